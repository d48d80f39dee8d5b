// Hostile bytes, streams and files through the command line (docs/hardening.md, "Hostile input"):
// endless lines and huge files fail fast in bounded memory (each run measured: wall time and peak
// RSS from wait4), a non-UTF-8 byte is one bad row, a log from a pipe or FIFO gives the file's
// result, a cut last row is not used, one wild timestamp costs one row, hostile URDFs are refused,
// and a number beyond a double in a JSON input names the file.
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "live_support.hpp"

namespace {

using Json = nlohmann::json;
using heft_cli_test::ReadFile;
using heft_cli_test::ReadLines;

std::string HostilePath(const std::string& name) {
  return Tmp(std::string("hostile_") + ::testing::UnitTest::GetInstance()->current_test_info()->name() + "_" + name);
}

struct Measured {
  int code = -1;          ///< exit code, or -signal
  double seconds = 0.0;   ///< wall time
  long peak_rss_kib = 0;  ///< of the process (wait4)
  std::string out;        ///< stdout and stderr
};

/// Runs `bash -c "exec heft ARGS"` (ARGS may hold redirections and process substitutions) with a
/// 30 s kill timer, and measures heft's own peak RSS. Outside a sanitizer build the address space is
/// capped at 2 GB, so that a heft without the bounds fails instead of filling the machine.
/// The peak comes from a small Python process in between, which starts bash and reads its children's
/// peak (RUSAGE_CHILDREN): a process forked from this test process, however it then execs, keeps the
/// test process's resident size as its own peak (Linux carries ru_maxrss across fork and exec), which
/// after heavy suites in one gtest process exceeds the bound by itself.
Measured RunMeasured(const std::string& args) {
  const std::string out_path = HostilePath("run.out"), result_path = HostilePath("run.result");
  std::string limit;
#if !defined(__SANITIZE_ADDRESS__)
  if (!HeftIsSanitized()) limit = "ulimit -v 2000000; ";
#endif
  const std::string script = limit + "exec " + HeftPath() + " " + args;
  const char* measure =
      "import resource, subprocess, sys\n"
      "try:\n"
      "    code = subprocess.run(sys.argv[2:], timeout=30).returncode\n"
      "except subprocess.TimeoutExpired:\n"
      "    code = -9\n"
      "open(sys.argv[1], 'w').write('%d %d' % (code, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss))\n";
  std::filesystem::remove(result_path);
  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int out = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(out, STDOUT_FILENO);
    ::dup2(out, STDERR_FILENO);
    ::execlp("python3", "python3", "-c", measure, result_path.c_str(), "/bin/bash", "-c", script.c_str(),
             static_cast<char*>(nullptr));
    ::_exit(127);
  }
  Measured m;
  int status = 0;
  ::waitpid(pid, &status, 0);
  m.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  m.out = ReadFile(out_path);
  std::istringstream result(ReadFile(result_path));
  if (!(result >> m.code >> m.peak_rss_kib)) {
    ADD_FAILURE() << "the measuring python3 failed (status " << status << "): " << m.out;
  }
  return m;
}

/// A sensor-frame log of the hammer, 10 s at 1 kHz, as heft simulate writes it.
std::string SimulatedLog() {
  const std::string log = HostilePath("log.csv");
  const CliRun sim = Heft("simulate --robot ur5e --payload hammer --frame sensor --sensor nadeau-low --duration 10 -q -o " +
                          log);
  EXPECT_EQ(sim.code, 0) << sim.out;
  return log;
}

std::vector<std::string> Lines(const std::string& path) {
  std::vector<std::string> lines;
  std::ifstream in(path, std::ios::binary);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

std::string Join(const std::vector<std::string>& lines, bool final_newline = true) {
  std::string s;
  for (std::size_t i = 0; i < lines.size(); ++i) s += lines[i] + (i + 1 < lines.size() || final_newline ? "\n" : "");
  return s;
}

std::string WriteText(const std::string& name, const std::string& text) {
  const std::string path = HostilePath(name);
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

void ExpectFastAndSmall(const Measured& m, const std::string& what, const std::string& message) {
  std::printf("%-58s exit %d, %.2f s, peak RSS %.1f MB\n", what.c_str(), m.code, m.seconds, m.peak_rss_kib / 1024.0);
  EXPECT_EQ(m.code, 1) << what << ": " << m.out;
  EXPECT_LT(m.seconds, 10.0) << what;
  EXPECT_LT(m.peak_rss_kib, 300 * 1024) << what;
  EXPECT_NE(m.out.find(message), std::string::npos) << what << ": " << m.out;
}

}  // namespace

// heft estimate, live, join and compensate on /dev/zero and on a 2 GB file of one line
// (sparse), and a robot YAML of 300 000 links, each fail within 10 s under 300 MB, naming the file.
TEST(HostileInputCli, EndlessLinesAndHugeFilesFailFastInBoundedMemory) {
  const std::string log = SimulatedLog();
  const std::string wrench = WriteText("w.csv", "t,fx,fy,fz,tx,ty,tz\n0,1,2,3,4,5,6\n");
  const std::string joints = WriteText("j.csv", "t,q1,q2,q3,q4,q5,q6\n0,0,0,0,0,0,0\n");
  const std::string payload = HostilePath("payload.json");
  ASSERT_EQ(Heft("estimate " + log + " -q -o " + payload).code, 0);
  const std::string sparse = HostilePath("sparse.csv");
  {
    const int fd = ::open(sparse.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::ftruncate(fd, off_t{2} << 30), 0);
    ::close(fd);
  }
  const std::string yaml = HostilePath("huge.yaml");
  {
    std::ofstream y(yaml);
    y << "name: big\ndh: standard\nlinks:\n";
    for (int i = 0; i < 300000; ++i) y << "  - {a: 0.1, alpha: 0, d: 0.1, mass: 1}\n";
  }
  const std::string out = HostilePath("out.csv");
  const std::string too_long = ":1: line longer than 1048576 bytes";
  for (const std::string& big : {std::string("/dev/zero"), sparse}) {
    ExpectFastAndSmall(RunMeasured("estimate " + big + " -q"), "estimate " + big, big + too_long);
    ExpectFastAndSmall(RunMeasured("live < " + big), "live < " + big, "stdin" + too_long);
    ExpectFastAndSmall(RunMeasured("join " + big + " " + joints + " -o " + out), "join " + big + " J", big + too_long);
    ExpectFastAndSmall(RunMeasured("join " + wrench + " " + big + " -o " + out), "join W " + big, big + too_long);
    ExpectFastAndSmall(RunMeasured("compensate " + big + " --payload " + payload + " -o " + out),
                       "compensate " + big, big + too_long);
  }
  ExpectFastAndSmall(RunMeasured("estimate " + log + " --robot " + yaml + " -q"), "estimate --robot 300 000-link YAML",
                     "larger than 1048576 bytes");
  ExpectFastAndSmall(RunMeasured("join " + wrench + " " + joints + " --robot " + yaml + " -o " + out),
                     "join --robot 300 000-link YAML", "larger than 1048576 bytes");
  std::filesystem::remove(sparse);
}

// Item 1: one 0xFF byte in a row is one bad row, counted and named with the byte escaped; heft
// estimate writes its result (exit 0) and heft live every report, all valid JSON.
TEST(HostileInputCli, NonUtf8ByteIsOneBadRow) {
  std::vector<std::string> lines = Lines(SimulatedLog());
  lines[501].insert(lines[501].find(',') + 1, "\xFF");
  const std::string bad = WriteText("ff.csv", Join(lines));
  const std::string result = HostilePath("ff.json");
  const CliRun r = Heft("estimate " + bad + " -q -o " + result);
  ASSERT_EQ(r.code, 0) << r.out;
  const Json j = Json::parse(ReadFile(result));
  EXPECT_EQ(j["samples_rejected"], 1);
  const std::string dump = j.dump();
  EXPECT_NE(dump.find(bad + ":502:2: column 'fx': bytes that are not UTF-8 text '\\\\xFF"), std::string::npos) << dump;

  const std::string live_out = HostilePath("ff.jsonl"), err = HostilePath("ff.err");
  heft_cli_test::LiveProcess live({"--report-every", "1", "-o", live_out}, live_out + ".stdout", err);
  ASSERT_TRUE(live.Write(Join(lines)));
  live.CloseInput();
  ASSERT_EQ(live.Wait(), 0) << ReadFile(err);
  const std::vector<Json> reports = ReadLines(live_out);
  ASSERT_GE(reports.size(), 9u);
  for (const Json& line : reports) EXPECT_EQ(line["live"]["report_failures"], 0) << line.dump();
  EXPECT_EQ(reports.back()["type"], "final");
  EXPECT_EQ(reports.back()["live"]["rows_skipped"], 1);

  // The same lines over UDP, ten to a datagram: the datagram with the byte costs its one row.
  const int probe = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(probe, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  ::getsockname(probe, reinterpret_cast<sockaddr*>(&a), &len);
  const int port = ntohs(a.sin_port);
  ::close(probe);
  const std::string udp_out = HostilePath("ff_udp.jsonl"), udp_err = HostilePath("ff_udp.err");
  std::filesystem::remove(udp_err);
  heft_cli_test::LiveProcess udp({"--udp", "127.0.0.1:" + std::to_string(port), "--header", lines[0], "--report-every",
                                  "1", "-o", udp_out},
                                 udp_out + ".stdout", udp_err);
  for (int waited = 0; ReadFile(udp_err).find("listening on udp") == std::string::npos && waited < 60000; waited += 10) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_NE(ReadFile(udp_err).find("listening on udp"), std::string::npos) << ReadFile(udp_err);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const int s = ::socket(AF_INET, SOCK_DGRAM, 0);
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  for (std::size_t i = 1; i < lines.size(); i += 10) {
    std::string datagram;
    for (std::size_t k = i; k < std::min(lines.size(), i + 10); ++k) datagram += lines[k] + "\n";
    ASSERT_GT(::sendto(s, datagram.data(), datagram.size(), 0, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ::close(s);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  udp.Signal(SIGTERM);
  ASSERT_EQ(udp.Wait(), 0) << ReadFile(udp_err);
  const std::vector<Json> udp_reports = ReadLines(udp_out);
  ASSERT_GE(udp_reports.size(), 2u);
  for (const Json& line : udp_reports) EXPECT_EQ(line["live"]["report_failures"], 0) << line.dump();
  EXPECT_EQ(udp_reports.back()["type"], "final");
  EXPECT_EQ(udp_reports.back()["live"]["rows_skipped"], 1);
}

// Item 4: a FIFO and a process substitution give the regular file's result (the default automatic
// cutoff reads the log twice).
TEST(HostileInputCli, FifoAndProcessSubstitutionGiveTheFileResult) {
  const std::string log = SimulatedLog();
  const std::string from_file = HostilePath("file.json"), from_subst = HostilePath("subst.json"),
                    from_fifo = HostilePath("fifo.json");
  ASSERT_EQ(Heft("estimate " + log + " -q -o " + from_file).code, 0);
  const Measured subst = RunMeasured("estimate <(cat " + log + ") -q -o " + from_subst);
  ASSERT_EQ(subst.code, 0) << subst.out;
  const std::string fifo = HostilePath("log.fifo");
  std::filesystem::remove(fifo);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  std::thread feeder([&] {
    std::ifstream in(log, std::ios::binary);
    std::ofstream f(fifo, std::ios::binary);
    f << in.rdbuf();
  });
  const Measured fifo_run = RunMeasured("estimate " + fifo + " -q -o " + from_fifo);
  feeder.join();
  ASSERT_EQ(fifo_run.code, 0) << fifo_run.out;
  const Json a = Json::parse(ReadFile(from_file));
  for (const std::string& other : {from_subst, from_fifo}) {
    const Json b = Json::parse(ReadFile(other));
    EXPECT_EQ(b["mass"], a["mass"]) << other;
    EXPECT_EQ(b["com"], a["com"]) << other;
    EXPECT_EQ(b["inertia_com"], a["inertia_com"]) << other;
    EXPECT_EQ(b["samples_used"], a["samples_used"]) << other;
  }
  std::filesystem::remove(fifo);
}

// Item 5: a last row cut mid-number, without its newline, is not used, and is named.
TEST(HostileInputCli, CutLastRowIsNotUsed) {
  std::vector<std::string> lines = Lines(SimulatedLog());
  const std::string whole = WriteText("whole.csv", Join(lines));
  std::string& last = lines.back();
  last.resize(last.size() - 7);  // the last number loses its last digits and still parses
  const std::string cut = WriteText("cut.csv", Join(lines, false));
  const std::string a = HostilePath("whole.json"), b = HostilePath("cut.json");
  ASSERT_EQ(Heft("estimate " + whole + " --cutoff none -q -o " + a).code, 0);
  const CliRun r = Heft("estimate " + cut + " --cutoff none -q -o " + b);
  ASSERT_EQ(r.code, 0) << r.out;
  const Json ja = Json::parse(ReadFile(a)), jb = Json::parse(ReadFile(b));
  EXPECT_EQ(jb["samples_rejected"], 1);
  EXPECT_EQ(jb["samples_used"].get<long>(), ja["samples_used"].get<long>() - 1);
  EXPECT_NE(jb.dump().find(cut + ":" + std::to_string(lines.size()) + ": the last line does not end in a newline"),
            std::string::npos)
      << jb["warnings"];
}

// Item 13: one t = 1e300 among 20 001 rows costs that row alone (not the 15 000 after it), with a
// "time" diagnostic naming it.
TEST(HostileInputCli, OneWildTimestampCostsOneRow) {
  std::string text = "t,fx,fy,fz,tx,ty,tz,sx,sy,sz,wx,wy,wz,dwx,dwy,dwz\n";
  char row[512];
  for (int i = 0; i <= 20000; ++i) {
    const double t = i == 5000 ? 1e300 : 0.001 * i;
    const double s = std::sin(0.002 * i), c = std::cos(0.0013 * i);
    std::snprintf(row, sizeof row, "%.17g,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,0,0,0\n", t,
                  2 * s, 2 * c, -6.8, 0.1 * c, -0.1 * s, 0.01, 2.9 * s, 2.9 * c, -6.8, 0.1 * s, 0.2 * c, 0.3, 0.0);
    text += row;
  }
  const std::string log = WriteText("wild.csv", text), result = HostilePath("wild.json");
  const CliRun r = Heft("estimate " + log + " --cutoff none -q -o " + result);
  ASSERT_EQ(r.code, 0) << r.out;
  const Json j = Json::parse(ReadFile(result));
  EXPECT_EQ(j["samples_rejected"], 1);
  EXPECT_EQ(j["samples_used"], 20000);
  bool time_diagnostic = false;
  for (const Json& d : j["diagnostics"]) {
    if (d["code"] == "time" && d["message"].get<std::string>().find(":5002:1:") != std::string::npos) {
      time_diagnostic = true;
    }
  }
  EXPECT_TRUE(time_diagnostic) << j["diagnostics"].dump();
}

// Item 14: 50 000 nested URDF elements are refused (not a segfault); a URDF link mass of nan or
// 1e999 (which urdfdom reports on the console and then drops, with the link's whole <inertial>) is
// refused by heft estimate and heft simulate, naming the file and the link.
TEST(HostileInputCli, HostileUrdfsAreRefused) {
  std::string deep = "<robot name=\"r\">";
  for (int i = 0; i < 50000; ++i) deep += "<a>";
  for (int i = 0; i < 50000; ++i) deep += "</a>";
  const std::string deep_path = WriteText("deep.urdf", deep + "</robot>\n");
  const Measured d =
      RunMeasured("simulate --robot " + deep_path + " --payload hammer --duration 1 -q -o " + HostilePath("deep.csv"));
  EXPECT_EQ(d.code, 1) << d.out;
  EXPECT_NE(d.out.find("nested more than 100 deep"), std::string::npos) << d.out;

  const auto urdf = [](const std::string& mass) {
    std::string s = "<robot name=\"m\">\n<link name=\"base\"/>\n";
    std::string prev = "base";
    for (int i = 1; i <= 6; ++i) {
      const std::string n = std::to_string(i);
      s += "<link name=\"l" + n + "\"><inertial><mass value=\"" + (i == 3 ? mass : std::string("1")) +
           "\"/><inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/></inertial></link>\n";
      s += "<joint name=\"j" + n + "\" type=\"revolute\"><parent link=\"" + prev + "\"/><child link=\"l" + n +
           "\"/><origin xyz=\"0 0 0.1\" rpy=\"" + (i % 2 ? "1.5708 0 0" : "0 1.5708 0") +
           "\"/><axis xyz=\"0 0 1\"/><limit lower=\"-3\" upper=\"3\" effort=\"100\" velocity=\"3\"/></joint>\n";
      prev = "l" + n;
    }
    return s + "</robot>\n";
  };
  const std::string good = WriteText("good.urdf", urdf("1"));
  const std::string log = HostilePath("urdf_log.csv");
  const CliRun sim = Heft("simulate --robot " + good + " --payload hammer --duration 2 -q -o " + log);
  ASSERT_EQ(sim.code, 0) << sim.out;
  for (const std::string mass : {"nan", "1e999"}) {
    const std::string bad = WriteText("mass.urdf", urdf(mass));
    const CliRun s = Heft("simulate --robot " + bad + " --payload hammer --duration 2 -q -o " + HostilePath("bad.csv"));
    EXPECT_EQ(s.code, 1) << mass << ": " << s.out;
    EXPECT_NE(s.out.find(bad + ": urdfdom could not read all of the file"), std::string::npos) << s.out;
    EXPECT_NE(s.out.find("l3"), std::string::npos) << s.out;
    const CliRun e = Heft("estimate " + log + " --robot " + bad + " -q");
    EXPECT_EQ(e.code, 1) << mass << ": " << e.out;
    EXPECT_NE(e.out.find(bad + ": urdfdom could not read all of the file"), std::string::npos) << e.out;
  }
}

// Item 16 (the readers' part): a number beyond a double (1e400) in heft report's result JSON or
// trace, or in simulate --compliant's item JSON, is an error naming the file.
TEST(HostileInputCli, NumberBeyondADoubleNamesTheFile) {
  const std::string log = SimulatedLog();
  const std::string result = HostilePath("result.json"), trace = HostilePath("trace.csv");
  ASSERT_EQ(Heft("estimate " + log + " --method rls --trace " + trace + " -q -o " + result).code, 0);
  std::string text = ReadFile(result);
  const std::size_t mass = text.find("\"mass\"");
  ASSERT_NE(mass, std::string::npos);
  const std::size_t colon = text.find(':', mass), end = text.find_first_of(",}", colon);
  text.replace(colon + 1, end - colon - 1, " 1e400");
  const std::string huge = WriteText("huge_result.json", text);
  const CliRun r = Heft("report " + huge + " -q -o " + HostilePath("report.html"));
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find(huge + ": not a valid JSON"), std::string::npos) << r.out;

  std::vector<std::string> lines = Lines(trace);
  ASSERT_GT(lines.size(), 3u);
  {
    std::stringstream fields(lines[2]);
    std::string first, rest;
    std::getline(fields, first, ',');
    std::size_t n = 1;
    for (std::string f; std::getline(fields, f, ',');) ++n;
    std::string row = first;
    for (std::size_t k = 1; k < n; ++k) row += ",1e400";
    lines[2] = row;
  }
  const std::string huge_trace = WriteText("huge_trace.csv", Join(lines));
  const CliRun t = Heft("report " + result + " --trace " + huge_trace + " -q -o " + HostilePath("report.html"));
  EXPECT_EQ(t.code, 1) << t.out;
  EXPECT_NE(t.out.find(huge_trace + ":3: column"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("beyond the range of a double"), std::string::npos) << t.out;

  const std::string item = WriteText("item.json",
                                     "{\"pivot\": [0, 0, 0.1], \"stiffness\": 1e400, \"damping\": 0.01, \"item\": "
                                     "{\"mass\": 0.1, \"com\": [0, 0, 0.05], \"inertia_pivot\": [1e-4, 0, 0, 1e-4, 0, "
                                     "1e-4]}}");
  const CliRun c = Heft("simulate --robot ur5e --payload hammer --compliant " + item + " --duration 1 -q -o " +
                        HostilePath("compliant.csv"));
  EXPECT_EQ(c.code, 1) << c.out;
  EXPECT_NE(c.out.find(item + ": not valid JSON"), std::string::npos) << c.out;
}
