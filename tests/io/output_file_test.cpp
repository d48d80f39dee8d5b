// The output module (heft/io/output_file.hpp): the input refused as the output, unique temporaries
// (concurrent writers), symlinks followed, devices and FIFOs written in place, whole lines in the
// stream modes (a file-size limit, a killed run's partial line), every write error reported. The
// command-line side is tests/cli/output_cli_test.cpp; the policy is docs/hardening.md, "Output files".
#include "heft/io/output_file.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "heft/io/result_json.hpp"
#include "support/test_tmp.hpp"

namespace heft {
namespace {

namespace fs = std::filesystem;

/// A fresh directory of this test's own.
std::string Dir() {
  const std::string d = (heft::test::TestTmpDir() / "fresh").string();
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string Read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void Put(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
}

/// Names in `dir` other than those listed.
std::vector<std::string> Others(const std::string& dir, const std::vector<std::string>& known) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (std::find(known.begin(), known.end(), n) == known.end()) names.push_back(n);
  }
  return names;
}

std::string ErrorOfOutputFile(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(OutputFile, ReplaceWritesATemporaryBesideTheTargetAndRenamesItOnCommit) {
  const std::string dir = Dir(), path = dir + "/result.json";
  Put(path, "old\n");
  ::chmod(path.c_str(), 0640);
  {
    OutputFile out(path);
    out.Write("new ");
    out.Printf("%d %s\n", 42, "bytes");
    EXPECT_EQ(Read(path), "old\n");  // the target is not opened before Commit
    const std::vector<std::string> others = Others(dir, {"result.json"});
    ASSERT_EQ(others.size(), 1u);
    EXPECT_EQ(others[0].rfind("result.json.tmp.", 0), 0u) << others[0];
    out.Commit();
    EXPECT_EQ(out.kind(), OutputKind::kRegularFile);
  }
  EXPECT_EQ(Read(path), "new 42 bytes\n");
  EXPECT_TRUE(Others(dir, {"result.json"}).empty());
  struct stat st {};
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0640u) << "the replaced file keeps its permission bits";
}

TEST(OutputFile, AnAbandonedWriteLeavesTheOldFileAndNoTemporary) {
  const std::string dir = Dir(), path = dir + "/log.csv";
  Put(path, "t,fx\n0,1\n");
  {
    OutputFile out(path);
    out.Write(std::string(200000, 'x'));  // more than the buffer: part of it reached the temporary
  }
  EXPECT_EQ(Read(path), "t,fx\n0,1\n");
  EXPECT_TRUE(Others(dir, {"log.csv"}).empty());
}

TEST(OutputFile, TheInputIsRefusedAsTheOutputAlsoThroughAHardLinkOrASymlink) {
  const std::string dir = Dir(), log = dir + "/log.csv";
  Put(log, "t,fx\n0,1\n");
  ASSERT_EQ(::link(log.c_str(), (dir + "/hard.csv").c_str()), 0);
  fs::create_symlink("log.csv", dir + "/soft.csv");
  for (const std::string& target : {log, dir + "/hard.csv", dir + "/soft.csv"}) {
    for (const OutputMode mode : {OutputMode::kReplace, OutputMode::kTruncate, OutputMode::kAppend}) {
      SCOPED_TRACE(target + " mode " + std::to_string(static_cast<int>(mode)));
      OutputOptions o;
      o.mode = mode;
      o.inputs = {"other.csv", log};
      const std::string message = ErrorOfOutputFile([&] { OutputFile out(target, o); });
      EXPECT_EQ(message, target + ": is the input " + log + " (the same file); write the output elsewhere");
      EXPECT_EQ(Read(log), "t,fx\n0,1\n");
      EXPECT_EQ(ErrorOfOutputFile([&] { RefuseInputAsOutput(target, {log}); }), message);
    }
  }
  EXPECT_EQ(ErrorOfOutputFile([&] { WriteFileAtomically(log, "{}", {log}); }).find("is the input"), log.size() + 2);
  // Another file of the same content is not the input.
  Put(dir + "/copy.csv", "t,fx\n0,1\n");
  EXPECT_EQ(ErrorOfOutputFile([&] { RefuseInputAsOutput(dir + "/copy.csv", {log}); }), "");
  EXPECT_EQ(ErrorOfOutputFile([&] { RefuseInputAsOutput(dir + "/new.csv", {log}); }), "");
}

// Writers of one target at the same time each have their own temporary, so every
// one succeeds and a reader only ever sees one writer's whole file (with a shared NAME.tmp, 228 of
// 600 concurrent runs failed "cannot replace" and readers saw empty or mixed files).
TEST(OutputFile, ConcurrentWritersOfOneTargetAllSucceedAndReadersSeeWholeFiles) {
  const std::string dir = Dir(), path = dir + "/same.json";
  Put(path, std::string(5000, 'a') + "\n");
  constexpr int kThreads = 8, kWrites = 40;
  std::atomic<int> failures{0};
  std::atomic<bool> done{false};
  std::string first_failure;
  std::mutex mutex;
  std::atomic<int> torn{0}, reads{0};
  std::thread reader([&] {
    while (!done.load()) {
      const std::string s = Read(path);
      ++reads;
      // Every version is 5000 copies of one letter and a newline.
      if (s.size() != 5001 || s.back() != '\n' || s.find_first_not_of(s[0]) != 5000) ++torn;
    }
  });
  std::vector<std::thread> writers;
  for (int w = 0; w < kThreads; ++w) {
    writers.emplace_back([&, w] {
      for (int k = 0; k < kWrites; ++k) {
        try {
          WriteFileAtomically(path, std::string(5000, static_cast<char>('b' + (w * kWrites + k) % 24)) + "\n");
        } catch (const std::exception& e) {
          std::lock_guard<std::mutex> lock(mutex);
          if (failures++ == 0) first_failure = e.what();
        }
      }
    });
  }
  for (std::thread& t : writers) t.join();
  done.store(true);
  reader.join();
  EXPECT_EQ(failures.load(), 0) << first_failure;
  EXPECT_EQ(torn.load(), 0) << "of " << reads.load() << " reads";
  EXPECT_TRUE(Others(dir, {"same.json"}).empty());
}

// A symlink is followed (its target replaced, the link kept), also a chain and a
// dangling link (its target created).
TEST(OutputFile, ASymlinkIsFollowedAndStaysALink) {
  const std::string dir = Dir();
  fs::create_directories(dir + "/real");
  Put(dir + "/real/result.json", "old");
  fs::create_symlink("real/result.json", dir + "/link.json");
  fs::create_symlink(dir + "/link.json", dir + "/chain.json");
  WriteFileAtomically(dir + "/link.json", "via link");
  EXPECT_TRUE(fs::is_symlink(dir + "/link.json"));
  EXPECT_EQ(Read(dir + "/real/result.json"), "via link");
  WriteFileAtomically(dir + "/chain.json", "via chain");
  EXPECT_TRUE(fs::is_symlink(dir + "/chain.json"));
  EXPECT_TRUE(fs::is_symlink(dir + "/link.json"));
  EXPECT_EQ(Read(dir + "/real/result.json"), "via chain");
  EXPECT_TRUE(Others(dir + "/real", {"result.json"}).empty()) << "the temporary goes beside the real file";
  fs::create_symlink("real/new.json", dir + "/dangling.json");
  WriteFileAtomically(dir + "/dangling.json", "created");
  EXPECT_TRUE(fs::is_symlink(dir + "/dangling.json"));
  EXPECT_EQ(Read(dir + "/real/new.json"), "created");
  fs::create_symlink("loop_b", dir + "/loop_a");
  fs::create_symlink("loop_a", dir + "/loop_b");
  EXPECT_NE(
      ErrorOfOutputFile([&] { WriteFileAtomically(dir + "/loop_a", "x"); }).find("Too many levels of symbolic links"),
      std::string::npos);
}

// A FIFO is written in place and stays a FIFO (the atomic writers replaced it by a
// regular file).
TEST(OutputFile, AFifoIsWrittenInPlaceAndStaysAFifo) {
  const std::string dir = Dir(), fifo = dir + "/pipe";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0) << std::strerror(errno);
  std::string got;
  std::thread reader([&] { got = Read(fifo); });
  std::string error = ErrorOfOutputFile([&] { WriteFileAtomically(fifo, "through the fifo\n"); });
  reader.join();
  EXPECT_EQ(error, "");
  EXPECT_EQ(got, "through the fifo\n");
  struct stat st {};
  ASSERT_EQ(::lstat(fifo.c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));
  EXPECT_TRUE(Others(dir, {"pipe"}).empty());
}

// A character device is written in place (as root, `-o /dev/null` became a regular
// file). A null device of the test's own (mknod needs root), not the system's.
TEST(OutputFile, ACharacterDeviceIsWrittenInPlaceAndStaysADevice) {
  const std::string dir = Dir(), dev = dir + "/null";
  if (::mknod(dev.c_str(), S_IFCHR | 0666, makedev(1, 3)) != 0) GTEST_SKIP() << "mknod: " << std::strerror(errno);
  EXPECT_EQ(ErrorOfOutputFile([&] { WriteFileAtomically(dev, "into the null device\n"); }), "");
  OutputOptions o;
  o.mode = OutputMode::kAppend;
  OutputFile lines(dev, o);
  EXPECT_EQ(lines.kind(), OutputKind::kDevice);
  lines.Write("{\"type\":\"final\"}\n");
  lines.Commit();
  struct stat st {};
  ASSERT_EQ(::lstat(dev.c_str(), &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode)) << "replaced by a regular file";
  EXPECT_TRUE(Others(dir, {"null"}).empty());
  // A directory and a block device are refused.
  EXPECT_EQ(ErrorOfOutputFile([&] { OutputFile out(dir); }), dir + ": is a directory");
  const std::string block = dir + "/block";
  if (::mknod(block.c_str(), S_IFBLK | 0600, makedev(7, 200)) == 0) {
    EXPECT_NE(ErrorOfOutputFile([&] { OutputFile out(block); }).find("is a block device"), std::string::npos);
  }
}

TEST(OutputFile, DescriptorPathsAreTheProcesssOwnDescriptors) {
  const std::string dir = Dir(), path = dir + "/fd.txt";
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::write(fd, "before\n", 7), 7);
  {
    OutputFile out("/dev/fd/" + std::to_string(fd));
    EXPECT_EQ(out.kind(), OutputKind::kDescriptor);
    out.Write("after\n");
    out.Commit();
  }
  ASSERT_EQ(::write(fd, "still open\n", 11), 11) << "the descriptor is the caller's: not closed";
  ::close(fd);
  EXPECT_EQ(Read(path), "before\nafter\nstill open\n");
  EXPECT_TRUE(Others(dir, {"fd.txt"}).empty());
}

// Every write error is reported (here ENOSPC from /dev/full, at Commit).
TEST(OutputFile, AWriteErrorIsReportedByCommit) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  OutputFile out("/dev/full");
  EXPECT_EQ(out.kind(), OutputKind::kDevice);
  out.Write("lost\n");
  EXPECT_EQ(ErrorOfOutputFile([&] { out.Commit(); }), "/dev/full: write error: No space left on device");
  EXPECT_TRUE(out.failed());
  EXPECT_EQ(ErrorOfOutputFile([&] { WriteOutputFile("/dev/full", "x"); }),
            "/dev/full: write error: No space left on device");
  EXPECT_NE(
      ErrorOfOutputFile([&] { WriteOutputFile(Dir() + "/no/such/dir.json", "x"); }).find("cannot create: No such file"),
      std::string::npos);
}

// Appending cuts the partial line a killed run left, and only that.
TEST(OutputFile, AppendCutsATrailingPartialLineAndKeepsEveryWholeOne) {
  const std::string dir = Dir(), path = dir + "/lines.jsonl";
  const std::string whole = "{\"t\":1}\n{\"t\":2}\n";
  struct Case {
    std::string before, kept;
  };
  const std::string long_partial(200000, 'p');  // longer than one backward read
  for (const Case& c : std::vector<Case>{{whole + "{\"t\":3,\"ma", whole},
                                         {whole, whole},
                                         {"", ""},
                                         {"no newline", ""},
                                         {whole + long_partial, whole},
                                         {long_partial + "\n" + long_partial, long_partial + "\n"}}) {
    Put(path, c.before);
    OutputOptions o;
    o.mode = OutputMode::kAppend;
    OutputFile out(path, o);
    EXPECT_EQ(Read(path), c.kept);
    out.Write("{\"t\":4}\n{\"t\":");  // the second line not yet complete: not written by Flush
    EXPECT_TRUE(out.Flush());
    EXPECT_EQ(Read(path), c.kept + "{\"t\":4}\n");
    out.Write("5}\n");
    out.Commit();
    EXPECT_EQ(Read(path), c.kept + "{\"t\":4}\n{\"t\":5}\n");
  }
  // kTruncate starts empty.
  OutputOptions t;
  t.mode = OutputMode::kTruncate;
  OutputFile fresh(path, t);
  EXPECT_EQ(Read(path), "");
  fresh.Commit();
}

// Under a file-size limit (RLIMIT_FSIZE, SIGXFSZ ignored as heft's CLI does) a
// stream keeps whole lines only and reports EFBIG; a replaced file is left as it was.
TEST(OutputFile, UnderAFileSizeLimitAStreamKeepsWholeLinesAndTheErrorIsReported) {
  const std::string dir = Dir(), lines = dir + "/lines.jsonl", result = dir + "/result.json";
  Put(result, "old result\n");
  int report[2];
  ASSERT_EQ(::pipe(report), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(report[0]);
    ::signal(SIGXFSZ, SIG_IGN);
    const rlimit limit{10000, 10000};
    ::setrlimit(RLIMIT_FSIZE, &limit);
    std::string messages;
    OutputOptions o;
    o.mode = OutputMode::kTruncate;
    OutputFile out(lines, o);
    for (int i = 0; i < 2000 && !out.failed(); ++i) {
      out.Printf("{\"type\":\"contact\",\"i\":%d,\"wrench\":[1,2,3,4,5,6]}\n", i);
      if (i % 7 == 0) out.Flush();
    }
    messages += ErrorOfOutputFile([&] { out.Commit(); }) + "\n";
    messages += ErrorOfOutputFile([&] { WriteFileAtomically(result, std::string(20000, 'n')); }) + "\n";
    (void)!::write(report[1], messages.data(), messages.size());
    ::_exit(0);
  }
  ::close(report[1]);
  std::string messages;
  char buf[512];
  for (ssize_t n; (n = ::read(report[0], buf, sizeof buf)) > 0;) messages.append(buf, static_cast<std::size_t>(n));
  ::close(report[0]);
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status)) << "killed by signal " << WTERMSIG(status);
  EXPECT_EQ(messages, lines + ": write error: File too large\n" + result + ": write error: File too large\n");
  const std::string got = Read(lines);
  ASSERT_FALSE(got.empty());
  EXPECT_LE(got.size(), 10000u);
  EXPECT_EQ(got.back(), '\n') << "a half line was left";
  EXPECT_EQ(Read(result), "old result\n");
  EXPECT_TRUE(Others(dir, {"lines.jsonl", "result.json"}).empty());
}

}  // namespace
}  // namespace heft
