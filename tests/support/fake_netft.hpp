#pragma once
// A loopback fake of an ATI Net F/T box for tests: a UDP socket on 127.0.0.1 (ephemeral port) served
// by a thread. It waits for an RDT start request, then streams one record per given wrench at a
// given rate, with chosen records dropped, reordered or duplicated, optionally several records per
// datagram; it stops on a stop request and starts over on the next start request.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <map>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

#include "heft/core/types.hpp"
#include "heft/io/netft.hpp"

namespace heft::test {

/// A bound loopback UDP socket that never answers: a device that is not there, or whose RDT output
/// is off. Close() frees the port (the kernel then answers datagrams to it with "port unreachable").
class SilentUdpPort {
 public:
  SilentUdpPort() {
    fd_ = ::socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof addr;
    if (fd_ < 0 || ::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0 ||
        ::getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len) != 0) {
      Close();
      throw std::runtime_error("SilentUdpPort: cannot bind a loopback UDP socket");
    }
    port_ = ntohs(addr.sin_port);
  }
  SilentUdpPort(const SilentUdpPort&) = delete;
  SilentUdpPort& operator=(const SilentUdpPort&) = delete;
  ~SilentUdpPort() { Close(); }
  int port() const noexcept { return port_; }
  void Close() noexcept {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }

 private:
  int fd_ = -1;
  int port_ = 0;
};

struct FakeNetFtOptions {
  /// Record k carries wrenches[k] (SI, the sensor's own sign), rounded to the nearest count.
  std::vector<Vec6> wrenches;
  double counts_per_force = kRdtDefaultCountsPerUnit;
  double counts_per_torque = kRdtDefaultCountsPerUnit;
  double rate_hz = 2000.0;               ///< records per second (a batch leaves at its first record's time)
  std::uint32_t first_sequence = 1;      ///< rdt_sequence of record 0; +1 per record, modulo 2^32
  std::uint32_t first_ft_sequence = 1000;
  std::uint32_t ft_sequence_step = 7;    ///< ft_sequence advance per record (the internal rate is higher)
  std::size_t records_per_datagram = 1;  ///< > 1: buffered-mode batches of consecutive sent records
  std::set<std::uint32_t> drop;       ///< sequences never sent
  std::set<std::uint32_t> reorder;    ///< sequences sent right after their successor instead of before
  std::set<std::uint32_t> duplicate;  ///< sequences sent twice in a row
  std::map<std::uint32_t, std::uint32_t> status;  ///< non-zero status words of chosen sequences
  // The keys of drop, reorder, duplicate and status are the sequences of the plain numbering
  // first_sequence + k (k the record's index), whatever numbering goes on the wire:
  /// Number packets, not records: every record of a datagram carries the datagram's sequence
  /// (first_sequence + its index), as a device that numbers packets would in buffered mode.
  bool packet_numbering = false;
  /// A reboot before record `restart_at` (none by default): nothing is sent for restart_pause_s,
  /// then the numbering starts again at restart_sequence (and ft_sequence at first_ft_sequence).
  std::size_t restart_at = static_cast<std::size_t>(-1);
  std::uint32_t restart_sequence = 1;
  double restart_pause_s = 0.0;
  /// From record `jump_at` on (none by default) the numbering is `jump_by` further on: a jump.
  std::size_t jump_at = static_cast<std::size_t>(-1);
  std::uint32_t jump_by = 0;
};

/// What the fake has done so far.
struct FakeNetFtReport {
  int start_requests = 0;
  int stop_requests = 0;
  int other_requests = 0;          ///< well-formed requests with another command
  int bad_requests = 0;            ///< datagrams that are not a valid request
  RdtRequest last_request;
  std::size_t datagrams_sent = 0;  ///< streamed datagrams (not counting SendRaw)
  std::size_t records_sent = 0;    ///< records in them (duplicates counted twice)
  bool streaming = false;
  int streams_completed = 0;       ///< times the whole send list (or sample_count records) went out
};

class FakeNetFt {
 public:
  /// Binds 127.0.0.1:0 and starts the serving thread.
  explicit FakeNetFt(FakeNetFtOptions options);
  ~FakeNetFt();
  FakeNetFt(const FakeNetFt&) = delete;
  FakeNetFt& operator=(const FakeNetFt&) = delete;

  int port() const { return port_; }
  FakeNetFtReport report() const;
  /// The counts record k carries (wrenches[k] rounded), with its wire sequence numbers.
  const RdtRecord& record(std::size_t k) const { return records_[k]; }
  /// Sequence numbers in the order the records go out (drops, reorders, duplicates applied).
  const std::vector<std::uint32_t>& send_order() const { return send_order_; }

  /// Waits until `streams_completed` reaches `n`; false on timeout.
  bool WaitForStreamsCompleted(int n, double timeout_s) const;
  /// Waits until `records_sent` reaches at least `n`; false on timeout.
  bool WaitForRecordsSent(std::size_t n, double timeout_s) const;
  /// Sends `bytes` as one datagram to the client that last sent a start request. False if none yet.
  bool SendRaw(const std::vector<std::uint8_t>& bytes);

 private:
  void Serve();

  FakeNetFtOptions options_;
  std::vector<RdtRecord> records_;            // one per wrench
  std::vector<std::uint32_t> send_order_;     // sequences
  std::vector<std::vector<std::uint8_t>> datagrams_;  // prebuilt, in send order
  std::vector<std::size_t> datagram_records_;         // records in each
  std::vector<double> datagram_due_;                  // seconds after the start request
  int fd_ = -1;
  int port_ = 0;
  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  FakeNetFtReport report_;
  bool have_client_ = false;
  sockaddr_in client_{};
  bool quit_ = false;
  std::thread thread_;
};

}  // namespace heft::test
