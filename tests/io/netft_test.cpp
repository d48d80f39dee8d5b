// The Net F/T RDT wire format against hand-built bytes, and the UDP client against the loopback fake
// device (tests/support/fake_netft.hpp): every counter is checked against what the fake was told to
// do, every value against the wrench the fake sent. Everything binds and talks to 127.0.0.1 only.
#include "heft/io/netft.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <functional>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "support/fake_netft.hpp"

namespace heft {
namespace {

using test::FakeNetFt;
using test::FakeNetFtOptions;

double Seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::vector<Vec6> RandomWrenches(std::size_t n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> force(-290.0, 290.0), torque(-10.0, 10.0);
  std::vector<Vec6> w(n);
  for (auto& v : w) v << force(rng), force(rng), force(rng), torque(rng), torque(rng), torque(rng);
  return w;
}

NetFtOptions LoopbackOptions(int port) {
  NetFtOptions o;
  o.address = "127.0.0.1";
  o.port = port;
  o.local_address = "127.0.0.1";
  o.local_port = 0;
  return o;
}

struct Collected {
  std::vector<NetFtSample> samples;
};

// Receives until the fake has finished its stream and nothing more arrives for `quiet_s`.
Collected ReceiveAll(NetFtClient& client, const FakeNetFt& fake, int streams, double quiet_s = 0.2) {
  Collected c;
  NetFtSample s;
  const double give_up = Seconds() + 30.0;
  while (Seconds() < give_up) {
    if (client.Receive(s, quiet_s) == NetFtReceiveStatus::kOk) {
      c.samples.push_back(s);
    } else if (fake.report().streams_completed >= streams) {
      break;
    }
  }
  return c;
}

// Each value is exactly counts / counts_per_unit and within half a count of the wrench sent.
void ExpectWithinCountQuantum(const NetFtSample& s, const FakeNetFt& fake, const std::vector<Vec6>& sent,
                              std::uint32_t first_sequence, double cpf, double cpt) {
  const std::size_t k = static_cast<std::uint32_t>(s.rdt_sequence - first_sequence);
  ASSERT_LT(k, sent.size());
  const RdtRecord& r = fake.record(k);
  for (int i = 0; i < 6; ++i) {
    const double cpu = i < 3 ? cpf : cpt;
    EXPECT_EQ(s.wrench[i], static_cast<double>(r.counts[static_cast<std::size_t>(i)]) / cpu) << "seq " << s.rdt_sequence;
    EXPECT_LE(std::abs(s.wrench[i] - sent[k][i]), 0.5 / cpu * (1 + 1e-9)) << "seq " << s.rdt_sequence << " axis " << i;
  }
}

TEST(NetFtWire, RequestIsEightBigEndianBytes) {
  std::uint8_t b[kRdtRequestSize];
  EncodeRdtRequest({RdtCommand::kStartRealTimeStreaming, 0}, b);
  EXPECT_EQ(std::vector<std::uint8_t>(b, b + 8), (std::vector<std::uint8_t>{0x12, 0x34, 0x00, 0x02, 0, 0, 0, 0}));
  EncodeRdtRequest({RdtCommand::kStopStreaming, 0}, b);
  EXPECT_EQ(std::vector<std::uint8_t>(b, b + 8), (std::vector<std::uint8_t>{0x12, 0x34, 0x00, 0x00, 0, 0, 0, 0}));
  // All four bytes of the sample count, most significant first.
  EncodeRdtRequest({RdtCommand::kStartBufferedStreaming, 0x01020304u}, b);
  EXPECT_EQ(std::vector<std::uint8_t>(b, b + 8),
            (std::vector<std::uint8_t>{0x12, 0x34, 0x00, 0x03, 0x01, 0x02, 0x03, 0x04}));
  EncodeRdtRequest({RdtCommand::kSetSoftwareBias, 0}, b);
  EXPECT_EQ(b[2], 0x00);
  EXPECT_EQ(b[3], 0x42);
  EncodeRdtRequest({RdtCommand::kResetThresholdLatch, 0}, b);
  EXPECT_EQ(b[3], 0x41);

  RdtRequest r;
  EncodeRdtRequest({RdtCommand::kStartBufferedStreaming, 0xDEADBEEFu}, b);
  ASSERT_EQ(DecodeRdtRequest(b, 8, r), RdtDecodeStatus::kOk);
  EXPECT_EQ(r.command, RdtCommand::kStartBufferedStreaming);
  EXPECT_EQ(r.sample_count, 0xDEADBEEFu);
  EXPECT_EQ(DecodeRdtRequest(b, 7, r), RdtDecodeStatus::kWrongLength);
  EXPECT_EQ(DecodeRdtRequest(b, 9, r), RdtDecodeStatus::kWrongLength);
  b[0] = 0x34;
  b[1] = 0x12;  // little-endian header: rejected
  EXPECT_EQ(DecodeRdtRequest(b, 8, r), RdtDecodeStatus::kBadHeader);
  EXPECT_EQ(DecodeRdtRequest(nullptr, 8, r), RdtDecodeStatus::kNullBuffer);
}

// A datagram written byte by byte: every field's most significant byte first, forces and torques
// two's complement.
const std::vector<std::uint8_t> kHandBuilt = {
    0x01, 0x02, 0x03, 0x04,  // rdt_sequence 0x01020304
    0x0A, 0x0B, 0x0C, 0x0D,  // ft_sequence  0x0A0B0C0D
    0x80, 0x00, 0x00, 0x01,  // status       0x80000001
    0xFF, 0xFF, 0xFF, 0xFF,  // Fx = -1
    0x00, 0x00, 0x01, 0x00,  // Fy = 256
    0x7F, 0xFF, 0xFF, 0xFF,  // Fz = INT32_MAX
    0x80, 0x00, 0x00, 0x00,  // Tx = INT32_MIN
    0xFF, 0xFF, 0xFF, 0x00,  // Ty = -256
    0x00, 0x0F, 0x42, 0x40,  // Tz = 1,000,000
};

TEST(NetFtWire, HandBuiltRecordDecodesInNetworkByteOrder) {
  RdtRecord r;
  ASSERT_EQ(DecodeRdtRecord(kHandBuilt.data(), kHandBuilt.size(), r), RdtDecodeStatus::kOk);
  EXPECT_EQ(r.rdt_sequence, 0x01020304u);
  EXPECT_EQ(r.ft_sequence, 0x0A0B0C0Du);
  EXPECT_EQ(r.status, 0x80000001u);
  EXPECT_EQ(r.counts[0], -1);
  EXPECT_EQ(r.counts[1], 256);
  EXPECT_EQ(r.counts[2], 2147483647);
  EXPECT_EQ(r.counts[3], -2147483647 - 1);
  EXPECT_EQ(r.counts[4], -256);
  EXPECT_EQ(r.counts[5], 1000000);
  std::uint8_t again[kRdtRecordSize];
  EncodeRdtRecord(r, again);
  EXPECT_EQ(std::vector<std::uint8_t>(again, again + kRdtRecordSize), kHandBuilt);

  const Vec6 w = RdtCountsToWrench(r, 1e6, 2e6);
  EXPECT_EQ(w[0], -1e-6);
  EXPECT_EQ(w[1], 256e-6);
  EXPECT_EQ(w[2], 2147.483647);
  EXPECT_EQ(w[3], -2147483648.0 / 2e6);
  EXPECT_EQ(w[4], -256 / 2e6);
  EXPECT_EQ(w[5], 0.5);
}

TEST(NetFtWire, OnlyWholeRecordsDecodeAndNoByteBeyondLenIsRead) {
  RdtRecord r;
  r.rdt_sequence = 77;
  for (const std::size_t len : {0u, 1u, 35u, 37u, 72u}) {
    std::vector<std::uint8_t> exact(kHandBuilt.begin(), kHandBuilt.end());
    exact.resize(len, 0xAB);
    exact.shrink_to_fit();
    EXPECT_EQ(DecodeRdtRecord(exact.data(), len, r), RdtDecodeStatus::kWrongLength) << len;
    EXPECT_EQ(r.rdt_sequence, 77u) << "untouched on failure";
  }
  EXPECT_EQ(DecodeRdtRecord(nullptr, 36, r), RdtDecodeStatus::kNullBuffer);

  // Every length 0..400 from an exactly sized heap buffer (a sanitizer build would catch an over-read).
  RdtRecord out[4];
  for (std::size_t len = 0; len <= 400; ++len) {
    std::vector<std::uint8_t> bytes(len);
    for (std::size_t i = 0; i < len; ++i) bytes[i] = kHandBuilt[i % kRdtRecordSize];
    std::size_t count = 99;
    const RdtDecodeStatus st = DecodeRdtDatagram(bytes.data(), len, out, 4, count);
    if (len == 0 || len % 36 != 0) {
      EXPECT_EQ(st, RdtDecodeStatus::kWrongLength) << len;
      EXPECT_EQ(count, 0u);
    } else if (len / 36 > 4) {
      EXPECT_EQ(st, RdtDecodeStatus::kTooManyRecords) << len;
      EXPECT_EQ(count, 0u);
    } else {
      ASSERT_EQ(st, RdtDecodeStatus::kOk) << len;
      ASSERT_EQ(count, len / 36);
      for (std::size_t i = 0; i < count; ++i) EXPECT_EQ(out[i].counts[2], 2147483647);
    }
  }
  std::size_t count = 0;
  EXPECT_EQ(DecodeRdtDatagram(nullptr, 36, out, 4, count), RdtDecodeStatus::kNullBuffer);
  EXPECT_STREQ(ToString(RdtDecodeStatus::kWrongLength), "wrong length");
}

TEST(NetFtClient, CountsDropsReordersDuplicatesAndStatusFromTheFakesStream) {
  const std::size_t n = 400;
  FakeNetFtOptions f;
  f.wrenches = RandomWrenches(n, 11);
  f.rate_hz = 2000.0;
  f.first_sequence = 1;
  f.drop = {10, 11, 57, 200};
  f.reorder = {30, 120, 301};
  f.duplicate = {75, 250};
  f.status = {{90, 0x80000000u}, {91, 0x00000004u}};
  FakeNetFt fake(f);
  NetFtClient client(LoopbackOptions(fake.port()));
  ASSERT_TRUE(client.Start());
  const Collected c = ReceiveAll(client, fake, 1);
  const auto rep = fake.report();
  EXPECT_EQ(rep.start_requests, 1);
  EXPECT_EQ(rep.datagrams_sent, n - 4 + 2);

  // What the fake did, counted from its instructions: a reordered record is a gap when its successor
  // arrives first, then a late record.
  const NetFtStatistics& st = client.statistics();
  EXPECT_EQ(st.datagrams, rep.datagrams_sent);
  EXPECT_EQ(st.received, n - 4 - 3);
  EXPECT_EQ(st.dropped, 4u + 3u);
  EXPECT_EQ(st.out_of_order, 3u + 2u);
  EXPECT_EQ(st.status_errors, 2u);
  EXPECT_EQ(st.malformed, 0u);
  EXPECT_EQ(st.resyncs, 0u);
  ASSERT_EQ(c.samples.size(), st.received);

  std::set<std::uint32_t> expected;
  for (std::uint32_t s = 1; s <= n; ++s) {
    if (f.drop.count(s) == 0 && f.reorder.count(s) == 0) expected.insert(s);
  }
  std::set<std::uint32_t> got;
  for (std::size_t i = 0; i < c.samples.size(); ++i) {
    const NetFtSample& s = c.samples[i];
    got.insert(s.rdt_sequence);
    if (i > 0) {
      EXPECT_GT(s.rdt_sequence, c.samples[i - 1].rdt_sequence);
      EXPECT_GE(s.host_time, c.samples[i - 1].host_time);
    }
    EXPECT_EQ(s.ft_sequence, f.first_ft_sequence + f.ft_sequence_step * (s.rdt_sequence - 1));
    EXPECT_EQ(s.status, f.status.count(s.rdt_sequence) ? f.status.at(s.rdt_sequence) : 0u);
    ExpectWithinCountQuantum(s, fake, f.wrenches, f.first_sequence, f.counts_per_force, f.counts_per_torque);
  }
  EXPECT_EQ(got, expected);
  // The fake paces its records: 400 at 2 kHz cannot arrive in less than 0.8 × 199.5 ms.
  EXPECT_GE(c.samples.back().host_time - c.samples.front().host_time, 0.8 * (n - 1) / f.rate_hz);
}

TEST(NetFtClient, BatchedDatagramsAreSplitIntoRecords) {
  const std::size_t n = 240;
  FakeNetFtOptions f;
  f.wrenches = RandomWrenches(n, 12);
  f.records_per_datagram = 8;
  f.counts_per_force = 1'000'000.0;
  f.counts_per_torque = 250'000.0;  // a calibration with other counts per N·m
  f.first_sequence = 1000;
  f.drop = {1005, 1100};
  f.reorder = {1050};
  f.duplicate = {1200};
  FakeNetFt fake(f);
  NetFtOptions o = LoopbackOptions(fake.port());
  o.stream_command = RdtCommand::kStartBufferedStreaming;
  o.counts_per_force = f.counts_per_force;
  o.counts_per_torque = f.counts_per_torque;
  NetFtClient client(o);
  ASSERT_TRUE(client.Start());
  const Collected c = ReceiveAll(client, fake, 1);
  EXPECT_EQ(fake.report().last_request.command, RdtCommand::kStartBufferedStreaming);
  const std::size_t sent = n - 2 + 1;
  EXPECT_EQ(fake.report().datagrams_sent, (sent + 7) / 8);
  const NetFtStatistics& st = client.statistics();
  EXPECT_EQ(st.datagrams, (sent + 7) / 8);
  EXPECT_EQ(st.received, n - 2 - 1);
  EXPECT_EQ(st.dropped, 3u);
  EXPECT_EQ(st.out_of_order, 2u);
  ASSERT_EQ(c.samples.size(), st.received);
  std::size_t shared_times = 0;
  for (std::size_t i = 0; i < c.samples.size(); ++i) {
    ExpectWithinCountQuantum(c.samples[i], fake, f.wrenches, f.first_sequence, o.counts_per_force,
                             o.counts_per_torque);
    if (i > 0 && c.samples[i].host_time == c.samples[i - 1].host_time) ++shared_times;
  }
  // Records of one datagram share its receive time: at least 7 of every 8 (minus the reorder's loss).
  EXPECT_GE(shared_times, c.samples.size() * 7 / 8 - 4);
}

TEST(NetFtClient, SequenceWrapAroundIsNotAGap) {
  const std::size_t n = 20;
  FakeNetFtOptions f;
  f.wrenches = RandomWrenches(n, 13);
  f.first_sequence = 0xFFFFFFFAu;  // ..., 0xFFFFFFFF, 0, 1, ...
  f.drop = {0xFFFFFFFFu, 0x00000000u};
  f.reorder = {0xFFFFFFFCu};
  f.duplicate = {2u};
  FakeNetFt fake(f);
  NetFtClient client(LoopbackOptions(fake.port()));
  ASSERT_TRUE(client.Start());
  const Collected c = ReceiveAll(client, fake, 1);
  const NetFtStatistics& st = client.statistics();
  EXPECT_EQ(st.received, n - 2 - 1);
  EXPECT_EQ(st.dropped, 3u);
  EXPECT_EQ(st.out_of_order, 2u);
  EXPECT_EQ(st.resyncs, 0u);
  ASSERT_EQ(c.samples.size(), n - 3);
  EXPECT_EQ(c.samples.front().rdt_sequence, 0xFFFFFFFAu);
  EXPECT_EQ(c.samples.back().rdt_sequence, f.first_sequence + static_cast<std::uint32_t>(n - 1));
  for (const auto& s : c.samples) {
    ExpectWithinCountQuantum(s, fake, f.wrenches, f.first_sequence, f.counts_per_force, f.counts_per_torque);
  }
}

TEST(NetFtClient, StopEndsTheStreamAndStartBeginsAnew) {
  FakeNetFtOptions f;
  f.wrenches = RandomWrenches(100000, 14);  // 50 s at 2 kHz: far longer than the test
  FakeNetFt fake(f);
  NetFtClient client(LoopbackOptions(fake.port()));
  ASSERT_TRUE(client.Start());
  NetFtSample s;
  for (int i = 0; i < 50; ++i) ASSERT_EQ(client.Receive(s, 2.0), NetFtReceiveStatus::kOk);
  EXPECT_EQ(s.rdt_sequence, 50u);
  ASSERT_TRUE(client.Stop());
  // Drain what was in flight; then nothing more comes.
  while (client.Receive(s, 0.2) == NetFtReceiveStatus::kOk) {
  }
  const auto after_stop = fake.report();
  EXPECT_EQ(after_stop.stop_requests, 1);
  EXPECT_FALSE(after_stop.streaming);
  EXPECT_LT(after_stop.records_sent, 100000u);
  EXPECT_EQ(client.statistics().received, after_stop.records_sent);
  const double t0 = Seconds();
  EXPECT_EQ(client.Receive(s, 0.2), NetFtReceiveStatus::kTimeout);
  EXPECT_GE(Seconds() - t0, 0.2);
  EXPECT_EQ(fake.report().records_sent, after_stop.records_sent);

  // The fake starts over at sequence 1, behind the last one seen; Start() forgets it.
  ASSERT_TRUE(client.Start());
  ASSERT_EQ(client.Receive(s, 2.0), NetFtReceiveStatus::kOk);
  EXPECT_EQ(s.rdt_sequence, 1u);
  EXPECT_EQ(fake.report().start_requests, 2);
  EXPECT_EQ(client.statistics().out_of_order, 0u);
  EXPECT_EQ(client.statistics().resyncs, 0u);
}

TEST(NetFtClient, SampleCountLimitsTheStream) {
  FakeNetFtOptions f;
  f.wrenches = RandomWrenches(1000, 15);
  FakeNetFt fake(f);
  NetFtOptions o = LoopbackOptions(fake.port());
  o.sample_count = 25;
  NetFtClient client(o);
  ASSERT_TRUE(client.Start());
  const Collected c = ReceiveAll(client, fake, 1);
  EXPECT_EQ(fake.report().last_request.sample_count, 25u);
  EXPECT_EQ(fake.report().records_sent, 25u);
  EXPECT_EQ(c.samples.size(), 25u);
}

TEST(NetFtClient, TimesOutWithNoDevice) {
  // A bound socket that never answers: the request goes nowhere, nothing comes back.
  test::SilentUdpPort silent;
  const int silent_port = silent.port();
  {
    NetFtClient client(LoopbackOptions(silent_port));
    ASSERT_TRUE(client.Start());
    NetFtSample s;
    const double t0 = Seconds();
    EXPECT_EQ(client.Receive(s, 0.25), NetFtReceiveStatus::kTimeout);
    const double waited = Seconds() - t0;
    EXPECT_GE(waited, 0.25);
    EXPECT_LT(waited, 1.0);
    EXPECT_EQ(client.statistics().received, 0u);
    EXPECT_EQ(client.statistics().datagrams, 0u);
  }
  silent.Close();
  // The same port, now closed: the kernel answers "port unreachable"; still a timeout, counted.
  NetFtClient client(LoopbackOptions(silent_port));
  ASSERT_TRUE(client.Start());
  NetFtSample s;
  const double t0 = Seconds();
  EXPECT_EQ(client.Receive(s, 0.25), NetFtReceiveStatus::kTimeout);
  EXPECT_GE(Seconds() - t0, 0.25);
  EXPECT_EQ(client.Receive(s, 0.0), NetFtReceiveStatus::kTimeout);
  EXPECT_EQ(client.statistics().received, 0u);
}

std::vector<std::uint8_t> Datagram(const std::vector<std::uint32_t>& sequences) {
  std::vector<std::uint8_t> bytes(sequences.size() * kRdtRecordSize);
  for (std::size_t i = 0; i < sequences.size(); ++i) {
    RdtRecord r;
    r.rdt_sequence = sequences[i];
    r.ft_sequence = 500 + static_cast<std::uint32_t>(i);
    r.counts = {1, 2, 3, 4, 5, static_cast<std::int32_t>(i)};
    EncodeRdtRecord(r, bytes.data() + i * kRdtRecordSize);
  }
  return bytes;
}

TEST(NetFtClient, MalformedDatagramsPacketNumberingAndRestartedStreams) {
  FakeNetFt fake(FakeNetFtOptions{});  // streams nothing by itself; the test sends raw datagrams
  NetFtClient client(LoopbackOptions(fake.port()));
  ASSERT_TRUE(client.Start());
  // Wait until the fake has seen the start request (it learns where to send).
  const double give_up = Seconds() + 5.0;
  while (fake.report().start_requests == 0 && Seconds() < give_up) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_EQ(fake.report().start_requests, 1);
  NetFtSample s;
  auto receive_all = [&] {
    std::vector<NetFtSample> out;
    while (client.Receive(s, 0.1) == NetFtReceiveStatus::kOk) out.push_back(s);
    return out;
  };

  ASSERT_TRUE(fake.SendRaw(std::vector<std::uint8_t>(kHandBuilt.begin(), kHandBuilt.end() - 1)));  // 35 bytes
  ASSERT_TRUE(fake.SendRaw(std::vector<std::uint8_t>(kRdtRecordSize * 65, 0)));  // more than 64 records
  EXPECT_TRUE(receive_all().empty());
  EXPECT_EQ(client.statistics().malformed, 2u);
  EXPECT_EQ(client.statistics().datagrams, 2u);

  // The hand-built record through the socket, in SI.
  ASSERT_TRUE(fake.SendRaw(kHandBuilt));
  auto got = receive_all();
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].rdt_sequence, 0x01020304u);
  EXPECT_EQ(got[0].wrench[1], 256e-6);
  EXPECT_EQ(got[0].wrench[5], 1.0);
  EXPECT_EQ(client.statistics().status_errors, 1u);

  // A device that numbers packets: the records of one datagram share its sequence.
  ASSERT_TRUE(fake.SendRaw(Datagram({0x01020305u, 0x01020305u, 0x01020305u})));
  ASSERT_TRUE(fake.SendRaw(Datagram({0x01020306u, 0x01020306u})));
  ASSERT_TRUE(fake.SendRaw(Datagram({0x01020306u})));  // a duplicate packet
  // The same record twice in one datagram is a duplicate, not packet numbering (same ft_sequence).
  auto twice = Datagram({0x01020307u});
  twice.insert(twice.end(), twice.begin(), twice.end());
  ASSERT_TRUE(fake.SendRaw(twice));
  got = receive_all();
  ASSERT_EQ(got.size(), 6u);
  EXPECT_EQ(got[2].wrench[5], 2e-6);  // the third record of the first batch
  EXPECT_EQ(client.statistics().dropped, 0u);
  EXPECT_EQ(client.statistics().out_of_order, 2u);

  // Far behind the last sequence: a restarted stream once three consecutive records confirm it
  // (resync; all three returned); slightly behind it then: late.
  ASSERT_TRUE(fake.SendRaw(Datagram({5u})));
  ASSERT_TRUE(fake.SendRaw(Datagram({6u})));
  ASSERT_TRUE(fake.SendRaw(Datagram({7u})));
  ASSERT_TRUE(fake.SendRaw(Datagram({6u})));
  ASSERT_TRUE(fake.SendRaw(Datagram({8u})));
  got = receive_all();
  ASSERT_EQ(got.size(), 4u);
  EXPECT_EQ(got[0].rdt_sequence, 5u);
  EXPECT_EQ(got[2].rdt_sequence, 7u);
  EXPECT_EQ(got[3].rdt_sequence, 8u);
  EXPECT_EQ(got[0].sequence_epoch, got[3].sequence_epoch);
  EXPECT_EQ(client.statistics().resyncs, 1u);
  EXPECT_EQ(client.statistics().out_of_order, 3u);
  EXPECT_EQ(client.statistics().junk, 0u);
  EXPECT_EQ(client.statistics().received, 1u + 6u + 4u);
}

// One sequence number far ahead is a stray (junk) unless the next records continue from it (a jump:
// resync); a reboot numbering from 1 is confirmed the same way; junk datagrams are junk, never
// dropped records; nothing of the genuine stream is lost. (Before: the stray made every later record
// late, or took 10^6 into `dropped`; junk pushed `dropped` to 2.6e12.)
TEST(NetFtClient, AStrayIsJunkAJumpOrARebootIsConfirmedAndJunkIsNeverDropped) {
  FakeNetFt fake(FakeNetFtOptions{});
  NetFtClient client(LoopbackOptions(fake.port()));
  ASSERT_TRUE(client.Start());
  const double give_up = Seconds() + 5.0;
  while (fake.report().start_requests == 0 && Seconds() < give_up) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_EQ(fake.report().start_requests, 1);
  NetFtSample s;
  auto receive_all = [&] {
    std::vector<NetFtSample> out;
    while (client.Receive(s, 0.1) == NetFtReceiveStatus::kOk) out.push_back(s);
    return out;
  };
  auto send = [&](std::uint32_t first, std::uint32_t count) {
    for (std::uint32_t q = first; q < first + count; ++q) ASSERT_TRUE(fake.SendRaw(Datagram({q})));
  };
  auto sequences = [](const std::vector<NetFtSample>& v) {
    std::vector<std::uint32_t> q;
    for (const NetFtSample& x : v) q.push_back(x.rdt_sequence);
    return q;
  };
  const NetFtStatistics& st = client.statistics();

  send(1, 10);
  std::vector<NetFtSample> got = receive_all();
  ASSERT_EQ(got.size(), 10u);
  const std::uint64_t epoch = got.back().sequence_epoch;

  // A lone wild number, then the stream goes on: junk.
  send(1000011, 1);
  send(11, 2);
  got = receive_all();
  EXPECT_EQ(sequences(got), (std::vector<std::uint32_t>{11, 12}));
  EXPECT_EQ(st.junk, 1u);
  EXPECT_EQ(st.dropped, 0u);
  EXPECT_EQ(st.out_of_order, 0u);
  EXPECT_EQ(got.back().sequence_epoch, epoch);

  // A jump: the numbering goes on from 10^6 ahead. Confirmed by three; every record returned.
  send(1000013, 4);
  got = receive_all();
  EXPECT_EQ(sequences(got), (std::vector<std::uint32_t>{1000013, 1000014, 1000015, 1000016}));
  EXPECT_EQ(st.resyncs, 1u);
  EXPECT_EQ(st.dropped, 0u);
  EXPECT_EQ(st.out_of_order, 0u);
  EXPECT_EQ(got.front().sequence_epoch, epoch + 1);
  EXPECT_EQ(got.back().sequence_epoch, epoch + 1);

  // A reboot: numbering from 1 again.
  send(1, 5);
  got = receive_all();
  EXPECT_EQ(sequences(got), (std::vector<std::uint32_t>{1, 2, 3, 4, 5}));
  EXPECT_EQ(st.resyncs, 2u);
  EXPECT_EQ(got.front().sequence_epoch, epoch + 2);
  EXPECT_EQ(st.out_of_order, 0u);

  // Junk: 300 datagrams of random bytes, 1 to 4 "records" each, between records of the stream.
  std::mt19937 rng(19);
  std::size_t junk_records = 0;
  for (int d = 0; d < 300; ++d) {
    const std::size_t records = 1 + rng() % 4;
    std::vector<std::uint8_t> bytes(records * kRdtRecordSize);
    for (auto& b : bytes) b = static_cast<std::uint8_t>(rng());
    ASSERT_TRUE(fake.SendRaw(bytes));
    junk_records += records;
    if (d % 100 == 99) send(6 + static_cast<std::uint32_t>(d / 100), 1);
  }
  send(9, 2);
  got = receive_all();
  EXPECT_EQ(sequences(got), (std::vector<std::uint32_t>{6, 7, 8, 9, 10}));
  EXPECT_EQ(st.junk, 1u + junk_records);
  EXPECT_EQ(st.dropped, 0u);
  EXPECT_EQ(st.resyncs, 2u);
  EXPECT_EQ(st.received, 10u + 2u + 4u + 5u + 5u);
  EXPECT_EQ(st.malformed, 0u);
}

// A device that numbers packets: every record of a batch carries the packet's sequence; all are
// returned, each with its place in the packet, and the clock spreads them over the packet (before:
// stamped alike, 3 of 4 were refused as duplicates).
TEST(NetFtClient, PerPacketNumberingReturnsAndStampsEveryRecord) {
  const std::size_t n = 400;
  FakeNetFtOptions f;
  f.wrenches = RandomWrenches(n, 21);
  f.records_per_datagram = 4;
  f.packet_numbering = true;
  f.rate_hz = 2000.0;
  FakeNetFt fake(f);
  NetFtOptions o = LoopbackOptions(fake.port());
  o.stream_command = RdtCommand::kStartBufferedStreaming;
  NetFtClient client(o);
  ASSERT_TRUE(client.Start());
  const Collected c = ReceiveAll(client, fake, 1);
  const NetFtStatistics& st = client.statistics();
  EXPECT_EQ(st.received, n);
  EXPECT_EQ(st.dropped, 0u);
  EXPECT_EQ(st.out_of_order, 0u);
  EXPECT_EQ(st.junk, 0u);
  EXPECT_EQ(st.resyncs, 0u);
  ASSERT_EQ(c.samples.size(), n);
  RdtStampClockOptions co;
  co.rate_hz = f.rate_hz / 4;  // packets per second
  co.anchor_records = 20;
  RdtStampClock clock(co);
  std::vector<std::pair<double, Vec6>> stamped;
  for (std::size_t k = 0; k < n; ++k) {
    const NetFtSample& x = c.samples[k];
    EXPECT_EQ(x.rdt_sequence, f.first_sequence + k / 4);
    EXPECT_EQ(x.packet_records, 4u);
    EXPECT_EQ(x.packet_index, k % 4);
    EXPECT_EQ(x.ft_sequence, fake.record(k).ft_sequence);
    clock.Push(x, stamped);
  }
  clock.Flush(stamped);
  ASSERT_EQ(stamped.size(), n);
  for (std::size_t k = 1; k < n; ++k) {
    EXPECT_NEAR(stamped[k].first - stamped[k - 1].first, 1.0 / f.rate_hz, 1e-9) << k;
  }
}

// A replay with a reboot (a 0.3 s pause, numbering from 1), a jump of 10^6 and
// per-packet numbering loses no record; each event is counted; the stamps stay on the device's time.
TEST(NetFtClient, ReplayWithARebootAJumpAndPacketNumberingLosesNoRecord) {
  const std::size_t n = 3000;
  FakeNetFtOptions f;
  f.wrenches = RandomWrenches(n, 22);
  f.records_per_datagram = 4;
  f.packet_numbering = true;
  f.rate_hz = 2000.0;
  f.first_sequence = 700;
  f.restart_at = 1200;
  f.restart_pause_s = 0.3;
  f.jump_at = 2400;
  f.jump_by = 1000000;
  FakeNetFt fake(f);
  NetFtOptions o = LoopbackOptions(fake.port());
  o.stream_command = RdtCommand::kStartBufferedStreaming;
  NetFtClient client(o);
  ASSERT_TRUE(client.Start());
  const Collected c = ReceiveAll(client, fake, 1);
  const NetFtStatistics& st = client.statistics();
  std::printf("received %llu, dropped %llu, out of order %llu, resyncs %llu, junk %llu\n",
              static_cast<unsigned long long>(st.received), static_cast<unsigned long long>(st.dropped),
              static_cast<unsigned long long>(st.out_of_order), static_cast<unsigned long long>(st.resyncs),
              static_cast<unsigned long long>(st.junk));
  EXPECT_EQ(st.received, n);
  EXPECT_EQ(st.resyncs, 2u);
  EXPECT_EQ(st.dropped, 0u);
  EXPECT_EQ(st.out_of_order, 0u);
  EXPECT_EQ(st.junk, 0u);
  ASSERT_EQ(c.samples.size(), n);
  RdtStampClockOptions co;  // the rate fitted
  RdtStampClock clock(co);
  std::vector<std::pair<double, Vec6>> stamped;
  for (std::size_t k = 0; k < n; ++k) {
    ASSERT_EQ(c.samples[k].ft_sequence, fake.record(k).ft_sequence) << k;  // in order, none missing
    clock.Push(c.samples[k], stamped);
  }
  clock.Flush(stamped);
  ASSERT_EQ(stamped.size(), n);
  EXPECT_EQ(clock.counters().anchored_epoch, 2u);
  EXPECT_NEAR(clock.rate_hz(), f.rate_hz / 4, 0.05 * f.rate_hz / 4);
  // Every stamp against the device's sampling time (k / rate, plus the pause after the reboot),
  // up to one offset: the transport delay and the start request's trip.
  const auto device_time = [&](std::size_t k) {
    return static_cast<double>(k) / f.rate_hz + (k >= f.restart_at ? f.restart_pause_s : 0.0);
  };
  const double offset = stamped[0].first - device_time(0);
  double worst = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    EXPECT_EQ(stamped[k].second, c.samples[k].wrench);
    if (k > 0) EXPECT_GT(stamped[k].first, stamped[k - 1].first) << k;
    worst = std::max(worst, std::abs(stamped[k].first - device_time(k) - offset));
  }
  std::printf("stamps vs the device's time: worst %.2f ms\n", 1e3 * worst);
  EXPECT_LT(worst, 0.05);  // scheduling on a loaded machine; a stale pairing would be 0.3 s off
}

// The stamp clock on made-up arrivals (1 kHz, 0.2 ms transport plus up to 0.5 ms of jitter).
struct ClockRun {
  std::vector<double> truth;  // the device's sampling time of each record pushed
  std::vector<std::pair<double, Vec6>> stamped;
};

ClockRun RunClock(RdtStampClock& clock, std::size_t n, const std::function<void(std::size_t, NetFtSample&, double&)>& edit) {
  ClockRun run;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> jitter(0.0, 5e-4);
  for (std::size_t k = 0; k < n; ++k) {
    NetFtSample s;
    s.rdt_sequence = 100 + static_cast<std::uint32_t>(k);
    s.sequence_epoch = 1;
    s.wrench = Vec6::Constant(static_cast<double>(k));
    double truth = 10.0 + 1e-3 * static_cast<double>(k);
    edit(k, s, truth);
    if (s.host_time == 0.0) s.host_time = truth + 2e-4 + jitter(rng);
    run.truth.push_back(truth);
    clock.Push(s, run.stamped);
  }
  clock.Flush(run.stamped);
  return run;
}

/// The largest |stamp − truth − offset| over records [from, to), offset the first record's.
double WorstStampError(const ClockRun& run, std::size_t from, std::size_t to) {
  const double offset = run.stamped[from].first - run.truth[from];
  double worst = 0.0;
  for (std::size_t k = from; k < to; ++k) worst = std::max(worst, std::abs(run.stamped[k].first - run.truth[k] - offset));
  return worst;
}

TEST(RdtStampClock, APauseWithoutANewNumberingIsStaleAndRestamped) {
  // The device stops for 3.5 s and goes on with the next sequence number (or reboots within
  // resync_distance): the stamps would pair its wrenches with joint states 3.5 s old.
  RdtStampClock clock;
  const ClockRun run = RunClock(clock, 4000, [](std::size_t k, NetFtSample&, double& truth) {
    if (k >= 2000) truth += 3.5;
  });
  ASSERT_EQ(run.stamped.size(), 4000u);
  EXPECT_EQ(clock.counters().anchored_behind, 1u);
  EXPECT_GE(clock.counters().restamped, 200u);  // held while they were stale, then restamped
  EXPECT_EQ(clock.counters().anchored_ahead, 0u);
  for (std::size_t k = 0; k < 4000; ++k) {
    ASSERT_NEAR(run.stamped[k].second[0], static_cast<double>(k), 0.0) << "order";
    ASSERT_NEAR(run.stamped[k].first, run.truth[k], 2e-3) << k;  // never 3.5 s off
  }
}

TEST(RdtStampClock, AReadingDelayKeepsTheStamps) {
  // The host reads nothing for 0.6 s, then the queued records at once: their stamps are right.
  RdtStampClock clock;
  const ClockRun run = RunClock(clock, 4000, [](std::size_t k, NetFtSample& s, double& truth) {
    if (k >= 2000 && k < 2600) s.host_time = 10.0 + 2.6 + 1e-6 * static_cast<double>(k - 2000);
    (void)truth;
  });
  EXPECT_EQ(clock.counters().anchored_behind, 0u);
  EXPECT_EQ(clock.counters().anchored_ahead, 0u);
  EXPECT_LT(WorstStampError(run, 0, 4000), 1e-3);
}

TEST(RdtStampClock, ANumberingThatRunsAheadOfTimeIsAnchoredAnew) {
  // 500 sequence numbers skipped in no time (a jump within max_gap, taken for a gap).
  RdtStampClock clock;
  const ClockRun run = RunClock(clock, 4000, [](std::size_t k, NetFtSample& s, double&) {
    if (k >= 2000) s.rdt_sequence += 500;
  });
  EXPECT_EQ(clock.counters().anchored_ahead, 1u);
  EXPECT_LT(WorstStampError(run, 0, 2000), 1e-3);
  EXPECT_LT(WorstStampError(run, 2100, 4000), 1e-3);
  for (std::size_t k = 2050; k < 4000; ++k) ASSERT_LT(run.stamped[k].first, run.truth[k] + 2e-3) << k;
}

TEST(RdtStampClock, ANewEpochIsAnchoredToItsArrivals) {
  // A reboot: numbering from 1 after 2 s of silence; the client says so (sequence_epoch).
  RdtStampClock clock;
  const ClockRun run = RunClock(clock, 4000, [](std::size_t k, NetFtSample& s, double& truth) {
    if (k >= 2000) {
      s.sequence_epoch = 2;
      s.rdt_sequence = 1 + static_cast<std::uint32_t>(k - 2000);
      truth += 2.0;
    }
  });
  EXPECT_EQ(clock.counters().anchored_epoch, 1u);
  EXPECT_EQ(clock.counters().anchored_behind, 0u);
  for (std::size_t k = 0; k < 4000; ++k) ASSERT_NEAR(run.stamped[k].first, run.truth[k], 1e-3) << k;
}

TEST(NetFtClient, BadOptionsAreNamed) {
  auto message = [](const NetFtOptions& o) {
    try {
      NetFtClient c(o);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  NetFtOptions o = LoopbackOptions(kRdtPort);
  o.address = "192.168.1";
  EXPECT_NE(message(o).find("NetFtOptions::address '192.168.1'"), std::string::npos) << message(o);
  o = LoopbackOptions(kRdtPort);
  o.local_address = "localhost";
  EXPECT_NE(message(o).find("local_address"), std::string::npos) << message(o);
  o = LoopbackOptions(0);
  EXPECT_NE(message(o).find("NetFtOptions::port"), std::string::npos) << message(o);
  o = LoopbackOptions(kRdtPort);
  o.counts_per_force = 0.0;
  EXPECT_NE(message(o).find("counts_per_force"), std::string::npos) << message(o);
  o = LoopbackOptions(kRdtPort);
  o.counts_per_torque = std::nan("");
  EXPECT_NE(message(o).find("counts_per_torque"), std::string::npos) << message(o);
  o = LoopbackOptions(kRdtPort);
  o.max_records_per_datagram = 0;
  EXPECT_NE(message(o).find("max_records_per_datagram"), std::string::npos) << message(o);
  o = LoopbackOptions(kRdtPort);
  o.resync_records = 0;
  EXPECT_NE(message(o).find("resync_records"), std::string::npos) << message(o);
  o = LoopbackOptions(kRdtPort);
  o.max_gap = 0;
  EXPECT_NE(message(o).find("max_gap"), std::string::npos) << message(o);
}

}  // namespace
}  // namespace heft
