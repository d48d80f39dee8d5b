#pragma once
// The I/O of `heft live` that must never hold up the sample loop: an output line queue drained by
// its own thread, a checkpoint writer thread, a UDP-datagram-to-pipe feeder, and process figures.
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "heft/core/log_sample.hpp"
#include "heft/io/csv_log.hpp"
#include "heft/io/output_file.hpp"

namespace heft::cli {

/// A single-producer byte ring of whole lines, written to an OutputFile (heft/io/output_file.hpp,
/// a stream mode: whole lines only) by a background thread. Push never blocks and never allocates:
/// a line that does not fit is dropped and counted. While lines come, the thread looks for more
/// every kBusyPollUs (at most that much latency, and at most 1/kBusyPollUs wake-ups a second
/// however many lines); once a look finds none it blocks until the next Push wakes it (no wake-ups
/// while no line comes; that first line goes out at once). The ring's memory is touched only as
/// lines fill it.
class AsyncLineWriter {
 public:
  static constexpr int kBusyPollUs = 1000;
  /// `out` stays the caller's and must outlive the writer; the caller commits it after Flush().
  /// @throws std::runtime_error if the thread cannot start.
  AsyncLineWriter(OutputFile& out, std::size_t capacity_bytes);
  ~AsyncLineWriter();
  AsyncLineWriter(const AsyncLineWriter&) = delete;
  AsyncLineWriter& operator=(const AsyncLineWriter&) = delete;

  /// Queues `line` (a '\n' is appended). False (and counted) when the queue is full.
  bool Push(std::string_view line) noexcept;
  /// Queues `line`, waiting for room if needed (for the last lines of a run).
  void PushWaiting(std::string_view line);
  /// Waits until everything queued is written (or writing failed).
  void Flush();
  std::uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }
  std::uint64_t written() const noexcept { return lines_written_.load(std::memory_order_relaxed); }
  /// True once a write failed (a full disk, a file-size limit, a reader of a pipe that went away:
  /// the OutputFile's error()); later lines are discarded.
  bool failed() const noexcept { return failed_.load(std::memory_order_relaxed); }

 private:
  void Run();
  OutputFile& out_;
  std::unique_ptr<char[]> ring_;  // not zero-filled: pages are mapped as lines reach them
  std::size_t size_ = 0;
  std::atomic<std::size_t> head_{0};  // total bytes pushed (producer)
  std::atomic<std::size_t> tail_{0};  // total bytes written (consumer)
  std::atomic<std::uint64_t> lines_pushed_{0};
  std::atomic<std::uint64_t> lines_written_{0};
  std::atomic<std::uint64_t> dropped_{0};
  std::atomic<bool> failed_{false};
  std::atomic<bool> stop_{false};
  std::atomic<bool> sleeping_{false};   // the thread blocks (or is about to) on wake_
  std::atomic<std::uint32_t> wake_{0};  // bumped to wake it: a Push while it sleeps, the destructor
  std::thread thread_;
};

/// What a LogReader had counted right after it returned a row (or at the end of a batch).
struct ReaderMark {
  std::size_t rows_read = 0;
  std::size_t rows_skipped = 0;
  std::size_t errors = 0;  ///< size of its errors()
};

/// Rows parsed on one thread (the producer: the reader of the input) and estimated on another (the
/// consumer), handed over in batches: a fixed ring of batches allocated at construction and reused,
/// one lock per batch handed over, never one per row. A producer that fills its batch only while
/// rows are already buffered (LogReader::NextReady) hands a trickle on row by row and a burst in
/// whole batches.
class RowBatchQueue {
 public:
  struct Batch {
    std::vector<LogSample> rows;    ///< rows_per_batch slots; [0, count) filled
    std::vector<ReaderMark> marks;  ///< the reader's counts right after each row
    std::size_t count = 0;
    ReaderMark end;                 ///< the reader's counts after the batch (later skipped rows included)
    std::vector<RowError> errors;   ///< the reader's errors() that came in with this batch
    bool last = false;              ///< nothing follows: the input ended, failed, or a stop came
    std::exception_ptr error;       ///< with `last`: what the reader threw, if anything
  };
  /// @throws std::bad_alloc.
  RowBatchQueue(std::size_t batches, std::size_t rows_per_batch);
  RowBatchQueue(const RowBatchQueue&) = delete;
  RowBatchQueue& operator=(const RowBatchQueue&) = delete;
  std::size_t rows_per_batch() const noexcept { return rows_per_batch_; }

  /// Producer: an empty batch to fill (count 0, no errors, not last), waiting while every batch is
  /// full; nullptr once the consumer has closed the queue.
  Batch* Acquire();
  /// Producer: hands the batch from Acquire() to the consumer.
  void Publish();
  /// Consumer: the next batch handed over, waiting for it; nullptr after the last one.
  Batch* Take();
  /// Consumer: gives the batch from Take() back.
  void Release();
  /// Consumer: takes no more batches; a producer waiting in Acquire() gets nullptr.
  void Close();

 private:
  std::vector<Batch> ring_;
  std::size_t rows_per_batch_ = 0;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::size_t published_ = 0, released_ = 0;  // batches handed over / given back, ever
  bool taken_ = false, closed_ = false;
};

/// Writes checkpoints (heft/io/state_archive.hpp WriteCheckpointFile) on its own thread, so that the
/// fsync'd write (tens of ms) never stalls the sample loop. One checkpoint in flight at a time: a
/// new one offered while the previous is still being written is skipped and counted.
class CheckpointWriter {
 public:
  CheckpointWriter(std::string path, std::string fingerprint);
  ~CheckpointWriter();
  CheckpointWriter(const CheckpointWriter&) = delete;
  CheckpointWriter& operator=(const CheckpointWriter&) = delete;

  /// Hands over a state payload; false (counted in skipped()) if a write is still in progress.
  bool Offer(std::vector<std::uint8_t>&& payload);
  /// Waits for the write in progress, then writes `payload` and waits for it (at the end of a run).
  void WriteNow(std::vector<std::uint8_t>&& payload);
  std::uint64_t written() const noexcept { return written_.load(); }
  std::uint64_t skipped() const noexcept { return skipped_.load(); }
  /// The last write error ("" when none).
  std::string last_error() const;

 private:
  void Run();
  std::string path_, fingerprint_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<std::uint8_t> pending_;
  bool has_pending_ = false;
  bool busy_ = false;
  bool stop_ = false;
  std::string error_;
  std::atomic<std::uint64_t> written_{0}, skipped_{0};
  std::thread thread_;
};

/// Receives UDP datagrams of CSV lines on a port and writes them into a pipe, whose read end a
/// LogReader reads like standard input. A datagram that does not end in '\n' gets one. Datagrams
/// are never cut or spliced: each goes into the pipe whole (a partial write is completed before
/// the next datagram is read) or, when the pipe has no room at all, is dropped and counted. While
/// it waits for room the socket's buffer fills; what the kernel drops then is counted too.
class UdpLineFeeder {
 public:
  /// Binds `address:port` (IPv4; port 0 picks a free one). `header`, if not empty, is written into
  /// the pipe first. @throws std::runtime_error with the system's message.
  UdpLineFeeder(const std::string& address, int port, const std::string& header);
  ~UdpLineFeeder();
  UdpLineFeeder(const UdpLineFeeder&) = delete;
  UdpLineFeeder& operator=(const UdpLineFeeder&) = delete;
  int read_fd() const noexcept { return pipe_read_; }
  int port() const noexcept { return port_; }
  std::uint64_t datagrams() const noexcept { return datagrams_.load(); }
  /// Datagrams dropped whole because the pipe was full (the reader fell behind).
  std::uint64_t overflowed() const noexcept { return overflowed_.load(); }
  /// The lines those datagrams held (each of their lines is a sample the reader never got).
  std::uint64_t overflowed_lines() const noexcept { return overflowed_lines_.load(); }
  /// Datagrams the kernel dropped because the socket's receive buffer was full (the reader fell
  /// behind: the receiver waits for room in the pipe meanwhile), as of the last datagram received.
  std::uint64_t socket_dropped() const noexcept { return socket_dropped_.load(); }
  /// Stops receiving and closes the pipe's write end (the reader then sees the end of the input).
  void Stop();

 private:
  void Run();
  int socket_ = -1, pipe_read_ = -1, pipe_write_ = -1, port_ = 0;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> datagrams_{0}, overflowed_{0}, overflowed_lines_{0}, socket_dropped_{0};
  std::thread thread_;
};

/// Durations of one per-sample step (heft live times EstimationSession::Push with it) in bins of
/// 0.25 us up to 1 ms, plus the maximum: percentiles over a report interval, allocation-free (a
/// fixed 16 KiB array; Add is an increment, Reset a memset).
class LatencyHistogram {
 public:
  static constexpr std::size_t kBins = 4000;
  static constexpr double kBinSeconds = 0.25e-6;
  void Add(double seconds) noexcept;
  /// The p-quantile (0 < p <= 1) in microseconds: the upper edge of the bin that holds it, or the
  /// maximum when it lies beyond the last bin; 0 when empty.
  double QuantileUs(double p) const noexcept;
  double MaxUs() const noexcept { return max_s_ * 1e6; }
  std::uint64_t count() const noexcept { return count_; }
  void Reset() noexcept;

 private:
  std::uint32_t bins_[kBins] = {};
  std::uint64_t count_ = 0, beyond_ = 0;
  double max_s_ = 0.0;
};

/// Resident set size of this process (KiB), from /proc/self/statm; 0 if unknown.
std::size_t ResidentKib() noexcept;
/// CPU time (user + system) this process has used, s.
double ProcessCpuSeconds() noexcept;
/// Bytes waiting to be read on `fd` (a pipe or socket; FIONREAD), or -1 if unknown.
long PendingInputBytes(int fd) noexcept;
/// Steady clock, s.
double SteadySeconds() noexcept;

}  // namespace heft::cli
