// Foreign CSVs, read as a user reads them (docs/log_format.md, "Foreign CSVs"): a PlotJuggler-style
// export, a lab's own names with units to convert, ROS 1 `rostopic echo -p` and ROS 2
// `ros2 topic echo --csv` wrench files for `heft join`, each against the same numbers in heft's own
// format; the refusals list the columns found and the closest names.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli/cli_support.hpp"

namespace {

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream s(line);
  std::string f;
  while (std::getline(s, f, ',')) out.push_back(f);
  return out;
}

/// A CSV file as columns by name (every value as text, exactly as written).
struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::size_t Column(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i) {
      if (header[i] == name) return i;
    }
    ADD_FAILURE() << "no column " << name;
    return 0;
  }
};

Table ReadTable(const std::string& path) {
  Table t;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  t.header = SplitCsv(line);
  while (std::getline(in, line)) {
    if (!line.empty()) t.rows.push_back(SplitCsv(line));
  }
  return t;
}

std::string Fmt(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

nlohmann::json JsonColumns(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

/// A simulated sensor-frame log, rewritten without dw (the motion an IMU gives: specific force and
/// gyro): heft's own format, and the same numbers as PlotJuggler exports them.
struct SensorLogs {
  std::string native, plotjuggler;
};

SensorLogs MakeSensorLogs(const std::string& stem, bool quoted_header) {
  const std::string sim = Tmp(stem + "_sim.csv");
  const CliRun r = Heft("simulate --robot ur5e --frame sensor --payload hammer --grasp 0,0,0.1 --sensor nadeau-low --duration 6 -q -o " + sim);
  EXPECT_EQ(r.code, 0) << r.out;
  const Table t = ReadTable(sim);
  SensorLogs logs{Tmp(stem + "_native.csv"), Tmp(stem + "_plotjuggler.csv")};
  std::ofstream native(logs.native), pj(logs.plotjuggler);
  native << "t,fx,fy,fz,tx,ty,tz,sx,sy,sz,wx,wy,wz\n";
  const char* axes[] = {"x", "y", "z"};
  std::string h = "__time,/ft_sensor/header/stamp";
  for (const char* kind : {"force", "torque"}) {
    for (const char* a : axes) h += std::string(",/ft_sensor/wrench/") + kind + "/" + a;
  }
  for (const char* a : axes) h += std::string(",/imu/linear_acceleration/") + a;
  for (const char* a : axes) h += std::string(",/imu/angular_velocity/") + a;
  h += ",/joint_states/elbow_joint/position";
  if (quoted_header) {
    std::string q;
    for (const std::string& name : SplitCsv(h)) q += (q.empty() ? "\"" : ",\"") + name + "\"";
    h = q;
  }
  pj << h << "\n";
  const std::size_t ct = t.Column("t");
  for (const auto& row : t.rows) {
    std::string s[3];
    for (int i = 0; i < 3; ++i) s[i] = row[t.Column(std::string("s") + axes[i])];
    native << row[ct];
    for (const char* c : {"fx", "fy", "fz", "tx", "ty", "tz"}) native << "," << row[t.Column(c)];
    for (const std::string& v : s) native << "," << v;
    for (const char* c : {"wx", "wy", "wz"}) native << "," << row[t.Column(c)];
    native << "\n";
    pj << row[ct] << "," << row[ct];
    for (const char* c : {"fx", "fy", "fz", "tx", "ty", "tz"}) pj << "," << row[t.Column(c)];
    for (const std::string& v : s) pj << "," << v;
    for (const char* c : {"wx", "wy", "wz"}) pj << "," << row[t.Column(c)];
    pj << ",0.5\n";
  }
  return logs;
}

/// The two results' parameters agree within `tolerance` of each one's std (0: bit for bit).
void ExpectSameEstimate(const std::string& a_json, const std::string& b_json, double tolerance) {
  const nlohmann::json a = JsonColumns(a_json), b = JsonColumns(b_json);
  ASSERT_TRUE(a.contains("phi")) << a.dump();
  ASSERT_EQ(a["phi"].size(), 10u);
  ASSERT_EQ(b["phi"].size(), 10u);
  for (std::size_t i = 0; i < 10; ++i) {
    const double x = a["phi"][i].get<double>(), y = b["phi"][i].get<double>();
    const double std_i = std::sqrt(a["covariance"][i][i].get<double>());
    EXPECT_NEAR(x, y, tolerance * std_i) << "phi[" << i << "]";
  }
  EXPECT_EQ(a["samples_used"], b["samples_used"]);
  EXPECT_GT(a["samples_used"].get<int>(), 5000);
}

TEST(ColumnsCli, PlotJugglerExportGivesTheEstimateOfTheSameNumbersInHeftsFormat) {
  for (const bool quoted : {false, true}) {
    const SensorLogs logs = MakeSensorLogs(quoted ? "pjq" : "pj", quoted);
    const std::string a = Tmp("pj_native.json"), b = Tmp("pj_mapped.json");
    const CliRun native = Heft("estimate " + logs.native + " --cutoff 5 -q -o " + a);
    ASSERT_EQ(native.code, 0) << native.out;
    const CliRun mapped = Heft("estimate " + logs.plotjuggler + " --columns plotjuggler --cutoff 5 -q -o " + b);
    ASSERT_EQ(mapped.code, 0) << mapped.out;
    // The same numbers parsed from the same text: the same estimate to the last bit.
    ExpectSameEstimate(a, b, 0.0);
  }
}

TEST(ColumnsCli, WithoutAMapAForeignFileIsRefusedListingItsColumnsAndTheClosestNames) {
  const SensorLogs logs = MakeSensorLogs("pjrefuse", false);
  const CliRun r = Heft("estimate " + logs.plotjuggler + " -q");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("missing column(s): t, fx"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("the file's columns are: __time, /ft_sensor/header/stamp, /ft_sensor/wrench/force/x"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("--columns"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("plotjuggler"), std::string::npos) << r.out;

  // A lab's own names: the refusal points at the near miss.
  const std::string lab = Tmp("lab_refuse.csv");
  std::ofstream(lab) << "t,Fx,Fy,Fz,tx,ty,tz,sx,sy,sz,wx,wy,wz\n0,1,2,3,4,5,6,7,8,9,1,2,3\n";
  const CliRun near = Heft("estimate " + lab + " -q");
  EXPECT_EQ(near.code, 1) << near.out;
  EXPECT_NE(near.out.find("'fx' ~ 'Fx'"), std::string::npos) << near.out;
}

TEST(ColumnsCli, ExplicitItemsRenameAndConvertUnits) {
  // Force in mN, torque in N·mm, gyro in deg/s, time in ms, in a column order of the lab's choosing.
  const SensorLogs logs = MakeSensorLogs("lab", false);
  const Table t = ReadTable(logs.native);
  const std::string lab = Tmp("lab_units.csv");
  {
    std::ofstream out(lab);
    out << "\"time [ms]\",Gx,Gy,Gz,Fx [mN],Fy [mN],Fz [mN],Mx,My,Mz,ax,ay,az\n";
    for (const auto& row : t.rows) {
      const auto v = [&](const char* name) { return std::strtod(row[t.Column(name)].c_str(), nullptr); };
      out << Fmt(v("t") * 1e3);
      for (const char* c : {"wx", "wy", "wz"}) out << "," << Fmt(v(c) * 180.0 / M_PI);
      for (const char* c : {"fx", "fy", "fz"}) out << "," << Fmt(v(c) * 1e3);
      for (const char* c : {"tx", "ty", "tz"}) out << "," << Fmt(v(c) * 1e3);
      for (const char* c : {"sx", "sy", "sz"}) out << "," << row[t.Column(c)];
      out << "\n";
    }
  }
  const std::string a = Tmp("lab_native.json"), b = Tmp("lab_mapped.json");
  ASSERT_EQ(Heft("estimate " + logs.native + " --cutoff 5 -q -o " + a).code, 0);
  const std::string deg = Fmt(M_PI / 180.0);
  const CliRun r = Heft("estimate " + lab + " --cutoff 5 -q -o " + b +
                        " --columns 't=time [ms]*1e-3,fx=Fx [mN]*1e-3,fy=Fy [mN]*1e-3,fz=Fz [mN]*1e-3,tx=Mx*1e-3,"
                        "ty=My*1e-3,tz=Mz*1e-3,wx=Gx*" + deg + ",wy=Gy*" + deg + ",wz=Gz*" + deg +
                        ",sx=ax,sy=ay,sz=az'");
  ASSERT_EQ(r.code, 0) << r.out;
  ExpectSameEstimate(a, b, 1e-6);  // the conversions round: not to the last bit, but far inside the std
}

TEST(ColumnsCli, MalformedMapsAreUsageErrorsNamingTheItem) {
  const SensorLogs logs = MakeSensorLogs("bad", false);
  struct Case {
    std::string spec, says;
  };
  const std::vector<Case> cases = {
      {"plotjugler", "did you mean 'plotjuggler'"},
      {"fxx=Fx", "'fxx' is not one of heft's columns"},
      {"fx=Fx*abc", "the factor 'abc'"},
      {"fx=Fx*0", "the factor '0'"},
      {"fx=", "an empty source"},
      {"fx=#0", "'#0' is not a field position"},
      {"fx=a,fx=b", "'fx' is given twice"},
      {"plotjuggler,rostopic", "two presets"},
      {"fx=a,,fy=b", "an empty item"},
  };
  for (const Case& c : cases) {
    const CliRun r = Heft("estimate " + logs.plotjuggler + " --columns '" + c.spec + "' -q");
    EXPECT_EQ(r.code, 2) << c.spec << ": " << r.out;
    EXPECT_NE(r.out.find(c.says), std::string::npos) << c.spec << ": " << r.out;
  }
  // A source the file does not have: a bad input (exit 1) naming the file, the source and the columns.
  const CliRun r = Heft("estimate " + logs.plotjuggler + " --columns 'plotjuggler,fx=/ft/wrench/force/x' -q");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find(logs.plotjuggler + ":1: column map: fx from '/ft/wrench/force/x', which is not a column"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("'/ft/wrench/force/x' ~ '/ft_sensor/wrench/force/x'"), std::string::npos) << r.out;
}

/// A simulated UR5e joint-space log split into heft's own wrench and joint files, and the same
/// wrench samples as `ros2 topic echo --csv` (headerless WrenchStamped) and `rostopic echo -p` write.
struct JoinFiles {
  std::string wrench, joints, ros2, ros1;
};

JoinFiles MakeJoinFiles() {
  const std::string sim = Tmp("cols_join_sim.csv");
  const CliRun r = Heft("simulate --robot ur5e --payload hammer --grasp 0,0,0.15 --sensor nadeau-low --duration 4 -q -o " + sim);
  EXPECT_EQ(r.code, 0) << r.out;
  const Table t = ReadTable(sim);
  JoinFiles f{Tmp("cols_wrench.csv"), Tmp("cols_joints.csv"), Tmp("cols_ros2.csv"), Tmp("cols_ros1.csv")};
  std::ofstream w(f.wrench), j(f.joints), r2(f.ros2), r1(f.ros1);
  w << "t,fx,fy,fz,tx,ty,tz\n";
  r1 << "%time,field.header.seq,field.header.stamp,field.header.frame_id,field.wrench.force.x,field.wrench.force.y,"
        "field.wrench.force.z,field.wrench.torque.x,field.wrench.torque.y,field.wrench.torque.z\n";
  j << "t";
  for (std::size_t c = 7; c < t.header.size(); ++c) j << "," << t.header[c];
  j << "\n";
  const long long epoch = 1700000000;  // stamps as a robot's clock gives them
  for (std::size_t k = 0; k < t.rows.size(); ++k) {
    const auto& row = t.rows[k];
    const double t_sim = std::strtod(row[0].c_str(), nullptr);
    const long long ns_total = std::llround(t_sim * 1e9);
    const long long sec = epoch + ns_total / 1000000000, nanosec = ns_total % 1000000000;
    // What heft computes from each format, in its order: sec·1 + nanosec·1e-9; stamp_ns·1e-9.
    double t_ros2 = 0.0;
    t_ros2 += 1.0 * static_cast<double>(sec);
    t_ros2 += 1e-9 * static_cast<double>(nanosec);
    w << Fmt(t_ros2);
    for (int c = 1; c < 7; ++c) w << "," << row[c];
    w << "\n";
    r2 << sec << "," << nanosec << ",ft_sensor_link";
    for (int c = 1; c < 7; ++c) r2 << "," << row[c];
    r2 << "\n";
    const long long stamp = sec * 1000000000 + nanosec;
    r1 << stamp + 250000 << "," << k << "," << stamp << ",ft_sensor_link";
    for (int c = 1; c < 7; ++c) r1 << "," << row[c];
    r1 << "\n";
    if (k % 2 != 0) continue;
    j << Fmt(t_ros2);
    for (std::size_t c = 7; c < row.size(); ++c) j << "," << row[c];
    j << "\n";
  }
  return f;
}

std::string SlurpColumns(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(ColumnsCli, Ros2TopicEchoCsvWrenchFileJoinsAsHeftsOwn) {
  const JoinFiles f = MakeJoinFiles();
  const std::string a = Tmp("cols_joined_native.csv"), b = Tmp("cols_joined_ros2.csv");
  const CliRun native = Heft("join " + f.wrench + " " + f.joints + " --robot ur5e -o " + a);
  ASSERT_EQ(native.code, 0) << native.out;
  const CliRun ros2 = Heft("join " + f.ros2 + " " + f.joints + " --robot ur5e --wrench-columns ros2-wrench -o " + b);
  ASSERT_EQ(ros2.code, 0) << ros2.out;
  const std::string joined = SlurpColumns(b);
  EXPECT_GT(joined.size(), 1000u);
  EXPECT_EQ(joined, SlurpColumns(a));  // every stamp and value the same
  // Without the preset, the headerless file is refused with what heft found.
  const CliRun plain = Heft("join " + f.ros2 + " " + f.joints + " --robot ur5e -o " + Tmp("cols_never.csv"));
  EXPECT_EQ(plain.code, 1) << plain.out;
  EXPECT_NE(plain.out.find("the file's columns are:"), std::string::npos) << plain.out;
  EXPECT_NE(plain.out.find("ros2-wrench"), std::string::npos) << plain.out;
}

TEST(ColumnsCli, RostopicEchoWrenchFileJoinsOnItsHeaderStamps) {
  const JoinFiles f = MakeJoinFiles();
  // heft's own wrench file with the stamps `field.header.stamp`·1e-9 gives.
  const Table ros1 = ReadTable(f.ros1);
  const std::string own = Tmp("cols_wrench_ros1stamps.csv");
  {
    std::ofstream out(own);
    out << "t,fx,fy,fz,tx,ty,tz\n";
    for (const auto& row : ros1.rows) {
      out << Fmt(1e-9 * std::strtod(row[2].c_str(), nullptr));
      for (int c = 4; c < 10; ++c) out << "," << row[c];
      out << "\n";
    }
  }
  const std::string a = Tmp("cols_joined_own.csv"), b = Tmp("cols_joined_ros1.csv");
  ASSERT_EQ(Heft("join " + own + " " + f.joints + " --robot ur5e -o " + a).code, 0);
  const CliRun r = Heft("join " + f.ros1 + " " + f.joints + " --robot ur5e --wrench-columns rostopic -o " + b);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_GT(SlurpColumns(b).size(), 1000u);
  EXPECT_EQ(SlurpColumns(b), SlurpColumns(a));
}

}  // namespace
