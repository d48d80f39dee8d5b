// The MCAP reader and the CDR decoders on hand-made files: every compression, and each malformed
// length, size and field refused with the file, the byte and the field named. The agreement with an
// independent writer (@mcap/core) is tests/oracle/mcap_oracle_test.sh.
#include <gtest/gtest.h>
#include <lz4frame.h>
#include <zstd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "heft/io/mcap_reader.hpp"
#include "heft/io/ros_messages.hpp"
#include "heft/io/rosbag1_reader.hpp"
#include "heft/pipeline/bag_log.hpp"
#include "support/mcap_builder.hpp"
#include "support/test_tmp.hpp"

namespace heft {
namespace {

using namespace heft_test;

/// A file of this test's own (tests/support/test_tmp.hpp).
std::string TmpPath(const std::string& name) { return heft::test::TestTmpPath(name); }

const double kW[6] = {1.5, -2.25, 9.81, 0.125, -0.0625, 3e-3};

/// Three wrench messages on channel 1 ('/ft', WrenchStamped), as chunk records.
std::string WrenchRecords() {
  std::string r = SchemaRecord(1, std::string(kWrenchStampedType)) + ChannelRecord(1, 1, "/ft");
  for (int k = 0; k < 3; ++k) r += MessageRecord(1, k, 1000000000ull * 5 + k * 1000000, WrenchCdr(5, k * 1000000, kW));
  return r;
}

std::string Zstd(const std::string& s) {
  std::string out(ZSTD_compressBound(s.size()), '\0');
  out.resize(ZSTD_compress(out.data(), out.size(), s.data(), s.size(), 3));
  return out;
}

std::string Lz4(const std::string& s) {
  std::string out(LZ4F_compressFrameBound(s.size(), nullptr), '\0');
  out.resize(LZ4F_compressFrame(out.data(), out.size(), s.data(), s.size(), nullptr));
  return out;
}

/// Reads every message and decodes it as a WrenchStamped; returns the count.
int ReadWrenchesMcapReader(const std::string& path) {
  McapReader reader(path);
  McapMessage m;
  int n = 0;
  while (reader.Next(m)) {
    WrenchStampedMessage w;
    DecodeWrenchStamped(m.data, w);
    EXPECT_EQ(w.header.sec, 5);
    EXPECT_EQ(w.header.nanosec, static_cast<std::uint32_t>(n * 1000000));
    for (int i = 0; i < 6; ++i) EXPECT_EQ(w.wrench[i], kW[i]);
    ++n;
  }
  return n;
}

std::string ErrorOfMcapReader(const std::string& path) {
  try {
    ReadWrenchesMcapReader(path);
  } catch (const McapError& e) {
    return e.what();
  }
  return "no error";
}

TEST(McapReader, ReadsUnchunkedUncompressedZstdAndLz4Chunks) {
  const std::string records = WrenchRecords();
  const std::vector<std::pair<std::string, std::string>> files = {
      {"unchunked", McapFile(records)},
      {"none", McapFile(ChunkRecord(records, "", records.size()))},
      {"zstd", McapFile(ChunkRecord(Zstd(records), "zstd", records.size()))},
      {"lz4", McapFile(ChunkRecord(Lz4(records), "lz4", records.size()))},
  };
  for (const auto& [name, bytes] : files) {
    const std::string path = TmpPath(name + ".mcap");
    WriteFile(path, bytes);
    EXPECT_TRUE(HasMcapMagic(path)) << name;
    EXPECT_EQ(ReadWrenchesMcapReader(path), 3) << name;
    McapReader reader(path);
    ASSERT_EQ(reader.Channels().size(), 1u) << name;
    EXPECT_EQ(reader.Channels()[0].topic, "/ft");
    EXPECT_EQ(reader.Channels()[0].schema_name, kWrenchStampedType);
    EXPECT_EQ(reader.profile(), "ros2");
  }
}

TEST(McapReader, ChunkThatDecompressesToAnotherSizeThanDeclaredIsRefused) {
  const std::string records = WrenchRecords();
  for (const std::string& c : {std::string("zstd"), std::string("lz4")}) {
    const std::string stored = c == "zstd" ? Zstd(records) : Lz4(records);
    for (const std::uint64_t declared : {records.size() - 7, records.size() + 7}) {
      const std::string path = TmpPath("size_" + c + ".mcap");
      WriteFile(path, McapFile(ChunkRecord(stored, c, declared)));
      const std::string e = ErrorOfMcapReader(path);
      EXPECT_NE(e.find(path + ": byte "), std::string::npos) << e;
      EXPECT_NE(e.find("(Chunk): field 'uncompressed_size'"), std::string::npos) << e;
      EXPECT_NE(e.find(std::to_string(declared)), std::string::npos) << e;
    }
  }
}

TEST(McapReader, ChunkBeyondTheLimitIsRefusedBeforeItIsRead) {
  const std::string records = WrenchRecords();
  const std::string path = TmpPath("huge.mcap");
  WriteFile(path, McapFile(ChunkRecord(Zstd(records), "zstd", std::uint64_t{1} << 50)));
  const std::string e = ErrorOfMcapReader(path);
  EXPECT_NE(e.find("field 'uncompressed_size': a chunk of 1125899906842624 bytes, more than"), std::string::npos) << e;
}

TEST(McapReader, CorruptedChunkCrcIsRefused) {
  const std::string records = WrenchRecords();
  const std::string path = TmpPath("crc.mcap");
  WriteFile(path, McapFile(ChunkRecord(records, "", records.size(), 0x12345678u)));
  EXPECT_NE(ErrorOfMcapReader(path).find("field 'uncompressed_crc'"), std::string::npos) << ErrorOfMcapReader(path);
}

TEST(McapReader, LengthsBeyondWhatRemainsAreRefusedNamingTheRecord) {
  const std::string records = WrenchRecords();
  // A message record inside a chunk whose length runs past the chunk.
  const std::string path = TmpPath("len.mcap");
  std::string inner = records;
  const std::size_t last = inner.size() - (1 + 8 + 22 + WrenchCdr(5, 2000000, kW).size());
  inner.replace(last + 1, 8, U64(1000));
  WriteFile(path, McapFile(ChunkRecord(inner, "", inner.size())));
  std::string e = ErrorOfMcapReader(path);
  EXPECT_NE(e.find("Chunk at byte "), std::string::npos) << e;
  EXPECT_NE(e.find("of its records (Message): field 'length': record length 1000 runs past the end of the chunk"),
            std::string::npos)
      << e;
  // A top-level record whose length runs past the data section.
  std::string file = McapFile(records);
  file.replace(8 + 1 + 8 + Str("ros2").size() + Str("heft test").size() + 1, 8, U64(1u << 30));
  WriteFile(path, file);
  e = ErrorOfMcapReader(path);
  EXPECT_NE(e.find(path + ": byte 38 (Schema): field 'length': record length 1073741824 runs past the end"),
            std::string::npos)
      << e;
  // A string length past its record.
  std::string schema = SchemaRecord(1, "x");
  schema.replace(1 + 8 + 2, 4, U32(999));
  WriteFile(path, McapFile(schema));
  e = ErrorOfMcapReader(path);
  EXPECT_NE(e.find("(Schema): field 'name': needs 999 byte(s)"), std::string::npos) << e;
}

TEST(McapReader, TruncatedAndForeignFilesAreRefused) {
  const std::string file = McapFile(ChunkRecord(Zstd(WrenchRecords()), "zstd", WrenchRecords().size()));
  const std::string path = TmpPath("cut.mcap");
  WriteFile(path, file.substr(0, file.size() - 20));
  EXPECT_NE(ErrorOfMcapReader(path).find("cut short"), std::string::npos) << ErrorOfMcapReader(path);
  WriteFile(path, "t,fx,fy\n1,2,3\n");
  EXPECT_FALSE(HasMcapMagic(path));
  EXPECT_NE(ErrorOfMcapReader(path).find("not an MCAP file: it starts with 74 2C 66 78"), std::string::npos)
      << ErrorOfMcapReader(path);
  WriteFile(path, McapFile(MessageRecord(7, 0, 1, "")));
  EXPECT_NE(ErrorOfMcapReader(path).find(
                "field 'channel_id': message on channel 7, which no Channel record before it defines"),
            std::string::npos)
      << ErrorOfMcapReader(path);
}

TEST(CdrDecoding, LittleAndBigEndianAgreeAndAlignmentIsFromThePayload) {
  WrenchStampedMessage le, be;
  DecodeWrenchStamped(WrenchCdr(7, 42, kW, true), le);
  DecodeWrenchStamped(WrenchCdr(7, 42, kW, false), be);
  EXPECT_EQ(le.header.sec, 7);
  EXPECT_EQ(be.header.nanosec, 42u);
  EXPECT_EQ(le.header.frame_id, "ft");
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(le.wrench[i], kW[i]);
    EXPECT_EQ(be.wrench[i], kW[i]);
  }
  // sec, nanosec (8 bytes), frame "ft" (4 + 3 = 7): 15 bytes, padded to 16, then the doubles.
  EXPECT_EQ(WrenchCdr(7, 42, kW).size(), 4u + 16u + 48u);
}

TEST(CdrDecoding, MalformedMessagesNameTheField) {
  const auto error = [](const std::string& bytes, auto decode) -> std::string {
    try {
      decode(bytes);
    } catch (const CdrError& e) {
      return e.what();
    }
    return "no error";
  };
  const auto wrench = [](const std::string& b) {
    WrenchStampedMessage m;
    DecodeWrenchStamped(b, m);
  };
  const auto joints = [](const std::string& b) {
    JointStateMessage m;
    DecodeJointState(b, m);
  };
  const std::string full = WrenchCdr(1, 2, kW);
  EXPECT_NE(error(full.substr(0, full.size() - 3), wrench).find("field 'wrench.torque.z': needs 8 byte(s)"),
            std::string::npos);
  EXPECT_NE(error("\x00\x01", wrench).find("field 'encapsulation'"), std::string::npos);
  EXPECT_NE(error(std::string("\x00\x03\x00\x00", 4) + full.substr(4), wrench).find("not plain CDR"), std::string::npos);
  EXPECT_NE(error(Cdr().Header(1, 1000000000).bytes(), wrench).find("field 'header.stamp.nanosec': 1000000000"),
            std::string::npos);
  // A sequence count far beyond the bytes left: refused before anything is allocated.
  Cdr huge;
  huge.Header(1, 0, "").U32(0xFFFFFFF0u);
  EXPECT_NE(error(huge.bytes(), joints).find("field 'name': a sequence of 4294967280 element(s)"), std::string::npos);
  EXPECT_NE(error(JointStateCdr(1, 0, {"a", "b"}, {1.0}, {}), joints).find("field 'position': 1 value(s) for 2 name(s)"),
            std::string::npos);
  Cdr no_nul;
  no_nul.Header(1, 0, "").U32(1).U32(2);
  EXPECT_NE(error(no_nul.bytes() + "ab", joints).find("field 'name[0]'"), std::string::npos);
}

/// A bag: wrench on /ft and joint states on /js (names in `order`), stamped alike at 1 kHz.
std::string JointBag(const std::vector<std::string>& names, const std::vector<int>& order, int rows) {
  std::string r = SchemaRecord(1, std::string(kWrenchStampedType)) + SchemaRecord(2, std::string(kJointStateType)) +
                  ChannelRecord(1, 1, "/ft") + ChannelRecord(2, 2, "/js");
  for (int k = 0; k < rows; ++k) {
    const std::uint32_t ns = static_cast<std::uint32_t>(k) * 1000000u;
    double w[6] = {double(k), 1, 2, 3, 4, 5};
    r += MessageRecord(1, k, 100000000000ull + ns, WrenchCdr(100, ns, w));
    std::vector<std::string> n;
    std::vector<double> q, dq;
    for (int j : order) {
      n.push_back(names[static_cast<std::size_t>(j)]);
      q.push_back(10.0 * (j + 1) + k);  // joint j's q: 10 (j + 1) + k
      dq.push_back(j + 1);
    }
    r += MessageRecord(2, k, 100000000000ull + ns, JointStateCdr(100, ns, n, q, dq));
  }
  return McapFile(ChunkRecord(Zstd(r), "zstd", r.size()));
}

TEST(BagLog, JointsAreMappedByNameWhateverTheirOrder) {
  const std::vector<std::string> names = {"j1", "j2", "j3"};
  const std::string path = TmpPath("joints.mcap");
  WriteFile(path, JointBag({"j1", "j2", "j3", "finger"}, {3, 2, 0, 1}, 20));
  BagReadOptions o;
  o.topics.wrench = "/ft";
  o.topics.joints = "/js";
  o.joint_names = names;
  // A name the robot does not have is an error unless it is to be ignored.
  try {
    ReadBagStreams(path, o, [](const LogSample&) {});
    ADD_FAILURE() << "the joint 'finger' the robot does not have was accepted";
  } catch (const McapError& e) {
    EXPECT_NE(std::string(e.what()).find("field 'name': 'finger' are not joints of the robot; the robot's joints: 'j1', "
                                         "'j2', 'j3'; the message's: 'finger', 'j3', 'j1', 'j2'"),
              std::string::npos)
        << e.what();
  }
  o.ignore_joints = {"finger"};
  int n = 0;
  const BagReadReport r = ReadBagStreams(path, o, [&](const LogSample& s) {
    EXPECT_EQ(s.wrench[0], double(n));
    EXPECT_DOUBLE_EQ(s.t, n * 1e-3);
    ASSERT_EQ(s.q.size(), 3);
    for (int j = 0; j < 3; ++j) {
      EXPECT_EQ(s.q[j], 10.0 * (j + 1) + n);
      EXPECT_EQ(s.dq[j], j + 1.0);
    }
    ++n;
  });
  EXPECT_EQ(n, 20);
  EXPECT_TRUE(r.has_dq);
  EXPECT_EQ(r.base_sec, 100);
  EXPECT_EQ(r.ignored_joint_names, std::vector<std::string>{"finger"});
  EXPECT_EQ(r.counters.wrenches_emitted, 20u);
}

TEST(BagLog, MissingJointOrTopicIsAnErrorListingTheNames) {
  const std::string path = TmpPath("missing.mcap");
  WriteFile(path, JointBag({"j1", "j2", "x3"}, {0, 1, 2}, 5));
  BagReadOptions o;
  o.topics.wrench = "/ft";
  o.topics.joints = "/js";
  o.joint_names = {"j1", "j2", "j3"};
  const auto error = [&] {
    try {
      ReadBagStreams(path, o, [](const LogSample&) {});
    } catch (const McapError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  std::string e = error();
  EXPECT_NE(e.find("topic '/js' (sensor_msgs/msg/JointState): field 'name': the robot's joint(s) 'j3' are not in the "
                   "message; the robot's joints: 'j1', 'j2', 'j3'; the message's: 'j1', 'j2', 'x3'"),
            std::string::npos)
      << e;
  o.topics.joints = "/joint_states";
  e = error();
  EXPECT_NE(e.find("no topic '/joint_states' (--joint-topic); the bag has '/ft' (geometry_msgs/msg/WrenchStamped), "
                   "'/js' (sensor_msgs/msg/JointState)"),
            std::string::npos)
      << e;
  o.topics.joints = "/ft";
  e = error();
  EXPECT_NE(e.find("topic '/ft' carries geometry_msgs/msg/WrenchStamped, --joint-topic needs sensor_msgs/msg/JointState"),
            std::string::npos)
      << e;
}

TEST(Rosbag1Reader, ReadsAChunkOfRos1MessagesAndRefusesAWrongDeclaredSize) {
  const std::string records = Ros1Connection(0, "/ft", "geometry_msgs/WrenchStamped") +
                              Ros1Message(0, 9, 500, Ros1Wrench(9, 500, kW)) + Ros1Message(0, 9, 600, Ros1Wrench(9, 600, kW));
  const std::string index = Ros1Connection(0, "/ft", "geometry_msgs/WrenchStamped");
  const std::string path = TmpPath("ros1.bag");
  WriteFile(path, Ros1Bag(records, index));
  ASSERT_TRUE(HasRosbag1Magic(path));
  EXPECT_FALSE(HasMcapMagic(path));
  Rosbag1Reader reader(path);
  ASSERT_EQ(reader.Channels().size(), 1u);
  EXPECT_EQ(reader.Channels()[0].schema_name, "geometry_msgs/WrenchStamped");
  McapMessage m;
  int n = 0;
  while (reader.Next(m)) {
    WrenchStampedMessage w;
    DecodeWrenchStamped(m.data, w, RosEncoding::kRos1);
    EXPECT_EQ(w.header.sec, 9);
    EXPECT_EQ(w.header.nanosec, n == 0 ? 500u : 600u);
    EXPECT_EQ(w.header.frame_id, "ft");
    EXPECT_EQ(m.log_time, 9000000000ull + (n == 0 ? 500u : 600u));
    for (int i = 0; i < 6; ++i) EXPECT_EQ(w.wrench[i], kW[i]);
    ++n;
  }
  EXPECT_EQ(n, 2);
  WriteFile(path, Ros1Bag(records, index, true, static_cast<long long>(records.size()) + 5));
  try {
    Rosbag1Reader bad(path);
    while (bad.Next(m)) {
    }
    ADD_FAILURE() << "a chunk declaring 5 bytes more than it holds was read";
  } catch (const McapError& e) {
    EXPECT_NE(std::string(e.what()).find("(chunk): field 'size': an uncompressed chunk of"), std::string::npos) << e.what();
  }
}

TEST(Rosbag1Reader, BagNeverClosedIsRefusedNamingReindex) {
  const std::string path = TmpPath("ros1_open.bag");
  WriteFile(path, Ros1Bag(Ros1Connection(0, "/ft", "geometry_msgs/WrenchStamped"), "", false));
  try {
    Rosbag1Reader reader(path);
    ADD_FAILURE() << "an unclosed bag was opened";
  } catch (const McapError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": byte 13 (bag header): field 'index_pos': 0: the bag was never closed"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("rosbag reindex"), std::string::npos);
  }
}

}  // namespace
}  // namespace heft
