/// @file
/// Tests of the CSV log reader and writer: exact round trips, header handling, and every kind of bad
/// row with its exact message and location.

#include "heft/io/csv_log.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <numbers>
#include <string>
#include <system_error>
#include <vector>

#include "support/test_tmp.hpp"

using heft::LogFormatError;
using heft::LogReader;
using heft::LogReaderOptions;
using heft::LogSample;
using heft::LogWriter;
using heft::LogWriterOptions;
using heft::MotionColumns;
using heft::RowError;
using heft::Vec3;
using heft::Vec6;

namespace {

/// A file of this test's own (tests/support/test_tmp.hpp).
std::string TmpPath(const std::string& name = "log.csv") {
  return heft::test::TestTmpPath(name);
}

std::string WriteFileCsvLog(const std::string& content, const std::string& name = "log.csv") {
  const std::string path = TmpPath(name);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << content;
  out.close();
  EXPECT_TRUE(out.good()) << path;
  return path;
}

std::string ReadFileText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::vector<LogSample> ReadAllCsvLog(LogReader& reader) {
  std::vector<LogSample> samples;
  LogSample s;
  while (reader.Next(s)) samples.push_back(s);
  return samples;
}

/// The smallest complete header (13 columns) and a row for it whose values are derived from `k`.
constexpr const char* kHeader = "t,fx,fy,fz,tx,ty,tz,sx,sy,sz,wx,wy,wz\n";
constexpr std::size_t kHeaderColumns = 13;

std::string Row(double t, int k) {
  std::string row = std::to_string(t);
  for (int i = 1; i <= 12; ++i) row += "," + std::to_string(k * 100 + i);
  return row + "\n";
}

/// What Row(t, k) reads as.
void ExpectRow(const LogSample& s, double t, int k) {
  EXPECT_EQ(s.t, t);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(s.wrench[i], k * 100 + 1 + i) << i;
  for (int i = 0; i < 3; ++i) EXPECT_EQ(s.specific_force_S[i], k * 100 + 7 + i) << i;
  for (int i = 0; i < 3; ++i) EXPECT_EQ(s.w_WS_S[i], k * 100 + 10 + i) << i;
  EXPECT_EQ(s.alpha_WS_S, Vec3::Zero());
}

/// Values that are hard to round-trip: non-terminating binary fractions, extremes, signed zero.
double Tricky(int row, int column) {
  static const double kValues[] = {
      1.0 / 3.0, -2.0 / 7.0,          0.1,  1e-300, -1.7976931348623157e308, 4.9e-324,
      -0.0,      123456789.123456789, 9.81, -1e22,  2.2250738585072014e-308, std::numbers::pi};
  constexpr int kCount = sizeof kValues / sizeof kValues[0];
  return kValues[(row * 7 + column) % kCount] / (1.0 + row * 1e-3);
}

struct WrittenRow {
  double t;
  Vec6 wrench;
  Vec3 a, g, w, dw;
};

std::vector<WrittenRow> MakeRows(int n) {
  std::vector<WrittenRow> rows;
  for (int r = 0; r < n; ++r) {
    WrittenRow x;
    x.t = 0.001 * r + 1.0 / 3.0;
    for (int i = 0; i < 6; ++i) x.wrench[i] = Tricky(r, i);
    for (int i = 0; i < 3; ++i) {
      x.a[i] = Tricky(r, 6 + i) * 1e-290;  // keeps a − g finite
      x.g[i] = Tricky(r, 9 + i) * 1e-290;
      x.w[i] = Tricky(r, 12 + i);
      x.dw[i] = Tricky(r, 15 + i);
    }
    rows.push_back(x);
  }
  return rows;
}

void CheckRoundTrip(const LogWriterOptions& options, const std::string& expected_header) {
  const std::string path = TmpPath();
  const std::vector<WrittenRow> rows = MakeRows(50);
  {
    LogWriter writer(path, options);
    for (const auto& x : rows) writer.Write(x.t, x.wrench, x.a, x.g, x.w, x.dw);
    writer.Close();
  }
  const std::string text = ReadFileText(path);
  EXPECT_EQ(text.substr(0, text.find('\n') + 1), expected_header);

  LogReader reader(path);
  EXPECT_EQ(reader.motion_columns(), options.motion);
  EXPECT_EQ(reader.has_angular_acceleration(), options.angular_acceleration);
  const std::vector<LogSample> samples = ReadAllCsvLog(reader);
  ASSERT_EQ(samples.size(), rows.size());
  EXPECT_EQ(reader.rows_read(), rows.size());
  EXPECT_EQ(reader.rows_skipped(), 0u);
  EXPECT_TRUE(reader.errors().empty());
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const WrittenRow& x = rows[r];
    const LogSample& s = samples[r];
    EXPECT_EQ(s.t, x.t) << r;
    for (int i = 0; i < 6; ++i) {
      EXPECT_EQ(s.wrench[i], x.wrench[i]) << r << " " << i;
      EXPECT_EQ(std::signbit(s.wrench[i]), std::signbit(x.wrench[i])) << r << " " << i;
    }
    const Vec3 expected_sf = x.a - x.g;
    const Vec3 expected_dw = options.angular_acceleration ? x.dw : Vec3::Zero();
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(s.specific_force_S[i], expected_sf[i]) << r << " " << i;
      EXPECT_EQ(s.w_WS_S[i], x.w[i]) << r << " " << i;
      EXPECT_EQ(s.alpha_WS_S[i], expected_dw[i]) << r << " " << i;
    }
  }
}

/// Asserts that constructing a reader on `path` throws LogFormatError whose message is `message`,
/// followed, for a missing column, by "; the file's columns are: …" (column_map.hpp's list).
void ExpectHeaderError(const std::string& path, const std::string& message, std::size_t line, std::size_t column,
                       const std::string& field) {
  try {
    LogReader reader(path);
    ADD_FAILURE() << "no exception for " << path;
  } catch (const LogFormatError& e) {
    const std::string what = e.what();
    if (message.find("missing column") != std::string::npos) {
      EXPECT_EQ(what.substr(0, message.size()), message) << what;
      EXPECT_EQ(what.substr(message.size(), 26), "; the file's columns are: ") << what;
    } else {
      EXPECT_EQ(what, message);
    }
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.line(), line);
    EXPECT_EQ(e.column(), column);
    EXPECT_EQ(e.field(), field);
  }
}

/// The reason a last line without its newline is not used.
const std::string kCutLastLine =
    ": the last line does not end in a newline: a row cut off (a crash, a full disk, an interrupted copy) can end in "
    "a cut-short number that still parses, so it is not used; if the row is complete, end the file with a newline";

void ExpectError(const RowError& error, const std::string& message, std::size_t line, std::size_t column,
                 const std::string& field) {
  EXPECT_EQ(error.message, message);
  EXPECT_EQ(error.line, line);
  EXPECT_EQ(error.column, column);
  EXPECT_EQ(error.field, field);
}

}  // namespace

// --- Round trips --------------------------------------------------------------------------------------------------

TEST(CsvLogRoundTrip, AccelerationAndGravityWithAngularAcceleration) {
  CheckRoundTrip({MotionColumns::kAccelerationAndGravity, true},
                 "t,fx,fy,fz,tx,ty,tz,ax,ay,az,gx,gy,gz,wx,wy,wz,dwx,dwy,dwz\n");
}

TEST(CsvLogRoundTrip, AccelerationAndGravityWithoutAngularAcceleration) {
  CheckRoundTrip({MotionColumns::kAccelerationAndGravity, false}, "t,fx,fy,fz,tx,ty,tz,ax,ay,az,gx,gy,gz,wx,wy,wz\n");
}

TEST(CsvLogRoundTrip, SpecificForceWithAngularAcceleration) {
  CheckRoundTrip({MotionColumns::kSpecificForce, true}, "t,fx,fy,fz,tx,ty,tz,sx,sy,sz,wx,wy,wz,dwx,dwy,dwz\n");
}

TEST(CsvLogRoundTrip, SpecificForceWithoutAngularAcceleration) {
  CheckRoundTrip({MotionColumns::kSpecificForce, false}, "t,fx,fy,fz,tx,ty,tz,sx,sy,sz,wx,wy,wz\n");
}

TEST(CsvLogRoundTrip, ManyRowsAcrossReadChunks) {
  // About 9 MB: many 1 MiB chunk boundaries fall inside rows.
  const std::string path = TmpPath();
  const std::vector<WrittenRow> rows = MakeRows(20000);
  {
    LogWriter writer(path);
    for (const auto& x : rows) writer.Write(x.t, x.wrench, x.a, x.g, x.w, x.dw);
    writer.Close();
  }
  LogReader reader(path);
  LogSample s;
  std::size_t n = 0;
  while (reader.Next(s)) {
    ASSERT_LT(n, rows.size());
    ASSERT_EQ(s.t, rows[n].t) << n;
    ASSERT_EQ(s.wrench, rows[n].wrench) << n;
    ASSERT_EQ(s.specific_force_S, Vec3(rows[n].a - rows[n].g)) << n;
    ASSERT_EQ(s.w_WS_S, rows[n].w) << n;
    ASSERT_EQ(s.alpha_WS_S, rows[n].dw) << n;
    ++n;
  }
  EXPECT_EQ(n, rows.size());
  EXPECT_EQ(reader.rows_read(), rows.size());
  EXPECT_EQ(reader.rows_skipped(), 0u);
}

// --- Writer -------------------------------------------------------------------------------------------------------

TEST(CsvLogWriter, WritesSeventeenSignificantDigits) {
  const std::string path = TmpPath();
  LogWriter writer(path, {MotionColumns::kSpecificForce, false});
  Vec6 wrench;
  wrench << 0.1, -2.5, 0.0, 1e-5, 1e20, 3.0;
  writer.Write(1.0 / 3.0, wrench, Vec3(1.0, 2.0, 3.0), Vec3(0.5, 0.25, 0.125), Vec3(0.0, 0.0, 1.0), Vec3::Ones());
  writer.Close();
  EXPECT_EQ(ReadFileText(path),
            "t,fx,fy,fz,tx,ty,tz,sx,sy,sz,wx,wy,wz\n"
            "0.33333333333333331,0.10000000000000001,-2.5,0,1.0000000000000001e-05,1e+20,3,0.5,1.75,2.875,0,0,1\n");
}

TEST(CsvLogWriter, CannotCreateThrows) {
  const std::string path = TmpPath("no_such_dir") + "/log.csv";
  try {
    LogWriter writer(path);
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), path + ": cannot create: No such file or directory");
  }
}

TEST(CsvLogWriter, CloseReportsWriteError) {
  if (!std::filesystem::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  LogWriter writer("/dev/full");
  writer.Write(0.0, Vec6::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3::Zero());
  try {
    writer.Close();
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "/dev/full: write error: No space left on device");
  }
}

TEST(CsvLogWriter, CloseIsIdempotentAndWriteAfterCloseThrows) {
  const std::string path = TmpPath();
  LogWriter writer(path);
  writer.Write(0.0, Vec6::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3::Zero());
  writer.Close();
  EXPECT_NO_THROW(writer.Close());
  EXPECT_THROW(writer.Write(1.0, Vec6::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3::Zero()),
               std::runtime_error);
  LogReader reader(path);
  EXPECT_EQ(ReadAllCsvLog(reader).size(), 1u);
}

TEST(CsvLogWriter, DestructorFlushesWithoutClose) {
  const std::string path = TmpPath();
  {
    LogWriter writer(path, {MotionColumns::kSpecificForce, false});
    writer.Write(2.0, Vec6::Constant(1.0), Vec3::Constant(3.0), Vec3::Constant(1.0), Vec3::Zero(), Vec3::Zero());
  }
  EXPECT_EQ(ReadFileText(path), "t,fx,fy,fz,tx,ty,tz,sx,sy,sz,wx,wy,wz\n2,1,1,1,1,1,1,2,2,2,0,0,0\n");
}

// --- Header -------------------------------------------------------------------------------------------------------

TEST(CsvLogHeader, ShuffledColumnsWithUnknownColumns) {
  const std::string path = WriteFileCsvLog(
      " wz ,note,gz,t,\tfx,fy,fz,ax,ay,az,tx,ty,tz,gx,gy,wx,wy,extra\n"
      "3,hello world,-9.5,0.25,1,2,3,0.5,0.75,-10,4,5,6,0.125,0.0625,1.5,2.5,\n"
      "6,,-9.75,0.5,-1,-2,-3,1.5,1.75,-20,-4,-5,-6,1.125,1.0625,-1.5,-2.5,x\n");
  LogReader reader(path);
  EXPECT_EQ(reader.header(), (std::vector<std::string>{"wz", "note", "gz", "t", "fx", "fy", "fz", "ax", "ay", "az",
                                                       "tx", "ty", "tz", "gx", "gy", "wx", "wy", "extra"}));
  EXPECT_EQ(reader.motion_columns(), MotionColumns::kAccelerationAndGravity);
  EXPECT_FALSE(reader.has_angular_acceleration());
  const auto samples = ReadAllCsvLog(reader);
  ASSERT_EQ(samples.size(), 2u);
  EXPECT_EQ(reader.rows_skipped(), 0u);
  EXPECT_EQ(samples[0].t, 0.25);
  EXPECT_EQ(samples[0].wrench, (Vec6() << 1, 2, 3, 4, 5, 6).finished());
  EXPECT_EQ(samples[0].specific_force_S, Vec3(0.5 - 0.125, 0.75 - 0.0625, -10 + 9.5));
  EXPECT_EQ(samples[0].w_WS_S, Vec3(1.5, 2.5, 3));
  EXPECT_EQ(samples[0].alpha_WS_S, Vec3::Zero());
  EXPECT_EQ(samples[1].t, 0.5);
  EXPECT_EQ(samples[1].wrench, (Vec6() << -1, -2, -3, -4, -5, -6).finished());
  EXPECT_EQ(samples[1].specific_force_S, Vec3(1.5 - 1.125, 1.75 - 1.0625, -20 + 9.75));
  EXPECT_EQ(samples[1].w_WS_S, Vec3(-1.5, -2.5, 6));
}

TEST(CsvLogHeader, BothMotionSetsUsesAccelerationAndGravity) {
  const std::string path = WriteFileCsvLog(
      "t,fx,fy,fz,tx,ty,tz,sx,sy,sz,ax,ay,az,gx,gy,gz,wx,wy,wz,dwz,dwy,dwx\n"
      "0,1,2,3,4,5,6,bad,bad,bad,10,20,30,1,2,3,7,8,9,0.3,0.2,0.1\n");
  LogReader reader(path);
  EXPECT_EQ(reader.motion_columns(), MotionColumns::kAccelerationAndGravity);
  EXPECT_TRUE(reader.has_angular_acceleration());
  const auto samples = ReadAllCsvLog(reader);
  ASSERT_EQ(samples.size(), 1u);
  EXPECT_EQ(samples[0].specific_force_S, Vec3(9, 18, 27));
  EXPECT_EQ(samples[0].w_WS_S, Vec3(7, 8, 9));
  EXPECT_EQ(samples[0].alpha_WS_S, Vec3(0.1, 0.2, 0.3));
}

TEST(CsvLogHeader, IncompleteAccelerationSetFallsBackToSpecificForce) {
  const std::string path =
      WriteFileCsvLog("t,fx,fy,fz,tx,ty,tz,ax,sx,sy,sz,wx,wy,wz\n0,1,2,3,4,5,6,x,7,8,9,10,11,12\n");
  LogReader reader(path);
  EXPECT_EQ(reader.motion_columns(), MotionColumns::kSpecificForce);
  const auto samples = ReadAllCsvLog(reader);
  ASSERT_EQ(samples.size(), 1u);
  EXPECT_EQ(samples[0].specific_force_S, Vec3(7, 8, 9));
}

TEST(CsvLogHeader, CrlfLineEndings) {
  const std::string path = WriteFileCsvLog(
      "# written on Windows\r\n"
      "t,fx,fy,fz,tx,ty,tz,sx,sy,sz,wx,wy,wz\r\n"
      "0.5,1,2,3,4,5,6,7,8,9,10,11,12\r\n"
      "\r\n"
      "0.75,1,2,3,4,5,6,7,8,9,10,11,13\r\n");
  LogReader reader(path);
  EXPECT_EQ(reader.header().back(), "wz");
  const auto samples = ReadAllCsvLog(reader);
  ASSERT_EQ(samples.size(), 2u);
  EXPECT_EQ(reader.rows_skipped(), 0u);
  EXPECT_EQ(samples[0].t, 0.5);
  EXPECT_EQ(samples[0].w_WS_S, Vec3(10, 11, 12));
  EXPECT_EQ(samples[1].t, 0.75);
  EXPECT_EQ(samples[1].w_WS_S, Vec3(10, 11, 13));
}

TEST(CsvLogHeader, CommentsAndBlankLinesAreSkippedButCountedInLineNumbers) {
  const std::string path = WriteFileCsvLog(std::string("# recorded by rig 3\n") +  // line 1
                                           "\n" +                                  // line 2
                                           "   # another comment\n" +              // line 3
                                           kHeader +                               // line 4
                                           Row(0.1, 1) +                           // line 5
                                           "# between rows\n" +                    // line 6
                                           " \t \n" +                              // line 7
                                           "\t#indented, with commas, 1,2,3\n" +   // line 8
                                           Row(0.2, 2) +                           // line 9
                                           "0.3,x,2,3,4,5,6,7,8,9,10,11,12\n" +    // line 10
                                           Row(0.4, 4));                           // line 11
  LogReader reader(path);
  const auto samples = ReadAllCsvLog(reader);
  ASSERT_EQ(samples.size(), 3u);
  ExpectRow(samples[0], 0.1, 1);
  ExpectRow(samples[1], 0.2, 2);
  ExpectRow(samples[2], 0.4, 4);
  EXPECT_EQ(reader.rows_read(), 3u);
  EXPECT_EQ(reader.rows_skipped(), 1u);
  ASSERT_EQ(reader.errors().size(), 1u);
  ExpectError(reader.errors()[0], path + ":10:2: column 'fx': malformed number 'x'", 10, 2, "fx");
}

TEST(CsvLogHeader, MissingColumnsMessageListsEveryMissingColumn) {
  const std::string path =
      WriteFileCsvLog("t,fx,fy,tx,ty,tz,ax,ay,az,gx,gy,gz,wx,wy\n0,1,2,3,4,5,6,7,8,9,10,11,12,13\n");
  ExpectHeaderError(path,
                    path +
                        ":1: missing column(s): fz, wz (need t, fx..tz, wx..wz and either ax..az with gx..gz or "
                        "sx..sz)",
                    1, 0, "fz");
}

TEST(CsvLogHeader, MissingMotionColumnsAreListed) {
  const std::string no_motion = WriteFileCsvLog("# c\nt,fx,fy,fz,tx,ty,tz,wx,wy,wz\n", "no_motion.csv");
  ExpectHeaderError(no_motion,
                    no_motion +
                        ":2: missing column(s): ax, ay, az, gx, gy, gz (need t, fx..tz, wx..wz and either "
                        "ax..az with gx..gz or sx..sz)",
                    2, 0, "ax");
  const std::string partial_s = WriteFileCsvLog("fx,fy,fz,tx,ty,tz,sy,wx,wy,wz\n", "partial_s.csv");
  ExpectHeaderError(partial_s,
                    partial_s +
                        ":1: missing column(s): t, sx, sz (need t, fx..tz, wx..wz and either ax..az with "
                        "gx..gz or sx..sz)",
                    1, 0, "t");
  const std::string partial_g = WriteFileCsvLog("t,fx,fy,fz,tx,ty,tz,ax,ay,az,gz,wx,wy,wz\n", "partial_g.csv");
  ExpectHeaderError(partial_g,
                    partial_g +
                        ":1: missing column(s): gx, gy (need t, fx..tz, wx..wz and either ax..az with "
                        "gx..gz or sx..sz)",
                    1, 0, "gx");
  // Both sets partial: the one closer to complete is reported, a/g on a tie.
  const std::string closer_s = WriteFileCsvLog("t,fx,fy,fz,tx,ty,tz,ax,sx,sy,wx,wy,wz\n", "closer_s.csv");
  ExpectHeaderError(closer_s,
                    closer_s +
                        ":1: missing column(s): sz (need t, fx..tz, wx..wz and either ax..az with gx..gz or "
                        "sx..sz)",
                    1, 0, "sz");
  const std::string tie = WriteFileCsvLog("t,fx,fy,fz,tx,ty,tz,ax,ay,az,gx,gy,sx,sy,wx,wy,wz\n", "tie.csv");
  ExpectHeaderError(tie,
                    tie +
                        ":1: missing column(s): gz (need t, fx..tz, wx..wz and either ax..az with gx..gz or "
                        "sx..sz)",
                    1, 0, "gz");
}

TEST(CsvLogHeader, Utf8ByteOrderMarkIsIgnored) {
  const std::string path = WriteFileCsvLog(std::string("\xEF\xBB\xBF") + kHeader + Row(0.1, 1));
  LogReader reader(path);
  EXPECT_EQ(reader.header().front(), "t");
  const auto samples = ReadAllCsvLog(reader);
  ASSERT_EQ(samples.size(), 1u);
  ExpectRow(samples[0], 0.1, 1);
}

TEST(CsvLogHeader, PartialAngularAccelerationSetIsAnError) {
  const std::string path = WriteFileCsvLog("t,fx,fy,fz,tx,ty,tz,sx,sy,sz,wx,wy,wz,dwx\n");
  ExpectHeaderError(path,
                    path +
                        ":1: missing column(s): dwy, dwz (the optional dwx..dwz must be given all three or not at "
                        "all)",
                    1, 0, "dwy");
  const std::string both = WriteFileCsvLog("t,fx,fy,fz,tx,ty,sx,sy,sz,wx,wy,wz,dwx,dwz\n", "both.csv");
  ExpectHeaderError(both,
                    both +
                        ":1: missing column(s): tz, dwy (need t, fx..tz, wx..wz and either ax..az with gx..gz or "
                        "sx..sz; the optional dwx..dwz must be given all three or not at all)",
                    1, 0, "tz");
}

TEST(CsvLogHeader, DuplicateColumnIsAnError) {
  const std::string path = WriteFileCsvLog("t,fx,fy,fz,tx,ty,tz,sx,sy,sz,wx,wy,wz, fy\n");
  ExpectHeaderError(path, path + ":1:14: duplicate column 'fy' (also column 3)", 1, 14, "fy");
}

TEST(CsvLogHeader, DuplicateUnknownColumnIsAllowed) {
  const std::string path =
      WriteFileCsvLog("note,t,fx,fy,fz,tx,ty,tz,sx,sy,sz,wx,wy,wz,note\na,0,1,2,3,4,5,6,7,8,9,10,11,12,b\n");
  LogReader reader(path);
  const auto samples = ReadAllCsvLog(reader);
  ASSERT_EQ(samples.size(), 1u);
  EXPECT_EQ(samples[0].w_WS_S, Vec3(10, 11, 12));
}

TEST(CsvLogHeader, EmptyFileIsAnError) {
  const std::string empty = WriteFileCsvLog("", "empty.csv");
  ExpectHeaderError(empty, empty + ": empty file: no header line", 0, 0, "");
  const std::string only_comments = WriteFileCsvLog("# nothing here\n\n   \n# still nothing", "comments.csv");
  ExpectHeaderError(only_comments, only_comments + ": empty file: no header line", 0, 0, "");
}

TEST(CsvLogHeader, MissingFileIsAnError) {
  const std::string path = TmpPath("does_not_exist.csv");
  ExpectHeaderError(path, path + ": cannot open: No such file or directory", 0, 0, "");
}

TEST(CsvLogHeader, DirectoryIsAnError) {
  const std::string dir = TmpPath("dir");
  std::filesystem::create_directories(dir);
  ExpectHeaderError(dir, dir + ": read error: Is a directory", 0, 0, "");
}

TEST(CsvLogHeader, HeaderOnlyFileHasNoRows) {
  const std::string path = WriteFileCsvLog(std::string(kHeader) + "\n# no data\n");
  LogReader reader(path);
  EXPECT_EQ(reader.header().size(), kHeaderColumns);
  LogSample s;
  s.t = 42.0;
  EXPECT_FALSE(reader.Next(s));
  EXPECT_FALSE(reader.Next(s));
  EXPECT_EQ(s.t, 42.0);
  EXPECT_EQ(reader.rows_read(), 0u);
  EXPECT_EQ(reader.rows_skipped(), 0u);
  EXPECT_EQ(reader.path(), path);
}

TEST(CsvLogHeader, HeaderWithoutNewlineHasNoRows) {
  const std::string path = WriteFileCsvLog("t,fx,fy,fz,tx,ty,tz,sx,sy,sz,wx,wy,wz");
  LogReader reader(path);
  EXPECT_EQ(reader.header().back(), "wz");
  LogSample s;
  EXPECT_FALSE(reader.Next(s));
  EXPECT_EQ(reader.rows_read(), 0u);
}

// --- Rows ---------------------------------------------------------------------------------------------------------

TEST(CsvLogRows, SpacesAndNumberFormsAreAccepted) {
  const std::string path =
      WriteFileCsvLog(std::string(kHeader) + "  1e-3 ,\t+2,-3.5e+1,.25,-.5,6.,7E2,  8,9 ,10,11,12,13\t\n");
  LogReader reader(path);
  const auto samples = ReadAllCsvLog(reader);
  ASSERT_EQ(samples.size(), 1u);
  EXPECT_EQ(samples[0].t, 1e-3);
  EXPECT_EQ(samples[0].wrench, (Vec6() << 2, -35, 0.25, -0.5, 6, 700).finished());
  EXPECT_EQ(samples[0].specific_force_S, Vec3(8, 9, 10));
  EXPECT_EQ(samples[0].w_WS_S, Vec3(11, 12, 13));
}

TEST(CsvLogRows, TextValueIsSkipped) {
  const std::string path =
      WriteFileCsvLog(std::string(kHeader) + Row(0.1, 1) + "0.2,1,2,3,4,5,6,7,8,9,ten,11,12\n" +  // line 3
                      "0.3,1,2,3,4,5,6,7,8,9,10 11,11,12\n" +                                     // line 4
                      "0.4,1,2,3,4,5,6,7,8,9,1x,11,12\n" +                                        // line 5
                      Row(0.5, 5));
  LogReader reader(path);
  const auto samples = ReadAllCsvLog(reader);
  ASSERT_EQ(samples.size(), 2u);
  ExpectRow(samples[0], 0.1, 1);
  ExpectRow(samples[1], 0.5, 5);
  EXPECT_EQ(reader.rows_skipped(), 3u);
  ASSERT_EQ(reader.errors().size(), 3u);
  ExpectError(reader.errors()[0], path + ":3:11: column 'wx': malformed number 'ten'", 3, 11, "wx");
  ExpectError(reader.errors()[1], path + ":4:11: column 'wx': malformed number '10 11'", 4, 11, "wx");
  ExpectError(reader.errors()[2], path + ":5:11: column 'wx': malformed number '1x'", 5, 11, "wx");
}

TEST(CsvLogRows, EmptyFieldIsMalformed) {
  const std::string path = WriteFileCsvLog(std::string(kHeader) + "0.2,1,2,3,4,5,6,7,8,9,10,11,  \n" + Row(0.3, 3));
  LogReader reader(path);
  const auto samples = ReadAllCsvLog(reader);
  ASSERT_EQ(samples.size(), 1u);
  ExpectRow(samples[0], 0.3, 3);
  ASSERT_EQ(reader.errors().size(), 1u);
  ExpectError(reader.errors()[0], path + ":2:13: column 'wz': malformed number ''", 2, 13, "wz");
}

TEST(CsvLogRows, NanAndInfAreSkipped) {
  const std::string path = WriteFileCsvLog(std::string(kHeader) + "0.1,nan,2,3,4,5,6,7,8,9,10,11,12\n" +  // line 2
                                           "0.2,1,2,3,4,5,6,7,8,9,10,11,inf\n" +                          // line 3
                                           "0.3,1,2,-Infinity,4,5,6,7,8,9,10,11,12\n" +                   // line 4
                                           "0.4,1,2,3,4,5,6,7,1e999,9,10,11,12\n" +                       // line 5
                                           "NaN,1,2,3,4,5,6,7,8,9,10,11,12\n" +                           // line 6
                                           "0.6,1,2,3,4,5,6,7,8,9,10,11,1e-999\n");  // line 7: underflow is zero
  LogReader reader(path);
  const auto samples = ReadAllCsvLog(reader);
  ASSERT_EQ(samples.size(), 1u);
  EXPECT_EQ(samples[0].t, 0.6);
  EXPECT_EQ(samples[0].w_WS_S, Vec3(10, 11, 0));
  EXPECT_EQ(reader.rows_skipped(), 5u);
  ASSERT_EQ(reader.errors().size(), 5u);
  ExpectError(reader.errors()[0], path + ":2:2: column 'fx': non-finite value 'nan'", 2, 2, "fx");
  ExpectError(reader.errors()[1], path + ":3:13: column 'wz': non-finite value 'inf'", 3, 13, "wz");
  ExpectError(reader.errors()[2], path + ":4:4: column 'fz': non-finite value '-Infinity'", 4, 4, "fz");
  ExpectError(reader.errors()[3], path + ":5:9: column 'sy': non-finite value '1e999'", 5, 9, "sy");
  ExpectError(reader.errors()[4], path + ":6:1: column 't': non-finite value 'NaN'", 6, 1, "t");
}

TEST(CsvLogRows, DuplicatedAndBackwardsTimestampsAreSkipped) {
  // `t` is the third column, so the error column is 3.
  const std::string path = WriteFileCsvLog(
      "fx,fy,t,fz,tx,ty,tz,sx,sy,sz,wx,wy,wz\n"
      "1,2,0.1,3,4,5,6,7,8,9,10,11,12\n"     // line 2
      "1,2,0.2,3,4,5,6,7,8,9,10,11,12\n"     // line 3
      "1,2,0.2,3,4,5,6,7,8,9,10,11,12\n"     // line 4: duplicated
      "1,2,0.15,3,4,5,6,7,8,9,10,11,12\n"    // line 5: backwards, compared with 0.2, the last accepted
      "1,2,x,3,4,5,6,7,8,9,10,11,12\n"       // line 6: malformed
      "1,2,0.25,3,4,5,6,7,8,9,10,11,12\n");  // line 7
  LogReader reader(path);
  const auto samples = ReadAllCsvLog(reader);
  ASSERT_EQ(samples.size(), 3u);
  EXPECT_EQ(samples[0].t, 0.1);
  EXPECT_EQ(samples[1].t, 0.2);
  EXPECT_EQ(samples[2].t, 0.25);
  EXPECT_EQ(reader.rows_read(), 3u);
  EXPECT_EQ(reader.rows_skipped(), 3u);
  ASSERT_EQ(reader.errors().size(), 3u);
  ExpectError(
      reader.errors()[0],
      path + ":4:3: column 't': time 0.2 is not after the previous time 0.2 (duplicated or backwards timestamp)", 4, 3,
      "t");
  ExpectError(reader.errors()[1],
              path +
                  ":5:3: column 't': time 0.15 is not after the previous time 0.2 (duplicated or backwards "
                  "timestamp)",
              5, 3, "t");
  ExpectError(reader.errors()[2], path + ":6:3: column 't': malformed number 'x'", 6, 3, "t");
}

TEST(CsvLogRows, FirstRowTimeMayBeNegative) {
  const std::string path = WriteFileCsvLog(std::string(kHeader) + Row(-5.0, 1) + Row(-4.0, 2));
  LogReader reader(path);
  EXPECT_EQ(ReadAllCsvLog(reader).size(), 2u);
  EXPECT_EQ(reader.rows_skipped(), 0u);
}

TEST(CsvLogRows, TruncatedLastLineIsSkipped) {
  const std::string path = WriteFileCsvLog(std::string(kHeader) + Row(0.1, 1) + Row(0.2, 2) + "0.3,301,302,30");
  LogReader reader(path);
  const auto samples = ReadAllCsvLog(reader);
  ASSERT_EQ(samples.size(), 2u);
  ExpectRow(samples[1], 0.2, 2);
  EXPECT_EQ(reader.rows_skipped(), 1u);
  ASSERT_EQ(reader.errors().size(), 1u);
  ExpectError(reader.errors()[0], path + ":4" + kCutLastLine, 4, 0, "");
}

TEST(CsvLogRows, TruncatedLastLineInsideNumberIsMalformed) {
  const std::string path = WriteFileCsvLog(std::string(kHeader) + Row(0.1, 1) + "0.2,1,2,3,4,5,6,7,8,9,10,11,1e");
  LogReader reader(path);
  EXPECT_EQ(ReadAllCsvLog(reader).size(), 1u);
  ASSERT_EQ(reader.errors().size(), 1u);
  ExpectError(reader.errors()[0], path + ":3" + kCutLastLine, 3, 0, "");
}

// A complete-looking last row without its newline cannot be told from one cut after a digit, so it
// is not used either (docs/log_format.md, "Lines").
TEST(CsvLogRows, CompleteLastLineWithoutNewlineIsNotUsed) {
  std::string last = Row(0.2, 2);
  last.pop_back();
  const std::string path = WriteFileCsvLog(std::string(kHeader) + Row(0.1, 1) + last);
  LogReader reader(path);
  const auto samples = ReadAllCsvLog(reader);
  ASSERT_EQ(samples.size(), 1u);
  ExpectRow(samples[0], 0.1, 1);
  EXPECT_EQ(reader.rows_skipped(), 1u);
  // A comment or blank last line without a newline is no row: nothing is skipped.
  LogReader comment(WriteFileCsvLog(std::string(kHeader) + Row(0.1, 1) + "# end", "comment.csv"));
  EXPECT_EQ(ReadAllCsvLog(comment).size(), 1u);
  EXPECT_EQ(comment.rows_skipped(), 0u);
}

TEST(CsvLogRows, TooFewFieldsInUnknownColumnIsSkipped) {
  const std::string path = WriteFileCsvLog(std::string("t,fx,fy,fz,tx,ty,tz,sx,sy,sz,wx,wy,wz,note,more\n") +
                                           "0.1,1,2,3,4,5,6,7,8,9,10,11,12,a\n");
  LogReader reader(path);
  EXPECT_EQ(ReadAllCsvLog(reader).size(), 0u);
  ASSERT_EQ(reader.errors().size(), 1u);
  ExpectError(reader.errors()[0], path + ":2:15: column 'more': row has 14 fields, header has 15", 2, 15, "more");
}

TEST(CsvLogRows, TooManyFieldsIsSkipped) {
  const std::string path = WriteFileCsvLog(std::string(kHeader) + "0.1,1,2,3,4,5,6,7,8,9,10,11,12,13,14\n" +
                                           "0.2,1,2,3,4,5,6,7,8,9,10,11,12,\n" + Row(0.3, 3));
  LogReader reader(path);
  const auto samples = ReadAllCsvLog(reader);
  ASSERT_EQ(samples.size(), 1u);
  ExpectRow(samples[0], 0.3, 3);
  ASSERT_EQ(reader.errors().size(), 2u);
  ExpectError(reader.errors()[0], path + ":2:14: row has 15 fields, header has 13", 2, 14, "");
  ExpectError(reader.errors()[1], path + ":3:14: row has 14 fields, header has 13", 3, 14, "");
}

TEST(CsvLogRows, SkippedRowDoesNotAlterFollowingRows) {
  // The bad row's leading fields parse before the bad `wy`; none of them may leak into the next row,
  // and the bad row's time must not become the "previous time".
  const std::string path = WriteFileCsvLog(
      "t,fx,fy,fz,tx,ty,tz,sx,sy,sz,wx,wy,wz,dwx,dwy,dwz\n"
      "1.0,1,2,3,4,5,6,7,8,9,10,11,12,13,14,15\n"
      "9.0,91,92,93,94,95,96,97,98,99,910,bad,912,913,914,915\n"
      "2.0,-1,-2,-3,-4,-5,-6,-7,-8,-9,-10,-11,-12,-13,-14,-15\n");
  LogReader reader(path);
  const auto samples = ReadAllCsvLog(reader);
  ASSERT_EQ(samples.size(), 2u);
  EXPECT_EQ(samples[1].t, 2.0);
  EXPECT_EQ(samples[1].wrench, (Vec6() << -1, -2, -3, -4, -5, -6).finished());
  EXPECT_EQ(samples[1].specific_force_S, Vec3(-7, -8, -9));
  EXPECT_EQ(samples[1].w_WS_S, Vec3(-10, -11, -12));
  EXPECT_EQ(samples[1].alpha_WS_S, Vec3(-13, -14, -15));
  EXPECT_EQ(reader.rows_skipped(), 1u);
  ASSERT_EQ(reader.errors().size(), 1u);
  ExpectError(reader.errors()[0], path + ":3:12: column 'wy': malformed number 'bad'", 3, 12, "wy");
}

TEST(CsvLogRows, ErrorsBeyondTheLimitAreCountedNotStored) {
  std::string content = kHeader;
  for (int i = 0; i < 5; ++i) content += "x,1,2,3,4,5,6,7,8,9,10,11,12\n";
  content += Row(1.0, 1);
  const std::string path = WriteFileCsvLog(content);
  LogReaderOptions options;
  options.max_stored_errors = 2;
  LogReader reader(path, options);
  EXPECT_EQ(ReadAllCsvLog(reader).size(), 1u);
  EXPECT_EQ(reader.rows_skipped(), 5u);
  ASSERT_EQ(reader.errors().size(), 2u);
  EXPECT_EQ(reader.errors()[1].line, 3u);
}

TEST(CsvLogRows, LongMalformedFieldIsQuotedShortened) {
  const std::string junk(100, 'z');
  const std::string path = WriteFileCsvLog(std::string(kHeader) + "0.1," + junk + ",2,3,4,5,6,7,8,9,10,11,12\n");
  LogReader reader(path);
  EXPECT_EQ(ReadAllCsvLog(reader).size(), 0u);
  ASSERT_EQ(reader.errors().size(), 1u);
  EXPECT_EQ(reader.errors()[0].message, path + ":2:2: column 'fx': malformed number '" + std::string(64, 'z') + "...'");
}

TEST(CsvLogRows, LineLongerThanTheReadChunkIsRead) {
  // An unknown column holding 3 MB of text forces the read buffer to grow past one chunk.
  const std::string path =
      WriteFileCsvLog("note,t,fx,fy,fz,tx,ty,tz,sx,sy,sz,wx,wy,wz\n" + std::string(3'000'000, 'n') +
                      ",0.1,1,2,3,4,5,6,7,8,9,10,11,12\nshort,0.2,1,2,3,4,5,6,7,8,9,10,11,13\n");
  EXPECT_THROW(ReadAllCsvLog(*std::make_unique<LogReader>(path)), heft::LineTooLongError);  // beyond the default 1 MiB
  LogReaderOptions options;
  options.max_line_bytes = 4'000'000;
  LogReader reader(path, options);
  const auto samples = ReadAllCsvLog(reader);
  ASSERT_EQ(samples.size(), 2u);
  EXPECT_EQ(samples[0].w_WS_S, Vec3(10, 11, 12));
  EXPECT_EQ(samples[1].t, 0.2);
  EXPECT_EQ(samples[1].w_WS_S, Vec3(10, 11, 13));
}

// --- Strict mode --------------------------------------------------------------------------------------------------

TEST(CsvLogStrict, FirstBadRowThrowsWithItsLocation) {
  const std::string path = WriteFileCsvLog(std::string(kHeader) + Row(0.1, 1) + "# comment\n" +
                                           "0.2,1,2,3,4,5,6,7,8,oops,10,11,12\n" +  // line 4
                                           "0.3,x,2,3,4,5,6,7,8,9,10,11,12\n");
  LogReaderOptions options;
  options.strict = true;
  LogReader reader(path, options);
  LogSample s;
  ASSERT_TRUE(reader.Next(s));
  ExpectRow(s, 0.1, 1);
  try {
    reader.Next(s);
    ADD_FAILURE() << "no exception";
  } catch (const LogFormatError& e) {
    EXPECT_EQ(std::string(e.what()), path + ":4:10: column 'sz': malformed number 'oops'");
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.line(), 4u);
    EXPECT_EQ(e.column(), 10u);
    EXPECT_EQ(e.field(), "sz");
  }
  EXPECT_EQ(reader.rows_read(), 1u);
}

TEST(CsvLogStrict, BackwardsTimeThrows) {
  const std::string path = WriteFileCsvLog(std::string(kHeader) + Row(0.5, 1) + Row(0.25, 2));
  LogReaderOptions options;
  options.strict = true;
  LogReader reader(path, options);
  LogSample s;
  ASSERT_TRUE(reader.Next(s));
  try {
    reader.Next(s);
    ADD_FAILURE() << "no exception";
  } catch (const LogFormatError& e) {
    EXPECT_EQ(std::string(e.what()),
              path +
                  ":3:1: column 't': time 0.25 is not after the previous time 0.5 (duplicated or backwards "
                  "timestamp)");
    EXPECT_EQ(e.line(), 3u);
    EXPECT_EQ(e.column(), 1u);
    EXPECT_EQ(e.field(), "t");
  }
}

TEST(CsvLogStrict, TooManyFieldsThrows) {
  const std::string path = WriteFileCsvLog(std::string(kHeader) + "0.1,1,2,3,4,5,6,7,8,9,10,11,12,13\n");
  LogReaderOptions options;
  options.strict = true;
  LogReader reader(path, options);
  LogSample s;
  try {
    reader.Next(s);
    ADD_FAILURE() << "no exception";
  } catch (const LogFormatError& e) {
    EXPECT_EQ(std::string(e.what()), path + ":2:14: row has 14 fields, header has 13");
    EXPECT_EQ(e.line(), 2u);
    EXPECT_EQ(e.column(), 14u);
    EXPECT_EQ(e.field(), "");
  }
}

TEST(CsvLogStrict, GoodFileReadsCompletely) {
  const std::string path = WriteFileCsvLog(std::string(kHeader) + Row(0.1, 1) + "\n" + Row(0.2, 2));
  LogReaderOptions options;
  options.strict = true;
  LogReader reader(path, options);
  EXPECT_EQ(ReadAllCsvLog(reader).size(), 2u);
}
