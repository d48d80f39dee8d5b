// heft live, run as a driver would run it: a process fed through a pipe (or UDP, or a fake Net F/T),
// its JSON lines read back: it keeps up with 7 kHz for 60 s with flat memory and the same estimate
// as heft estimate, and killed and resumed from its checkpoint it ends as the uninterrupted run.
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "live_io.hpp"
#include "live_support.hpp"
#include "heft/model/rigid_payload.hpp"
#include "heft/sim/synthetic_log.hpp"
#include "heft/robot/robot.hpp"
#include "heft/robot/robot_loader.hpp"
#include "heft/sim/payload_source.hpp"
#include "support/fake_netft.hpp"

namespace {

using Json = nlohmann::json;

using heft_cli_test::ExpectSameEstimate;
using heft_cli_test::LiveProcess;
using heft_cli_test::LogLines;
using heft_cli_test::ReadFile;
using heft_cli_test::ReadLines;

std::string WriteLog(const std::string& name, double duration_s, double rate_hz, std::uint64_t seed = 7) {
  return heft_cli_test::WriteHammerLog(name, duration_s, rate_hz, seed);
}

TEST(LiveCli, FinalEstimateEqualsHeftEstimateForEveryMethod) {
  const std::string log = WriteLog("live_same.csv", 6.0, 1000.0);
  for (const std::string method : {"batch", "rls", "rtls", "kf"}) {
    SCOPED_TRACE(method);
    const std::string est = Tmp("live_same_" + method + ".json"), fin = Tmp("live_same_final_" + method + ".json");
    const std::string extra = method == "kf" ? " --process-noise 1e-4,1e-5,1e-6" : method == "rtls" ? " --noise-accel 0.02" : "";
    ASSERT_EQ(Heft("estimate " + log + " --cutoff none --bias --method " + method + extra + " -q -o " + est).code, 0);
    const std::string out = Tmp("live_same_" + method + ".jsonl");
    const CliRun r = Heft("live --bias --method " + method + extra + " --final " + fin + " -o " + out + " < " + log);
    ASSERT_EQ(r.code, 0) << r.out;
    const Json a = Json::parse(ReadFile(est));
    ExpectSameEstimate(a, Json::parse(ReadFile(fin)));
    const std::vector<Json> lines = ReadLines(out);
    ASSERT_GE(lines.size(), 10u);  // an estimate every 0.5 s of stream time, and the final one
    EXPECT_EQ(lines.back()["type"], "final");
    EXPECT_EQ(lines[3]["type"], "estimate");
    // The final line carries the result's keys too, equal to heft estimate's.
    Json final_line = lines.back();
    ExpectSameEstimate(a, final_line);
    EXPECT_EQ(final_line["live"]["rows_read"], a["rows_read"]);
  }
}

TEST(LiveCli, MalformedLinesAreSkippedCountedAndNamed) {
  const std::vector<std::string> lines = LogLines(WriteLog("live_bad_src.csv", 3.0, 1000.0));
  std::string text;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    text += lines[i];
    if (i == 100) text += "1.2,abc,3\n";  // line 102 of the stream (the header is line 1)
    if (i == 900) text += "not,a,number,at,all,,,,,,,,,,,,,,\n";
  }
  const std::string log = Tmp("live_bad.csv");
  std::ofstream(log) << text;
  const std::string est = Tmp("live_bad_est.json"), out = Tmp("live_bad.jsonl");
  ASSERT_EQ(Heft("estimate " + log + " --cutoff none -q -o " + est).code, 0);
  const CliRun r = Heft("live -o " + out + " < " + log);
  ASSERT_EQ(r.code, 0) << r.out;
  const Json final_line = ReadLines(out).back();
  EXPECT_EQ(final_line["rows_skipped"], 2);
  ASSERT_EQ(final_line["row_errors"].size(), 2u);
  EXPECT_NE(final_line["row_errors"][0].get<std::string>().find("stdin:102:2: column 'fx'"), std::string::npos)
      << final_line["row_errors"][0];
  const Json a = Json::parse(ReadFile(est));
  EXPECT_EQ(final_line["phi"], a["phi"]);
  EXPECT_EQ(final_line["samples_used"], a["samples_used"]);
  // --strict makes the first one fatal.
  const CliRun strict = Heft("live --strict -o " + out + " < " + log);
  EXPECT_EQ(strict.code, 1);
  EXPECT_NE(strict.out.find("stdin:102:2: column 'fx'"), std::string::npos) << strict.out;
}

// The reader parses ahead of the estimator (batches of rows handed to the estimator's thread), but
// every line counts the rows as of its own sample: rows_read the good rows up to it, rows_skipped and
// row_errors the bad lines before it, as a reader in step with the estimator would.
TEST(LiveCli, EveryLineCountsTheRowsUpToItsOwnSample) {
  const std::vector<std::string> lines = LogLines(WriteLog("live_counts_src.csv", 3.0, 1000.0));
  std::string text = lines[0];
  std::vector<double> good_t;        // times of the good rows, in order
  std::vector<std::size_t> bad_before;  // per good row: bad lines before it
  std::size_t bad = 0;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    if (i % 250 == 0) {
      text += "1.5,abc,3\n";
      ++bad;
    }
    text += lines[i];
    good_t.push_back(std::stod(lines[i]));
    bad_before.push_back(bad);
  }
  const std::string log = Tmp("live_counts.csv"), out = Tmp("live_counts.jsonl");
  std::ofstream(log) << text;
  const CliRun r = Heft("live --report-every 0.1 -o " + out + " < " + log);
  ASSERT_EQ(r.code, 0) << r.out;
  const std::vector<Json> got = ReadLines(out);
  std::size_t checked = 0;
  for (const Json& j : got) {
    if (j["type"] != "estimate") continue;
    const double t = j["t"].get<double>();
    const std::size_t k = static_cast<std::size_t>(std::upper_bound(good_t.begin(), good_t.end(), t) - good_t.begin());
    ASSERT_GT(k, 0u);
    EXPECT_EQ(j["live"]["rows_read"].get<std::size_t>(), k) << "t " << t;
    EXPECT_EQ(j["rows_read"].get<std::size_t>(), k) << "t " << t;
    EXPECT_EQ(j["rows_skipped"].get<std::size_t>(), bad_before[k - 1]) << "t " << t;
    EXPECT_EQ(j["row_errors"].size(), std::min<std::size_t>(bad_before[k - 1], 20)) << "t " << t;
    ++checked;
  }
  EXPECT_GT(checked, 20u);
  const Json& final_line = got.back();
  ASSERT_EQ(final_line["type"], "final");
  EXPECT_EQ(final_line["rows_read"].get<std::size_t>(), good_t.size());
  EXPECT_EQ(final_line["rows_skipped"].get<std::size_t>(), bad);
}

// A 7 kHz stream for 60 s through a pipe, paced in real time.
TEST(LiveCli, KeepsUpWithA7kHzStreamFor60sWithFlatMemory) {
#if defined(__SANITIZE_ADDRESS__)
  // Under scripts/sanitize.sh heft runs 5-10x slower and ASan's quarantine holds freed memory back
  // (measured: 83 us per sample, RSS +23 MiB in 50 s): keeping up and flat memory cannot be judged.
  // The live code paths are exercised by the other LiveCli tests.
  GTEST_SKIP() << "a real-time and memory test; meaningless in an AddressSanitizer build";
#endif
  const double rate = 7000.0, duration = 60.0;
  const std::string log = WriteLog("live_7k.csv", duration, rate, 21);
  const std::vector<std::string> lines = LogLines(log);
  const std::string out = Tmp("live_7k.jsonl"), err = Tmp("live_7k.err"), fin = Tmp("live_7k_final.json");
  LiveProcess live({"--method", "rls", "--bias", "--report-every", "1", "--final", fin, "-o", out}, out + ".stdout", err);
  // Feed at 7 kHz by the wall clock, in 5 ms bursts (35 lines), as a driver's loop would.
  const auto start = std::chrono::steady_clock::now();
  ASSERT_TRUE(live.Write(lines[0]));
  std::size_t next = 1;
  double worst_behind_s = 0.0;
  while (next < lines.size()) {
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const std::size_t due = std::min(lines.size(), 1 + static_cast<std::size_t>(elapsed * rate));
    std::string burst;
    for (; next < due; ++next) burst += lines[next];
    if (!burst.empty()) ASSERT_TRUE(live.Write(burst));
    worst_behind_s = std::max(worst_behind_s, elapsed - static_cast<double>(next - 1) / rate);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const double feed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  live.CloseInput();
  ASSERT_EQ(live.Wait(), 0) << ReadFile(err);
  const std::vector<Json> reports = ReadLines(out);
  ASSERT_GE(reports.size(), 55u);
  // Backlog: bytes waiting in the pipe when each report was written. A heft that keeps up reads
  // every burst as it comes (a 5 ms burst is ~35 lines, ~18 kB); one that falls behind lets the
  // pipe fill to its 64 KiB and then holds up the feeder.
  std::vector<double> backlog, rss, cost, lag;
  for (const Json& j : reports) {
    backlog.push_back(j["live"]["input_backlog_bytes"].get<double>());
    rss.push_back(j["live"]["rss_kib"].get<double>());
    cost.push_back(j["live"]["cpu_per_sample_us"].get<double>());
    lag.push_back(j["live"]["lag_s"].get<double>());
  }
  const double max_backlog = *std::max_element(backlog.begin(), backlog.end());
  const double rss_10s = rss[10], rss_end = rss[rss.size() - 2];
  std::vector<double> sorted_cost(cost.begin() + 1, cost.end());
  std::sort(sorted_cost.begin(), sorted_cost.end());
  const double lag_10s = lag[10], lag_end = lag[lag.size() - 2];
  std::printf("7 kHz for %.1f s (fed in %.2f s, feeder at most %.3f s behind): %zu reports, max backlog %.0f bytes, "
              "rss %.0f KiB at 10 s -> %.0f KiB at the end, cpu per sample median %.2f us, lag %.4f s at 10 s -> %.4f s "
              "at the end, output lines dropped %s\n",
              duration, feed_s, worst_behind_s, reports.size(), max_backlog, rss_10s, rss_end,
              sorted_cost[sorted_cost.size() / 2], lag_10s, lag_end, reports.back()["live"]["output_lines_dropped"].dump().c_str());
  EXPECT_LT(max_backlog, 32768.0) << "heft live fell behind the stream";
  EXPECT_LT(lag_end - lag_10s, 0.5) << "the time behind the stream grew";
  EXPECT_LT(rss_end - rss_10s, 1024.0) << "memory grew by more than 1 MiB over 50 s";
  // One core at 7 kHz gives 143 us per sample; heft must leave most of it.
  EXPECT_LT(sorted_cost[sorted_cost.size() / 2], 40.0);
  EXPECT_EQ(reports.back()["live"]["output_lines_dropped"], 0);
  // The final estimate equals heft estimate's on the same log.
  const std::string est = Tmp("live_7k_est.json");
  ASSERT_EQ(Heft("estimate " + log + " --cutoff none --method rls --bias -q -o " + est).code, 0);
  ExpectSameEstimate(Json::parse(ReadFile(est)), Json::parse(ReadFile(fin)));
}

// Killed (SIGKILL) mid-stream, restarted with --resume and the stream replayed from its
// start, the final estimate equals the uninterrupted run's.
TEST(LiveCli, KilledAndResumedFromItsCheckpointGivesTheUninterruptedEstimate) {
  const std::string log = WriteLog("live_kill.csv", 12.0, 1000.0, 5);
  const std::vector<std::string> lines = LogLines(log);
  for (const std::string method : {"rls", "batch"}) {
    SCOPED_TRACE(method);
    const std::string ckpt = Tmp("live_kill_" + method + ".ckpt");
    std::remove(ckpt.c_str());
    const std::string whole = Tmp("live_kill_whole_" + method + ".json");
    ASSERT_EQ(Heft("live --method " + method + " --bias --final " + whole + " -o " + whole + "l < " + log).code, 0);
    {
      const std::string out = Tmp("live_kill_first.jsonl"), err = Tmp("live_kill_first.err");
      LiveProcess first({"--method", method, "--bias", "--checkpoint", ckpt, "--checkpoint-every", "0.25", "-o", out},
                        out + ".stdout", err);
      // Feed 7 of the 12 s at 5x real time, then kill it without warning.
      const std::size_t upto = 7000;
      for (std::size_t i = 0; i < upto; i += 50) {
        std::string burst;
        for (std::size_t k = i; k < std::min(upto, i + 50); ++k) burst += lines[k];
        ASSERT_TRUE(first.Write(burst));
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(300));
      first.Signal(SIGKILL);
      EXPECT_EQ(first.Wait(), -SIGKILL);
    }
    // The restart replays the whole stream; what the checkpoint holds is skipped.
    const std::string resumed = Tmp("live_kill_resumed_" + method + ".json"), out = Tmp("live_kill_resumed.jsonl");
    const CliRun r = Heft("live --method " + method + " --bias --checkpoint " + ckpt + " --resume --final " + resumed +
                          " -o " + out + " < " + log);
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("resumed from"), std::string::npos) << r.out;
    const Json final_line = ReadLines(out).back();
    const std::size_t replayed = final_line["live"]["rows_replayed"].get<std::size_t>();
    std::printf("%s: the checkpoint held %zu of the %zu rows\n", method.c_str(), replayed, lines.size() - 1);
    EXPECT_GT(replayed, 4000u);
    EXPECT_LE(replayed, 7000u);
    ExpectSameEstimate(Json::parse(ReadFile(whole)), Json::parse(ReadFile(resumed)));
  }
}

TEST(LiveCli, SigtermEndsWithAFinalLineAndACheckpoint) {
  const std::vector<std::string> lines = LogLines(WriteLog("live_term.csv", 4.0, 1000.0));
  const std::string out = Tmp("live_term.jsonl"), err = Tmp("live_term.err"), ckpt = Tmp("live_term.ckpt");
  std::remove(ckpt.c_str());
  LiveProcess live({"--checkpoint", ckpt, "-o", out}, out + ".stdout", err);
  for (std::size_t i = 0; i < 2500; ++i) ASSERT_TRUE(live.Write(lines[i]));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  live.Signal(SIGTERM);  // the input stays open: the blocked read must return
  EXPECT_EQ(live.Wait(), 0) << ReadFile(err);
  const std::vector<Json> reports = ReadLines(out);
  ASSERT_FALSE(reports.empty());
  EXPECT_EQ(reports.back()["type"], "final");
  EXPECT_EQ(reports.back()["live"]["rows_read"], 2499);
  EXPECT_GE(reports.back()["live"]["checkpoints_written"].get<int>(), 1);
  std::ifstream ck(ckpt, std::ios::binary);
  EXPECT_TRUE(ck.good()) << "no checkpoint at " << ckpt;
}

TEST(LiveCli, CompensateWritesTheContactWrenchOfEverySample) {
  const std::string log = WriteLog("live_comp.csv", 6.0, 1000.0);
  const std::string out = Tmp("live_comp.jsonl");
  const CliRun r = Heft("live --bias --method rls --compensate -o " + out + " < " + log);
  ASSERT_EQ(r.code, 0) << r.out;
  std::size_t contacts = 0;
  double sum_sq = 0.0;
  std::size_t late = 0;
  for (const Json& j : ReadLines(out)) {
    if (j["type"] != "contact") continue;
    ++contacts;
    if (j["t"].get<double>() > 3.0) {  // converged: no contact in this log, so the contact is noise
      sum_sq += std::pow(j["wrench"][2].get<double>(), 2);
      ++late;
    }
  }
  // From the first report (0.5 s) on, every sample gets a contact line.
  EXPECT_GT(contacts, 5000u);
  ASSERT_GT(late, 2000u);
  const double rms_fz = std::sqrt(sum_sq / static_cast<double>(late));
  std::printf("contact fz rms after 3 s: %.4f N (sensor noise 0.05 N)\n", rms_fz);
  EXPECT_LT(rms_fz, 0.08);
}

int FreeUdpPort() {
  const int s = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len);
  const int port = ntohs(a.sin_port);
  ::close(s);
  return port;
}

// UDP framing never splices: 60 KB datagrams into a pipe that fills (its reader busy) each arrive
// whole or not at all, and a datagram's last line without a newline ends at the datagram's end.
// (A datagram the pipe took only part of had its tail lost and its cut last line joined to the next
// datagram's first: `122` + `136.734,…` read as t = 122136.734.)
TEST(LiveCli, UdpDatagramsAreNeverCutOrSplicedWhenThePipeFills) {
  heft::cli::UdpLineFeeder feeder("127.0.0.1", 0, "");
  constexpr std::size_t kLines = 1000, kWidth = 60;  // 60 000 bytes a datagram
  const auto line_of = [&](std::size_t d, std::size_t k) {
    std::string text = std::to_string(d) + "," + std::to_string(k) + ",";
    text.append(kWidth - 1 - text.size(), static_cast<char>('a' + (d + k) % 26));
    return text;  // kWidth - 1 characters, the newline makes kWidth
  };
  const auto datagram_of = [&](std::size_t d) {
    std::string bytes;
    for (std::size_t k = 0; k < kLines; ++k) bytes += line_of(d, k) + "\n";
    bytes.pop_back();  // the last line without its newline: the datagram's end ends it
    return bytes;
  };
  const int s = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(feeder.port()));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  std::size_t sent = 0;
  const auto send_one = [&]() {
    const std::string bytes = datagram_of(sent);
    ASSERT_EQ(::sendto(s, bytes.data(), bytes.size(), 0, reinterpret_cast<sockaddr*>(&a), sizeof a),
              static_cast<ssize_t>(bytes.size()));
    ++sent;
  };
  const auto wait_received = [&](std::size_t n, double timeout_s) {
    for (double w = 0; feeder.datagrams() < n && w < timeout_s; w += 0.002) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return feeder.datagrams() >= n;
  };
  // 1. Nobody reads the pipe (at most 1 MiB): it fills after about 17 datagrams. Each is sent once
  // the previous one was taken from the socket, so the socket's own buffer never overflows.
  for (int i = 0; i < 30; ++i) {
    send_one();
    if (!wait_received(sent, 5.0)) break;  // the feeder waits for room to finish a datagram
  }
  // 2. The reader starts; 3. five more datagrams while it reads.
  std::string got;  // the reader thread's until it is joined
  std::atomic<std::size_t> bytes_read{0};
  std::thread reader([&] {
    char buf[65536];
    for (;;) {
      const ssize_t n = ::read(feeder.read_fd(), buf, sizeof buf);
      if (n <= 0) break;
      got.append(buf, static_cast<std::size_t>(n));
      bytes_read += static_cast<std::size_t>(n);
    }
  });
  ASSERT_TRUE(wait_received(sent, 30.0)) << feeder.datagrams() << " of " << sent;
  for (int i = 0; i < 5; ++i) {
    send_one();
    ASSERT_TRUE(wait_received(sent, 30.0)) << feeder.datagrams() << " of " << sent;
  }
  ::close(s);
  // Everything taken into the pipe has been read: wait until the bytes read stop growing.
  const std::size_t expected = (feeder.datagrams() - feeder.overflowed()) * kLines * kWidth;
  for (double w = 0; bytes_read.load() < expected && w < 30.0; w += 0.01) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // nothing more should come
  feeder.Stop();
  reader.join();
  const std::uint64_t whole = feeder.datagrams() - feeder.overflowed();
  std::printf("datagrams %zu sent, %llu received, %llu dropped whole (pipe full), %zu bytes read\n", sent,
              static_cast<unsigned long long>(feeder.datagrams()),
              static_cast<unsigned long long>(feeder.overflowed()), got.size());
  const int pipe_size = ::fcntl(feeder.read_fd(), F_GETPIPE_SZ);
  EXPECT_GT(static_cast<long>(whole * kLines * kWidth), static_cast<long>(pipe_size)) << "the pipe never filled";
  ASSERT_EQ(got.size(), whole * kLines * kWidth) << "a datagram was cut";
  // Line by line: whole datagrams, each line as sent.
  std::size_t pos = 0, datagrams = 0;
  while (pos < got.size()) {
    const std::size_t d = std::stoul(got.substr(pos, got.find(',', pos) - pos));
    for (std::size_t k = 0; k < kLines; ++k) {
      const std::size_t end = got.find('\n', pos);
      ASSERT_NE(end, std::string::npos);
      ASSERT_EQ(got.substr(pos, end - pos), line_of(d, k)) << "datagram " << d << " line " << k;
      pos = end + 1;
    }
    ++datagrams;
  }
  EXPECT_EQ(datagrams, whole);
}

TEST(LiveCli, UdpDatagramsOfCsvLines) {
  const std::string log = WriteLog("live_udp.csv", 3.0, 1000.0);
  const std::vector<std::string> lines = LogLines(log);
  const int port = FreeUdpPort();
  const std::string out = Tmp("live_udp.jsonl"), err = Tmp("live_udp.err");
  std::string header = lines[0];
  header.pop_back();
  std::filesystem::remove(err);  // a previous run's "listening" must not be read before the child truncates it
  LiveProcess live({"--udp", "127.0.0.1:" + std::to_string(port), "--header", header, "-o", out}, out + ".stdout", err);
  // Datagrams sent before the socket is bound are lost: wait until heft says it listens (a fixed
  // 300 ms was too short for a heft built with the sanitizers, scripts/sanitize.sh).
  for (int waited = 0; ReadFile(err).find("listening on udp") == std::string::npos && waited < 60000; waited += 10) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_NE(ReadFile(err).find("listening on udp"), std::string::npos) << ReadFile(err);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // and into its receive loop
  const int s = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  for (std::size_t i = 1; i < lines.size(); i += 10) {
    std::string datagram;
    for (std::size_t k = i; k < std::min(lines.size(), i + 10); ++k) datagram += lines[k];
    ASSERT_GT(::sendto(s, datagram.data(), datagram.size(), 0, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    // Paced as a 1 kHz driver would send (10 lines every 10 ms), 10 times faster: a datagram a
    // millisecond, so that a loaded machine (or a sanitizer build) does not overflow the socket's
    // receive buffer, which a real-time 1 kHz driver would not either.
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ::close(s);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  live.Signal(SIGTERM);
  ASSERT_EQ(live.Wait(), 0) << ReadFile(err);
  const Json final_line = ReadLines(out).back();
  EXPECT_EQ(final_line["type"], "final");
  EXPECT_EQ(final_line["live"]["udp"]["datagrams"], (lines.size() - 1 + 9) / 10);
  EXPECT_EQ(final_line["live"]["udp"]["overflowed"], 0);
  const std::string est = Tmp("live_udp_est.json");
  ASSERT_EQ(Heft("estimate " + log + " --cutoff none -q -o " + est).code, 0);
  ExpectSameEstimate(Json::parse(ReadFile(est)), final_line);
}

// A bad --udp or --netft-port is a usage error (exit 2) naming the option, before anything listens.
TEST(LiveCli, BadUdpEndpointOrNetFtPortIsAUsageError) {
  for (const char* udp : {"127.0.0.1:70000", ":abc", "abc", "127.0.0.1:", "300.1.1.1:5005", "127.0.0.1:-1",
                          "127.0.0.1:99999999999"}) {
    const CliRun r = Heft(std::string("live --udp '") + udp + "' </dev/null");
    EXPECT_EQ(r.code, 2) << udp << ": " << r.out;
    EXPECT_NE(r.out.find(std::string("--udp '") + udp + "'"), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("listening"), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("stoi"), std::string::npos) << r.out;
  }
  const CliRun port = Heft("live --netft 127.0.0.1 --netft-port 70000 --robot ur5e </dev/null");
  EXPECT_EQ(port.code, 2) << port.out;
  EXPECT_NE(port.out.find("--netft-port"), std::string::npos) << port.out;
}

// SIGINT or SIGTERM before the header (before any sample) ends the run as any stop does: exit 0,
// and a final line saying that nothing was estimated.
TEST(LiveCli, StoppedBeforeTheHeaderExitsZeroWithAFinalLineSayingSo) {
  for (const int sig : {SIGINT, SIGTERM}) {
    SCOPED_TRACE(sig == SIGINT ? "SIGINT" : "SIGTERM");
    const std::string out = Tmp("live_stop_early.jsonl"), err = Tmp("live_stop_early.err");
    std::remove(out.c_str());
    LiveProcess live({"-o", out}, out + ".stdout", err);
    // The handler installed and the header's read begun: a signal before that read starts would be
    // seen only at the next read's interruption.
    ASSERT_TRUE(live.WaitUntilCatching(sig, 60.0));
    ASSERT_TRUE(live.WaitUntilBlockedInRead(60.0));
    live.Signal(sig);
    ASSERT_EQ(live.Wait(), 0) << ReadFile(err);
    EXPECT_NE(ReadFile(err).find("before any sample"), std::string::npos) << ReadFile(err);
    const std::vector<Json> lines = ReadLines(out);
    ASSERT_EQ(lines.size(), 1u) << ReadFile(out);
    EXPECT_EQ(lines[0]["type"], "final");
    EXPECT_NE(lines[0]["error"].get<std::string>().find("before any sample"), std::string::npos);
  }
  // The input ending before any sample is still an error.
  EXPECT_EQ(Heft("live </dev/null").code, 1);
}

// A bad --netft address, or --netft without --robot, is a usage error (exit 2) naming the option,
// as a bad --udp is, before anything is opened or read.
TEST(LiveCli, BadNetFtAddressOrNetFtWithoutRobotIsAUsageError) {
  for (const char* address : {"not-an-address", "300.1.1.1", "192.168.1", "::1", "192.168.1.1:49152"}) {
    const CliRun r = Heft(std::string("live --netft '") + address + "' --robot ur5e </dev/null");
    EXPECT_EQ(r.code, 2) << address << ": " << r.out;
    EXPECT_NE(r.out.find(std::string("--netft '") + address + "'"), std::string::npos) << r.out;
  }
  const CliRun no_robot = Heft("live --netft 127.0.0.1 </dev/null");
  EXPECT_EQ(no_robot.code, 2) << no_robot.out;
  EXPECT_NE(no_robot.out.find("--netft needs --robot"), std::string::npos) << no_robot.out;
}

// A stop signal at any moment ends heft live promptly, exit 0, with a final line. Here the hardest
// moment, made certain: the signal is already pending when heft starts (sent while blocked, as a
// parent that blocks SIGTERM leaves it), so it arrives as heft installs its handler, before the
// first read has begun. Before, that read then blocked until input came, and a signal blocked by
// the parent never arrived at all. For standard input, --udp and --netft (the joint header).
TEST(LiveCli, StopSignalBeforeTheFirstReadEndsPromptly) {
  const std::vector<std::vector<std::string>> inputs = {
      {}, {"--udp", "127.0.0.1:0"}, {"--netft", "127.0.0.1", "--netft-port", "9", "--robot", "ur5e"}};
  for (const int sig : {SIGINT, SIGTERM}) {
    for (const std::vector<std::string>& input : inputs) {
      const std::string name = (sig == SIGINT ? "SIGINT " : "SIGTERM ") + (input.empty() ? "stdin" : input[0]);
      SCOPED_TRACE(name);
      const std::string out = Tmp("live_stop_pending.jsonl"), err = Tmp("live_stop_pending.err");
      std::remove(out.c_str());
      std::vector<std::string> args = input;
      args.insert(args.end(), {"-o", out});
      sigset_t block, old;
      sigemptyset(&block);
      sigaddset(&block, sig);
      ASSERT_EQ(::pthread_sigmask(SIG_BLOCK, &block, &old), 0);
      const auto start = std::chrono::steady_clock::now();
      LiveProcess live(args, out + ".stdout", err);  // the child starts with `sig` blocked
      live.Signal(sig);                               // pending in the child, across its exec
      ASSERT_EQ(::pthread_sigmask(SIG_SETMASK, &old, nullptr), 0);
      const int code = live.WaitFor(30.0);  // the input stays open and silent: only the signal ends it
      const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::printf("%s: exit %d after %.3f s\n", name.c_str(), code, took);
      ASSERT_NE(code, LiveProcess::kTimedOut) << "still running 30 s after the signal; " << ReadFile(err);
      EXPECT_EQ(code, 0) << ReadFile(err);
      const std::vector<Json> lines = ReadLines(out);
      ASSERT_EQ(lines.size(), 1u) << ReadFile(out);
      EXPECT_EQ(lines[0]["type"], "final");
      EXPECT_NE(lines[0]["error"].get<std::string>().find("before any sample"), std::string::npos);
    }
  }
}

// Output lines that do not fit the queue are lost output: heft live says so on standard error and
// exits 1, having written whole lines only and the final line. The writer is held up for certain:
// -o is a FIFO nobody reads until the whole input has been fed, so the 64 KiB queue and the FIFO's
// buffer take about 900 of the ~19 500 contact lines --compensate writes. (Before, exit 0.)
TEST(LiveCli, DroppedOutputLinesAreLostOutputAndExitOne) {
  const std::vector<std::string> lines = LogLines(WriteLog("live_drop_out.csv", 20.0, 1000.0));
  const std::string fifo = Tmp("live_drop_out.fifo"), err = Tmp("live_drop_out.err");
  std::remove(fifo.c_str());
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  // A heft that refused its arguments has gone: writing to it must fail the test, not kill it.
  const auto previous = std::signal(SIGPIPE, SIG_IGN);
  LiveProcess live({"--compensate", "--output-queue", "64", "-o", fifo}, fifo + ".stdout", err);
  const int reader = ::open(fifo.c_str(), O_RDONLY | O_NONBLOCK);  // heft's open for writing then succeeds
  ASSERT_GE(reader, 0);
  bool fed = true;
  for (const std::string& line : lines) fed = fed && live.Write(line);
  std::signal(SIGPIPE, previous);
  ASSERT_TRUE(fed) << ReadFile(err);
  // Every line is read (heft asks for a 1 MiB pipe, which holds much of the stream) while nothing
  // takes the output out; at most 16 x 256 rows parsed ahead may still be estimated after the output
  // is read from here, a fraction of the 20 000.
  ASSERT_TRUE(live.WaitUntilInputRead(60.0));
  live.CloseInput();
  ASSERT_EQ(::fcntl(reader, F_SETFL, 0), 0);  // blocking reads from here
  std::string got;
  char buf[65536];
  for (ssize_t n; (n = ::read(reader, buf, sizeof buf)) != 0;) {
    if (n < 0 && errno == EAGAIN) continue;
    ASSERT_GT(n, 0) << std::strerror(errno);
    got.append(buf, static_cast<std::size_t>(n));
  }
  ::close(reader);
  const int code = live.Wait();
  EXPECT_EQ(code, 1) << ReadFile(err);
  EXPECT_NE(ReadFile(err).find("output line(s) dropped"), std::string::npos) << ReadFile(err);
  ASSERT_FALSE(got.empty());
  ASSERT_EQ(got.back(), '\n');
  std::vector<Json> parsed;
  std::istringstream in(got);
  for (std::string line; std::getline(in, line);) parsed.push_back(Json::parse(line));  // whole lines only
  ASSERT_FALSE(parsed.empty());
  const Json& final_line = parsed.back();
  EXPECT_EQ(final_line["type"], "final");
  const std::uint64_t dropped = final_line["live"]["output_lines_dropped"].get<std::uint64_t>();
  std::printf("%zu lines received, %llu dropped\n", parsed.size(), static_cast<unsigned long long>(dropped));
  EXPECT_GT(dropped, 1000u);
}

// Input lost because the estimator fell behind — UDP datagrams the kernel drops while the receiver
// waits for room in the full pipe, or datagrams dropped whole when the pipe has none — is counted
// (live.udp.socket_dropped, overflowed, samples_dropped) and raises the warning input_dropped in the
// later lines, the final one and --final; the run still exits 0, since only estimation input was
// lost. With --compensate each lost sample is a missing contact line: exit 1, said on standard
// error. The estimator is made slow (a report every 10 samples, --report-every 0.01) and 600
// datagrams of 60 KB (36 MB, about 94 000 lines) come within about 0.4 s: four times what the
// socket's buffer (8 MiB at most here) and the pipe (1 MiB) hold, and many times what the estimator
// takes meanwhile.
TEST(LiveCli, InputDroppedBehindTheEstimatorIsCountedWarnedAndWithCompensateLostOutput) {
  // The datagrams are read from the log as they are sent, and only the output's last line is read
  // back: this test keeps its own memory small (the CLI tests measure heft's peak RSS, which a
  // forked child inherits from this process).
  const std::string log = WriteLog("live_drop_in.csv", 100.0, 1000.0);
  std::size_t longest = 0, rows = 0;
  std::string header;
  {
    std::ifstream in(log);
    std::getline(in, header);
    for (std::string line; std::getline(in, line); ++rows) longest = std::max(longest, line.size() + 1);
  }
  const std::size_t kPerDatagram = 60000 / longest;  // as many lines as fit a 60 KB datagram
  constexpr std::size_t kDatagrams = 600;
  ASSERT_GE(rows / kPerDatagram, kDatagrams);
  for (const bool compensate : {false, true}) {
    SCOPED_TRACE(compensate ? "--compensate" : "estimate only");
    const int port = FreeUdpPort();
    const std::string out = Tmp("live_drop_in.jsonl"), err = Tmp("live_drop_in.err"), fin = Tmp("live_drop_in.json");
    std::filesystem::remove(err);
    std::filesystem::remove(fin);
    std::vector<std::string> args = {"--udp", "127.0.0.1:" + std::to_string(port), "--header", header,
                                     "--report-every", "0.01", "-o", out, "--final", fin};
    if (compensate) args.push_back("--compensate");
    LiveProcess live(args, out + ".stdout", err);
    for (int waited = 0; ReadFile(err).find("listening on udp") == std::string::npos && waited < 60000; waited += 10) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ASSERT_NE(ReadFile(err).find("listening on udp"), std::string::npos) << ReadFile(err);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // into its receive loop
    const int s = ::socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    std::ifstream in(log);
    std::string line;
    std::getline(in, line);  // the header, given with --header
    for (std::size_t d = 0; d < kDatagrams; ++d) {
      std::string datagram;
      for (std::size_t k = 0; k < kPerDatagram && std::getline(in, line); ++k) datagram += line + "\n";
      ASSERT_GT(::sendto(s, datagram.data(), datagram.size(), 0, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
      std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
    ::close(s);
    // Let the estimator take what reached it (its main thread waits for input for half a second
    // on end), then stop.
    for (int idle = 0, waited = 0; idle < 5 && waited < 1200; ++waited) {
      idle = live.WaitUntilBlockedInRead(0.005) ? idle + 1 : 0;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    live.Signal(SIGTERM);
    const int code = live.Wait();
    std::string text;  // the output's tail, which holds the final line
    {
      std::ifstream tail(out, std::ios::binary | std::ios::ate);
      const std::streamoff size = tail.tellg();
      const std::streamoff from = std::max<std::streamoff>(0, size - (1 << 20));
      tail.seekg(from);
      text.assign(static_cast<std::size_t>(size - from), '\0');
      tail.read(text.data(), size - from);
    }
    ASSERT_GT(text.size(), 1u);
    const Json final_line = Json::parse(text.substr(text.rfind('\n', text.size() - 2) + 1));
    ASSERT_EQ(final_line["type"], "final");
    const Json& udp = final_line["live"]["udp"];
    std::printf("%s: %zu datagrams of %zu lines sent; udp %s, samples_dropped %s, rows_read %s, exit %d\n",
                compensate ? "--compensate" : "estimate", kDatagrams, kPerDatagram, udp.dump().c_str(),
                final_line["live"]["samples_dropped"].dump().c_str(), final_line["live"]["rows_read"].dump().c_str(),
                code);
    const std::uint64_t socket_dropped = udp["socket_dropped"].get<std::uint64_t>();
    const std::uint64_t overflowed = udp["overflowed"].get<std::uint64_t>();
    ASSERT_GT(socket_dropped + overflowed, 0u) << "nothing was dropped";
    EXPECT_EQ(udp["overflowed_lines"].get<std::uint64_t>(), kPerDatagram * overflowed);
    EXPECT_EQ(final_line["live"]["samples_dropped"], udp["overflowed_lines"]);
    for (const Json& result : {final_line, Json::parse(ReadFile(fin))}) {  // the final line and --final
      const Json* found = nullptr;
      for (const Json& d : result["diagnostics"]) {
        if (d["code"] == "input_dropped") found = &d;
      }
      ASSERT_NE(found, nullptr) << result["diagnostics"].dump();
      EXPECT_EQ((*found)["severity"], "warning");
      const std::string message = (*found)["message"].get<std::string>();
      if (socket_dropped > 0) {
        EXPECT_NE(message.find(std::to_string(socket_dropped) + " UDP datagram(s) dropped by the kernel"),
                  std::string::npos)
            << message;
      }
      if (overflowed > 0) {
        EXPECT_NE(message.find(std::to_string(overflowed) + " UDP datagram(s) dropped whole"), std::string::npos)
            << message;
      }
      EXPECT_FALSE((*found)["remedy"].get<std::string>().empty());
    }
    if (compensate) {
      EXPECT_EQ(code, 1) << ReadFile(err);
      EXPECT_NE(ReadFile(err).find("the contact lines of the lost samples are missing"), std::string::npos)
          << ReadFile(err);
    } else {
      EXPECT_EQ(code, 0) << ReadFile(err);
    }
  }
}

// The wrench from a (fake) Net F/T box, the joint states from standard input: a UR5e holding the
// hammer still at one pose. The box reports the load on the sensor, the opposite of heft's wrench.
TEST(LiveCli, NetFtWrenchJoinedWithJointStatesFromStdin) {
  const heft::RobotModel model = heft::RobotPreset("ur5e");
  const heft::Robot robot(model);
  heft::JointVector q(6), zero = heft::JointVector::Zero(6);
  q << 0.3, -1.2, 1.4, -1.7, -1.5, 0.4;
  heft::RobotData data;
  const heft::SensorMotion motion = robot.SensorMotionFromJointState(q, zero, zero, data).motion();
  const heft::RigidPayload payload = heft::MountedPayload(heft::FindWorkshopTool("hammer"));
  const heft::Vec6 heft_wrench = heft::PayloadWrench(payload, motion);
  heft::test::FakeNetFtOptions fo;
  std::mt19937_64 rng(2);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (int k = 0; k < 3000; ++k) {
    heft::Vec6 reading = -heft_wrench;
    for (int c = 0; c < 6; ++c) reading[c] += (c < 3 ? 0.05 : 0.0025) * noise(rng);
    fo.wrenches.push_back(reading);
  }
  fo.rate_hz = 1000.0;
  fo.drop = {100, 101, 2000};
  fo.reorder = {500};
  heft::test::FakeNetFt fake(fo);
  const std::string out = Tmp("live_netft.jsonl"), err = Tmp("live_netft.err");
  LiveProcess live({"--netft", "127.0.0.1", "--netft-port", std::to_string(fake.port()), "--robot", "ur5e",
                    "--report-every", "0.5", "-o", out},
                   out + ".stdout", err);
  ASSERT_TRUE(live.Write("t,q1,q2,q3,q4,q5,q6\n"));
  // Joint states at 500 Hz on the steady clock while the box streams (3 s from heft's start request,
  // which a slow start — a sanitizer build — delays), and 400 ms beyond its last record.
  const auto start = std::chrono::steady_clock::now();
  auto streamed = std::chrono::steady_clock::time_point::max();
  char line[256];
  while (std::chrono::steady_clock::now() - start < std::chrono::seconds(60) &&
         std::chrono::steady_clock::now() - streamed < std::chrono::milliseconds(400)) {
    if (streamed == std::chrono::steady_clock::time_point::max() && fake.report().streams_completed >= 1) {
      streamed = std::chrono::steady_clock::now();
    }
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
    std::snprintf(line, sizeof line, "%.9f,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", t, q[0], q[1], q[2], q[3], q[4], q[5]);
    ASSERT_TRUE(live.Write(line));
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  live.CloseInput();
  ASSERT_EQ(live.Wait(), 0) << ReadFile(err);
  EXPECT_EQ(ReadFile(err).find("Net F/T at"), std::string::npos) << ReadFile(err);  // no silence told
  const Json final_line = ReadLines(out).back();
  ASSERT_EQ(final_line["type"], "final") << final_line.dump();
  const Json& netft = final_line["live"]["netft"];
  std::printf("netft: %s; sync: %s; mass %.4f kg (true %.4f)\n", netft.dump().c_str(),
              final_line["live"]["sync"].dump().c_str(), final_line["mass"].get<double>(), payload.mass);
  EXPECT_EQ(netft["received"], 2996);  // 3000 sent, 3 dropped, the late one of the reordered pair refused
  EXPECT_EQ(netft["dropped"], 4);      // 100, 101, 2000 — and 500, skipped over when 501 came first
  EXPECT_EQ(netft["out_of_order"], 1);
  // One static pose identifies the mass (and the COM across gravity): the estimate must find it.
  EXPECT_GT(final_line["samples_used"].get<int>(), 2500);
  EXPECT_NEAR(final_line["mass"].get<double>(), payload.mass, 0.01);
}

// A box that does not answer (wrong address, RDT output off: here a bound UDP port that never
// replies) is told on stderr after a second and again every 5 s, while joint states keep coming, not only when the
// input ends; the end then names the Net F/T as the reason nothing was estimated. A box that streams raises no such
// message (NetFtWrenchJoinedWithJointStatesFromStdin).
TEST(LiveCli, NetFtWithNoBoxAnsweringSaysSoWhileWaitingAndAtTheEnd) {
  const heft::test::SilentUdpPort silent;
  const int port = silent.port();
  const std::string out = Tmp("live_netft_silent.jsonl"), err = Tmp("live_netft_silent.err");
  LiveProcess live({"--netft", "127.0.0.1", "--netft-port", std::to_string(port), "--robot", "ur5e", "-o", out},
                   out + ".stdout", err);
  ASSERT_TRUE(live.Write("t,q1,q2,q3,q4,q5,q6\n"));
  const auto start = std::chrono::steady_clock::now();
  double told_after = -1.0;
  char line[160];
  // Up to 30 s (a slow sanitizer build starts late); heft tells after 1 s of silence.
  while (std::chrono::steady_clock::now() - start < std::chrono::seconds(30)) {
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
    std::snprintf(line, sizeof line, "%.9f,0.3,-1.2,1.4,-1.7,-1.5,0.4\n", t);
    ASSERT_TRUE(live.Write(line));
    if (ReadFile(err).find("no record from the Net F/T at 127.0.0.1:" + std::to_string(port)) != std::string::npos) {
      told_after = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::printf("told after %.2f s of silence\n", told_after);
  ASSERT_GT(told_after, 0.0) << "no message on stderr in 30 s: " << ReadFile(err);
  EXPECT_GE(told_after, 0.9);  // not before the second of silence has passed
  // And it keeps saying so: again 5 s later while the silence lasts.
  double reminded_after = -1.0;
  while (std::chrono::steady_clock::now() - start < std::chrono::seconds(40)) {
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
    std::snprintf(line, sizeof line, "%.9f,0.3,-1.2,1.4,-1.7,-1.5,0.4\n", t);
    ASSERT_TRUE(live.Write(line));
    if (ReadFile(err).find("still no record from the Net F/T at 127.0.0.1:" + std::to_string(port)) !=
        std::string::npos) {
      reminded_after = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::printf("told again after %.2f s of silence\n", reminded_after);
  ASSERT_GT(reminded_after, 0.0) << "no second message on stderr in 40 s: " << ReadFile(err);
  EXPECT_GE(reminded_after - told_after, 4.5);  // not more often than every 5 s
  live.CloseInput();
  EXPECT_EQ(live.Wait(), 1);
  const std::string e = ReadFile(err);
  EXPECT_NE(e.find("the input ended before any sample: no record came from the Net F/T at 127.0.0.1"), std::string::npos)
      << e;
  EXPECT_NE(e.find("RDT output is enabled"), std::string::npos) << e;  // what to check
}

// Through heft live: the box numbers packets (4 records each), reboots after 1500
// records (0.6 s without data, then numbering from 1; the arm meanwhile moves to another pose), jumps
// 10^6 ahead after 3000, and two junk datagrams come in between. No record is lost, each event is
// counted in the final line, and no wrench is paired with the joint states of the other pose (that
// would show in the estimate: before, the rebooted box's records were refused as late until its
// numbering passed the old one, then stamped as if no time had passed; the jump took 10^6 into
// `dropped` and the stamps 4000 s ahead; 3 of each packet's 4 records were refused as duplicates).
TEST(LiveCli, NetFtRebootJumpPacketNumberingAndJunkLoseNoRecordAndPairNoneStale) {
  const heft::RobotModel model = heft::RobotPreset("ur5e");
  const heft::Robot robot(model);
  heft::JointVector qa(6), qb(6), zero = heft::JointVector::Zero(6);
  qa << 0.3, -1.2, 1.4, -1.7, -1.5, 0.4;
  qb << 0.3, -1.2, 1.4, -0.6, -0.4, 1.6;
  heft::RobotData data;
  const heft::RigidPayload payload = heft::MountedPayload(heft::FindWorkshopTool("hammer"));
  const auto wrench_at = [&](const heft::JointVector& q) {
    return heft::PayloadWrench(payload, robot.SensorMotionFromJointState(q, zero, zero, data).motion());
  };
  const heft::Vec6 wa = wrench_at(qa), wb = wrench_at(qb);
  constexpr std::size_t kRecords = 4000, kReboot = 1500, kJump = 3000;
  heft::test::FakeNetFtOptions fo;
  std::mt19937_64 rng(4);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (std::size_t k = 0; k < kRecords; ++k) {
    heft::Vec6 reading = -(k < kReboot ? wa : wb);
    for (int c = 0; c < 6; ++c) reading[c] += (c < 3 ? 0.05 : 0.0025) * noise(rng);
    fo.wrenches.push_back(reading);
  }
  fo.rate_hz = 1000.0;
  fo.records_per_datagram = 4;
  fo.packet_numbering = true;
  fo.restart_at = kReboot;
  fo.restart_pause_s = 0.6;  // below heft live's 1 s, after which it sends a new start request
  fo.jump_at = kJump;
  fo.jump_by = 1000000;
  heft::test::FakeNetFt fake(fo);
  const std::string out = Tmp("live_netft_events.jsonl"), err = Tmp("live_netft_events.err");
  LiveProcess live({"--netft", "127.0.0.1", "--netft-port", std::to_string(fake.port()), "--robot", "ur5e",
                    "--report-every", "0", "-o", out},
                   out + ".stdout", err);
  ASSERT_TRUE(live.Write("t,q1,q2,q3,q4,q5,q6\n"));
  const auto start = std::chrono::steady_clock::now();
  auto streamed = std::chrono::steady_clock::time_point::max();
  auto rebooting = std::chrono::steady_clock::time_point::max();
  bool junk_sent = false;
  char line[256];
  while (std::chrono::steady_clock::now() - start < std::chrono::seconds(60) &&
         std::chrono::steady_clock::now() - streamed < std::chrono::milliseconds(400)) {
    const heft::test::FakeNetFtReport rep = fake.report();
    if (rebooting == std::chrono::steady_clock::time_point::max() && rep.records_sent >= kReboot) {
      rebooting = std::chrono::steady_clock::now();
    }
    if (streamed == std::chrono::steady_clock::time_point::max() && rep.streams_completed >= 1) {
      streamed = std::chrono::steady_clock::now();
    }
    if (!junk_sent && rep.records_sent >= 2500) {
      std::vector<std::uint8_t> bytes(72);
      for (auto& b : bytes) b = static_cast<std::uint8_t>(rng());
      ASSERT_TRUE(fake.SendRaw(bytes));
      junk_sent = true;
    }
    // The arm is at pose A while the box sends the records before the reboot, at pose B after: it
    // moves 0.3 s into the box's second of silence (so that no wrench of either pose is joined with
    // the step between them).
    const heft::JointVector& q =
        std::chrono::steady_clock::now() - rebooting < std::chrono::milliseconds(300) ? qa : qb;
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
    std::snprintf(line, sizeof line, "%.9f,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", t, q[0], q[1], q[2], q[3], q[4], q[5]);
    ASSERT_TRUE(live.Write(line));
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  live.CloseInput();
  ASSERT_EQ(live.Wait(), 0) << ReadFile(err);
  const Json final_line = ReadLines(out).back();
  ASSERT_EQ(final_line["type"], "final") << final_line.dump();
  const Json& netft = final_line["live"]["netft"];
  const Json& clock = final_line["live"]["netft_clock"];
  const Json& sync = final_line["live"]["sync"];
  std::printf("netft: %s\nclock: %s\nsync: %s\nmass %.4f kg (true %.4f)\n", netft.dump().c_str(), clock.dump().c_str(),
              sync.dump().c_str(), final_line["mass"].get<double>(), payload.mass);
  EXPECT_EQ(netft["received"], kRecords);
  EXPECT_EQ(netft["resyncs"], 2);
  EXPECT_EQ(netft["junk"], 2);
  EXPECT_EQ(netft["dropped"], 0);
  EXPECT_EQ(netft["out_of_order"], 0);
  EXPECT_EQ(clock["anchored_epoch"], 2);
  EXPECT_EQ(clock["stamped"], kRecords);
  EXPECT_EQ(sync["wrenches_out_of_order"], 0);
  EXPECT_EQ(sync["wrenches_stale"], 0);
  // Every record joined, but those the joint stream's start and end leave unmatched (a few ms).
  EXPECT_GT(sync["wrenches_emitted"].get<int>(), static_cast<int>(kRecords) - 40);
  EXPECT_NEAR(final_line["mass"].get<double>(), payload.mass, 0.01);
  const Json& com = final_line["com"];
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(com[i].get<double>(), payload.p_SoCm_S[i], 3e-3) << i;
}

}  // namespace
