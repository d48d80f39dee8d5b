// The progress indicator (cli/progress.hpp): forced into terminal mode it draws, at most 10 times a
// second, and erases itself; in automatic mode it draws on a terminal (a pseudo-terminal here) and
// not on a file or a pipe. And the CLI as a user runs it: `heft estimate` on a long log through a
// pipe writes no progress; with stderr on a pseudo-terminal it shows progress and erases it.
#include <gtest/gtest.h>
#include <pty.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cli/cli_support.hpp"
#include "progress.hpp"

namespace {

using heft::cli::LogReadingProgress;
using heft::cli::Progress;
using heft::cli::ProgressMode;
using heft::cli::ProgressUnit;

// A FILE* writing into memory, and what was written.
struct MemoryStream {
  char* data = nullptr;
  std::size_t size = 0;
  std::FILE* file = open_memstream(&data, &size);
  std::string text() {
    std::fflush(file);
    return std::string(data, size);
  }
  ~MemoryStream() {
    std::fclose(file);
    std::free(data);
  }
};

std::size_t Count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + what.size())) ++n;
  return n;
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(Progress, ForcedTerminalModeDrawsAtMostTenTimesASecondAndErases) {
  MemoryStream out;
  double now = 0.0;
  std::size_t draws = 0;
  {
    Progress progress("heft estimate", ProgressUnit::kBytes, ProgressMode::kAlways, out.file, "",
                      [&now] { return now; });
    ASSERT_TRUE(progress.enabled());
    // 3 s of updates every millisecond: 3000 calls.
    for (int k = 0; k <= 3000; ++k) {
      now = 1e-3 * k;
      progress.Update(1e3 * k, 3e6);
    }
    draws = progress.draws();
    const std::string text = out.text();
    // One drawing at t = 0, then one about every 0.1 s (the first millisecond at least 0.1 s after
    // the last): at most 1 + 3 / 0.1 = 31, at least 3 / 0.101.
    EXPECT_GE(draws, 29u);
    EXPECT_LE(draws, 31u);
    EXPECT_EQ(Count(text, "\r\033[K"), draws);
    EXPECT_NE(text.find("heft estimate:   0 % (0.0 of 3.0 MB)"), std::string::npos) << text;
    EXPECT_NE(text.find("heft estimate:  50 % (1.5 of 3.0 MB, "), std::string::npos) << text;
    // Time left from the mean rate, once a second has passed: none at 0.9 s, 1 s left at 2 s.
    EXPECT_NE(text.find("(0.9 of 3.0 MB)"), std::string::npos) << text;
    EXPECT_NE(text.find("(2.0 of 3.0 MB, 1 s left)"), std::string::npos) << text;
    EXPECT_EQ(text.find('\n'), std::string::npos) << "progress must stay on one line";
  }
  // The destructor erased the line.
  const std::string text = out.text();
  EXPECT_EQ(Count(text, "\r\033[K"), draws + 1);
  EXPECT_EQ(text.substr(text.size() - 4), "\r\033[K");
}

TEST(Progress, ClearErasesAndTheNextUpdateRedrawsFinishStopsDrawing) {
  MemoryStream out;
  double now = 0.0;
  Progress progress("heft_accuracy", ProgressUnit::kCount, ProgressMode::kAlways, out.file, "runs",
                    [&now] { return now; });
  progress.Update(1, 60);
  now = 0.01;
  progress.Update(2, 60);  // within 0.1 s: not drawn
  EXPECT_EQ(progress.draws(), 1u);
  progress.Clear();
  progress.Update(3, 60);  // after Clear: drawn again at once
  EXPECT_EQ(progress.draws(), 2u);
  EXPECT_NE(out.text().find("heft_accuracy:   5 % (3 of 60 runs)"), std::string::npos) << out.text();
  progress.Finish();
  const std::size_t size = out.text().size();
  now = 10.0;
  progress.Update(60, 60);
  EXPECT_EQ(out.text().size(), size) << "no drawing after Finish";
}

TEST(Progress, AutomaticModeIsQuietOnAFileAndOnAPipe) {
  std::FILE* file = std::tmpfile();
  ASSERT_NE(file, nullptr);
  {
    Progress progress("x", ProgressUnit::kSeconds, ProgressMode::kAuto, file);
    EXPECT_FALSE(progress.enabled());
    progress.Update(1.0, 2.0);
  }
  EXPECT_EQ(std::ftell(file), 0L);
  std::fclose(file);

  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  std::FILE* write_end = fdopen(fds[1], "w");
  {
    Progress progress("x", ProgressUnit::kSeconds, ProgressMode::kAuto, write_end);
    EXPECT_FALSE(progress.enabled());
    progress.Update(1.0, 2.0);
  }
  std::fclose(write_end);
  char c;
  EXPECT_EQ(read(fds[0], &c, 1), 0) << "something was written to the pipe";
  close(fds[0]);
}

TEST(Progress, AutomaticModeDrawsOnATerminal) {
  int master = -1, slave = -1;
  ASSERT_EQ(openpty(&master, &slave, nullptr, nullptr, nullptr), 0);
  std::FILE* tty = fdopen(slave, "w");
  const char* term = std::getenv("TERM");
  const std::string saved = term ? term : "";
  setenv("TERM", "xterm", 1);
  {
    Progress progress("heft simulate", ProgressUnit::kSeconds, ProgressMode::kAuto, tty);
    EXPECT_TRUE(progress.enabled());
    progress.Update(5.0, 20.0);
    EXPECT_EQ(progress.draws(), 1u);
  }
  setenv("TERM", "dumb", 1);
  EXPECT_FALSE(heft::cli::IsProgressTerminal(tty)) << "TERM=dumb cannot erase a line";
  if (term) setenv("TERM", saved.c_str(), 1); else unsetenv("TERM");
  std::fclose(tty);
  char buffer[256];
  const ssize_t n = read(master, buffer, sizeof buffer);
  ASSERT_GT(n, 0);
  const std::string text(buffer, static_cast<std::size_t>(n));
  EXPECT_NE(text.find("heft simulate:  25 % (5.0 of 20.0 s)"), std::string::npos) << text;
  close(master);
}

TEST(Progress, LogReadingProgressNamesTheSecondPass) {
  MemoryStream out;
  double now = 0.0;
  Progress progress("heft estimate", ProgressUnit::kBytes, ProgressMode::kAlways, out.file, "",
                    [&now] { return now; });
  const auto callback = LogReadingProgress(progress);
  callback(500000, 1000000);
  now = 1.0;
  callback(1000000, 1000000);
  now = 2.0;
  callback(250000, 1000000);  // the file read again from its start
  const std::string text = out.text();
  EXPECT_NE(text.find("heft estimate:  50 % (0.5 of 1.0 MB)"), std::string::npos) << text;
  EXPECT_NE(text.find("heft estimate: 100 % (1.0 of 1.0 MB)"), std::string::npos) << text;
  EXPECT_NE(text.find("heft estimate, pass 2:  25 % (0.2 of 1.0 MB"), std::string::npos) << text;
}

// A log long enough for EstimateFromLog to report progress several times (every 16384 rows).
const std::string& LongLog() {
  static const std::string log = [] {
    const std::string path = Tmp("progress_long.csv");
    const CliRun sim = Heft("simulate --robot ur5e --payload hammer --duration 80 -q -o " + path);
    EXPECT_EQ(sim.code, 0) << sim.out;
    return path;
  }();
  return log;
}

TEST(CliProgress, EstimateThroughAPipeWritesNoProgress) {
  const CliRun run = Heft("estimate " + LongLog() + " --robot ur5e");  // stdout and stderr into a pipe
  ASSERT_EQ(run.code, 0) << run.out;
  EXPECT_NE(run.out.find("mass"), std::string::npos) << run.out;
  EXPECT_EQ(run.out.find('\r'), std::string::npos) << run.out;
  EXPECT_EQ(run.out.find("\033["), std::string::npos) << run.out;
  EXPECT_EQ(run.out.find(" MB"), std::string::npos) << run.out;
}

/// Runs heft with `args`, its stderr on a pseudo-terminal and its stdout into `stdout_path`; returns
/// what the terminal received, and the exit status in `code` (-1 if it did not exit normally).
std::string RunWithStderrOnATerminal(const std::vector<std::string>& args, const std::string& stdout_path, int& code) {
  code = -1;
  int master = -1;
  const pid_t pid = forkpty(&master, nullptr, nullptr, nullptr);
  if (pid < 0) return "forkpty failed";
  if (pid == 0) {
    std::FILE* out = std::fopen(stdout_path.c_str(), "w");
    if (out == nullptr) _exit(120);
    dup2(fileno(out), STDOUT_FILENO);
    setenv("TERM", "xterm", 1);
    std::vector<char*> argv{const_cast<char*>(HEFT_CLI_PATH)};
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(HEFT_CLI_PATH, argv.data());
    _exit(121);
  }
  std::string tty;
  char buffer[4096];
  for (;;) {
    const ssize_t n = read(master, buffer, sizeof buffer);
    if (n > 0) tty.append(buffer, static_cast<std::size_t>(n));
    else if (n < 0 && errno == EINTR) continue;
    else break;  // EIO once the child has closed the terminal
  }
  close(master);
  int status = 0;
  if (waitpid(pid, &status, 0) == pid && WIFEXITED(status)) code = WEXITSTATUS(status);
  return tty;
}

TEST(CliProgress, EstimateWithStderrOnATerminalShowsProgressAndErasesIt) {
  const std::string stdout_path = Tmp("progress_tty_stdout.txt");
  int code = -1;
  const std::string tty = RunWithStderrOnATerminal({"estimate", LongLog(), "--robot", "ur5e"}, stdout_path, code);
  ASSERT_EQ(code, 0) << tty;
  EXPECT_NE(tty.find("heft estimate: "), std::string::npos) << tty;
  EXPECT_NE(tty.find(" MB)"), std::string::npos) << tty;
  // Erased at the end: the last thing on the terminal is the erase sequence.
  ASSERT_GE(tty.size(), 4u);
  EXPECT_EQ(tty.substr(tty.size() - 4), "\r\033[K") << tty;
  const std::string summary = Slurp(stdout_path);
  EXPECT_NE(summary.find("mass"), std::string::npos) << summary;
  EXPECT_EQ(summary.find('\r'), std::string::npos) << "progress leaked into stdout";
}

TEST(CliProgress, ExciteWithStderrOnATerminalCountsTheEvaluationsAndErasesThem) {
  const std::string stdout_path = Tmp("progress_excite_stdout.txt");
  const std::string trajectory = Tmp("progress_excite.csv");
  int code = -1;
  const std::string tty = RunWithStderrOnATerminal(
      {"excite", "--robot", "ur5e", "--max-evals", "400", "--starts", "1", "-o", trajectory}, stdout_path, code);
  ASSERT_EQ(code, 0) << tty;
  EXPECT_NE(tty.find("heft excite: "), std::string::npos) << tty;
  EXPECT_NE(tty.find(" of 400 evaluations)"), std::string::npos) << tty;
  ASSERT_GE(tty.size(), 4u);
  EXPECT_EQ(tty.substr(tty.size() - 4), "\r\033[K") << tty;
  const std::string summary = Slurp(stdout_path);
  EXPECT_NE(summary.find("condition number"), std::string::npos) << summary;
  EXPECT_EQ(summary.find('\r'), std::string::npos) << "progress leaked into stdout";
}

TEST(CliProgress, ExciteThroughAPipeWritesNoProgress) {
  const CliRun run = Heft("excite --robot ur5e --max-evals 400 --starts 1 -o " + Tmp("progress_excite_pipe.csv"));
  ASSERT_EQ(run.code, 0) << run.out;
  EXPECT_EQ(run.out.find('\r'), std::string::npos) << run.out;
  EXPECT_EQ(run.out.find("evaluations)"), std::string::npos) << run.out;
}

}  // namespace
