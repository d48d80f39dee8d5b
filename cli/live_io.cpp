#include "live_io.hpp"

#include <arpa/inet.h>
#include <linux/sock_diag.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "heft/io/state_archive.hpp"

namespace heft::cli {

// ---------------------------------------------------------------------------------------------
AsyncLineWriter::AsyncLineWriter(OutputFile& out, std::size_t capacity_bytes)
    : out_(out), ring_(new char[capacity_bytes]()), size_(capacity_bytes) {  // zeroed: every page resident from the start (flat RSS)
  thread_ = std::thread([this] { Run(); });
}

AsyncLineWriter::~AsyncLineWriter() {
  stop_.store(true);
  wake_.fetch_add(1);
  wake_.notify_one();
  if (thread_.joinable()) thread_.join();
}

bool AsyncLineWriter::Push(std::string_view line) noexcept {
  const std::size_t n = line.size() + 1;
  const std::size_t head = head_.load(std::memory_order_relaxed);
  const std::size_t tail = tail_.load(std::memory_order_acquire);
  if (failed() || n > size_ - (head - tail)) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  // The line, then its '\n', in at most two pieces (the ring's end, then its start).
  const std::size_t begin = head % size_;
  const std::size_t first = std::min(line.size(), size_ - begin);
  std::memcpy(ring_.get() + begin, line.data(), first);
  std::memcpy(ring_.get(), line.data() + first, line.size() - first);
  ring_[(head + line.size()) % size_] = '\n';
  head_.store(head + n, std::memory_order_seq_cst);
  lines_pushed_.fetch_add(1, std::memory_order_relaxed);
  // The thread looks at head_ after it says it sleeps, and this looks at sleeping_ after head_ is
  // stored (both sequentially consistent): one of the two sees the other, so no line waits unseen.
  if (sleeping_.load(std::memory_order_seq_cst)) {
    wake_.fetch_add(1);
    wake_.notify_one();
  }
  return true;
}

void AsyncLineWriter::PushWaiting(std::string_view line) {
  if (line.size() + 1 > size_) {
    dropped_.fetch_add(1);
    return;
  }
  for (;;) {
    const std::size_t used = head_.load() - tail_.load();
    if (failed() || line.size() + 1 <= size_ - used) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  (void)Push(line);
}

void AsyncLineWriter::Flush() {
  while (!failed() && tail_.load() != head_.load()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
}

void AsyncLineWriter::Run() {
  const std::size_t size = size_;
  bool wrote = false;  // the last look found lines: look again after kBusyPollUs
  for (;;) {
    const std::size_t head = head_.load(std::memory_order_acquire);
    std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (head == tail) {
      if (stop_.load()) return;
      if (wrote) {
        wrote = false;
        std::this_thread::sleep_for(std::chrono::microseconds(kBusyPollUs));
        continue;
      }
      const std::uint32_t seen = wake_.load();
      sleeping_.store(true, std::memory_order_seq_cst);
      if (head_.load(std::memory_order_seq_cst) == tail && !stop_.load()) wake_.wait(seen);
      sleeping_.store(false, std::memory_order_relaxed);
      continue;
    }
    wrote = true;
    // Hand the contiguous part from tail, up to the ring's end, to the OutputFile, which writes
    // whole lines only (a line split by the ring's end waits there for its rest).
    const std::size_t begin = tail % size;
    const std::size_t len = std::min(head - tail, size - begin);
    out_.Write(std::string_view(ring_.get() + begin, len));
    (void)out_.Flush();
    if (out_.failed()) {
      failed_.store(true);
      tail_.store(head, std::memory_order_release);  // discard: the output is lost
      continue;
    }
    const std::size_t newlines =
        static_cast<std::size_t>(std::count(ring_.get() + begin, ring_.get() + begin + len, '\n'));
    tail += len;
    tail_.store(tail, std::memory_order_release);
    lines_written_.fetch_add(newlines, std::memory_order_relaxed);
  }
}

// ---------------------------------------------------------------------------------------------
RowBatchQueue::RowBatchQueue(std::size_t batches, std::size_t rows_per_batch)
    : ring_(std::max<std::size_t>(batches, 2)), rows_per_batch_(std::max<std::size_t>(rows_per_batch, 1)) {
  for (Batch& b : ring_) {
    b.rows.resize(rows_per_batch_);
    b.marks.resize(rows_per_batch_);
  }
}

RowBatchQueue::Batch* RowBatchQueue::Acquire() {
  std::unique_lock<std::mutex> lock(mutex_);
  cv_.wait(lock, [&] { return closed_ || published_ - released_ < ring_.size(); });
  if (closed_) return nullptr;
  Batch& b = ring_[published_ % ring_.size()];
  b.count = 0;
  b.end = ReaderMark{};
  b.errors.clear();
  b.last = false;
  b.error = nullptr;
  return &b;
}

void RowBatchQueue::Publish() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++published_;
  }
  cv_.notify_all();
}

RowBatchQueue::Batch* RowBatchQueue::Take() {
  std::unique_lock<std::mutex> lock(mutex_);
  cv_.wait(lock, [&] { return closed_ || published_ > released_; });
  if (closed_) return nullptr;
  taken_ = true;
  return &ring_[released_ % ring_.size()];
}

void RowBatchQueue::Release() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!taken_) return;
    taken_ = false;
    ++released_;
  }
  cv_.notify_all();
}

void RowBatchQueue::Close() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    closed_ = true;
  }
  cv_.notify_all();
}

// ---------------------------------------------------------------------------------------------
CheckpointWriter::CheckpointWriter(std::string path, std::string fingerprint)
    : path_(std::move(path)), fingerprint_(std::move(fingerprint)) {
  thread_ = std::thread([this] { Run(); });
}

CheckpointWriter::~CheckpointWriter() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

bool CheckpointWriter::Offer(std::vector<std::uint8_t>&& payload) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (busy_ || has_pending_) {
      ++skipped_;
      return false;
    }
    pending_ = std::move(payload);
    has_pending_ = true;
  }
  cv_.notify_all();
  return true;
}

void CheckpointWriter::WriteNow(std::vector<std::uint8_t>&& payload) {
  std::unique_lock<std::mutex> lock(mutex_);
  cv_.wait(lock, [&] { return !busy_ && !has_pending_; });
  pending_ = std::move(payload);
  has_pending_ = true;
  cv_.notify_all();
  cv_.wait(lock, [&] { return !busy_ && !has_pending_; });
}

std::string CheckpointWriter::last_error() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return error_;
}

void CheckpointWriter::Run() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    cv_.wait(lock, [&] { return stop_ || has_pending_; });
    if (!has_pending_) return;  // stop with nothing pending
    std::vector<std::uint8_t> payload = std::move(pending_);
    has_pending_ = false;
    busy_ = true;
    lock.unlock();
    std::string error;
    try {
      WriteCheckpointFile(path_, fingerprint_, payload);
    } catch (const std::exception& e) {
      error = e.what();
    }
    lock.lock();
    busy_ = false;
    if (error.empty()) {
      ++written_;
    } else {
      error_ = error;
    }
    cv_.notify_all();
  }
}

// ---------------------------------------------------------------------------------------------
UdpLineFeeder::UdpLineFeeder(const std::string& address, int port, const std::string& header) {
  socket_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (socket_ < 0) throw std::runtime_error(std::string("udp: cannot open a socket: ") + std::strerror(errno));
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  if (::inet_pton(AF_INET, address.c_str(), &addr.sin_addr) != 1) {
    ::close(socket_);
    throw std::runtime_error("udp: '" + address + "' is not an IPv4 address");
  }
  if (::bind(socket_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    const int err = errno;
    ::close(socket_);
    throw std::runtime_error("udp: cannot bind " + address + ":" + std::to_string(port) + ": " + std::strerror(err));
  }
  const int rcvbuf = 8 << 20;  // room for bursts (the kernel caps it at net.core.rmem_max)
  ::setsockopt(socket_, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
  socklen_t len = sizeof addr;
  ::getsockname(socket_, reinterpret_cast<sockaddr*>(&addr), &len);
  port_ = ntohs(addr.sin_port);
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) {
    ::close(socket_);
    throw std::runtime_error(std::string("udp: cannot create a pipe: ") + std::strerror(errno));
  }
  pipe_read_ = fds[0];
  pipe_write_ = fds[1];
  ::fcntl(pipe_write_, F_SETPIPE_SZ, 1 << 20);  // room for bursts; best effort
  if (!header.empty()) {
    const std::string line = header + "\n";
    if (::write(pipe_write_, line.data(), line.size()) != static_cast<ssize_t>(line.size())) {
      throw std::runtime_error("udp: cannot write the header into the pipe");
    }
  }
  ::fcntl(pipe_write_, F_SETFL, O_NONBLOCK);
  thread_ = std::thread([this] { Run(); });
}

UdpLineFeeder::~UdpLineFeeder() {
  Stop();
  if (pipe_read_ >= 0) ::close(pipe_read_);
}

void UdpLineFeeder::Stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
  if (socket_ >= 0) ::close(socket_);
  socket_ = -1;
  if (pipe_write_ >= 0) ::close(pipe_write_);
  pipe_write_ = -1;
}

void UdpLineFeeder::Run() {
  std::vector<char> buffer(65536 + 1);
  // Datagrams the kernel dropped because the socket's receive buffer was full (the receiver waits
  // for room in the pipe meanwhile): its count for the socket (socket(7) SO_MEMINFO, sk_drops),
  // read whenever no datagram is waiting and once more at the end.
  const auto read_socket_drops = [this] {
    std::uint32_t meminfo[SK_MEMINFO_VARS] = {};
    socklen_t len = sizeof meminfo;
    if (::getsockopt(socket_, SOL_SOCKET, SO_MEMINFO, meminfo, &len) == 0 && len > SK_MEMINFO_DROPS * sizeof(std::uint32_t)) {
      socket_dropped_.store(meminfo[SK_MEMINFO_DROPS]);
    }
  };
  while (!stop_.load()) {
    pollfd p{socket_, POLLIN, 0};
    if (::poll(&p, 1, 20) <= 0) {
      read_socket_drops();
      continue;
    }
    const ssize_t n = ::recv(socket_, buffer.data(), buffer.size() - 1, 0);
    if (n <= 0) continue;
    ++datagrams_;
    std::size_t len = static_cast<std::size_t>(n);
    if (buffer[len - 1] != '\n') buffer[len++] = '\n';  // the datagram's end ends its last line
    // A datagram goes into the pipe whole or not at all: a pipe with no room drops it (counted);
    // one the pipe takes only part of (a write beyond PIPE_BUF into a nearly full pipe) is
    // completed as the reader makes room, so that no line is ever cut and joined to the next
    // datagram's first. Meanwhile the socket's buffer holds the next datagrams.
    std::size_t written = 0;
    while (written < len) {
      const ssize_t w = ::write(pipe_write_, buffer.data() + written, len - written);
      if (w > 0) {
        written += static_cast<std::size_t>(w);
        continue;
      }
      if (w < 0 && errno == EINTR) continue;
      if (w < 0 && errno != EAGAIN && errno != EWOULDBLOCK) break;  // the reader is gone
      if (written == 0) break;  // no room at all: drop the datagram whole
      pollfd out{pipe_write_, POLLOUT, 0};
      (void)::poll(&out, 1, 20);
      if (stop_.load()) break;
    }
    if (written < len) {
      ++overflowed_;
      overflowed_lines_ += static_cast<std::uint64_t>(std::count(buffer.data() + written, buffer.data() + len, '\n'));
      if (written > 0) {
        // Stopped mid-datagram (the run ends): spoil the cut line so that the reader refuses it
        // (not a number) instead of reading a number cut short.
        (void)::write(pipe_write_, "#\n", 2);
      }
    }
  }
  read_socket_drops();
}

// ---------------------------------------------------------------------------------------------
std::size_t ResidentKib() noexcept {
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (!f) return 0;
  unsigned long size = 0, resident = 0;
  const int got = std::fscanf(f, "%lu %lu", &size, &resident);
  std::fclose(f);
  if (got != 2) return 0;
  return static_cast<std::size_t>(resident) * static_cast<std::size_t>(::sysconf(_SC_PAGESIZE)) / 1024;
}

double ProcessCpuSeconds() noexcept {
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

long PendingInputBytes(int fd) noexcept {
  int n = 0;
  if (::ioctl(fd, FIONREAD, &n) != 0) return -1;
  return n;
}

void LatencyHistogram::Add(double seconds) noexcept {
  ++count_;
  if (seconds > max_s_) max_s_ = seconds;
  const double bin = seconds / kBinSeconds;
  if (!(bin >= 0.0)) {
    ++bins_[0];  // a clock that stepped back: the shortest bin
  } else if (bin < static_cast<double>(kBins)) {
    ++bins_[static_cast<std::size_t>(bin)];
  } else {
    ++beyond_;
  }
}

double LatencyHistogram::QuantileUs(double p) const noexcept {
  if (count_ == 0) return 0.0;
  const double rank = std::ceil(p * static_cast<double>(count_));
  const std::uint64_t target = rank < 1.0 ? 1 : static_cast<std::uint64_t>(rank);
  std::uint64_t seen = 0;
  for (std::size_t i = 0; i < kBins; ++i) {
    seen += bins_[i];
    if (seen >= target) return static_cast<double>(i + 1) * kBinSeconds * 1e6;
  }
  return MaxUs();
}

void LatencyHistogram::Reset() noexcept {
  std::memset(bins_, 0, sizeof bins_);
  count_ = 0;
  beyond_ = 0;
  max_s_ = 0.0;
}

double SteadySeconds() noexcept {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace heft::cli
