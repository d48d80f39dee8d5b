#pragma once
/// @file
/// ATI Net F/T Raw Data Transfer (RDT): the wire format as pure functions, and a UDP client.
///
/// Protocol (ATI Industrial Automation, "Net F/T Installation and Operation Manual", document
/// 9620-05-Net FT, section "Raw Data Transfer (RDT)"; the same layout is used by the public drivers
/// netft_rdt_driver (Willow Garage, BSD) and ATI's own Java demo class NetFTRDTPacket):
/// - UDP, device port 49152, every field in network byte order (big-endian).
/// - Request, 8 bytes: uint16 command_header = 0x1234, uint16 command, uint32 sample_count
///   (0 = stream until a stop request).
///   Commands: 0x0000 stop streaming, 0x0002 start high-speed real-time streaming, 0x0003 start
///   high-speed buffered streaming, 0x0004 start multi-unit streaming, 0x0041 reset threshold latch,
///   0x0042 set software bias.
/// - Record, 36 bytes: uint32 rdt_sequence, uint32 ft_sequence, uint32 status, then int32 Fx, Fy, Fz,
///   Tx, Ty, Tz in counts. In buffered mode one datagram carries several records back to back, so a
///   datagram is a whole multiple of 36 bytes.
/// - SI values are counts / counts_per_force (N) and counts / counts_per_torque (N·m); both are
///   properties of the sensor's active calibration (the Net F/T web page shows them). 1,000,000 is
///   the usual value for metric calibrations (netft_rdt_driver's default; docs/sensors.md).
///
/// **Sign.** The Net F/T reports the load applied *to the sensor*. heft's wrench is the wrench the
/// sensor exerts *on the payload* (docs/conventions.md), the negative. NetFtClient returns the raw
/// reading in SI (the sensor's own sign): give it to heft with wrench sign −1, e.g.
/// `F_heft = -sample.wrench`, or `LogEstimationOptions::wrench_sign = -1`. See docs/netft.md.

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "heft/core/types.hpp"

namespace heft {

/// The Net F/T's RDT UDP port.
inline constexpr int kRdtPort = 49152;
/// The required first field of every RDT request.
inline constexpr std::uint16_t kRdtCommandHeader = 0x1234;
/// Size of an RDT request (bytes).
inline constexpr std::size_t kRdtRequestSize = 8;
/// Size of one RDT record (bytes).
inline constexpr std::size_t kRdtRecordSize = 36;
/// The metric calibrations' counts per N and per N·m (netft_rdt_driver; docs/sensors.md).
inline constexpr double kRdtDefaultCountsPerUnit = 1'000'000.0;

/// RDT request commands (manual 9620-05-Net FT, table "RDT commands").
enum class RdtCommand : std::uint16_t {
  kStopStreaming = 0x0000,
  kStartRealTimeStreaming = 0x0002,  ///< one record per datagram, at the RDT output rate
  kStartBufferedStreaming = 0x0003,  ///< several records per datagram
  kStartMultiUnitStreaming = 0x0004,
  kResetThresholdLatch = 0x0041,
  kSetSoftwareBias = 0x0042,
};

/// One RDT request.
struct RdtRequest {
  RdtCommand command = RdtCommand::kStopStreaming;
  std::uint32_t sample_count = 0;  ///< 0: stream until stopped
};

/// One RDT record as on the wire (counts, not yet SI).
struct RdtRecord {
  std::uint32_t rdt_sequence = 0;  ///< increases by one per packet sent (see docs/netft.md)
  std::uint32_t ft_sequence = 0;   ///< the device's internal sample counter
  std::uint32_t status = 0;        ///< bit-mapped system status; 0 = healthy
  std::array<std::int32_t, 6> counts{};  ///< Fx, Fy, Fz, Tx, Ty, Tz
};

/// Outcome of decoding bytes from the wire.
enum class RdtDecodeStatus {
  kOk,
  kNullBuffer,       ///< bytes == nullptr with len > 0 (or out == nullptr)
  kWrongLength,      ///< not the exact size (request: 8; record: 36; datagram: a positive multiple of 36)
  kBadHeader,        ///< a request whose command_header is not 0x1234
  kTooManyRecords,   ///< a datagram with more records than the caller's buffer holds
};

/// "ok", "wrong length", ...
const char* ToString(RdtDecodeStatus status) noexcept;

/// Writes `request` as the 8 wire bytes.
void EncodeRdtRequest(const RdtRequest& request, std::uint8_t* out) noexcept;
/// Reads an 8-byte request (what the device receives). Reads no byte past `len`.
RdtDecodeStatus DecodeRdtRequest(const std::uint8_t* bytes, std::size_t len, RdtRequest& out) noexcept;

/// Writes `record` as the 36 wire bytes (what the device sends).
void EncodeRdtRecord(const RdtRecord& record, std::uint8_t* out) noexcept;
/// Reads exactly one 36-byte record. Reads no byte past `len`; `out` is untouched on failure.
RdtDecodeStatus DecodeRdtRecord(const std::uint8_t* bytes, std::size_t len, RdtRecord& out) noexcept;
/// Reads a datagram of `len / 36` records into `out[0..capacity)`, setting `count`. Fails (count 0,
/// nothing decoded) unless `len` is a positive multiple of 36 and the records fit. Reads no byte past `len`.
RdtDecodeStatus DecodeRdtDatagram(const std::uint8_t* bytes, std::size_t len, RdtRecord* out,
                                  std::size_t capacity, std::size_t& count) noexcept;

/// The record's counts in SI: [Fx Fy Fz]/counts_per_force (N), [Tx Ty Tz]/counts_per_torque (N·m),
/// in the sensor's own sign (the load on the sensor; heft's wrench is the negative).
Vec6 RdtCountsToWrench(const RdtRecord& record, double counts_per_force, double counts_per_torque) noexcept;

/// Options of NetFtClient.
struct NetFtOptions {
  std::string address = "192.168.1.1";  ///< the device's IPv4 address (ATI's factory default)
  int port = kRdtPort;                   ///< the device's RDT port
  std::string local_address = "0.0.0.0"; ///< local IPv4 address to bind (tests: 127.0.0.1)
  int local_port = 0;                    ///< local port to bind; 0 = any free port
  double counts_per_force = kRdtDefaultCountsPerUnit;   ///< counts per N (> 0)
  double counts_per_torque = kRdtDefaultCountsPerUnit;  ///< counts per N·m (> 0)
  /// The streaming request Start() sends: real-time, buffered or multi-unit.
  RdtCommand stream_command = RdtCommand::kStartRealTimeStreaming;
  std::uint32_t sample_count = 0;        ///< records Start() asks for; 0 = until Stop()
  /// The most records one datagram may carry (buffered mode); larger datagrams count as malformed.
  std::size_t max_records_per_datagram = 64;
  /// Sequence rules (docs/netft.md, "Sequence numbers"). A record 1 … `max_gap` ahead of the last
  /// accepted one continues the stream (the numbers skipped count in `dropped`); one at most
  /// `resync_distance` behind it (or equal) is late or a duplicate (`out_of_order`). Any other
  /// record — far ahead (a jump), far behind (a device reboot numbering from 1), or junk — fits no
  /// stream: it is held as the start of a possible new numbering, which `resync_records`
  /// consecutive sequence numbers, with no record of the old numbering between them, confirm
  /// (`resyncs`; the held records are then returned). Held records that are not confirmed are
  /// counted in `junk`.
  std::uint32_t max_gap = 1000;
  std::uint32_t resync_distance = 64;  ///< see max_gap; ≥ 0
  std::size_t resync_records = 3;      ///< see max_gap; 1 … 16 (1: every such record resyncs at once)
  int receive_buffer_bytes = 1 << 20;    ///< SO_RCVBUF request; 0 = the system default
};

/// Counters from the RDT sequence numbers and the status words since construction.
struct NetFtStatistics {
  std::uint64_t datagrams = 0;        ///< datagrams read from the socket (any content)
  std::uint64_t malformed = 0;        ///< datagrams that were not a whole number of records (ignored)
  std::uint64_t received = 0;         ///< records accepted and returned by Receive
  /// Sequence numbers skipped over: a record arriving with sequence last + k (k ≥ 1) adds k − 1.
  std::uint64_t dropped = 0;
  /// Records at most resync_distance behind the last accepted one (late or duplicate); not returned.
  /// A record that arrives after its successor counts once here and once in `dropped`.
  std::uint64_t out_of_order = 0;
  std::uint64_t status_errors = 0;    ///< accepted records with a non-zero status word
  /// New numberings confirmed (a jump, a device reboot, a restarted stream; see NetFtOptions::max_gap).
  /// The sequence numbers between the old and the new numbering are ambiguous (a long outage looks
  /// like a renumbering): they are not counted in `dropped`.
  std::uint64_t resyncs = 0;
  /// Records whose sequence fitted neither the stream nor a new numbering the next records confirmed
  /// (junk datagrams, a lone wild sequence number): not returned.
  std::uint64_t junk = 0;
  std::uint64_t socket_errors = 0;    ///< failed receives (e.g. ICMP port unreachable on loopback)
};

/// One accepted record, converted.
struct NetFtSample {
  /// Steady clock (s) when its datagram arrived: the kernel's receive stamp (SO_TIMESTAMPNS) moved
  /// onto the steady clock, else the time it was read; never earlier than the previous datagram's.
  /// Shared by the records of a datagram.
  double host_time = 0.0;
  std::uint32_t rdt_sequence = 0;
  std::uint32_t ft_sequence = 0;
  std::uint32_t status = 0;        ///< non-zero: the device reports a problem (also counted)
  /// Which numbering rdt_sequence belongs to: 1 for the first record after the first Start(), +1 at
  /// every Start() and every resync. Sequence differences mean something only within one epoch.
  std::uint64_t sequence_epoch = 0;
  /// Records of its datagram that carry this same rdt_sequence (1 for a device numbering records;
  /// the batch size for one numbering packets), and this record's place among them (0-based).
  std::uint32_t packet_records = 1;
  std::uint32_t packet_index = 0;
  Vec6 wrench = Vec6::Zero();      ///< SI, the sensor's sign (load on the sensor): heft needs −wrench
};

/// Outcome of NetFtClient::Receive.
enum class NetFtReceiveStatus {
  kOk,       ///< `sample` holds the next accepted record
  kTimeout,  ///< nothing acceptable arrived within the timeout
};

/// A Net F/T RDT client over a POSIX UDP socket connected to the device (only its datagrams are read).
///
/// Construction opens and binds the socket and allocates the record buffer; Start(), Stop() and
/// Receive() allocate nothing and throw nothing (Receive is noexcept). Not thread-safe.
class NetFtClient {
 public:
  /// Opens a UDP socket, binds `local_address:local_port`, connects to `address:port`.
  /// @throws std::invalid_argument naming the option on a bad address, port or calibration value;
  /// std::runtime_error with the system's message when the socket cannot be opened or bound.
  explicit NetFtClient(const NetFtOptions& options);
  /// Sends a stop request if streaming was started, and closes the socket.
  ~NetFtClient();
  NetFtClient(const NetFtClient&) = delete;
  NetFtClient& operator=(const NetFtClient&) = delete;

  /// Sends the start request (options.stream_command, options.sample_count) and forgets the last
  /// sequence number, so the first record after it is accepted whatever its sequence. UDP may lose
  /// the request: when Receive times out, call Start() again. Returns false when the send failed.
  bool Start() noexcept;
  /// Sends a stop request. Returns false when the send failed.
  bool Stop() noexcept;
  /// Sends any request (e.g. kSetSoftwareBias). Returns false when the send failed.
  bool Send(RdtCommand command, std::uint32_t sample_count = 0) noexcept;

  /// Waits up to `timeout_s` (≥ 0; poll resolution 1 ms) for the next accepted record; records of a
  /// batched datagram (and records held until a new numbering was confirmed) are returned one per
  /// call without waiting. The socket is read up to kReadBatch datagrams per system call
  /// (recvmmsg(2)), so a caller that lets datagrams gather (drains with timeout 0, then sleeps)
  /// pays one call per batch, not one per datagram. Late and duplicate records, junk and malformed datagrams are counted and
  /// skipped (NetFtOptions::max_gap gives the rules). Inside one datagram, a record with the same RDT
  /// sequence as its accepted predecessor but a later ft_sequence is accepted too (a device that
  /// numbers packets rather than records).
  NetFtReceiveStatus Receive(NetFtSample& sample, double timeout_s) noexcept;

  /// True while records or datagrams already read are waiting to be examined: Receive(sample, 0)
  /// gets to them without reading the socket.
  bool buffered() const noexcept { return releasing_ || pending_next_ < pending_count_ || batch_next_ < batch_count_; }

  const NetFtStatistics& statistics() const noexcept { return stats_; }
  const NetFtOptions& options() const noexcept { return options_; }
  /// The local port the socket is bound to (useful with local_port = 0).
  int local_port() const noexcept { return local_port_; }
  /// Datagrams one system call reads at most.
  static constexpr std::size_t kReadBatch = 64;

 private:
  /// What the sequence rules make of a record.
  enum class Verdict { kAccept, kRefuse, kHold, kConfirmed };
  /// Applies the sequence rules to record `i` of the pending datagram.
  Verdict Classify(std::size_t i) noexcept;
  void Fill(const RdtRecord& r, double host_time, std::uint32_t packet_records, std::uint32_t packet_index,
            NetFtSample& out) const noexcept;
  void AcceptRecord(const RdtRecord& r) noexcept;  // counts it and makes it the last
  void DropCandidate() noexcept;                   // the held records were junk
  /// Reads up to kReadBatch queued datagrams without waiting; false when none was queued.
  bool ReadBatch() noexcept;

  NetFtOptions options_;
  int fd_ = -1;
  int local_port_ = 0;
  bool started_ = false;
  bool have_last_ = false;
  std::uint32_t last_sequence_ = 0;
  std::uint32_t last_ft_sequence_ = 0;
  std::uint64_t epoch_ = 0;
  NetFtStatistics stats_;
  // A candidate new numbering: records held until resync_records consecutive sequences confirm it.
  struct Held {
    RdtRecord record;
    double host_time;
    std::uint32_t packet_records, packet_index;
  };
  std::unique_ptr<Held[]> held_;  // resync_records · max_records_per_datagram
  std::size_t held_capacity_ = 0, held_count_ = 0, held_next_ = 0;
  bool releasing_ = false;  // confirmed: held_[held_next_ .. held_count_) are returned next
  std::size_t candidate_distinct_ = 0;   // distinct sequences in the candidate
  std::uint32_t candidate_last_ = 0;     // its last sequence
  // The last batched read: kReadBatch slots of max_records_per_datagram·36 + 1 bytes, with their
  // recvmmsg(2) headers, control buffers (the receive stamp) and arrival times.
  struct ReadBatchBuffers;  // defined in netft.cpp
  std::unique_ptr<ReadBatchBuffers> batch_;
  std::size_t batch_count_ = 0, batch_next_ = 0;
  double last_arrival_ = -std::numeric_limits<double>::infinity();
  std::unique_ptr<RdtRecord[]> records_;      // max_records_per_datagram
  std::size_t datagram_capacity_ = 0;
  std::size_t pending_count_ = 0;  // records of the last datagram
  std::size_t pending_next_ = 0;   // next one to examine
  bool pending_prev_accepted_ = false;
  bool pending_prev_held_ = false;
  double pending_time_ = 0.0;
  std::unique_ptr<std::uint32_t[]> pending_packet_records_;  // per record: records sharing its sequence
  std::unique_ptr<std::uint32_t[]> pending_packet_index_;    // per record: its place among them
};

/// Options of RdtStampClock.
struct RdtStampClockOptions {
  /// The device's RDT output rate: records per second (packets per second for a device that numbers
  /// packets). 0: fitted (least squares) to the first `fit_records` records' arrival times.
  double rate_hz = 0.0;
  std::size_t fit_records = 500;    ///< records the first fit takes (≥ 2)
  std::size_t anchor_records = 50;  ///< records a new anchoring takes (≥ 1)
  /// A stamp later than its record's arrival by more than this: the clock is ahead (the numbering
  /// ran ahead of time): it is anchored anew at once.
  double max_lead_s = 0.05;
  /// Stamps earlier than their records' arrival by more than max_lag_s for longer than lag_hold_s
  /// of arrival time: the clock is behind (the device paused, or rebooted within resync_distance):
  /// those records are held meanwhile and restamped by the new anchoring. A shorter spell of late
  /// arrivals is a reading delay (a busy host): those records keep their stamps.
  double max_lag_s = 0.5;
  double lag_hold_s = 0.25;
};

/// What RdtStampClock did.
struct RdtStampClockCounters {
  std::size_t stamped = 0;            ///< records released with a stamp
  std::size_t anchored_epoch = 0;     ///< anchorings for a new numbering (Start, resync)
  std::size_t anchored_ahead = 0;     ///< anchorings because a stamp ran ahead of its arrival
  std::size_t anchored_behind = 0;    ///< anchorings because the stamps fell behind their arrivals
  std::size_t restamped = 0;          ///< records whose stale stamp was replaced by such an anchoring
};

/// Stamps Net F/T records on the host's clock from their RDT sequence numbers: the device samples
/// at a fixed rate, the host receives with network and scheduling jitter, so t = t0 + k / rate, with
/// k the sequence counted from the numbering's first record (records of one packet spread evenly
/// over it: k + packet_index / packet_records), the rate given or fitted to the first records'
/// arrival times, and t0 the earliest (arrival − k / rate) over the anchoring's records (so the
/// stamps lag the true sampling by the smallest transport delay seen). Jitter-free stamps keep the
/// conditioner's gap test from restarting the filter on every late datagram.
///
/// It anchors anew (t0 from the next anchor_records records, the rate kept) when the numbering
/// changes (NetFtSample::sequence_epoch), when a stamp runs ahead of its arrival, and when stamps
/// stay behind their arrivals (stale: paired with joint states from long before); see
/// RdtStampClockOptions. Records are released in order; a stamp is never later than its arrival
/// by more than max_lead_s.
class RdtStampClock {
 public:
  /// @throws std::invalid_argument for a negative or non-finite rate or non-positive limits.
  explicit RdtStampClock(const RdtStampClockOptions& options = {});
  /// Takes a record; appends to `ready` the (stamp, wrench) of the records now released.
  void Push(const NetFtSample& sample, std::vector<std::pair<double, Vec6>>& ready);
  /// Releases every record still held (the stream ended), stamped as well as they can be.
  void Flush(std::vector<std::pair<double, Vec6>>& ready);
  /// The rate used (Hz); 0 before it is known.
  double rate_hz() const noexcept { return rate_; }
  const RdtStampClockCounters& counters() const noexcept { return counters_; }

 private:
  struct Held {
    double k, arrival;
    Vec6 wrench;
  };
  /// t0 (and the rate) from held_; `after_last`: the first held record follows the last released.
  void Anchor(std::vector<std::pair<double, Vec6>>& ready, bool after_last);
  void Release(double t, const Vec6& w, std::vector<std::pair<double, Vec6>>& ready);

  RdtStampClockOptions options_;
  double rate_ = 0.0;
  double t0_ = 0.0;
  bool anchored_ = false;  // t0_ valid
  bool have_epoch_ = false;
  std::uint64_t epoch_ = 0;
  std::uint32_t last_sequence_ = 0;
  std::int64_t k_ = 0;
  std::vector<Held> held_;      // records waiting for an anchoring
  bool lagging_ = false;        // held_ holds late records (not an anchoring)
  bool anchor_after_last_ = false;  // the pending anchoring is of a new numbering after another
  double last_released_ = -std::numeric_limits<double>::infinity();
  RdtStampClockCounters counters_;
};

}  // namespace heft
