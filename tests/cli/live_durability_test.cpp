// heft live's durability as a process: SIGKILL at random moments while it
// checkpoints constantly never leaves an unreadable checkpoint, and each checkpoint so left resumes to
// the uninterrupted run's estimate; a damaged checkpoint is refused with a clear message and left as
// it was; the checkpoint and the --final result are replaced by rename, never rewritten in place.
// The library side (the file format, CRC-32, WriteCheckpointFile) is tests/io/state_archive_test.cpp.
#include <fcntl.h>
#include <signal.h>
#include <sys/inotify.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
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

#include "live_support.hpp"
#include "heft/io/output_file.hpp"
#include "heft/io/state_archive.hpp"
#include "heft/model/rigid_payload.hpp"
#include "heft/sim/synthetic_log.hpp"
#include "heft/pipeline/estimation_session.hpp"
#include "heft/sim/payload_source.hpp"

namespace {

using Json = nlohmann::json;
namespace fs = std::filesystem;

using heft_cli_test::ExpectSameEstimate;
using heft_cli_test::LogLines;
using heft_cli_test::ReadFile;
using heft_cli_test::ReadLines;
using heft_cli_test::WriteFile;
using LiveChild = heft_cli_test::LiveProcess;

std::string WriteDurableLog(const std::string& name, double duration_s, double rate_hz, std::uint64_t seed) {
  return heft_cli_test::WriteHammerLog(name, duration_s, rate_hz, seed);
}

/// The fingerprint stored in a checkpoint's header (bytes 16 … 16+f, docs in state_archive.hpp), or
/// "" if the file is too short to hold one. Only used to ask ReadCheckpointFile for exactly that
/// fingerprint: the file is then checked (magic, version, lengths, CRC-32) by the library's reader.
std::string StoredFingerprint(const std::string& bytes) {
  if (bytes.size() < 16) return "";
  std::uint32_t f = 0;
  std::memcpy(&f, bytes.data() + 12, 4);
  if (bytes.size() < 16 + static_cast<std::size_t>(f)) return "";
  return bytes.substr(16, f);
}

/// Whether ReadCheckpointFile accepts the file at `path` with the fingerprint it carries, and the
/// reason if not.
bool CheckpointReadable(const std::string& path, std::string* reason) {
  const std::string fp = StoredFingerprint(ReadFile(path));
  try {
    (void)heft::ReadCheckpointFile(path, fp);
    return true;
  } catch (const heft::CheckpointError& e) {
    *reason = e.what();
    return false;
  }
}

const std::vector<std::string> kEstimation = {"--method", "rls", "--bias"};

/// The temporaries an OutputFile has beside `target` (target.tmp.XXXXXX), by path.
std::vector<std::string> Temporaries(const std::string& target) {
  std::vector<std::string> found;
  const std::string prefix = heft::OutputTemporaryPrefix(target);
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(fs::path(target).parent_path(), ec)) {
    if (e.path().string().rfind(prefix, 0) == 0) found.push_back(e.path().string());
  }
  return found;
}

std::string Joined(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& a : v) s += a + " ";
  return s;
}

// The stream is fed at 10x real time (1 kHz stream, 50-line bursts every 5 ms) with
// --checkpoint-every 0.05 s of stream time: a checkpoint is due every 5 ms of wall time and the
// checkpoint thread writes one (1.7 MB, fsync, rename) whenever it is free. The even trials kill at a
// uniformly random moment in 0.3 … 1.5 s (seeded); on this machine the thread is writing in about one
// of six such moments. The odd trials aim at the write itself: from their random moment on, the test
// watches for a temporary file beside the checkpoint and kills 0 … 0.5 ms after it appears.
TEST(LiveDurability, KilledAt20RandomMomentsWhileCheckpointingLeavesAWholeCheckpointThatResumes) {
  std::signal(SIGPIPE, SIG_IGN);  // a write to the killed child's pipe must fail, not kill the test
  const std::string log = WriteDurableLog("dur_kill.csv", 20.0, 1000.0, 11);
  const std::vector<std::string> lines = LogLines(log);
  ASSERT_GE(lines.size(), 20001u);  // header + 20 s at 1 kHz
  const std::string whole = Tmp("dur_kill_whole.json");
  {
    const CliRun r = Heft("live " + Joined(kEstimation) + "--final " + whole + " -o " + whole + "l < " + log);
    ASSERT_EQ(r.code, 0) << r.out;
  }
  const Json uninterrupted = Json::parse(ReadFile(whole));

  const std::string ckpt = Tmp("dur_kill.ckpt");
  std::remove(ckpt.c_str());
  std::mt19937 rng(20261213);
  std::uniform_real_distribution<double> kill_at(0.3, 1.5), after_tmp_us(0.0, 500.0);
  int killed_mid_write = 0, torn_temporaries = 0, killed_before_any = 0;
  std::vector<std::size_t> rows_in_checkpoint;
  for (int trial = 0; trial < 20; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    for (const std::string& t : Temporaries(ckpt)) std::remove(t.c_str());
    const double deadline = kill_at(rng);
    const std::string out = Tmp("dur_kill_run.jsonl"), err = Tmp("dur_kill_run.err");
    std::vector<std::string> args = kEstimation;
    args.insert(args.end(), {"--checkpoint", ckpt, "--checkpoint-every", "0.05", "-o", out});
    {
      LiveChild live(args, out + ".stdout", err);
      const auto start = std::chrono::steady_clock::now();
      ASSERT_TRUE(live.Write(lines[0]));
      std::size_t next = 1;
      const bool aim_at_write = trial % 2 == 1;
      const auto delay = std::chrono::microseconds(static_cast<int>(after_tmp_us(rng)));
      for (bool armed = false;;) {
        const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        if (elapsed >= deadline && !aim_at_write) break;
        if (elapsed >= deadline + 2.0) break;  // no write seen for 2 s: kill anyway
        std::string burst;
        for (std::size_t k = 0; k < 50 && next < lines.size(); ++k) burst += lines[next++];
        ASSERT_FALSE(burst.empty()) << "the stream ran out before the kill moment";
        ASSERT_TRUE(live.Write(burst)) << ReadFile(err);
        armed = armed || elapsed >= deadline;
        // Wait 5 ms for the next burst; once armed, watch for a write in progress meanwhile.
        const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(5);
        bool seen = false;
        while (std::chrono::steady_clock::now() < until && !seen) {
          if (armed && !Temporaries(ckpt).empty()) seen = true;
          else std::this_thread::sleep_for(std::chrono::microseconds(armed ? 20 : 5000));
        }
        if (seen) {
          std::this_thread::sleep_for(delay);
          break;
        }
      }
      live.Signal(SIGKILL);
      ASSERT_EQ(live.Wait(), -SIGKILL) << ReadFile(err);
    }
    // A temporary beside the checkpoint means the kill landed between its creation and its rename.
    if (const std::vector<std::string> left = Temporaries(ckpt); !left.empty()) {
      ++killed_mid_write;
      std::string why;
      if (!CheckpointReadable(left.front(), &why)) ++torn_temporaries;
    }
    if (!fs::exists(ckpt)) {
      // Killed before its first checkpoint, with none from an earlier run: "the old file" is no file.
      ASSERT_TRUE(rows_in_checkpoint.empty()) << "a checkpoint disappeared";
      ++killed_before_any;
      continue;
    }
    std::string reason;
    ASSERT_TRUE(CheckpointReadable(ckpt, &reason)) << reason;
    ASSERT_EQ(StoredFingerprint(ReadFile(ckpt)).rfind("heft-live/1 ", 0), 0u);
    // Resume from exactly this checkpoint (a copy: the resumed run writes its own) and replay the
    // whole stream: the final estimate must be the uninterrupted run's, every key.
    const std::string copy = Tmp("dur_kill_copy.ckpt"), resumed = Tmp("dur_kill_resumed.json");
    fs::copy_file(ckpt, copy, fs::copy_options::overwrite_existing);
    const CliRun r = Heft("live " + Joined(kEstimation) + "--checkpoint " + copy + " --resume --final " + resumed +
                          " -o " + resumed + "l < " + log);
    ASSERT_EQ(r.code, 0) << r.out;
    ASSERT_NE(r.out.find("resumed from"), std::string::npos) << r.out;
    const std::size_t replayed = ReadLines(resumed + "l").back()["live"]["rows_replayed"].get<std::size_t>();
    rows_in_checkpoint.push_back(replayed);
    ExpectSameEstimate(uninterrupted, Json::parse(ReadFile(resumed)));
  }
  std::string held;
  for (std::size_t n : rows_in_checkpoint) held += std::to_string(n) + " ";
  std::printf("20 SIGKILLs: %d landed while a checkpoint was being written (a .tmp beside it; %d of those torn), "
              "%d before the first checkpoint; every checkpoint left was readable and resumed to the uninterrupted "
              "estimate; rows held: %s\n",
              killed_mid_write, torn_temporaries, killed_before_any, held.c_str());
  // The test is only a test of killing during checkpointing if some kills did land mid-write.
  EXPECT_GE(killed_mid_write, 3);
  EXPECT_GE(rows_in_checkpoint.size(), 15u);
  // Most checkpoints must hold the estimator running (past the first 256 samples, which only measure
  // the rate), so that the resumes above restore its state and not just held samples. How far a run
  // gets by its kill moment depends on the machine's load, hence a count, not every trial.
  const auto running = std::count_if(rows_in_checkpoint.begin(), rows_in_checkpoint.end(),
                                     [](std::size_t n) { return n > heft::EstimationSession::kRateSamples; });
  EXPECT_GE(running, 10);
}

/// A valid checkpoint of the short log, for the refusal tests.
std::string MakeCheckpoint(const std::string& log, const std::string& name) {
  const std::string ckpt = Tmp(name);
  std::remove(ckpt.c_str());
  const CliRun r = Heft("live " + Joined(kEstimation) + "--checkpoint " + ckpt + " -o " + ckpt + ".jsonl < " + log);
  EXPECT_EQ(r.code, 0) << r.out;
  return ckpt;
}

TEST(LiveDurability, CorruptedTruncatedOrForeignCheckpointIsRefusedWithItsReasonAndLeftAsItWas) {
  const std::string log = WriteDurableLog("dur_refuse.csv", 3.0, 1000.0, 3);
  const std::string good = ReadFile(MakeCheckpoint(log, "dur_refuse_good.ckpt"));
  ASSERT_GT(good.size(), 1000u);
  struct Case {
    std::string name;
    std::string bytes;
    std::string reason;  // must appear in the message
  };
  std::vector<Case> cases;
  {
    std::string b = good;
    b[b.size() / 2] = static_cast<char>(b[b.size() / 2] ^ 0x10);  // one bit in the state payload
    cases.push_back({"bit flip in the payload", b, "CRC-32 mismatch"});
  }
  {
    std::string b = good;
    b[20] = static_cast<char>(b[20] ^ 0x01);  // inside the fingerprint: caught by the CRC first
    cases.push_back({"bit flip in the fingerprint", b, "CRC-32 mismatch"});
  }
  {
    std::string b = good;
    b[b.size() - 1] = static_cast<char>(b[b.size() - 1] ^ 0xFF);  // the stored CRC itself
    cases.push_back({"damaged CRC", b, "CRC-32 mismatch"});
  }
  cases.push_back({"truncated to half", good.substr(0, good.size() / 2), "truncated"});
  cases.push_back({"last byte missing", good.substr(0, good.size() - 1), "truncated"});
  cases.push_back({"only the magic", good.substr(0, 8), "truncated"});
  cases.push_back({"empty", "", "truncated: 0 bytes"});
  cases.push_back({"one byte appended", good + "x", "corrupted"});
  cases.push_back({"a text file", "t,fx,fy,fz\n0,1,2,3\n", "not a heft checkpoint"});
  const std::string ckpt = Tmp("dur_refuse.ckpt"), out = Tmp("dur_refuse.jsonl"), fin = Tmp("dur_refuse_final.json");
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    WriteFile(ckpt, c.bytes);
    std::remove(out.c_str());
    std::remove(fin.c_str());
    const CliRun r = Heft("live " + Joined(kEstimation) + "--checkpoint " + ckpt + " --resume --final " + fin + " -o " +
                          out + " < " + log);
    EXPECT_EQ(r.code, 1) << r.out;
    // One clear line: the command, the file, the reason.
    EXPECT_NE(r.out.find("heft live: error: checkpoint " + ckpt + ": "), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(c.reason), std::string::npos) << r.out;
    // Nothing estimated, nothing overwritten: the damaged file stays for inspection.
    EXPECT_FALSE(fs::exists(fin));
    EXPECT_TRUE(ReadLines(out).empty());
    EXPECT_EQ(ReadFile(ckpt), c.bytes) << "the refused checkpoint was modified";
  }
  // Options other than the checkpoint's are refused too, naming both fingerprints.
  WriteFile(ckpt, good);
  const CliRun other = Heft("live --method batch --bias --checkpoint " + ckpt + " --resume -o " + out + " < " + log);
  EXPECT_EQ(other.code, 1) << other.out;
  EXPECT_NE(other.out.find("written with other options"), std::string::npos) << other.out;
  EXPECT_EQ(ReadFile(ckpt), good);
  // The control: the undamaged bytes are accepted by the same command.
  const CliRun ok = Heft("live " + Joined(kEstimation) + "--checkpoint " + ckpt + " --resume --final " + fin + " -o " +
                         out + " < " + log);
  EXPECT_EQ(ok.code, 0) << ok.out;
  EXPECT_NE(ok.out.find("resumed from"), std::string::npos) << ok.out;
}

/// inotify events on one directory: (mask, name).
std::vector<std::pair<std::uint32_t, std::string>> DrainEvents(int fd) {
  std::vector<std::pair<std::uint32_t, std::string>> events;
  alignas(inotify_event) char buf[65536];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n <= 0) break;
    for (ssize_t at = 0; at < n;) {
      const auto* e = reinterpret_cast<const inotify_event*>(buf + at);
      events.emplace_back(e->mask, e->len > 0 ? std::string(e->name) : std::string());
      at += static_cast<ssize_t>(sizeof(inotify_event) + e->len);
    }
  }
  return events;
}

int CountEvents(const std::vector<std::pair<std::uint32_t, std::string>>& events, std::uint32_t mask,
                const std::string& name) {
  int n = 0;
  for (const auto& [m, nm] : events) n += (m & mask) != 0 && nm == name ? 1 : 0;
  return n;
}

/// Events on names starting with `prefix` (the temporaries NAME.tmp.XXXXXX).
int CountPrefixEvents(const std::vector<std::pair<std::uint32_t, std::string>>& events, std::uint32_t mask,
                      const std::string& prefix) {
  int n = 0;
  for (const auto& [m, nm] : events) n += (m & mask) != 0 && nm.rfind(prefix, 0) == 0 ? 1 : 0;
  return n;
}

// Atomic replacement, observed from outside: the kernel's inotify events on the directory show every
// write going to a temporary FILE.tmp.XXXXXX and FILE appearing only by rename (IN_MOVED_TO), never opened for writing
// or modified in place (a truncate-and-write would show IN_MODIFY on FILE itself).
TEST(LiveDurability, CheckpointAndFinalResultAreReplacedByRenameNeverWrittenInPlace) {
  const std::string log = WriteDurableLog("dur_rename.csv", 4.0, 1000.0, 4);
  const fs::path dir = fs::path(Tmp("dur_rename_dir"));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string fin = (dir / "final.json").string(), ckpt = (dir / "run.ckpt").string();
  const std::string old_result = "{\"old\": true}\n";
  WriteFile(fin, old_result);
  const std::string out = Tmp("dur_rename.jsonl");

  const int fd = ::inotify_init1(IN_NONBLOCK | IN_CLOEXEC);
  ASSERT_GE(fd, 0) << std::strerror(errno);
  ASSERT_GE(::inotify_add_watch(fd, dir.c_str(), IN_MODIFY | IN_CLOSE_WRITE | IN_MOVED_TO | IN_CREATE | IN_OPEN), 0);
  const CliRun r = Heft("live " + Joined(kEstimation) + "--checkpoint " + ckpt + " --checkpoint-every 0.5 --final " +
                        fin + " -o " + out + " < " + log);
  ASSERT_EQ(r.code, 0) << r.out;
  const auto events = DrainEvents(fd);
  ::close(fd);
  const int written = ReadLines(out).back()["live"]["checkpoints_written"].get<int>();
  std::printf("inotify: final.json modified in place %d, renamed into place %d; run.ckpt modified in place %d, "
              "renamed into place %d (checkpoints written before the final line: %d); writes to the .tmp files %d\n",
              CountEvents(events, IN_MODIFY, "final.json"), CountEvents(events, IN_MOVED_TO, "final.json"),
              CountEvents(events, IN_MODIFY, "run.ckpt"), CountEvents(events, IN_MOVED_TO, "run.ckpt"), written,
              CountPrefixEvents(events, IN_MODIFY, "final.json.tmp.") + CountPrefixEvents(events, IN_MODIFY, "run.ckpt.tmp."));
  EXPECT_EQ(CountEvents(events, IN_MODIFY | IN_CLOSE_WRITE, "final.json"), 0);
  EXPECT_EQ(CountEvents(events, IN_MOVED_TO, "final.json"), 1);
  EXPECT_GE(CountPrefixEvents(events, IN_MODIFY, "final.json.tmp."), 1);
  EXPECT_EQ(CountEvents(events, IN_MODIFY | IN_CLOSE_WRITE, "run.ckpt"), 0);
  // The file is read at full speed, so most of the 8 due checkpoints are skipped while one is being
  // written; the first is always taken (the writer is idle), so there are at least two renames: one
  // mid-run and the one at the end.
  EXPECT_GE(CountEvents(events, IN_MOVED_TO, "run.ckpt"), 2);
  EXPECT_GE(CountEvents(events, IN_MOVED_TO, "run.ckpt"), written + 1);
  EXPECT_TRUE(Temporaries(fin).empty());
  EXPECT_TRUE(Temporaries(ckpt).empty());
  EXPECT_TRUE(Json::parse(ReadFile(fin)).contains("mass"));

  // A run killed before its end leaves the previous result untouched (it is never opened early).
  WriteFile(fin, old_result);
  {
    const std::vector<std::string> lines = LogLines(log);
    std::vector<std::string> args = kEstimation;
    args.insert(args.end(), {"--final", fin, "-o", out});
    LiveChild live(args, out + ".stdout", out + ".err");
    for (std::size_t i = 0; i < 2000; ++i) ASSERT_TRUE(live.Write(lines[i]));
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    live.Signal(SIGKILL);
    EXPECT_EQ(live.Wait(), -SIGKILL);
  }
  EXPECT_EQ(ReadFile(fin), old_result);
}

}  // namespace
