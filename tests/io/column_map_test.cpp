// Column maps (heft/io/column_map.hpp): parsing, presets against headers, and the readers that use
// them (LogReader, CsvColumnReader) against the same numbers under heft's own names.
#include "heft/io/column_map.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "heft/io/csv_log.hpp"
#include "heft/io/csv_columns.hpp"
#include "support/test_tmp.hpp"

namespace heft {
namespace {

std::string WriteLog(const std::string& name, const std::string& text) {
  const std::string path = heft::test::TestTmpPath(name);
  std::ofstream(path) << text;
  return path;
}

TEST(ColumnMap, ParsesItemsFactorsSumsPositionsAndOnePreset) {
  const ColumnMap m = ParseColumnMap(" plotjuggler , fx=\"Fx, raw\"*-1e-3 , t=sec+nanosec*1e-9,q1=#7 ");
  EXPECT_EQ(m.preset, "plotjuggler");
  ASSERT_EQ(m.items.size(), 3u);
  EXPECT_EQ(m.items[0].heft, "fx");
  ASSERT_EQ(m.items[0].terms.size(), 1u);
  EXPECT_EQ(m.items[0].terms[0].name, "Fx, raw");
  EXPECT_EQ(m.items[0].terms[0].factor, -1e-3);
  ASSERT_EQ(m.items[1].terms.size(), 2u);
  EXPECT_EQ(m.items[1].terms[0].name, "sec");
  EXPECT_EQ(m.items[1].terms[1].factor, 1e-9);
  EXPECT_EQ(m.items[2].terms[0].position, 7u);
  EXPECT_FALSE(m.headerless());
  EXPECT_TRUE(ParseColumnMap("ros2-wrench").headerless());
  EXPECT_TRUE(ParseColumnMap("").empty());
  // An exponent's sign is not a '+' between terms.
  const ColumnMap e = ParseColumnMap("t=stamp*1e+0");
  ASSERT_EQ(e.items[0].terms.size(), 1u);
  EXPECT_EQ(e.items[0].terms[0].factor, 1.0);
}

TEST(ColumnMap, RefusesWhatItCannotRead) {
  for (const char* spec : {"plotjugler", "fxx=a", "fx=a*x", "fx=a*0", "fx=", "fx=#0", "fx=a,fx=b",
                           "plotjuggler,rostopic", "fx=a,,fy=b", "q0=a", "q01=a", "dq99=a"}) {
    EXPECT_THROW((void)ParseColumnMap(spec), ColumnMapError) << spec;
  }
}

TEST(ColumnMap, APresetRuleMatchingTwoColumnsIsRefusedNamingBoth) {
  const ColumnMap m = ParseColumnMap("plotjuggler");
  const std::vector<std::string> header{"__time", "/ft/wrench/force/x", "/ft_filtered/wrench/force/x"};
  try {
    (void)ResolveColumnMap(m, header, "f.csv", 1);
    FAIL() << "no throw";
  } catch (const ColumnMapError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("f.csv:1: column map plotjuggler: fx matches '/ft/wrench/force/x', '/ft_filtered/wrench/force/x'"),
              std::string::npos)
        << what;
  }
  // Named explicitly, it is read.
  const auto r = ResolveColumnMap(ParseColumnMap("plotjuggler,fx=/ft/wrench/force/x"), header, "f.csv", 1);
  ASSERT_GE(r.size(), 2u);
  EXPECT_EQ(r[0].heft, "fx");
  EXPECT_EQ(r[0].terms[0].field, 1u);
}

TEST(ColumnMap, QuotedHeadersSplitOnlyOutsideQuotes) {
  const auto h = SplitHeaderLine(" \"t\",\"a, b\" , c ,\"say \"\"hi\"\"\"");
  ASSERT_EQ(h.size(), 4u);
  EXPECT_EQ(h[0], "t");
  EXPECT_EQ(h[1], "a, b");
  EXPECT_EQ(h[2], "c");
  EXPECT_EQ(h[3], "say \"hi\"");
}

TEST(ColumnMap, LogReaderThroughAMapReadsTheSameSamplesAsHeftsOwnNames) {
  const std::string own = WriteLog("own.csv",
                                   "t,fx,fy,fz,tx,ty,tz,sx,sy,sz,wx,wy,wz\n"
                                   "0.5,1,2,3,4,5,6,7,8,9,0.1,0.2,0.3\n"
                                   "0.75,-1,-2,-3,-4,-5,-6,-7,-8,-9,-0.1,-0.2,-0.3\n");
  // The same rows under other names, another order, forces in mN, time as two columns; and a
  // column named like one of heft's that the map replaces (ignored, not a duplicate).
  const std::string foreign = WriteLog("foreign.csv",
                                       "\"sec\",frac,Fx,Fy,Fz,Tx,Ty,Tz,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z,fx\n"
                                       "0,0.5,1000,2000,3000,4,5,6,7,8,9,0.1,0.2,0.3,99\n"
                                       "0,0.75,-1000,-2000,-3000,-4,-5,-6,-7,-8,-9,-0.1,-0.2,-0.3,99\n");
  LogReaderOptions o;
  o.columns = ParseColumnMap(
      "t=sec+frac,fx=Fx*1e-3,fy=Fy*1e-3,fz=Fz*1e-3,tx=Tx,ty=Ty,tz=Tz,sx=acc_x,sy=acc_y,sz=acc_z,wx=gyr_x,wy=gyr_y,"
      "wz=gyr_z");
  LogReader a(own), b(foreign, o);
  LogSample x, y;
  int rows = 0;
  while (a.Next(x)) {
    ASSERT_TRUE(b.Next(y));
    EXPECT_EQ(x.t, y.t);
    EXPECT_EQ(x.wrench, y.wrench);
    EXPECT_EQ(x.specific_force_S, y.specific_force_S);
    EXPECT_EQ(x.w_WS_S, y.w_WS_S);
    ++rows;
  }
  EXPECT_FALSE(b.Next(y));
  EXPECT_EQ(rows, 2);
  EXPECT_EQ(b.rows_skipped(), 0u);
}

TEST(ColumnMap, HeaderlessRos2WrenchFileReadsItsFirstLineAsARow) {
  const std::string path = WriteLog("ros2.csv",
                                    "1700000000,500000000,ft_link,1,2,3,4,5,6\n"
                                    "1700000000,501000000,ft_link,-1,-2,-3,-4,-5,-6\n");
  WrenchCsvReader r(path, ParseColumnMap("ros2-wrench"));
  double t = 0.0;
  Vec6 w;
  ASSERT_TRUE(r.Next(t, w));
  EXPECT_EQ(t, 1700000000.0 + 500000000.0 * 1e-9);
  EXPECT_EQ(w, (Vec6() << 1, 2, 3, 4, 5, 6).finished());
  ASSERT_TRUE(r.Next(t, w));
  EXPECT_EQ(w[5], -6.0);
  EXPECT_FALSE(r.Next(t, w));
  // Without the preset its first row is taken for a header, and refused naming what was found.
  try {
    WrenchCsvReader plain(path);
    FAIL() << "no throw";
  } catch (const LogFormatError& e) {
    EXPECT_NE(std::string(e.what()).find("the file's columns are: 1700000000, 500000000, ft_link"), std::string::npos)
        << e.what();
  }
}

// A file separated by ';' (with decimal commas, as spreadsheets in many locales write CSV) or by
// tabs is one column to heft: the refusal says which separator it found and how to convert the file,
// and a comma-separated header with a stray ';' in a name gets no such advice.
TEST(ColumnMap, AHeaderSeparatedBySemicolonsOrTabsIsRefusedSayingHowToConvertIt) {
  const auto message = [](const std::string& name, const std::string& text) {
    try {
      LogReader reader(WriteLog(name, text));
    } catch (const LogFormatError& e) {
      return std::string(e.what());
    }
    return std::string("no throw");
  };
  const std::string semi = message("semi.csv", "t;fx;fy;fz;tx;ty;tz;sx;sy;sz;wx;wy;wz\n0;1,5;0;0;0;0;0;0;0;9,81;0;0;0\n");
  EXPECT_NE(semi.find("the header has no comma but 12 ';' separators"), std::string::npos) << semi;
  EXPECT_NE(semi.find("sed -e 's/,/./g' -e 's/;/,/g'"), std::string::npos) << semi;
  const std::string tab = message("tab.csv", "t\tfx\tfy\tfz\ttx\tty\ttz\tsx\tsy\tsz\twx\twy\twz\n");
  EXPECT_NE(tab.find("the header has no comma but 12 tab separators"), std::string::npos) << tab;
  EXPECT_NE(tab.find("tr '\\t' ','"), std::string::npos) << tab;
  const std::string comma = message("comma.csv", "t,fx;x,fy,fz,tx,ty,tz\n");
  EXPECT_NE(comma.find("missing column"), std::string::npos) << comma;
  EXPECT_EQ(comma.find("separators"), std::string::npos) << comma;
}

}  // namespace
}  // namespace heft
