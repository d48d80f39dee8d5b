#pragma once
// heft live run as a driver runs it, for the CLI tests (live_cli_test.cpp, live_durability_test.cpp,
// faults_cli_test.cpp): a child process fed through a pipe, its JSON lines read back, and the small
// file helpers those tests share. Needs cli_support.hpp's Tmp() and HEFT_CLI_PATH.
#include <fcntl.h>
#include <signal.h>
#include <sys/ioctl.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli_support.hpp"
#include "heft/model/rigid_payload.hpp"
#include "heft/sim/synthetic_log.hpp"
#include "heft/sim/payload_source.hpp"

namespace heft_cli_test {

using Json = nlohmann::json;

/// `heft live ARGS…` as a child process with a pipe on its standard input; stdout and stderr go to
/// files. The destructor closes the pipe and SIGKILLs a child that has not been waited for.
class LiveProcess {
 public:
  LiveProcess(const std::vector<std::string>& args, const std::string& out_path, const std::string& err_path) {
    int fds[2];
    EXPECT_EQ(::pipe(fds), 0);
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(fds[0], STDIN_FILENO);
      ::close(fds[0]);
      ::close(fds[1]);
      const int out = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int err = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(out, STDOUT_FILENO);
      ::dup2(err, STDERR_FILENO);
      const std::string heft = HeftPath();
      std::vector<std::string> all = {heft, "live"};
      all.insert(all.end(), args.begin(), args.end());
      std::vector<char*> argv;
      for (std::string& a : all) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(heft.c_str(), argv.data());
      ::_exit(127);
    }
    ::close(fds[0]);
    stdin_ = fds[1];
  }
  LiveProcess(const LiveProcess&) = delete;
  LiveProcess& operator=(const LiveProcess&) = delete;
  ~LiveProcess() {
    CloseInput();
    if (pid_ > 0 && !waited_) {
      ::kill(pid_, SIGKILL);
      (void)Wait();
    }
  }
  /// Writes everything (blocking while the pipe is full); false once the reader has gone.
  bool Write(const char* data, std::size_t n) {
    while (n > 0) {
      const ssize_t w = ::write(stdin_, data, n);
      if (w < 0) return false;
      data += w;
      n -= static_cast<std::size_t>(w);
    }
    return true;
  }
  bool Write(const std::string& s) { return Write(s.data(), s.size()); }
  /// Waits (up to timeout_s) until the child has read everything written into its standard input
  /// (the pipe is empty: FIONREAD); false on timeout.
  bool WaitUntilInputRead(double timeout_s) const {
    for (double waited = 0.0; waited < timeout_s; waited += 0.01) {
      int pending = 0;
      if (stdin_ < 0 || (::ioctl(stdin_, FIONREAD, &pending) == 0 && pending == 0)) return true;
      ::usleep(10000);
    }
    return false;
  }
  void CloseInput() {
    if (stdin_ >= 0) ::close(stdin_);
    stdin_ = -1;
  }
  void Signal(int sig) { ::kill(pid_, sig); }
  pid_t pid() const { return pid_; }
  /// Waits (up to timeout_s) until the child's main thread waits for its standard input: blocked
  /// reading it, or in poll(2), with which heft's reader waits for input in slices
  /// (/proc/PID/syscall: the system call it waits in and its first argument); false on timeout.
  bool WaitUntilBlockedInRead(double timeout_s) const {
    for (double waited = 0.0; waited < timeout_s; waited += 0.01) {
      std::ifstream f("/proc/" + std::to_string(pid_) + "/syscall");
      long number = -1;
      std::string fd;
      if (f >> number >> fd && ((number == SYS_read && fd == "0x0") || number == SYS_poll || number == SYS_ppoll)) {
        return true;
      }
      ::usleep(10000);
    }
    return false;
  }
  /// Waits (up to timeout_s) until the child catches `sig` (its handler is installed: SigCgt in
  /// /proc/PID/status); false on timeout.
  bool WaitUntilCatching(int sig, double timeout_s) const {
    for (double waited = 0.0; waited < timeout_s; waited += 0.01) {
      std::ifstream status("/proc/" + std::to_string(pid_) + "/status");
      std::string line;
      while (std::getline(status, line)) {
        if (line.rfind("SigCgt:", 0) == 0 && ((std::stoull(line.substr(7), nullptr, 16) >> (sig - 1)) & 1u) != 0) {
          return true;
        }
      }
      ::usleep(10000);
    }
    return false;
  }
  /// Exit code, or −signal; kTimedOut (the child then SIGKILLed and reaped) if it has not ended
  /// within timeout_s.
  static constexpr int kTimedOut = -1000;
  int WaitFor(double timeout_s) {
    for (double waited = 0.0; waited < timeout_s; waited += 0.01) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        waited_ = true;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
      }
      ::usleep(10000);
    }
    ::kill(pid_, SIGKILL);
    (void)Wait();
    return kTimedOut;
  }
  /// Exit code, or −signal.
  int Wait() {
    int status = 0;
    ::waitpid(pid_, &status, 0);
    waited_ = true;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
  }

 private:
  pid_t pid_ = -1;
  int stdin_ = -1;
  bool waited_ = false;
};

/// The whole file, bytes as they are ("" if it cannot be read).
inline std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline void WriteFile(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
}

/// Every non-empty line of a JSON-lines file, parsed.
inline std::vector<Json> ReadLines(const std::string& path) {
  std::vector<Json> lines;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty()) lines.push_back(Json::parse(line));
  }
  return lines;
}

/// The lines of a log file, header first, each with its newline (ready to be fed to heft live).
inline std::vector<std::string> LogLines(const std::string& path) {
  std::vector<std::string> lines;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) lines.push_back(line + "\n");
  return lines;
}

/// A sensor-frame synthetic log of the hammer with a constant sensor bias, written to Tmp(name).
inline std::string WriteHammerLog(const std::string& name, double duration_s, double rate_hz, std::uint64_t seed) {
  const heft::RigidPayload payload = heft::MountedPayload(heft::FindWorkshopTool("hammer"));
  heft::SyntheticLogOptions o;
  o.duration_s = duration_s;
  o.rate_hz = rate_hz;
  o.noise_seed = seed;
  o.bias << 0.4, -0.3, 0.2, 0.01, -0.02, 0.015;
  const std::string path = Tmp(name);
  heft::WriteSyntheticLog(path, payload, o);
  return path;
}

/// Every key of `expected` (e.g. heft estimate's result) is in `actual` (e.g. heft live's final line)
/// with the same value.
inline void ExpectSameEstimate(const Json& expected, const Json& actual) {
  for (auto it = expected.begin(); it != expected.end(); ++it) {
    ASSERT_TRUE(actual.contains(it.key())) << it.key();
    EXPECT_EQ(it.value(), actual[it.key()]) << "key " << it.key();
  }
}

}  // namespace heft_cli_test
