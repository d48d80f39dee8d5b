// ATI Net F/T RDT: wire format and UDP client. Protocol source: ATI Industrial Automation, Net F/T
// Installation and Operation Manual (9620-05-Net FT), "Raw Data Transfer (RDT)"; see netft.hpp.
#include "heft/io/netft.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace heft {
namespace {

void Put16(std::uint16_t v, std::uint8_t* out) noexcept {
  out[0] = static_cast<std::uint8_t>(v >> 8);
  out[1] = static_cast<std::uint8_t>(v);
}

void Put32(std::uint32_t v, std::uint8_t* out) noexcept {
  out[0] = static_cast<std::uint8_t>(v >> 24);
  out[1] = static_cast<std::uint8_t>(v >> 16);
  out[2] = static_cast<std::uint8_t>(v >> 8);
  out[3] = static_cast<std::uint8_t>(v);
}

std::uint16_t Get16(const std::uint8_t* in) noexcept {
  return static_cast<std::uint16_t>((std::uint16_t{in[0]} << 8) | std::uint16_t{in[1]});
}

std::uint32_t Get32(const std::uint8_t* in) noexcept {
  return (std::uint32_t{in[0]} << 24) | (std::uint32_t{in[1]} << 16) | (std::uint32_t{in[2]} << 8) |
         std::uint32_t{in[3]};
}

// Decodes 36 bytes known to be present.
void DecodeRecordUnchecked(const std::uint8_t* in, RdtRecord& out) noexcept {
  out.rdt_sequence = Get32(in);
  out.ft_sequence = Get32(in + 4);
  out.status = Get32(in + 8);
  for (std::size_t i = 0; i < 6; ++i) {
    // Two's complement reinterpretation of the big-endian word (well-defined in C++20).
    out.counts[i] = static_cast<std::int32_t>(Get32(in + 12 + 4 * i));
  }
}

double SteadySeconds() noexcept {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

in_addr ParseIpv4(const std::string& text, const char* option) {
  in_addr addr{};
  if (inet_pton(AF_INET, text.c_str(), &addr) != 1) {
    throw std::invalid_argument(std::string("NetFtOptions::") + option + " '" + text +
                                "' is not an IPv4 address (dotted quad, e.g. 192.168.1.1)");
  }
  return addr;
}

std::string SystemError(const std::string& what) {
  return "Net F/T client: " + what + ": " + std::strerror(errno);
}

}  // namespace

const char* ToString(RdtDecodeStatus status) noexcept {
  switch (status) {
    case RdtDecodeStatus::kOk: return "ok";
    case RdtDecodeStatus::kNullBuffer: return "null buffer";
    case RdtDecodeStatus::kWrongLength: return "wrong length";
    case RdtDecodeStatus::kBadHeader: return "bad header";
    case RdtDecodeStatus::kTooManyRecords: return "too many records";
  }
  return "unknown";
}

void EncodeRdtRequest(const RdtRequest& request, std::uint8_t* out) noexcept {
  Put16(kRdtCommandHeader, out);
  Put16(static_cast<std::uint16_t>(request.command), out + 2);
  Put32(request.sample_count, out + 4);
}

RdtDecodeStatus DecodeRdtRequest(const std::uint8_t* bytes, std::size_t len, RdtRequest& out) noexcept {
  if (bytes == nullptr && len > 0) return RdtDecodeStatus::kNullBuffer;
  if (len != kRdtRequestSize) return RdtDecodeStatus::kWrongLength;
  if (Get16(bytes) != kRdtCommandHeader) return RdtDecodeStatus::kBadHeader;
  out.command = static_cast<RdtCommand>(Get16(bytes + 2));
  out.sample_count = Get32(bytes + 4);
  return RdtDecodeStatus::kOk;
}

void EncodeRdtRecord(const RdtRecord& record, std::uint8_t* out) noexcept {
  Put32(record.rdt_sequence, out);
  Put32(record.ft_sequence, out + 4);
  Put32(record.status, out + 8);
  for (std::size_t i = 0; i < 6; ++i) Put32(static_cast<std::uint32_t>(record.counts[i]), out + 12 + 4 * i);
}

RdtDecodeStatus DecodeRdtRecord(const std::uint8_t* bytes, std::size_t len, RdtRecord& out) noexcept {
  if (bytes == nullptr && len > 0) return RdtDecodeStatus::kNullBuffer;
  if (len != kRdtRecordSize) return RdtDecodeStatus::kWrongLength;
  DecodeRecordUnchecked(bytes, out);
  return RdtDecodeStatus::kOk;
}

RdtDecodeStatus DecodeRdtDatagram(const std::uint8_t* bytes, std::size_t len, RdtRecord* out,
                                  std::size_t capacity, std::size_t& count) noexcept {
  count = 0;
  if ((bytes == nullptr && len > 0) || (out == nullptr && capacity > 0)) return RdtDecodeStatus::kNullBuffer;
  if (len == 0 || len % kRdtRecordSize != 0) return RdtDecodeStatus::kWrongLength;
  const std::size_t n = len / kRdtRecordSize;
  if (n > capacity) return RdtDecodeStatus::kTooManyRecords;
  for (std::size_t i = 0; i < n; ++i) DecodeRecordUnchecked(bytes + i * kRdtRecordSize, out[i]);
  count = n;
  return RdtDecodeStatus::kOk;
}

Vec6 RdtCountsToWrench(const RdtRecord& record, double counts_per_force, double counts_per_torque) noexcept {
  Vec6 w;
  for (int i = 0; i < 3; ++i) {
    w[i] = static_cast<double>(record.counts[static_cast<std::size_t>(i)]) / counts_per_force;
    w[i + 3] = static_cast<double>(record.counts[static_cast<std::size_t>(i + 3)]) / counts_per_torque;
  }
  return w;
}

struct NetFtClient::ReadBatchBuffers {
  struct Control {
    alignas(cmsghdr) unsigned char bytes[CMSG_SPACE(sizeof(timespec))];
  };
  std::vector<std::uint8_t> datagrams;  // kReadBatch slots of datagram_capacity_ + 1 bytes
  std::array<iovec, kReadBatch> iovecs{};
  std::array<mmsghdr, kReadBatch> messages{};
  std::array<Control, kReadBatch> controls{};
  std::array<double, kReadBatch> arrivals{};
};

NetFtClient::NetFtClient(const NetFtOptions& options) : options_(options) {
  if (!(options.counts_per_force > 0.0) || !std::isfinite(options.counts_per_force)) {
    throw std::invalid_argument("NetFtOptions::counts_per_force must be finite and > 0, got " +
                                std::to_string(options.counts_per_force));
  }
  if (!(options.counts_per_torque > 0.0) || !std::isfinite(options.counts_per_torque)) {
    throw std::invalid_argument("NetFtOptions::counts_per_torque must be finite and > 0, got " +
                                std::to_string(options.counts_per_torque));
  }
  if (options.port < 1 || options.port > 65535) {
    throw std::invalid_argument("NetFtOptions::port must be in 1..65535, got " + std::to_string(options.port));
  }
  if (options.local_port < 0 || options.local_port > 65535) {
    throw std::invalid_argument("NetFtOptions::local_port must be in 0..65535, got " +
                                std::to_string(options.local_port));
  }
  if (options.max_records_per_datagram < 1 || options.max_records_per_datagram > 1024) {
    throw std::invalid_argument("NetFtOptions::max_records_per_datagram must be in 1..1024, got " +
                                std::to_string(options.max_records_per_datagram));
  }
  if (options.receive_buffer_bytes < 0) {
    throw std::invalid_argument("NetFtOptions::receive_buffer_bytes must be >= 0, got " +
                                std::to_string(options.receive_buffer_bytes));
  }
  const in_addr remote = ParseIpv4(options.address, "address");
  const in_addr local = ParseIpv4(options.local_address, "local_address");

  if (options.resync_records < 1 || options.resync_records > 16) {
    throw std::invalid_argument("NetFtOptions::resync_records must be in 1..16, got " +
                                std::to_string(options.resync_records));
  }
  if (options.max_gap < 1) throw std::invalid_argument("NetFtOptions::max_gap must be >= 1, got 0");

  datagram_capacity_ = options.max_records_per_datagram * kRdtRecordSize;
  held_capacity_ = options.resync_records * options.max_records_per_datagram;
  held_ = std::make_unique<Held[]>(held_capacity_);
  pending_packet_records_ = std::make_unique<std::uint32_t[]>(options.max_records_per_datagram);
  pending_packet_index_ = std::make_unique<std::uint32_t[]>(options.max_records_per_datagram);
  // One spare byte each: a datagram longer than the capacity is then seen as too long, not truncated.
  batch_ = std::make_unique<ReadBatchBuffers>();
  batch_->datagrams.resize(kReadBatch * (datagram_capacity_ + 1));
  records_ = std::make_unique<RdtRecord[]>(options.max_records_per_datagram);

  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw std::runtime_error(SystemError("socket"));
  try {
    if (options.receive_buffer_bytes > 0) {
      const int size = options.receive_buffer_bytes;
      (void)::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &size, sizeof size);  // a hint; the kernel may cap it
    }
    // The kernel's receive time of each datagram (socket(7) SO_TIMESTAMPNS): the arrival, however
    // late a batched read takes it. Without it, the read time stands in.
    const int on = 1;
    (void)::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on);
    sockaddr_in local_addr{};
    local_addr.sin_family = AF_INET;
    local_addr.sin_addr = local;
    local_addr.sin_port = htons(static_cast<std::uint16_t>(options.local_port));
    if (::bind(fd_, reinterpret_cast<const sockaddr*>(&local_addr), sizeof local_addr) != 0) {
      throw std::runtime_error(SystemError("bind " + options.local_address + ":" +
                                           std::to_string(options.local_port)));
    }
    sockaddr_in remote_addr{};
    remote_addr.sin_family = AF_INET;
    remote_addr.sin_addr = remote;
    remote_addr.sin_port = htons(static_cast<std::uint16_t>(options.port));
    if (::connect(fd_, reinterpret_cast<const sockaddr*>(&remote_addr), sizeof remote_addr) != 0) {
      throw std::runtime_error(SystemError("connect " + options.address + ":" + std::to_string(options.port)));
    }
    sockaddr_in bound{};
    socklen_t bound_len = sizeof bound;
    if (::getsockname(fd_, reinterpret_cast<sockaddr*>(&bound), &bound_len) != 0) {
      throw std::runtime_error(SystemError("getsockname"));
    }
    local_port_ = ntohs(bound.sin_port);
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
}

NetFtClient::~NetFtClient() {
  if (fd_ >= 0) {
    if (started_) (void)Stop();
    ::close(fd_);
  }
}

bool NetFtClient::Send(RdtCommand command, std::uint32_t sample_count) noexcept {
  std::uint8_t bytes[kRdtRequestSize];
  EncodeRdtRequest(RdtRequest{command, sample_count}, bytes);
  const ssize_t n = ::send(fd_, bytes, sizeof bytes, MSG_NOSIGNAL);
  return n == static_cast<ssize_t>(sizeof bytes);
}

bool NetFtClient::Start() noexcept {
  have_last_ = false;
  pending_count_ = pending_next_ = 0;
  releasing_ = false;
  DropCandidate();
  started_ = true;
  return Send(options_.stream_command, options_.sample_count);
}

bool NetFtClient::Stop() noexcept {
  started_ = false;
  return Send(RdtCommand::kStopStreaming, 0);
}

void NetFtClient::AcceptRecord(const RdtRecord& r) noexcept {
  have_last_ = true;
  last_sequence_ = r.rdt_sequence;
  last_ft_sequence_ = r.ft_sequence;
  ++stats_.received;
  if (r.status != 0) ++stats_.status_errors;
}

void NetFtClient::DropCandidate() noexcept {
  if (releasing_) return;  // confirmed, not a candidate
  stats_.junk += held_count_;
  held_count_ = held_next_ = 0;
  candidate_distinct_ = 0;
}

NetFtClient::Verdict NetFtClient::Classify(std::size_t i) noexcept {
  const RdtRecord& r = records_[i];
  const std::uint32_t seq = r.rdt_sequence;
  if (!have_last_) {  // the first record after Start(): the device's answer to our request
    ++epoch_;
    AcceptRecord(r);
    return Verdict::kAccept;
  }
  // Per-packet numbering: the same sequence as its predecessor in this datagram, a later F/T sample
  // (a duplicated record repeats its ft_sequence too).
  const bool same_packet = i > 0 && seq == records_[i - 1].rdt_sequence &&
                           static_cast<std::int32_t>(r.ft_sequence - records_[i - 1].ft_sequence) > 0;
  const auto hold = [&](std::uint32_t distinct_add) {
    Held& h = held_[held_count_++];
    h.record = r;
    h.host_time = pending_time_;
    h.packet_records = pending_packet_records_[i];
    h.packet_index = pending_packet_index_[i];
    candidate_distinct_ += distinct_add;
    candidate_last_ = seq;
  };
  if (same_packet && pending_prev_accepted_) {
    AcceptRecord(r);
    return Verdict::kAccept;
  }
  if (same_packet && pending_prev_held_ && held_count_ < held_capacity_) {
    hold(0);
    return Verdict::kHold;
  }
  // Serial-number arithmetic: the signed difference modulo 2^32 handles wrap-around.
  const std::int32_t d = static_cast<std::int32_t>(seq - last_sequence_);
  if (d >= 1 && static_cast<std::int64_t>(d) <= static_cast<std::int64_t>(options_.max_gap)) {
    stats_.dropped += static_cast<std::uint64_t>(d - 1);
    DropCandidate();  // the old numbering goes on: what was held fits no stream
    AcceptRecord(r);
    return Verdict::kAccept;
  }
  if (d <= 0 && -static_cast<std::int64_t>(d) <= static_cast<std::int64_t>(options_.resync_distance)) {
    ++stats_.out_of_order;
    return Verdict::kRefuse;
  }
  // Fits no stream: the start or the continuation of a candidate numbering.
  const bool continues =
      held_count_ > 0 && static_cast<std::int32_t>(seq - candidate_last_) == 1 && held_count_ < held_capacity_;
  if (!continues) DropCandidate();
  hold(1);
  if (candidate_distinct_ < options_.resync_records) return Verdict::kHold;
  // Confirmed: a new numbering. Its held records are returned next, in order.
  ++stats_.resyncs;
  ++epoch_;
  for (std::size_t k = 0; k < held_count_; ++k) {
    ++stats_.received;
    if (held_[k].record.status != 0) ++stats_.status_errors;
  }
  have_last_ = true;
  last_sequence_ = seq;
  last_ft_sequence_ = r.ft_sequence;
  candidate_distinct_ = 0;
  held_next_ = 0;
  releasing_ = true;
  return Verdict::kConfirmed;
}

void NetFtClient::Fill(const RdtRecord& r, double host_time, std::uint32_t packet_records,
                       std::uint32_t packet_index, NetFtSample& out) const noexcept {
  out.host_time = host_time;
  out.rdt_sequence = r.rdt_sequence;
  out.ft_sequence = r.ft_sequence;
  out.status = r.status;
  out.sequence_epoch = epoch_;
  out.packet_records = packet_records;
  out.packet_index = packet_index;
  out.wrench = RdtCountsToWrench(r, options_.counts_per_force, options_.counts_per_torque);
}

bool NetFtClient::ReadBatch() noexcept {
  ReadBatchBuffers& b = *batch_;
  const std::size_t stride = datagram_capacity_ + 1;
  for (std::size_t i = 0; i < kReadBatch; ++i) {
    b.iovecs[i].iov_base = b.datagrams.data() + i * stride;
    b.iovecs[i].iov_len = stride;
    msghdr& h = b.messages[i].msg_hdr;
    h = msghdr{};
    h.msg_iov = &b.iovecs[i];
    h.msg_iovlen = 1;
    h.msg_control = b.controls[i].bytes;
    h.msg_controllen = sizeof b.controls[i].bytes;
    b.messages[i].msg_len = 0;
  }
  const int got = ::recvmmsg(fd_, b.messages.data(), static_cast<unsigned>(kReadBatch), MSG_DONTWAIT, nullptr);
  if (got <= 0) {
    if (got < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) ++stats_.socket_errors;
    return false;
  }
  // Kernel stamps are on the real-time clock: moved onto the steady clock by the two clocks'
  // difference now. A stamp that is missing, or that would lie in the future or more than a second
  // back (the real-time clock stepped), is replaced by the read time; arrivals never go back.
  const double steady_now = SteadySeconds();
  timespec real{};
  ::clock_gettime(CLOCK_REALTIME, &real);
  const double real_now = static_cast<double>(real.tv_sec) + 1e-9 * static_cast<double>(real.tv_nsec);
  for (int i = 0; i < got; ++i) {
    double arrival = steady_now;
    msghdr& h = b.messages[static_cast<std::size_t>(i)].msg_hdr;
    for (cmsghdr* c = CMSG_FIRSTHDR(&h); c != nullptr; c = CMSG_NXTHDR(&h, c)) {
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS && c->cmsg_len >= CMSG_LEN(sizeof(timespec))) {
        timespec ts{};
        std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
        const double age = real_now - (static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec));
        if (age >= 0.0 && age <= 1.0) arrival = steady_now - age;
      }
    }
    arrival = std::max(arrival, last_arrival_);
    last_arrival_ = arrival;
    b.arrivals[static_cast<std::size_t>(i)] = arrival;
  }
  batch_count_ = static_cast<std::size_t>(got);
  batch_next_ = 0;
  return true;
}

NetFtReceiveStatus NetFtClient::Receive(NetFtSample& sample, double timeout_s) noexcept {
  const double deadline = SteadySeconds() + (timeout_s > 0.0 ? timeout_s : 0.0);
  bool read_any = false;
  for (;;) {
    // Records of a confirmed new numbering first: they are older than the rest of the datagram.
    if (releasing_) {
      const Held& h = held_[held_next_++];
      Fill(h.record, h.host_time, h.packet_records, h.packet_index, sample);
      if (held_next_ == held_count_) {
        held_count_ = held_next_ = 0;
        releasing_ = false;
      }
      return NetFtReceiveStatus::kOk;
    }
    bool released = false;
    while (!released && pending_next_ < pending_count_) {
      const std::size_t i = pending_next_++;
      const Verdict v = Classify(i);
      pending_prev_accepted_ = v == Verdict::kAccept || v == Verdict::kConfirmed;
      pending_prev_held_ = v == Verdict::kHold;
      if (v == Verdict::kAccept) {
        Fill(records_[i], pending_time_, pending_packet_records_[i], pending_packet_index_[i], sample);
        return NetFtReceiveStatus::kOk;
      }
      released = v == Verdict::kConfirmed;
    }
    if (released) continue;
    // A flood of unusable datagrams must not hold the caller past its deadline.
    if (read_any && SteadySeconds() >= deadline) return NetFtReceiveStatus::kTimeout;
    // The datagrams of the last batched read first; then read whatever is queued (up to kReadBatch
    // datagrams in one system call); wait only when the socket is empty.
    if (batch_next_ == batch_count_) {
      batch_next_ = batch_count_ = 0;
      if (!ReadBatch()) {
        const double remaining = deadline - SteadySeconds();
        if (remaining <= 0.0) return NetFtReceiveStatus::kTimeout;
        pollfd pfd{fd_, POLLIN, 0};
        const int ms = static_cast<int>(std::ceil(remaining * 1e3));
        const int ready = ::poll(&pfd, 1, ms);
        if (ready == 0 && SteadySeconds() >= deadline) return NetFtReceiveStatus::kTimeout;
        continue;
      }
    }
    const std::size_t slot = batch_next_++;
    const std::uint8_t* datagram = batch_->datagrams.data() + slot * (datagram_capacity_ + 1);
    const std::size_t n = batch_->messages[slot].msg_len;
    const double now = batch_->arrivals[slot];
    read_any = true;
    ++stats_.datagrams;
    std::size_t count = 0;
    if (DecodeRdtDatagram(datagram, n, records_.get(),
                          options_.max_records_per_datagram, count) != RdtDecodeStatus::kOk) {
      ++stats_.malformed;
      continue;
    }
    // Runs of records sharing a sequence number (a device that numbers packets).
    for (std::size_t first = 0; first < count;) {
      std::size_t last = first + 1;
      while (last < count && records_[last].rdt_sequence == records_[first].rdt_sequence) ++last;
      for (std::size_t k = first; k < last; ++k) {
        pending_packet_records_[k] = static_cast<std::uint32_t>(last - first);
        pending_packet_index_[k] = static_cast<std::uint32_t>(k - first);
      }
      first = last;
    }
    pending_count_ = count;
    pending_next_ = 0;
    pending_prev_accepted_ = false;
    pending_prev_held_ = false;
    pending_time_ = now;
  }
}

RdtStampClock::RdtStampClock(const RdtStampClockOptions& options) : options_(options), rate_(options.rate_hz) {
  if (!(options.rate_hz >= 0.0) || !std::isfinite(options.rate_hz)) {
    throw std::invalid_argument("RdtStampClockOptions::rate_hz must be finite and >= 0");
  }
  if (options.fit_records < 2 || options.anchor_records < 1) {
    throw std::invalid_argument("RdtStampClockOptions: fit_records must be >= 2 and anchor_records >= 1");
  }
  if (!(options.max_lead_s > 0.0) || !(options.max_lag_s > 0.0) || !(options.lag_hold_s > 0.0)) {
    throw std::invalid_argument("RdtStampClockOptions: max_lead_s, max_lag_s and lag_hold_s must be > 0");
  }
  held_.reserve(std::max(options.fit_records, options.anchor_records) + 1);
}

void RdtStampClock::Release(double t, const Vec6& w, std::vector<std::pair<double, Vec6>>& ready) {
  ready.emplace_back(t, w);
  ++counters_.stamped;
  last_released_ = t;
}

void RdtStampClock::Anchor(std::vector<std::pair<double, Vec6>>& ready, bool after_last) {
  if (held_.empty()) return;
  if (!(rate_ > 0.0)) {  // least-squares slope of arrival time over k
    double mk = 0, mt = 0;
    for (const Held& h : held_) {
      mk += h.k;
      mt += h.arrival;
    }
    mk /= static_cast<double>(held_.size());
    mt /= static_cast<double>(held_.size());
    double skt = 0, skk = 0;
    for (const Held& h : held_) {
      skt += (h.k - mk) * (h.arrival - mt);
      skk += (h.k - mk) * (h.k - mk);
    }
    if (skk > 0 && skt > 0) rate_ = skk / skt;
  }
  if (!(rate_ > 0.0)) {  // too few records to tell a rate: each at its arrival
    for (const Held& h : held_) Release(h.arrival, h.wrench, ready);
    held_.clear();
    return;
  }
  double t0 = std::numeric_limits<double>::infinity();
  for (const Held& h : held_) t0 = std::min(t0, h.arrival - h.k / rate_);
  // A new numbering without a pause (a jump): its first record comes a period after the old
  // numbering's last, not before it (the earliest-arrival estimate may fall a few jitters short).
  if (after_last) t0 = std::max(t0, last_released_ + (1.0 - held_.front().k) / rate_);
  t0_ = t0;
  anchored_ = true;
  for (const Held& h : held_) Release(t0_ + h.k / rate_, h.wrench, ready);
  held_.clear();
}

void RdtStampClock::Push(const NetFtSample& s, std::vector<std::pair<double, Vec6>>& ready) {
  if (!have_epoch_ || s.sequence_epoch != epoch_) {
    // A new numbering: what is held is stamped by the old one; the new one is anchored anew.
    if (lagging_) {  // stale since lag_hold_s or not: restamped from their arrivals
      ++counters_.anchored_behind;
      counters_.restamped += held_.size();
      lagging_ = false;
    }
    Anchor(ready, false);
    if (have_epoch_) ++counters_.anchored_epoch;
    anchor_after_last_ = have_epoch_;
    have_epoch_ = true;
    epoch_ = s.sequence_epoch;
    k_ = 0;
    anchored_ = false;
  } else {
    k_ += static_cast<std::int64_t>(static_cast<std::int32_t>(s.rdt_sequence - last_sequence_));
  }
  last_sequence_ = s.rdt_sequence;
  double k = static_cast<double>(k_);
  if (s.packet_records > 1 && s.packet_index < s.packet_records) {
    k += static_cast<double>(s.packet_index) / static_cast<double>(s.packet_records);
  }
  if (!anchored_) {
    held_.push_back({k, s.host_time, s.wrench});
    if (held_.size() >= (rate_ > 0.0 ? options_.anchor_records : options_.fit_records)) {
      Anchor(ready, anchor_after_last_);
      anchor_after_last_ = false;
    }
    return;
  }
  const double stamp = t0_ + k / rate_;
  const double lag = s.host_time - stamp;
  if (lag < -options_.max_lead_s) {
    // Ahead of time: the numbering ran ahead (a jump the sequence rules took for a gap).
    for (const Held& h : held_) Release(t0_ + h.k / rate_, h.wrench, ready);
    held_.clear();
    lagging_ = false;
    ++counters_.anchored_ahead;
    anchored_ = false;
    anchor_after_last_ = false;
    held_.push_back({k, s.host_time, s.wrench});
    if (held_.size() >= options_.anchor_records) Anchor(ready, false);
    return;
  }
  if (lag > options_.max_lag_s) {
    held_.push_back({k, s.host_time, s.wrench});
    lagging_ = true;
    constexpr std::size_t kMaxLagging = 1u << 16;
    if (s.host_time - held_.front().arrival >= options_.lag_hold_s || held_.size() >= kMaxLagging) {
      // Behind for too long: stale stamps, not a reading delay. Anchor anew from these records.
      ++counters_.anchored_behind;
      counters_.restamped += held_.size();
      lagging_ = false;
      Anchor(ready, false);
    }
    return;
  }
  if (lagging_) {  // a reading delay, now caught up: the held records keep their stamps
    for (const Held& h : held_) Release(t0_ + h.k / rate_, h.wrench, ready);
    held_.clear();
    lagging_ = false;
  }
  Release(stamp, s.wrench, ready);
}

void RdtStampClock::Flush(std::vector<std::pair<double, Vec6>>& ready) {
  if (lagging_) {
    for (const Held& h : held_) Release(t0_ + h.k / rate_, h.wrench, ready);
    held_.clear();
    lagging_ = false;
    return;
  }
  Anchor(ready, anchor_after_last_);
}

}  // namespace heft
