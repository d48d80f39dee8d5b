// Every writer of the command line through the one output module (heft/io/output_file.hpp,
// docs/hardening.md "Output files"), run as a user runs heft: the input refused as the output, no
// exit 0 after output was lost (a full disk, a file-size limit, a closed pipe), symlinks, device
// nodes and FIFOs, concurrent runs writing one file, and heft live --resume appending to its lines,
// also when killed at random moments. The library side is tests/io/output_file_test.cpp.
#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "live_support.hpp"

namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;
using heft_cli_test::ExpectSameEstimate;
using heft_cli_test::LiveProcess;
using heft_cli_test::LogLines;
using heft_cli_test::ReadFile;
using heft_cli_test::WriteFile;

/// A fresh directory of this test's own.
std::string Dir() {
  const std::string d = Tmp(std::string("out_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

/// How a child heft runs.
struct Child {
  std::string stdin_path = "/dev/null";
  std::string stdout_path;          // "" : a file beside stderr's
  bool stdout_closed_pipe = false;  // a pipe whose reader has gone
  long fsize_limit = -1;            // RLIMIT_FSIZE in bytes, -1: none
  bool ignore_sigxfsz = false;      // as a parent that ignores it would leave it (inherited over exec)
  bool ignore_sigpipe = false;
};

struct Ran {
  int code;  // exit code, or −signal
  std::string err;
};

Ran RunHeft(const std::vector<std::string>& args, const Child& c = {}) {
  const std::string err_path = Tmp("out_child.err." + std::to_string(::getpid()));
  const std::string out_path = c.stdout_path.empty() ? err_path + ".stdout" : c.stdout_path;
  int dead[2] = {-1, -1};
  if (c.stdout_closed_pipe) {
    EXPECT_EQ(::pipe(dead), 0);
    ::close(dead[0]);
  }
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int in = ::open(c.stdin_path.c_str(), O_RDONLY);
    ::dup2(in, STDIN_FILENO);
    if (c.stdout_closed_pipe) {
      ::dup2(dead[1], STDOUT_FILENO);
    } else {
      const int out = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(out, STDOUT_FILENO);
    }
    const int err = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(err, STDERR_FILENO);
    if (c.ignore_sigxfsz) ::signal(SIGXFSZ, SIG_IGN);
    if (c.ignore_sigpipe) ::signal(SIGPIPE, SIG_IGN);
    if (c.fsize_limit >= 0) {
      const rlimit limit{static_cast<rlim_t>(c.fsize_limit), static_cast<rlim_t>(c.fsize_limit)};
      ::setrlimit(RLIMIT_FSIZE, &limit);
    }
    const std::string heft = HeftPath();
    std::vector<std::string> all = {heft};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(heft.c_str(), argv.data());
    ::_exit(127);
  }
  if (dead[1] >= 0) ::close(dead[1]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status), ReadFile(err_path)};
}

std::string JoinLines(const std::vector<std::string>& args) {
  std::string s;
  for (const std::string& a : args) s += a + " ";
  return s;
}

/// The inputs the commands below read, made once per test directory.
struct Inputs {
  std::string log, result, wrench, joints;
};

Inputs MakeInputs(const std::string& dir) {
  Inputs in;
  in.log = dir + "/log.csv";
  fs::copy_file(heft_cli_test::WriteHammerLog("out_inputs_log.csv", 3.0, 1000.0, 5), in.log,
                fs::copy_options::overwrite_existing);
  in.result = dir + "/result.json";
  const CliRun r = Heft("estimate " + in.log + " --bias -q -o " + in.result);
  EXPECT_EQ(r.code, 0) << r.out;
  in.wrench = dir + "/wrench.csv";
  in.joints = dir + "/joints.csv";
  std::string w = "t,fx,fy,fz,tx,ty,tz\n", j = "t,q1,q2\n";
  for (int i = 0; i <= 200; ++i) {
    const double t = i * 0.01;
    w += std::to_string(t) + ",1,2,3,0.1,0.2,0.3\n";
    j += std::to_string(t) + "," + std::to_string(0.1 * t) + "," + std::to_string(-0.2 * t) + "\n";
  }
  WriteFile(in.wrench, w);
  WriteFile(in.joints, j);
  return in;
}

/// Every writer of the command line, writing `out` (the command's -o or the named option).
std::vector<std::vector<std::string>> Writers(const Inputs& in, const std::string& out) {
  return {
      {"estimate", in.log, "-q", "-o", out},
      {"estimate", in.log, "-q", "--trace", out},
      {"compensate", in.log, "--payload", in.result, "-q", "-o", out},
      {"export", in.result, "--to", "yaml", "-o", out},
      {"report", in.result, "-q", "-o", out},
      {"join", in.wrench, in.joints, "-o", out},
      {"simulate", "--robot", "ur5e", "--payload", "hammer", "--duration", "0.5", "-q", "-o", out},
      {"excite", "--robot", "ur5e", "--harmonics", "2", "--max-evals", "5", "--starts", "1", "-q", "-o", out},
  };
}

bool IsRegularFile(const std::string& p) {
  struct stat st {};
  return ::lstat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

// `-o` naming the input (also through a hard link or a symlink) is refused with exit
// 1 before anything is written; the input stays byte for byte.
TEST(OutputCli, TheInputIsRefusedAsTheOutput) {
  const std::string dir = Dir();
  const Inputs in = MakeInputs(dir);
  ASSERT_EQ(::link(in.log.c_str(), (dir + "/hard.csv").c_str()), 0);
  fs::create_symlink("log.csv", dir + "/soft.csv");
  const std::string log_bytes = ReadFile(in.log), result_bytes = ReadFile(in.result);
  const std::string wrench_bytes = ReadFile(in.wrench), joint_bytes = ReadFile(in.joints);
  struct Case {
    std::vector<std::string> args;
    std::string stdin_path;
  };
  const std::vector<Case> cases = {
      {{"compensate", in.log, "--payload", in.result, "-o", in.log}, ""},
      {{"compensate", in.log, "--payload", in.result, "-o", dir + "/hard.csv"}, ""},
      {{"compensate", in.log, "--payload", in.result, "-o", in.result}, ""},
      {{"join", in.wrench, in.joints, "-o", in.wrench}, ""},
      {{"join", in.wrench, in.joints, "-o", in.joints}, ""},
      {{"estimate", in.log, "-o", in.log}, ""},
      {{"estimate", in.log, "-o", dir + "/soft.csv"}, ""},
      {{"estimate", in.log, "--trace", in.log}, ""},
      {{"export", in.result, "--to", "urdf", "-o", in.result}, ""},
      {{"report", in.result, "-o", in.result}, ""},
      {{"live", "-o", in.log}, in.log},
      {{"live", "--final", in.log}, in.log},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(JoinLines(c.args));
    Child child;
    if (!c.stdin_path.empty()) child.stdin_path = c.stdin_path;
    const Ran r = RunHeft(c.args, child);
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_NE(r.err.find("(the same file); write the output elsewhere"), std::string::npos) << r.err;
    EXPECT_EQ(ReadFile(in.log), log_bytes);
    EXPECT_EQ(ReadFile(in.result), result_bytes);
    EXPECT_EQ(ReadFile(in.wrench), wrench_bytes);
    EXPECT_EQ(ReadFile(in.joints), joint_bytes);
    EXPECT_TRUE(fs::is_symlink(dir + "/soft.csv"));
  }
}

/// A full device of the test's own (mknod c 1 7, as /dev/full), so that an old heft that replaced
/// device nodes could not replace the system's; "" when mknod is not permitted.
std::string OwnFullDevice(const std::string& dir) {
  const std::string dev = dir + "/full";
  return ::mknod(dev.c_str(), S_IFCHR | 0666, makedev(1, 7)) == 0 ? dev : "";
}

// A full disk (ENOSPC: /dev/full) on standard output or -o makes
// every command exit 1 (heft live and heft export exited 0).
TEST(OutputCli, NoCommandExitsZeroOnAFullDisk) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  const std::string dir = Dir();
  const Inputs in = MakeInputs(dir);
  Child to_full;
  to_full.stdout_path = "/dev/full";
  Child live_in = to_full;
  live_in.stdin_path = in.log;
  struct Case {
    std::vector<std::string> args;
    Child child;
  };
  std::vector<Case> cases = {
      {{"live"}, live_in},
      {{"live", "--compensate"}, live_in},
      {{"export", in.result, "--to", "yaml"}, to_full},
      {{"export", in.result, "--to", "yaml", "-o", "-"}, to_full},
      {{"estimate", in.log}, to_full},
      {{"estimate", in.log, "-q", "-o", "-"}, to_full},
      {{"compensate", in.log, "--payload", in.result, "-q", "-o", "-"}, to_full},
      {{"--help"}, to_full},
  };
  const std::string full = OwnFullDevice(dir);
  if (!full.empty()) {
    Child quiet;
    quiet.stdin_path = in.log;
    cases.push_back({{"live", "-o", full}, quiet});
    cases.push_back({{"live", "--final", full, "-o", dir + "/lines.jsonl"}, quiet});
    for (const auto& w : Writers(in, full)) cases.push_back({w, Child{}});
  }
  for (const Case& c : cases) {
    SCOPED_TRACE(JoinLines(c.args));
    const Ran r = RunHeft(c.args, c.child);
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_NE(r.err.find("No space left on device"), std::string::npos) << r.err;
  }
  if (!full.empty()) {
    struct stat st {};
    ASSERT_EQ(::lstat(full.c_str(), &st), 0);
    EXPECT_TRUE(S_ISCHR(st.st_mode)) << "the device was replaced";
  }
}

// Under a file-size limit (RLIMIT_FSIZE; SIGXFSZ ignored, as a
// parent may leave it, or not) every writer exits 1 naming EFBIG; heft live's lines end with a whole line
// (it left a half line and exited 0), and an atomic writer leaves no file. With SIGXFSZ at its
// default heft ignores it itself: the same.
TEST(OutputCli, NoCommandExitsZeroUnderAFileSizeLimit) {
  const std::string dir = Dir();
  const Inputs in = MakeInputs(dir);
  for (const bool parent_ignores : {true, false}) {
    SCOPED_TRACE(parent_ignores ? "SIGXFSZ ignored by the parent" : "SIGXFSZ at its default");
    Child limited;
    limited.fsize_limit = 40000;  // room for a few lines (an estimate line is about 8 KB, a contact line 150 B)
    limited.ignore_sigxfsz = parent_ignores;
    limited.stdout_path = "/dev/null";
    limited.stdin_path = in.log;
    const std::string lines = dir + "/lines.jsonl";
    std::remove(lines.c_str());
    const Ran live = RunHeft({"live", "--compensate", "-o", lines}, limited);
    EXPECT_EQ(live.code, 1) << live.err;
    EXPECT_NE(live.err.find("File too large"), std::string::npos) << live.err;
    const std::string text = ReadFile(lines);
    ASSERT_FALSE(text.empty());
    EXPECT_LE(text.size(), 40000u);
    EXPECT_EQ(text.back(), '\n') << "a half line was left";
    for (const std::string& l : LogLines(lines)) EXPECT_NO_THROW((void)Json::parse(l)) << l;
    limited.stdin_path = "/dev/null";
    limited.fsize_limit = 3000;  // below every writer's output here (the result JSON is about 11 KB)
    for (const auto& w : Writers(in, dir + "/out")) {
      if (w[0] == "export") continue;  // its output fits in 3000 bytes: below
      SCOPED_TRACE(JoinLines(w));
      std::remove((dir + "/out").c_str());
      const Ran r = RunHeft(w, limited);
      EXPECT_EQ(r.code, 1) << r.err;
      EXPECT_NE(r.err.find("File too large"), std::string::npos) << r.err;
      EXPECT_FALSE(fs::exists(dir + "/out")) << "a partial file was left";
    }
    Child tiny = limited;
    tiny.fsize_limit = 100;
    std::remove((dir + "/out").c_str());
    const Ran exported = RunHeft({"export", in.result, "--to", "yaml", "-o", dir + "/out"}, tiny);
    EXPECT_EQ(exported.code, 1) << exported.err;
    EXPECT_FALSE(fs::exists(dir + "/out"));
  }
}

// A closed pipe on standard output (EPIPE; SIGPIPE ignored by the parent or not) makes
// every command exit 1 with the reason, never exit 0 (heft live and heft export did) and never die
// by the signal mid-line.
TEST(OutputCli, NoCommandExitsZeroIntoAClosedPipe) {
  const std::string dir = Dir();
  const Inputs in = MakeInputs(dir);
  for (const bool parent_ignores : {true, false}) {
    SCOPED_TRACE(parent_ignores ? "SIGPIPE ignored by the parent" : "SIGPIPE at its default");
    Child closed;
    closed.stdout_closed_pipe = true;
    closed.ignore_sigpipe = parent_ignores;
    Child live = closed;
    live.stdin_path = in.log;
    for (const auto& [args, child] : std::vector<std::pair<std::vector<std::string>, Child>>{
             {{"live"}, live},
             {{"export", in.result, "--to", "yaml"}, closed},
             {{"estimate", in.log}, closed},
             {{"compensate", in.log, "--payload", in.result, "-q", "-o", "-"}, closed}}) {
      SCOPED_TRACE(JoinLines(args));
      const Ran r = RunHeft(args, child);
      EXPECT_EQ(r.code, 1) << r.err;
      EXPECT_NE(r.err.find("Broken pipe"), std::string::npos) << r.err;
    }
  }
}

// heft live ends its run when its output is lost (a full device as -o, a stream that
// never ends): it exits 1 by itself, with the reason, after its final checkpoint; it ran on,
// discarding every line, for as long as the stream lasted.
TEST(OutputCli, LiveEndsItsRunWhenItsOutputIsLost) {
  std::signal(SIGPIPE, SIG_IGN);  // the write to the ended child's pipe must fail, not kill the test
  const std::string dir = Dir();
  const std::string full = OwnFullDevice(dir);
  if (full.empty()) GTEST_SKIP() << "mknod not permitted";
  const std::vector<std::string> lines = LogLines(heft_cli_test::WriteHammerLog("out_lost.csv", 30.0, 1000.0, 9));
  const std::string ckpt = dir + "/run.ckpt";
  LiveProcess live({"--checkpoint", ckpt, "-o", full}, dir + "/stdout", dir + "/stderr");
  const auto start = std::chrono::steady_clock::now();
  bool ended = false;
  for (std::size_t next = 0; next < lines.size() && !ended;) {
    std::string burst;
    for (std::size_t k = 0; k < 500 && next < lines.size(); ++k) burst += lines[next++];
    ended = !live.Write(burst);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));  // 25x real time: 30 s of stream in 1.2 s
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(ended) << "heft live still ran after the whole stream (" << seconds << " s)";
  EXPECT_EQ(live.Wait(), 1);
  const std::string err = ReadFile(dir + "/stderr");
  EXPECT_NE(err.find("No space left on device"), std::string::npos) << err;
  EXPECT_TRUE(fs::exists(ckpt)) << "no final checkpoint";
  std::printf("heft live with its output lost ended by itself after %.2f s of feeding\n", seconds);
}

// A symlink as the output is followed by every writer: the file it names gets the
// output, the link stays a link (the atomic writers replaced the link, compensate wrote through it).
TEST(OutputCli, EveryWriterFollowsASymlinkAndKeepsIt) {
  const std::string dir = Dir();
  const Inputs in = MakeInputs(dir);
  fs::create_directories(dir + "/real");
  const std::string real = dir + "/real/target", link = dir + "/link";
  fs::create_symlink("real/target", link);
  std::vector<std::pair<std::vector<std::string>, std::string>> cases;
  for (const auto& w : Writers(in, link)) cases.push_back({w, "/dev/null"});
  cases.push_back({{"live", "-o", link}, in.log});
  cases.push_back({{"live", "--final", link}, in.log});
  cases.push_back({{"live", "--checkpoint", link}, in.log});
  for (const auto& [args, stdin_path] : cases) {
    SCOPED_TRACE(JoinLines(args));
    WriteFile(real, "old");
    Child c;
    c.stdin_path = stdin_path;
    const Ran r = RunHeft(args, c);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(fs::is_symlink(link)) << "the link was replaced";
    EXPECT_TRUE(IsRegularFile(real));
    const std::string got = ReadFile(real);
    EXPECT_GT(got.size(), 10u);
    EXPECT_NE(got, "old");
    for (const auto& e : fs::directory_iterator(dir + "/real")) {
      EXPECT_EQ(e.path().filename(), "target") << "left beside it";
    }
  }
}

// A device node or a FIFO as the output is written in place and stays what it was
// (as root, -o /dev/null was replaced by a regular file). The null device is the test's own.
TEST(OutputCli, DeviceNodesAndFifosAreWrittenInPlace) {
  const std::string dir = Dir();
  const Inputs in = MakeInputs(dir);
  const std::string null = dir + "/null";
  if (::mknod(null.c_str(), S_IFCHR | 0666, makedev(1, 3)) == 0) {
    std::vector<std::pair<std::vector<std::string>, std::string>> cases;
    for (const auto& w : Writers(in, null)) cases.push_back({w, "/dev/null"});
    cases.push_back({{"live", "-o", null}, in.log});
    cases.push_back({{"live", "--resume", "--checkpoint", dir + "/c.ckpt", "-o", null}, in.log});
    cases.push_back({{"live", "--final", null}, in.log});
    for (const auto& [args, stdin_path] : cases) {
      SCOPED_TRACE(JoinLines(args));
      Child c;
      c.stdin_path = stdin_path;
      const Ran r = RunHeft(args, c);
      EXPECT_EQ(r.code, 0) << r.err;
      struct stat st {};
      ASSERT_EQ(::lstat(null.c_str(), &st), 0);
      ASSERT_TRUE(S_ISCHR(st.st_mode)) << "replaced by a regular file";
    }
  } else {
    std::printf("mknod not permitted (%s): the device case is left out\n", std::strerror(errno));
  }
  // A FIFO: the result JSON goes through it to its reader, and it stays a FIFO.
  const std::string fifo = dir + "/fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  std::string got;
  std::thread reader([&] { got = ReadFile(fifo); });
  const Ran r = RunHeft({"estimate", in.log, "-q", "-o", fifo});
  reader.join();
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NO_THROW(EXPECT_TRUE(Json::parse(got).contains("mass"))) << got.substr(0, 200);
  struct stat st {};
  ASSERT_EQ(::lstat(fifo.c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));
  for (const auto& e : fs::directory_iterator(dir)) {
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();
  }
}

// Runs writing one output at the same time each use their own temporary: all
// succeed, and a reader watching the file only ever sees a whole one (a shared NAME.tmp made 228 of
// 600 such runs fail "cannot replace").
TEST(OutputCli, ConcurrentRunsWritingOneOutputAllSucceed) {
  const std::string dir = Dir();
  const Inputs in = MakeInputs(dir);
  const std::string out = dir + "/same.yaml";
  ASSERT_EQ(Heft("export " + in.result + " --to yaml -o " + out).code, 0);
  const std::string expected = ReadFile(out);
  std::atomic<bool> done{false};
  std::atomic<int> reads{0}, torn{0};
  std::thread watcher([&] {
    while (!done.load()) {
      ++reads;
      if (ReadFile(out) != expected) ++torn;
    }
  });
  constexpr int kRuns = 60;
  std::vector<pid_t> pids;
  const std::string err = dir + "/err";
  const std::string heft = HeftPath();
  for (int i = 0; i < kRuns; ++i) {
    const pid_t pid = ::fork();
    if (pid == 0) {
      const int e = ::open((err + std::to_string(i)).c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(e, STDERR_FILENO);
      ::dup2(e, STDOUT_FILENO);
      ::execl(heft.c_str(), heft.c_str(), "export", in.result.c_str(), "--to", "yaml", "-o", out.c_str(),
              static_cast<char*>(nullptr));
      ::_exit(127);
    }
    pids.push_back(pid);
  }
  int failed = 0;
  std::string first;
  for (int i = 0; i < kRuns; ++i) {
    int status = 0;
    ::waitpid(pids[static_cast<std::size_t>(i)], &status, 0);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      if (failed++ == 0) first = ReadFile(err + std::to_string(i));
    }
  }
  done.store(true);
  watcher.join();
  std::printf("%d concurrent runs writing one file: %d failed; %d reads, %d of them not the whole file\n", kRuns,
              failed, reads.load(), torn.load());
  EXPECT_EQ(failed, 0) << first;
  EXPECT_EQ(torn.load(), 0);
  EXPECT_EQ(ReadFile(out), expected);
  for (const auto& e : fs::directory_iterator(dir)) {
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();
  }
}

// `heft live --resume -o LINES` appends: the lines of the interrupted run stay (they
// were truncated away), a partial last line it left is cut, and the resumed run ends with the
// estimate of an uninterrupted run.
TEST(OutputCli, LiveResumeAppendsToItsLinesAndCutsAPartialLastLine) {
  const std::string dir = Dir();
  const std::string log = heft_cli_test::WriteHammerLog("out_resume.csv", 4.0, 1000.0, 8);
  const std::vector<std::string> lines = LogLines(log);
  const std::string half = dir + "/half.csv";
  std::string first_half;
  for (std::size_t i = 0; i < lines.size() / 2; ++i) first_half += lines[i];
  WriteFile(half, first_half);
  const std::string whole = dir + "/whole.json";
  ASSERT_EQ(Heft("live --method rls --bias --final " + whole + " -o " + dir + "/whole.jsonl < " + log).code, 0);

  const std::string ckpt = dir + "/run.ckpt", out = dir + "/lines.jsonl", fin = dir + "/final.json";
  const CliRun first = Heft("live --method rls --bias --checkpoint " + ckpt + " --resume -o " + out + " < " + half);
  ASSERT_EQ(first.code, 0) << first.out;
  const std::string before = ReadFile(out);
  ASSERT_GT(std::count(before.begin(), before.end(), '\n'), 3);
  WriteFile(out, before + "{\"type\":\"estimate\",\"t\":2.1,\"ma");  // as a kill mid-write leaves it
  const CliRun second = Heft("live --method rls --bias --checkpoint " + ckpt + " --resume --final " + fin + " -o " +
                             out + " < " + log);
  ASSERT_EQ(second.code, 0) << second.out;
  const std::string after = ReadFile(out);
  ASSERT_GT(after.size(), before.size());
  EXPECT_EQ(after.substr(0, before.size()), before) << "the interrupted run's lines were lost";
  for (const std::string& l : LogLines(out)) EXPECT_NO_THROW((void)Json::parse(l)) << l;
  EXPECT_EQ(Json::parse(LogLines(out).back())["type"], "final");
  ExpectSameEstimate(Json::parse(ReadFile(whole)), Json::parse(ReadFile(fin)));
  // Without --resume the lines start afresh.
  ASSERT_EQ(Heft("live --method rls -o " + out + " < " + half).code, 0);
  EXPECT_NE(ReadFile(out).substr(0, before.size()), before);
}

// `heft live --checkpoint C --resume -o OUT` killed at 20 random moments, each run
// resumed from the previous one's checkpoint with the stream replayed from its start, and a last run
// to the end: OUT keeps every whole line each killed run had written, in order, holds only whole
// JSON lines, and the last run ends with the uninterrupted run's estimate.
TEST(OutputCli, LiveKilledAt20RandomMomentsKeepsEveryLineAndEndsWithTheUninterruptedEstimate) {
  std::signal(SIGPIPE, SIG_IGN);  // a write to a killed child's pipe must fail, not kill the test
  const std::string dir = Dir();
  const std::string log = heft_cli_test::WriteHammerLog("out_kill.csv", 12.0, 1000.0, 12);
  const std::vector<std::string> lines = LogLines(log);
  const std::vector<std::string> estimation = {"--method", "rls", "--bias", "--compensate", "--report-every", "0.1"};
  const std::string whole = dir + "/whole.json";
  ASSERT_EQ(Heft("live " + JoinLines(estimation) + "--final " + whole + " -o " + dir + "/whole.jsonl < " + log).code,
            0);

  const std::string ckpt = dir + "/run.ckpt", out = dir + "/lines.jsonl";
  std::mt19937 rng(20261224);
  std::uniform_real_distribution<double> kill_at(0.2, 1.2);
  std::string kept;  // the whole lines OUT held after the previous kill
  int partial_lines_left = 0;
  for (int trial = 0; trial < 20; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    std::vector<std::string> args = estimation;
    args.insert(args.end(), {"--checkpoint", ckpt, "--checkpoint-every", "0.05", "--resume", "-o", out});
    const double deadline = kill_at(rng);
    {
      LiveProcess live(args, dir + "/stdout", dir + "/stderr");
      const auto start = std::chrono::steady_clock::now();
      std::size_t next = 0;
      // 10x real time: 50 lines every 5 ms of a 1 kHz stream.
      while (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() < deadline &&
             next < lines.size()) {
        std::string burst;
        for (std::size_t k = 0; k < 50 && next < lines.size(); ++k) burst += lines[next++];
        ASSERT_TRUE(live.Write(burst)) << ReadFile(dir + "/stderr");
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
      live.Signal(SIGKILL);
      ASSERT_EQ(live.Wait(), -SIGKILL) << ReadFile(dir + "/stderr");
    }
    const std::string now = ReadFile(out);
    ASSERT_GE(now.size(), kept.size());
    ASSERT_EQ(now.substr(0, kept.size()), kept) << "lines written before an earlier kill were lost";
    const std::size_t nl = now.rfind('\n');
    kept = nl == std::string::npos ? std::string() : now.substr(0, nl + 1);
    partial_lines_left += kept.size() < now.size() ? 1 : 0;
  }
  const std::string fin = dir + "/final.json";
  const CliRun last = Heft("live " + JoinLines(estimation) + "--checkpoint " + ckpt + " --resume --final " + fin +
                           " -o " + out + " < " + log);
  ASSERT_EQ(last.code, 0) << last.out;
  const std::string all = ReadFile(out);
  ASSERT_EQ(all.substr(0, kept.size()), kept) << "the last run lost earlier lines";
  std::size_t count = 0;
  for (const std::string& l : LogLines(out)) {
    ASSERT_NO_THROW((void)Json::parse(l)) << l;
    ++count;
  }
  EXPECT_EQ(Json::parse(LogLines(out).back())["type"], "final");
  ExpectSameEstimate(Json::parse(ReadFile(whole)), Json::parse(ReadFile(fin)));
  std::printf("20 SIGKILLs of heft live --resume -o: %zu whole lines kept across the runs (%zu bytes before the last "
              "run), %d kills left a partial last line (cut by the next run)\n",
              count, kept.size(), partial_lines_left);
}

}  // namespace
