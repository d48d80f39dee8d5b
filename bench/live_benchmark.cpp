/// @file
/// `heft live` throughput through a pipe and Net F/T CPU, each beside its reference in the same run
/// (docs/live.md, "Throughput and CPU").
///
///   heft_live_bench HEFT [--rows N] [--log FILE] [--repeat R] [--netft-seconds S] [--netft-rate HZ ...]
///
/// 1. A sensor-frame log (`heft simulate`, 10 kHz, N rows; or --log FILE) is held in memory. For each
///    mode (--method rls, rls --detect-changes, rtls --bias, the default batch method) it runs R times
///    `heft estimate LOG --cutoff none MODE` (the same rows from the file, the same estimate) and `heft live MODE` with
///    the log written into its standard input through a pipe by this process, and prints the median rows/s (wall time
///    from the start of the child to its exit) and CPU per row (the child's getrusage).
/// 2. A simulated ATI Net F/T (RDT over UDP on 127.0.0.1, one record per datagram at each --netft-rate,
///    7000 Hz by default) streams for S seconds to `heft live --netft 127.0.0.1 --robot ur5e`, whose
///    standard input gets joint states at 500 Hz; it prints the child's CPU as a share of one core
///    over its lifetime and per record.
/// The load average is printed before and after: the machine may be shared.
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "heft/io/netft.hpp"

namespace {

double Now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n == 0 ? 0.0 : n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string LoadAverage() {
  double l[3] = {0, 0, 0};
  if (::getloadavg(l, 3) != 3) return "unknown";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.2f %.2f %.2f", l[0], l[1], l[2]);
  return buf;
}

struct ChildRun {
  double wall_s = 0.0;
  double cpu_s = 0.0;  // user + system of the child
  int status = 0;
};

/// Runs argv with stdin from `stdin_fd` (-1: /dev/null) and stdout/stderr to `out_path`; `feed`, if
/// set, runs on this thread meanwhile (it writes the child's input and closes its end).
template <class Feed>
ChildRun Spawn(const std::vector<std::string>& args, int stdin_read, int stdin_write, const std::string& out_path,
               Feed&& feed) {
  ChildRun r;
  const double t0 = Now();
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int in = stdin_read >= 0 ? stdin_read : ::open("/dev/null", O_RDONLY);
    ::dup2(in, STDIN_FILENO);
    if (stdin_write >= 0) ::close(stdin_write);
    const int out = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(out, STDOUT_FILENO);
    ::dup2(out, STDERR_FILENO);
    std::vector<char*> argv;
    std::vector<std::string> copy = args;
    for (std::string& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  if (stdin_read >= 0) ::close(stdin_read);
  feed();
  rusage u{};
  ::wait4(pid, &r.status, 0, &u);
  r.wall_s = Now() - t0;
  r.cpu_s = static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
            1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
  return r;
}

bool Ok(const ChildRun& r, const std::string& what, const std::string& out) {
  if (WIFEXITED(r.status) && WEXITSTATUS(r.status) == 0) return true;
  std::fprintf(stderr, "%s failed (status %d); see %s\n", what.c_str(), r.status, out.c_str());
  return false;
}

std::vector<std::string> Split(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> v;
  for (std::string w; in >> w;) v.push_back(w);
  return v;
}

/// One record per datagram at `rate_hz` to whoever sent the start request, for `seconds`.
class RdtSender {
 public:
  RdtSender(double rate_hz, double seconds) : rate_(rate_hz), seconds_(seconds) {
    fd_ = ::socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a);
    socklen_t len = sizeof a;
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
    thread_ = std::thread([this] { Run(); });
  }
  ~RdtSender() {
    stop_ = true;
    thread_.join();
    ::close(fd_);
  }
  int port() const { return port_; }
  bool done() const { return done_.load(); }
  std::size_t sent() const { return sent_.load(); }
  double started() const { return started_.load(); }

 private:
  void Run() {
    sockaddr_in peer{};
    socklen_t peer_len = sizeof peer;
    std::uint8_t req[64];
    while (!stop_) {  // wait for the start request
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 50) <= 0) continue;
      const ssize_t n = ::recvfrom(fd_, req, sizeof req, 0, reinterpret_cast<sockaddr*>(&peer), &peer_len);
      heft::RdtRequest r;
      if (n > 0 && heft::DecodeRdtRequest(req, static_cast<std::size_t>(n), r) == heft::RdtDecodeStatus::kOk &&
          r.command == heft::RdtCommand::kStartRealTimeStreaming) {
        break;
      }
    }
    started_ = Now();
    timespec next{};
    ::clock_gettime(CLOCK_MONOTONIC, &next);
    const long period_ns = static_cast<long>(1e9 / rate_);
    const std::size_t total = static_cast<std::size_t>(rate_ * seconds_);
    heft::RdtRecord rec;
    std::uint8_t bytes[heft::kRdtRecordSize];
    for (std::size_t k = 0; k < total && !stop_; ++k) {
      rec.rdt_sequence = static_cast<std::uint32_t>(k + 1);
      rec.ft_sequence = static_cast<std::uint32_t>(7 * k);
      // The load on the sensor of a 1 kg payload at rest, with a little noise (counts).
      rec.counts = {static_cast<std::int32_t>(k % 7) * 1000, -2000, 9810000 + static_cast<std::int32_t>(k % 5) * 1000,
                    100000, -50000, 1000};
      heft::EncodeRdtRecord(rec, bytes);
      (void)::sendto(fd_, bytes, sizeof bytes, 0, reinterpret_cast<sockaddr*>(&peer), peer_len);
      ++sent_;
      next.tv_nsec += period_ns;
      while (next.tv_nsec >= 1000000000L) {
        next.tv_nsec -= 1000000000L;
        ++next.tv_sec;
      }
      ::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
    }
    done_ = true;
  }
  double rate_, seconds_;
  int fd_ = -1, port_ = 0;
  std::atomic<bool> stop_{false}, done_{false};
  std::atomic<std::size_t> sent_{0};
  std::atomic<double> started_{0.0};
  std::thread thread_;
};

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr,
                 "usage: %s HEFT [--rows N] [--log FILE] [--repeat R] [--netft-seconds S] [--netft-rate HZ ...]\n",
                 argv[0]);
    return 2;
  }
  ::signal(SIGPIPE, SIG_IGN);
  const std::string heft = argv[1];
  std::size_t rows = 600000;
  std::string log;
  int repeat = 3;
  double netft_seconds = 10.0;
  std::vector<double> netft_rates;
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--rows") rows = std::stoul(argv[i + 1]);
    else if (a == "--log") log = argv[i + 1];
    else if (a == "--repeat") repeat = std::stoi(argv[i + 1]);
    else if (a == "--netft-seconds") netft_seconds = std::stod(argv[i + 1]);
    else if (a == "--netft-rate") netft_rates.push_back(std::stod(argv[i + 1]));
    else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    }
  }
  if (netft_rates.empty()) netft_rates = {7000.0};
  const std::string tmp = "/tmp/heft_live_bench_" + std::to_string(::getpid());
  const std::string out = tmp + ".out";
  std::printf("load average at start: %s\n", LoadAverage().c_str());
  if (log.empty()) {
    log = tmp + ".csv";
    char duration[32];
    std::snprintf(duration, sizeof duration, "%.4f", static_cast<double>(rows) / 10000.0);
    const ChildRun sim = Spawn({heft, "simulate", "--robot", "ur5e", "--payload", "hammer", "--sensor", "nadeau-low",
                                "--frame", "sensor", "--rate", "10000", "--duration", duration, "-o", log, "-q"},
                               -1, -1, out, [] {});
    if (!Ok(sim, "heft simulate", out)) return 1;
  }
  std::string bytes;
  {
    std::ifstream f(log, std::ios::binary);
    std::ostringstream s;
    s << f.rdbuf();
    bytes = s.str();
  }
  const std::size_t lines = static_cast<std::size_t>(std::count(bytes.begin(), bytes.end(), '\n'));
  const double data_rows = lines > 0 ? static_cast<double>(lines - 1) : 0.0;
  std::printf("log: %s, %.0f rows, %.1f MB; medians of %d runs\n", log.c_str(), data_rows, bytes.size() / 1e6, repeat);
  std::printf("%-34s %14s %12s   %14s %12s   %s\n", "mode", "estimate rows/s", "us CPU/row", "live rows/s",
              "us CPU/row", "live/estimate");
  const std::vector<std::string> modes = {"--method rls", "--method rls --detect-changes", "--method rtls --bias", ""};
  for (const std::string& mode : modes) {
    std::vector<double> est_rate, est_cpu, live_rate, live_cpu;
    for (int k = 0; k < repeat; ++k) {
      // --cutoff none: what heft live does with a stream (unfiltered; on the same rows the same estimate).
      std::vector<std::string> e = {heft, "estimate", log, "--cutoff", "none", "-q", "-o", tmp + ".json"};
      for (const std::string& w : Split(mode)) e.push_back(w);
      const ChildRun er = Spawn(e, -1, -1, out, [] {});
      if (!Ok(er, "heft estimate " + mode, out)) return 1;
      est_rate.push_back(data_rows / er.wall_s);
      est_cpu.push_back(1e6 * er.cpu_s / data_rows);

      std::vector<std::string> l = {heft, "live", "--report-every", "0.5"};
      for (const std::string& w : Split(mode)) l.push_back(w);
      int fds[2];
      if (::pipe2(fds, O_CLOEXEC) != 0) return 1;
      const ChildRun lr = Spawn(l, fds[0], fds[1], out, [&] {
        const char* p = bytes.data();
        std::size_t left = bytes.size();
        while (left > 0) {
          const ssize_t w = ::write(fds[1], p, left);
          if (w <= 0) break;
          p += w;
          left -= static_cast<std::size_t>(w);
        }
        ::close(fds[1]);
      });
      if (!Ok(lr, "heft live " + mode, out)) return 1;
      live_rate.push_back(data_rows / lr.wall_s);
      live_cpu.push_back(1e6 * lr.cpu_s / data_rows);
    }
    std::printf("%-34s %14.0f %12.3f   %14.0f %12.3f   %.2f\n", mode.empty() ? "(batch, the default)" : mode.c_str(),
                Median(est_rate), Median(est_cpu), Median(live_rate), Median(live_cpu),
                Median(live_rate) / Median(est_rate));
    std::fflush(stdout);
  }

  for (const double rate : netft_rates) {
    RdtSender sender(rate, netft_seconds);
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) return 1;
    const ChildRun nr = Spawn({heft, "live", "--netft", "127.0.0.1", "--netft-port", std::to_string(sender.port()),
                               "--robot", "ur5e", "--report-every", "0.5", "-o", tmp + ".netft.jsonl"},
                              fds[0], fds[1], out, [&] {
                                const char* header = "t,q1,q2,q3,q4,q5,q6\n";
                                (void)!::write(fds[1], header, std::strlen(header));
                                char line[256];
                                // Joint states at 500 Hz on the steady clock until the stream ends.
                                const double t_end_limit = Now() + netft_seconds + 60.0;
                                while (!sender.done() && Now() < t_end_limit) {
                                  const int n = std::snprintf(line, sizeof line,
                                                              "%.9f,0.3,-1.2,1.4,-1.7,-1.5,0.4\n", Now());
                                  if (::write(fds[1], line, static_cast<std::size_t>(n)) != n) break;
                                  std::this_thread::sleep_for(std::chrono::milliseconds(2));
                                }
                                ::close(fds[1]);
                              });
    if (!Ok(nr, "heft live --netft", out)) return 1;
    const double records = static_cast<double>(sender.sent());
    std::printf("netft %5.0f Hz, %.0f s: %.0f records; heft live used %.3f s CPU in %.2f s: %.1f %% of one core, "
                "%.1f us a record\n",
                rate, netft_seconds, records, nr.cpu_s, nr.wall_s, 100.0 * nr.cpu_s / nr.wall_s,
                records > 0 ? 1e6 * nr.cpu_s / records : 0.0);
    std::fflush(stdout);
  }
  std::printf("load average at end: %s\n", LoadAverage().c_str());
  std::remove((tmp + ".csv").c_str());
  std::remove((tmp + ".json").c_str());
  std::remove((tmp + ".netft.jsonl").c_str());
  std::remove(out.c_str());
  return 0;
}
