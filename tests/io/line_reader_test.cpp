/// @file
/// Hostile bytes in text inputs (docs/hardening.md): the bounded line reader, UTF-8, a last line
/// without its newline, a wild timestamp, a log from a pipe, and the size and depth limits of the
/// robot files. Each test is one of the items of the second hardening round.

#include "heft/io/line_reader.hpp"

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "heft/io/csv_log.hpp"
#include "heft/model/rigid_payload.hpp"
#include "heft/sim/synthetic_log.hpp"
#include "heft/pipeline/log_estimation.hpp"
#include "heft/io/csv_columns.hpp"
#include "heft/robot/robot_loader.hpp"
#include "heft/sim/payload_source.hpp"
#include "heft/sim/trajectory.hpp"
#include "support/test_tmp.hpp"

using heft::LineReader;
using heft::LineTooLongError;
using heft::LogFormatError;
using heft::LogReader;
using heft::LogReaderOptions;
using heft::LogSample;
using heft::TextLine;

namespace {

/// A file of this test's own (tests/support/test_tmp.hpp).
using ::heft::test::TestTmpPath;

std::string WriteText(const std::string& content, const std::string& name = "log.csv") {
  const std::string path = TestTmpPath(name);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << content;
  return path;
}

constexpr const char* kLogHeader = "t,fx,fy,fz,tx,ty,tz,sx,sy,sz,wx,wy,wz\n";

std::string LogRow(double t, int k = 1) {
  char buf[256];
  std::snprintf(buf, sizeof buf, "%.17g,%d,2,3,4,5,6,7,8,9,10,11,12\n", t, k);
  return buf;
}

std::vector<LogSample> ReadEverySample(LogReader& reader) {
  std::vector<LogSample> samples;
  LogSample s;
  while (reader.Next(s)) samples.push_back(s);
  return samples;
}

/// Peak resident set size of this process so far (KiB).
long PeakRssKib() {
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

}  // namespace

// --- the bounded line reader ----------------------------------------------------------------------------------------

TEST(LineReader, LinesNumbersAndTheUnterminatedLast) {
  const std::string path = WriteText("a\r\n\nbb\nccc");
  LineReader in(path);
  TextLine l;
  ASSERT_TRUE(in.Next(l));
  EXPECT_EQ(l.text, "a");
  EXPECT_EQ(l.number, 1u);
  EXPECT_TRUE(l.terminated);
  ASSERT_TRUE(in.Next(l));
  EXPECT_EQ(l.text, "");
  ASSERT_TRUE(in.Next(l));
  EXPECT_EQ(l.text, "bb");
  ASSERT_TRUE(in.Next(l));
  EXPECT_EQ(l.text, "ccc");
  EXPECT_EQ(l.number, 4u);
  EXPECT_FALSE(l.terminated);
  EXPECT_FALSE(in.Next(l));
  EXPECT_EQ(in.bytes_consumed(), 10u);
}

// /dev/zero is one endless line: refused at the limit, naming the file and line, in bounded memory,
// and again on every later call.
TEST(LineReader, DevZeroFailsAtTheLimitInBoundedMemory) {
  const long before = PeakRssKib();
  const auto start = std::chrono::steady_clock::now();
  LineReader in("/dev/zero");
  TextLine l;
  try {
    in.Next(l);
    FAIL() << "no error";
  } catch (const LineTooLongError& e) {
    EXPECT_EQ(e.file(), "/dev/zero");
    EXPECT_EQ(e.line(), 1u);
    EXPECT_NE(std::string(e.what()).find("/dev/zero:1: line longer than 1048576 bytes"), std::string::npos) << e.what();
  }
  EXPECT_THROW(in.Next(l), LineTooLongError);
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(2));
  EXPECT_LT(PeakRssKib() - before, 16 * 1024);  // two buffers of a MiB, not the input
}

TEST(LineReader, LimitIsOverridableAndNamesTheLine) {
  const std::string path = WriteText("short\n" + std::string(5000, 'x') + "\nnext\n");
  heft::LineReaderOptions o;
  o.max_line_bytes = 4096;
  LineReader in(path, o);
  TextLine l;
  ASSERT_TRUE(in.Next(l));
  try {
    in.Next(l);
    FAIL() << "no error";
  } catch (const LineTooLongError& e) {
    EXPECT_EQ(e.line(), 2u);
    EXPECT_EQ(std::string(e.what()).rfind(path + ":2: line longer than 4096 bytes", 0), 0u) << e.what();
  }
  o.max_line_bytes = 5000;
  LineReader wide(path, o);
  ASSERT_TRUE(wide.Next(l));
  ASSERT_TRUE(wide.Next(l));
  EXPECT_EQ(l.text.size(), 5000u);
}

// A 2 GB file of one line (sparse: no disk used): refused at the first MiB.
TEST(LineReader, TwoGigabyteOneLineFileFailsFast) {
  const std::string path = TestTmpPath("sparse.csv");
  {
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::ftruncate(fd, off_t{2} << 30), 0);
    ::close(fd);
  }
  const auto start = std::chrono::steady_clock::now();
  EXPECT_THROW(LogReader reader(path), LineTooLongError);
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(2));
  std::filesystem::remove(path);
}

TEST(Utf8, ValidatorFollowsRfc3629) {
  EXPECT_TRUE(heft::IsValidUtf8("plain ascii, 1.5e3"));
  EXPECT_TRUE(heft::IsValidUtf8("N\xC2\xB7m \xE2\x82\xAC \xF0\x9F\x98\x80"));  // N·m € 😀
  EXPECT_FALSE(heft::IsValidUtf8("\xFF"));
  EXPECT_FALSE(heft::IsValidUtf8("\xC0\xAF"));          // overlong '/'
  EXPECT_FALSE(heft::IsValidUtf8("\xED\xA0\x80"));      // a surrogate
  EXPECT_FALSE(heft::IsValidUtf8("\xF4\x90\x80\x80"));  // beyond U+10FFFF
  EXPECT_FALSE(heft::IsValidUtf8("abc\xE2\x82"));       // cut short
  EXPECT_EQ(heft::FirstInvalidUtf8("0123456789\x80"), 10u);
  EXPECT_EQ(heft::PrintableText("a\xFF" "b\x01"), "a\\xFFb\\x01");
  EXPECT_TRUE(heft::IsValidUtf8(heft::PrintableText("\xF0\x9F\x98")));
}

// --- the sensor-frame log reader ------------------------------------------------------------------------------------

// One 0xFF byte: that row is bad, counted like any other, and its message is UTF-8 (it goes into the
// result JSON's row errors).
TEST(HostileLog, NonUtf8RowIsABadRowWithAPrintableMessage) {
  const std::string path = WriteText(std::string(kLogHeader) + LogRow(0.1) +
                                     "0.2,1,2,\xFF"
                                     "3,4,5,6,7,8,9,10,11,12\n" +
                                     LogRow(0.3));
  LogReader reader(path);
  EXPECT_EQ(ReadEverySample(reader).size(), 2u);
  EXPECT_EQ(reader.rows_skipped(), 1u);
  ASSERT_EQ(reader.errors().size(), 1u);
  const heft::RowError& e = reader.errors()[0];
  EXPECT_EQ(e.line, 3u);
  EXPECT_EQ(e.column, 4u);
  EXPECT_EQ(e.field, "fz");
  EXPECT_EQ(e.message, path + ":3:4: column 'fz': bytes that are not UTF-8 text '\\xFF3' (a binary or corrupted row)");
  EXPECT_TRUE(heft::IsValidUtf8(e.message));
}

TEST(HostileLog, NonUtf8HeaderIsFatalAndPrintable) {
  const std::string path = WriteText("t,fx\xFE,fy,fz,tx,ty,tz,sx,sy,sz,wx,wy,wz\n" + LogRow(0.1));
  try {
    LogReader reader(path);
    FAIL() << "no error";
  } catch (const LogFormatError& e) {
    EXPECT_EQ(e.line(), 1u);
    EXPECT_NE(std::string(e.what()).find("the header is not UTF-8 text"), std::string::npos) << e.what();
    EXPECT_TRUE(heft::IsValidUtf8(e.what()));
  }
}

// A row cut mid-number (no final newline) parses as a valid, wrong number: it is not used.
TEST(HostileLog, LastRowWithoutNewlineIsNotUsed) {
  const std::string path =
      WriteText(std::string(kLogHeader) + LogRow(0.1) + LogRow(0.2) + "0.3,1,2,3,4,5,6,7,8,9,10,11,1");
  LogReader reader(path);
  const auto samples = ReadEverySample(reader);
  ASSERT_EQ(samples.size(), 2u);
  EXPECT_EQ(samples.back().t, 0.2);
  EXPECT_EQ(reader.rows_skipped(), 1u);
  ASSERT_EQ(reader.errors().size(), 1u);
  EXPECT_EQ(reader.errors()[0].line, 4u);
  EXPECT_NE(reader.errors()[0].message.find(path + ":4: the last line does not end in a newline"), std::string::npos)
      << reader.errors()[0].message;
  // With its newline the same row is used.
  LogReader whole(
      WriteText(std::string(kLogHeader) + LogRow(0.1) + LogRow(0.2) + "0.3,1,2,3,4,5,6,7,8,9,10,11,1\n", "whole.csv"));
  EXPECT_EQ(ReadEverySample(whole).size(), 3u);
}

// One t = 1e300 among 20 001 rows at 1 kHz: that row is dropped, counted and named; the 15 000 rows
// after it are read.
TEST(HostileLog, OneWildTimestampDropsOnlyThatRow) {
  std::string text = kLogHeader;
  for (int i = 0; i <= 20000; ++i) text += LogRow(i == 5000 ? 1e300 : 0.001 * i, i);
  const std::string path = WriteText(text);
  LogReader reader(path);
  const auto samples = ReadEverySample(reader);
  EXPECT_EQ(samples.size(), 20000u);
  EXPECT_EQ(reader.rows_skipped(), 1u);
  EXPECT_EQ(reader.time_outliers(), 1u);
  ASSERT_EQ(reader.errors().size(), 1u);
  EXPECT_EQ(reader.errors()[0].line, 5002u);
  EXPECT_EQ(reader.errors()[0].message,
            path + ":5002:1: column 't': time 1e+300 is out of line with its neighbours (previous 4.999, next 5.001 "
                   "on line 5003): a wild timestamp, the row is dropped");
  for (std::size_t i = 1; i < samples.size(); ++i) ASSERT_GT(samples[i].t, samples[i - 1].t);
  EXPECT_EQ(samples.back().t, 20.0);
  EXPECT_EQ(samples[5000].wrench[0], 5001.0);  // the row after the wild one, with its own data
}

// A real gap (a pause in recording) is held only until the next row shows it is in order: no row lost.
TEST(HostileLog, GapInTimeIsNotAWildTimestamp) {
  std::string text = kLogHeader;
  for (int i = 0; i < 10; ++i) text += LogRow(0.001 * i, i);
  for (int i = 0; i < 10; ++i) text += LogRow(100.0 + 0.001 * i, 100 + i);
  text += LogRow(100.0095, 200);
  LogReader reader(WriteText(text));
  EXPECT_EQ(ReadEverySample(reader).size(), 21u);
  EXPECT_EQ(reader.rows_skipped(), 0u);
  EXPECT_EQ(reader.time_outliers(), 0u);
}

TEST(HostileLog, WildFirstTimestampIsDropped) {
  std::string text = std::string(kLogHeader) + LogRow(1e300, 0);
  for (int i = 1; i < 100; ++i) text += LogRow(0.001 * i, i);
  LogReader reader(WriteText(text));
  EXPECT_EQ(ReadEverySample(reader).size(), 99u);
  EXPECT_EQ(reader.time_outliers(), 1u);
}

// Strict mode holds nothing back: the row after the wild one throws, naming the wild time.
TEST(HostileLog, StrictModeThrowsAfterTheWildTimestamp) {
  std::string text = kLogHeader;
  for (int i = 0; i < 20; ++i) text += LogRow(i == 10 ? 1e300 : 0.001 * i, i);
  LogReaderOptions o;
  o.strict = true;
  LogReader reader(WriteText(text), o);
  try {
    ReadEverySample(reader);
    FAIL() << "no error";
  } catch (const LogFormatError& e) {
    EXPECT_EQ(e.line(), 13u);
    EXPECT_NE(std::string(e.what()).find("not after the previous time 1e+300"), std::string::npos) << e.what();
  }
}

// --- logs that cannot be read twice ---------------------------------------------------------------------------------

// heft estimate's default automatic cutoff reads the log more than once: from a FIFO the result is
// the regular file's, bit for bit.
TEST(HostileLog, FifoGivesTheFileResult) {
  heft::SyntheticLogOptions so;
  so.duration_s = 6.0;
  so.rate_hz = 500.0;
  so.noise_seed = 3;
  const std::string file = TestTmpPath("log.csv");
  heft::WriteSyntheticLog(file, heft::MountedPayload(heft::FindWorkshopTool("hammer")), so);
  heft::LogEstimationOptions o;
  o.auto_cutoff_by_default = true;
  const heft::EstimationResult expected = heft::EstimateFromLog(file, o);
  ASSERT_TRUE(expected.auto_cutoff.has_value());

  const std::string fifo = TestTmpPath("log.fifo");
  std::filesystem::remove(fifo);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  std::thread feeder([&] {
    std::ifstream in(file, std::ios::binary);
    std::ofstream out(fifo, std::ios::binary);
    out << in.rdbuf();
  });
  const heft::EstimationResult got = heft::EstimateFromLog(fifo, o);
  feeder.join();
  EXPECT_EQ(got.phi.vector(), expected.phi.vector());
  EXPECT_EQ(got.samples_used, expected.samples_used);
  ASSERT_TRUE(got.auto_cutoff.has_value());
  EXPECT_EQ(got.auto_cutoff->cutoff_hz, expected.auto_cutoff->cutoff_hz);
  std::filesystem::remove(fifo);
}

// --- the other text readers -----------------------------------------------------------------------------------------

TEST(HostileText, JoinReadersRefuseNonUtf8TruncatedAndEndlessInput) {
  const std::string bad = WriteText("t,fx,fy,fz,tx,ty,tz\n0.1,1,2,3,4,5,6\n0.2,1,\xFF,3,4,5,6\n", "w_bad.csv");
  heft::WrenchCsvReader w(bad);
  double t = 0;
  heft::Vec6 f;
  ASSERT_TRUE(w.Next(t, f));
  try {
    w.Next(t, f);
    FAIL() << "no error";
  } catch (const LogFormatError& e) {
    EXPECT_EQ(e.line(), 3u);
    EXPECT_NE(std::string(e.what()).find("not UTF-8"), std::string::npos) << e.what();
    EXPECT_TRUE(heft::IsValidUtf8(e.what()));
  }
  const std::string cut = WriteText("t,fx,fy,fz,tx,ty,tz\n0.1,1,2,3,4,5,6\n0.2,1,2,3,4,5,6", "w_cut.csv");
  heft::WrenchCsvReader c(cut);
  ASSERT_TRUE(c.Next(t, f));
  try {
    c.Next(t, f);
    FAIL() << "no error";
  } catch (const LogFormatError& e) {
    EXPECT_NE(std::string(e.what()).find(cut + ":3: the last line does not end in a newline"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(heft::JointCsvReader j("/dev/zero"), LineTooLongError);
}

TEST(HostileText, TrajectoryFileRefusesEndlessAndTruncatedInput) {
  EXPECT_THROW(heft::FileTrajectory t("/dev/zero"), LineTooLongError);
  const std::string cut = WriteText("t,q1\n0,0\n1,0.5\n2,0.7", "traj.csv");
  try {
    heft::FileTrajectory t(cut);
    FAIL() << "no error";
  } catch (const LogFormatError& e) {
    EXPECT_NE(std::string(e.what()).find(":4: the last line does not end in a newline"), std::string::npos) << e.what();
  }
}

// --- robot files ----------------------------------------------------------------------------------------------------

TEST(HostileRobot, DeeplyNestedUrdfIsRefusedBeforeParsing) {
  std::string xml = "<robot name=\"r\">";
  for (int i = 0; i < 50000; ++i) xml += "<a>";
  for (int i = 0; i < 50000; ++i) xml += "</a>";
  xml += "</robot>\n";
  const std::string path = WriteText(xml, "deep.urdf");
  try {
    heft::LoadRobotUrdf(path);
    FAIL() << "no error";
  } catch (const heft::RobotModelError& e) {
    EXPECT_NE(std::string(e.what()).find("nested more than 100 deep"), std::string::npos) << e.what();
  }
}

namespace {

std::string UrdfWithMass(const std::string& mass, const std::string& where) {
  const std::string inertial = "<inertial><mass value=\"" + mass +
                               "\"/><inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/>"
                               "</inertial>";
  return "<robot name=\"m\">\n<link name=\"base\"/>\n<link name=\"arm\">" + std::string(where == "arm" ? inertial : "") +
         "</link>\n<link name=\"tool\">" + (where == "tool" ? inertial : "") +
         "</link>\n"
         "<joint name=\"j1\" type=\"revolute\"><parent link=\"base\"/><child link=\"arm\"/><axis xyz=\"0 0 1\"/>"
         "<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\n"
         "<joint name=\"j2\" type=\"fixed\"><parent link=\"arm\"/><child link=\"tool\"/></joint>\n</robot>\n";
}

}  // namespace

TEST(HostileRobot, NonFiniteUrdfMassIsRefused) {
  for (const std::string mass : {"nan", "1e999", "inf"}) {
    for (const std::string where : {"arm", "tool"}) {
      const std::string path = WriteText(UrdfWithMass(mass, where), "mass.urdf");
      try {
        const heft::RobotModel m = heft::LoadRobotUrdf(path);
        ADD_FAILURE() << "mass " << mass << " on " << where << " accepted: " << m.links[0].mass;
      } catch (const heft::RobotModelError& e) {
        // urdfdom's own complaint ("mass [nan] is not a float ... Link [arm]"), or heft's when
        // urdfdom reads the value ("link 'tool': <mass value> is not a finite number").
        const std::string what = e.what();
        EXPECT_TRUE(what.find("Link [" + where + "]") != std::string::npos ||
                    what.find("link '" + where + "'") != std::string::npos)
            << what;
        EXPECT_TRUE(what.find("not a float") != std::string::npos || what.find("not a finite number") != std::string::npos)
            << what;
      }
    }
  }
  EXPECT_NO_THROW(heft::LoadRobotUrdf(WriteText(UrdfWithMass("0.5", "tool"), "ok.urdf")));
}

TEST(HostileRobot, HugeYamlIsRefusedBeforeParsing) {
  const std::string path = TestTmpPath("huge.yaml");
  {
    std::ofstream out(path);
    out << "name: big\ndh: standard\nlinks:\n";
    for (int i = 0; i < 300000; ++i) out << "  - {a: 0.1, alpha: 0, d: 0.1, mass: 1}\n";
  }
  const long before = PeakRssKib();
  const auto start = std::chrono::steady_clock::now();
  try {
    heft::LoadRobotYaml(path);
    FAIL() << "no error";
  } catch (const heft::RobotModelError& e) {
    EXPECT_NE(std::string(e.what()).find("larger than 1048576 bytes"), std::string::npos) << e.what();
  }
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(2));
  EXPECT_LT(PeakRssKib() - before, 16 * 1024);
  EXPECT_THROW(heft::LoadRobotYaml("/dev/zero"), heft::RobotModelError);
  EXPECT_THROW(heft::LoadRobotUrdf("/dev/zero"), heft::RobotModelError);
}
