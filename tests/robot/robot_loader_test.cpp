// Robot models from YAML, URDF and presets: every field, every error's location, forward kinematics
// of a URDF against its origins multiplied by hand, and the presets' home poses.

#include "heft/robot/robot_loader.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "heft/robot/robot.hpp"
#include "heft/spatial/so3.hpp"
#include "support/test_tmp.hpp"

namespace heft {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = std::numbers::pi;

std::string WriteModel(const std::string& name, const std::string& text) {
  const std::string path = heft::test::TestTmpPath(name);
  std::ofstream(path) << text;
  return path;
}

/// Runs `load` and checks the RobotModelError: its line, field and message (which must start with
/// "PATH:LINE:" and name the field) and that it contains `problem`.
void ExpectError(const std::function<void()>& load, const std::string& path, std::size_t line,
                 const std::string& field, const std::string& problem) {
  try {
    load();
    ADD_FAILURE() << "no error; expected line " << line << ", field '" << field << "'";
  } catch (const RobotModelError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(e.file(), path) << msg;
    EXPECT_EQ(e.line(), line) << msg;
    EXPECT_EQ(e.field(), field) << msg;
    EXPECT_EQ(msg.rfind(path + ":" + std::to_string(line) + ":", 0), 0u) << msg;
    if (!field.empty()) {
      EXPECT_NE(msg.find("field '" + field + "': "), std::string::npos) << msg;
    }
    EXPECT_NE(msg.find(problem), std::string::npos) << msg;
  }
}

void ExpectYamlError(const std::string& name, const std::string& yaml, std::size_t line, const std::string& field,
                     const std::string& problem) {
  const std::string path = WriteModel(name, yaml);
  ExpectError([&] { LoadRobotYaml(path); }, path, line, field, problem);
}

void ExpectSameModel(const RobotModel& a, const RobotModel& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.convention, b.convention);
  EXPECT_EQ(a.gravity_B, b.gravity_B);
  EXPECT_LT((a.X_NS.matrix() - b.X_NS.matrix()).cwiseAbs().maxCoeff(), 1e-15);
  ASSERT_EQ(a.dof(), b.dof());
  for (std::size_t i = 0; i < a.links.size(); ++i) {
    SCOPED_TRACE("link " + std::to_string(i));
    const LinkParameters& x = a.links[i];
    const LinkParameters& y = b.links[i];
    EXPECT_EQ(x.a, y.a);
    EXPECT_EQ(x.alpha, y.alpha);
    EXPECT_EQ(x.d, y.d);
    EXPECT_EQ(x.theta_offset, y.theta_offset);
    EXPECT_EQ(x.type, y.type);
    EXPECT_EQ(x.mass, y.mass);
    EXPECT_EQ(x.com, y.com);
    EXPECT_EQ(x.inertia_com, y.inertia_com);
    EXPECT_EQ(x.limits.q_min, y.limits.q_min);
    EXPECT_EQ(x.limits.q_max, y.limits.q_max);
    EXPECT_EQ(x.limits.dq_max, y.limits.dq_max);
    EXPECT_EQ(x.limits.ddq_max, y.limits.ddq_max);
    EXPECT_EQ(x.limits.tau_max, y.limits.tau_max);
  }
}

// ---------------------------------------------------------------------------------------------------------------------
// YAML

const char* const kFullYaml = R"(# every field of the schema
name: test_arm
dh: modified
gravity: [0.1, -0.2, -9.7]
links:
  - a: 0.1
    alpha: 0.2
    d: 0.3
    theta_offset: 0.4
    type: revolute
    mass: 1.5
    com: [0.01, 0.02, 0.03]
    inertia: [0.04, 0.001, 0.002, 0.05, 0.003, 0.06]
    q_min: -1.1
    q_max: 1.2
    dq_max: 2.5
    ddq_max: 10
    tau_max: 50
  - {a: -0.2, alpha: -0.5, d: 0.05, type: prismatic, mass: 0.7, q_min: 0, q_max: 0.3, tau_max: .inf}
sensor:
  xyz: [0.01, -0.02, 0.05]
  rpy: [0.1, -0.2, 0.3]
)";

TEST(RobotLoaderYaml, ReadsEveryField) {
  const std::string path = WriteModel("full.yaml", kFullYaml);
  const RobotModel m = LoadRobotYaml(path);
  EXPECT_EQ(m.name, "test_arm");
  EXPECT_EQ(m.convention, DhConvention::kModified);
  EXPECT_EQ(m.gravity_B, Vec3(0.1, -0.2, -9.7));
  EXPECT_EQ(m.source, path);
  ASSERT_EQ(m.dof(), 2);

  const LinkParameters& l0 = m.links[0];
  EXPECT_EQ(l0.a, 0.1);
  EXPECT_EQ(l0.alpha, 0.2);
  EXPECT_EQ(l0.d, 0.3);
  EXPECT_EQ(l0.theta_offset, 0.4);
  EXPECT_EQ(l0.type, JointType::kRevolute);
  EXPECT_EQ(l0.mass, 1.5);
  EXPECT_EQ(l0.com, Vec3(0.01, 0.02, 0.03));
  Mat3 I;
  I << 0.04, 0.001, 0.002, 0.001, 0.05, 0.003, 0.002, 0.003, 0.06;
  EXPECT_EQ(l0.inertia_com, I);
  EXPECT_EQ(l0.limits.q_min, -1.1);
  EXPECT_EQ(l0.limits.q_max, 1.2);
  EXPECT_EQ(l0.limits.dq_max, 2.5);
  EXPECT_EQ(l0.limits.ddq_max, 10.0);
  EXPECT_EQ(l0.limits.tau_max, 50.0);

  // The flow-style link, with defaults for what it leaves out.
  const LinkParameters& l1 = m.links[1];
  EXPECT_EQ(l1.a, -0.2);
  EXPECT_EQ(l1.alpha, -0.5);
  EXPECT_EQ(l1.d, 0.05);
  EXPECT_EQ(l1.theta_offset, 0.0);
  EXPECT_EQ(l1.type, JointType::kPrismatic);
  EXPECT_EQ(l1.mass, 0.7);
  EXPECT_EQ(l1.com, Vec3::Zero());
  EXPECT_EQ(l1.inertia_com, Mat3::Zero());
  EXPECT_EQ(l1.limits.q_min, 0.0);
  EXPECT_EQ(l1.limits.q_max, 0.3);
  EXPECT_EQ(l1.limits.dq_max, kInf);
  EXPECT_EQ(l1.limits.ddq_max, kInf);
  EXPECT_EQ(l1.limits.tau_max, kInf);

  EXPECT_EQ(m.X_NS.translation(), Vec3(0.01, -0.02, 0.05));
  // rpy is URDF's: R = Rz(yaw)·Ry(pitch)·Rx(roll).
  const Mat3 R = Eigen::AngleAxisd(0.3, Vec3::UnitZ()).toRotationMatrix() *
                 Eigen::AngleAxisd(-0.2, Vec3::UnitY()).toRotationMatrix() *
                 Eigen::AngleAxisd(0.1, Vec3::UnitX()).toRotationMatrix();
  EXPECT_LT((m.X_NS.linear() - R).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(RobotLoaderYaml, MinimalFileGetsTheDocumentedDefaults) {
  const std::string path = WriteModel("minimal_arm.yml", "dh: standard\nlinks:\n  - {a: 0.5, alpha: 0, d: 0}\n");
  const RobotModel m = LoadRobotYaml(path);
  EXPECT_EQ(m.name, "minimal_arm");  // the file's stem
  EXPECT_EQ(m.convention, DhConvention::kStandard);
  EXPECT_EQ(m.gravity_B, Vec3(0, 0, -9.81));
  EXPECT_TRUE(m.X_NS.isApprox(Pose::Identity()));
  ASSERT_EQ(m.dof(), 1);
  EXPECT_EQ(m.links[0].type, JointType::kRevolute);
  EXPECT_EQ(m.links[0].mass, 0.0);
  EXPECT_EQ(m.links[0].limits.q_min, -kInf);
  EXPECT_EQ(m.links[0].limits.q_max, kInf);
  EXPECT_EQ(m.links[0].limits.tau_max, kInf);
}

TEST(RobotLoaderYaml, RoundTripsThroughRobotModelToYaml) {
  std::vector<RobotModel> models{LoadRobotYaml(WriteModel("full_again.yaml", kFullYaml))};
  for (const auto& name : RobotPresetNames()) {
    RobotModel preset = RobotPreset(name);
    if (preset.convention != DhConvention::kJointOrigins) {
      models.push_back(std::move(preset));
      continue;
    }
    // The YAML schema holds DH tables: a joint-origin preset (a maker's URDF chain) is refused by name.
    try {
      RobotModelToYaml(preset);
      ADD_FAILURE() << name << ": no error";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("'" + name + "' uses joint origins"), std::string::npos) << e.what();
    }
  }
  for (const RobotModel& original : models) {
    SCOPED_TRACE(original.name);
    const std::string path = WriteModel("roundtrip_" + original.name + ".yaml", RobotModelToYaml(original));
    const RobotModel back = LoadRobotYaml(path);
    EXPECT_EQ(back.source, path);
    ExpectSameModel(back, original);
  }
}

TEST(RobotLoaderYaml, WriterRefusesJointOriginModels) {
  RobotModel m;
  m.convention = DhConvention::kJointOrigins;
  m.links.resize(1);
  EXPECT_THROW(RobotModelToYaml(m), std::invalid_argument);
}

// Each malformed file names the exact line (1-based) and field.
const char* const kGoodHead = "name: bad\ndh: standard\nlinks:\n  - {a: 0, alpha: 0, d: 0.1}\n";  // lines 1-4

TEST(RobotLoaderYaml, TextMassNamesLineAndField) {
  ExpectYamlError("text_mass.yaml", std::string(kGoodHead) + "  - a: 0.2\n    alpha: 0\n    d: 0\n    mass: abc\n", 8,
                  "links[1].mass", "expected a number, got 'abc'");
}

TEST(RobotLoaderYaml, TwoElementComNamesLineAndField) {
  ExpectYamlError("short_com.yaml",
                  std::string(kGoodHead) + "  - a: 0.2\n    alpha: 0\n    d: 0\n    mass: 1\n    com: [0.1, 0.2]\n", 9,
                  "links[1].com", "expected a list of 3 numbers, got 2");
}

TEST(RobotLoaderYaml, MissingDNamesTheLinkAndTheKey) {
  // The link map starts on line 5; the error points there and says which key is missing.
  ExpectYamlError("missing_d.yaml", std::string(kGoodHead) + "  - a: 0.2\n    alpha: 0\n    mass: 1\n", 5,
                  "links[1].d", "missing required key 'd'");
}

TEST(RobotLoaderYaml, UnknownKeyIsNamed) {
  ExpectYamlError("typo.yaml", std::string(kGoodHead) + "  - a: 0.2\n    alpha: 0\n    d: 0\n    masss: 1\n", 8,
                  "links[1].masss", "unknown key 'masss'");
  ExpectYamlError("typo_top.yaml", std::string(kGoodHead) + "sensr: {xyz: [0, 0, 0]}\n", 5, "sensr",
                  "unknown key 'sensr'");
}

TEST(RobotLoaderYaml, BadDhValueIsNamed) {
  ExpectYamlError("bad_dh.yaml", "name: bad\ndh: craig\nlinks:\n  - {a: 0, alpha: 0, d: 0.1}\n", 2, "dh",
                  "unknown DH convention 'craig'");
}

TEST(RobotLoaderYaml, SyntaxErrorHasYamlCppsLine) {
  // "   alpha" is indented one column short of "a": the block sequence entry ends early.
  ExpectYamlError("syntax.yaml", std::string(kGoodHead) + "  - a: 0.2\n   alpha: 0\n", 6, "",
                  "YAML syntax error");
}

TEST(RobotLoaderYaml, NegativeMassFromValidateIsLocated) {
  ExpectYamlError("negative_mass.yaml",
                  std::string(kGoodHead) + "  - a: 0.2\n    alpha: 0\n    d: 0\n  - a: 0\n    alpha: 0\n    d: 0\n"
                                           "    mass: -1.5\n",
                  11, "links[2].mass", "is negative");
}

TEST(RobotLoaderYaml, OtherMistakesAreLocated) {
  ExpectYamlError("bad_type.yaml", std::string(kGoodHead) + "  - {a: 0, alpha: 0, d: 0, type: helical}\n", 5,
                  "links[1].type", "unknown joint type 'helical'");
  ExpectYamlError("scalar_link.yaml", std::string(kGoodHead) + "  - 3\n", 5, "links[1]", "expected a map");
  ExpectYamlError("no_links.yaml", "name: bad\ndh: standard\n", 1, "links", "missing required key 'links'");
  ExpectYamlError("inertia_len.yaml", std::string(kGoodHead) + "  - {a: 0, alpha: 0, d: 0, inertia: [1, 0, 0]}\n", 5,
                  "links[1].inertia", "expected a list of 6 numbers, got 3");
  ExpectYamlError("limits.yaml", std::string(kGoodHead) + "  - {a: 0, alpha: 0, d: 0, q_min: 1, q_max: -1}\n", 5,
                  "links[1].q_min", "is above q_max");
  ExpectYamlError("gravity.yaml", std::string(kGoodHead) + "gravity: [0, 0, x]\n", 5, "gravity[2]",
                  "expected a number, got 'x'");
  ExpectYamlError("dup.yaml", std::string(kGoodHead) + "  - {a: 0, alpha: 0, d: 0, a: 1}\n", 5, "links[1].a",
                  "duplicate key");
}

// A link inertia no rigid body has: principal moments breaking A + B >= C. The tensor is UFACTORY's xArm 6 link 2 as
// xarm_ros2's master branch gives it (principal moments 0.00306, 0.02364, 0.02690 kg·m²): positive definite, and its
// diagonal alone passes the test, so only the principal moments show it. A thin rod's (0, I, I: A + B = C) passes.
constexpr const char* kNonPhysicalInertia = "[0.0248674, -0.00430651, -0.00067797, 0.00485548, 0.00457245, 0.02387827]";

TEST(RobotLoaderYaml, NonPhysicalLinkInertiaIsLocated) {
  ExpectYamlError("triangle.yaml",
                  std::string(kGoodHead) + "  - {a: 0, alpha: 0, d: 0, mass: 1.71, inertia: " + kNonPhysicalInertia +
                      "}\n",
                  5, "links[1].inertia", "break the triangle inequality A + B >= C");
  const std::string rod = WriteModel(
      "rod.yaml", std::string(kGoodHead) + "  - {a: 0, alpha: 0, d: 0, mass: 1, inertia: [0, 0, 0, 0.1, 0, 0.1]}\n");
  EXPECT_NO_THROW(LoadRobotYaml(rod));
}

TEST(RobotModelValidate, RefusesNonPhysicalLinkInertia) {
  RobotModel m = RobotPreset("ur5e");
  m.links[2].inertia_com << 0.0248674, -0.00430651, -0.00067797,  //
      -0.00430651, 0.00485548, 0.00457245,                          //
      -0.00067797, 0.00457245, 0.02387827;
  try {
    m.Validate();
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("robot model 'ur5e', link 3, field 'inertia': is not a rigid body's"), std::string::npos) << msg;
    EXPECT_NE(msg.find("0.00305792 + 0.0236436 < 0.0268997"), std::string::npos) << msg;
  }
  // Moments on the bound (a thin rod, a flat plate) and tiny violations from rounding (1e-13 kg·m²) pass.
  m.links[2].inertia_com = Vec3(0.0, 0.2, 0.2).asDiagonal();
  EXPECT_NO_THROW(m.Validate());
  m.links[2].inertia_com = Vec3(0.1, 0.2, 0.3 + 1e-13).asDiagonal();
  EXPECT_NO_THROW(m.Validate());
  m.links[2].inertia_com = Vec3(0.1, 0.2, 0.3 + 1e-9).asDiagonal();
  EXPECT_THROW(m.Validate(), std::invalid_argument);
}

TEST(RobotLoaderYaml, UnreadableFileNamesIt) {
  const std::string path = heft::test::TestTmpPath("does_not_exist.yaml");
  try {
    LoadRobotYaml(path);
    FAIL() << "no error";
  } catch (const RobotModelError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": cannot open the file (No such file or directory)");
  }
}

// ---------------------------------------------------------------------------------------------------------------------
// URDF

/// A toy arm: base → j1 (revolute) → link1 [+ camera, fixed, off the path] → j2 (continuous, axis −z)
/// → link2 [+ finger, revolute branch: ignored] → elbow_offset (fixed) → link2b → j3 (prismatic, axis
/// (1,1,0)) → link3 → j4 (revolute, axis y) → link4 → flange (fixed) → tool0 → payload (fixed, below
/// the tip: excluded). Origins and inertial frames are rotated.
const char* const kToyUrdf = R"(<?xml version="1.0"?>
<robot name="toy_arm">
  <link name="base_link">
    <inertial><origin xyz="0 0 0.05"/><mass value="5"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0.3" rpy="0 0 0.2"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.0" velocity="1.5" effort="40"/>
  </joint>
  <link name="link1">
    <inertial><origin xyz="0.01 0.02 0.1" rpy="0.3 -0.2 0.1"/><mass value="2"/>
      <inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.03" iyz="0.0015" izz="0.01"/></inertial>
  </link>
  <joint name="camera_mount" type="fixed">
    <parent link="link1"/><child link="camera"/><origin xyz="0.05 0 0.12" rpy="0 0.5 0"/>
  </joint>
  <link name="camera">
    <inertial><origin xyz="0.01 0 0" rpy="0 0 0.4"/><mass value="0.3"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.0015"/></inertial>
  </link>
  <joint name="j2" type="continuous">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0 0.1 0.2" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 -1"/>
    <limit velocity="2" effort="20"/>
  </joint>
  <link name="link2">
    <inertial><origin xyz="0.2 0 0.01" rpy="0 0.1 0"/><mass value="3"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.05"/></inertial>
  </link>
  <joint name="finger_joint" type="revolute">
    <parent link="link2"/><child link="finger"/><origin xyz="0.1 0 0"/><axis xyz="1 0 0"/>
    <limit lower="0" upper="1" velocity="1" effort="1"/>
  </joint>
  <link name="finger">
    <inertial><mass value="9"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
  </link>
  <joint name="elbow_offset" type="fixed">
    <parent link="link2"/><child link="link2b"/><origin xyz="0.4 0 0" rpy="0.1 0.2 0.3"/>
  </joint>
  <link name="link2b">
    <inertial><origin xyz="0 0.01 0.02" rpy="0.2 0 -0.3"/><mass value="0.5"/>
      <inertia ixx="0.002" ixy="0.0001" ixz="0" iyy="0.003" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="j3" type="prismatic">
    <parent link="link2b"/><child link="link3"/>
    <origin xyz="0 0 0.05" rpy="0 -0.3 0"/><axis xyz="1 1 0"/>
    <limit lower="0" upper="0.2" velocity="0.5" effort="100"/>
  </joint>
  <link name="link3">
    <inertial><origin xyz="0.05 0 0"/><mass value="1"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.004"/></inertial>
  </link>
  <joint name="j4" type="revolute">
    <parent link="link3"/><child link="link4"/><origin xyz="0 0 0.1"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" velocity="3" effort="10"/>
  </joint>
  <link name="link4">
    <inertial><origin xyz="0 0 0.03"/><mass value="0.4"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0002"/></inertial>
  </link>
  <joint name="flange" type="fixed">
    <parent link="link4"/><child link="tool0"/><origin xyz="0 0 0.08" rpy="0 0 0.7853981633974483"/>
  </joint>
  <link name="tool0">
    <inertial><origin xyz="0 0 0.01" rpy="0.5 0 0"/><mass value="0.2"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0003"/></inertial>
  </link>
  <joint name="payload_joint" type="fixed">
    <parent link="tool0"/><child link="payload"/><origin xyz="0 0 0.05"/>
  </joint>
  <link name="payload">
    <inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
</robot>
)";

Pose Origin(const Vec3& xyz, const Vec3& rpy) {
  Pose X = Pose::Identity();
  X.linear() = RotationFromRpy(rpy);
  X.translation() = xyz;
  return X;
}
Pose Rot(const Vec3& axis, double q) {
  Pose X = Pose::Identity();
  X.linear() = Eigen::AngleAxisd(q, axis.normalized()).toRotationMatrix();
  return X;
}
Pose Trans(const Vec3& v) {
  Pose X = Pose::Identity();
  X.translation() = v;
  return X;
}

/// A URDF <inertial>: mass, COM and inertia about it, the latter in the inertia frame rotated by rpy.
struct Body {
  double m;
  Vec3 xyz, rpy;
  Mat3 I;  // in the rotated inertia frame
};
Mat3 Diag(double a, double b, double c) { return Vec3(a, b, c).asDiagonal(); }

/// Bodies rigidly joined, each at pose X (its link frame in the common frame): total mass, COM and
/// inertia about that COM by the parallel-axis theorem, all in the common frame.
void Combine(const std::vector<std::pair<Body, Pose>>& bodies, double& m, Vec3& c, Mat3& I) {
  m = 0;
  c.setZero();
  for (const auto& [b, X] : bodies) {
    m += b.m;
    c += b.m * (X * b.xyz);
  }
  c /= m;
  I.setZero();
  for (const auto& [b, X] : bodies) {
    const Mat3 R = X.linear() * RotationFromRpy(b.rpy);
    const Vec3 r = X * b.xyz - c;
    I += R * b.I * R.transpose() + b.m * (r.squaredNorm() * Mat3::Identity() - r * r.transpose());
  }
}

const Pose kO1 = Origin({0, 0, 0.3}, {0, 0, 0.2});
const Pose kOCamera = Origin({0.05, 0, 0.12}, {0, 0.5, 0});
const Pose kO2 = Origin({0, 0.1, 0.2}, {kPi / 2, 0, 0});
const Pose kOElbow = Origin({0.4, 0, 0}, {0.1, 0.2, 0.3});
const Pose kO3 = Origin({0, 0, 0.05}, {0, -0.3, 0});
const Pose kO4 = Origin({0, 0, 0.1}, {0, 0, 0});
const Pose kOFlange = Origin({0, 0, 0.08}, {0, 0, kPi / 4});
const Vec3 kAxis3 = Vec3(1, 1, 0).normalized();

TEST(RobotLoaderUrdf, ToyArmLoadsWithFixedJointsFolded) {
  const std::string path = WriteModel("toy_arm.urdf", kToyUrdf);
  UrdfOptions options;
  options.tip = "tool0";
  options.X_tip_S = Origin({0.001, 0.002, 0.03}, {0.1, 0.2, -0.3});
  options.gravity_B = Vec3(0, 9.81, 0);
  const RobotModel m = LoadRobotUrdf(path, options);
  EXPECT_EQ(m.name, "toy_arm");
  EXPECT_EQ(m.source, path);
  EXPECT_EQ(m.convention, DhConvention::kJointOrigins);
  EXPECT_EQ(m.gravity_B, Vec3(0, 9.81, 0));
  ASSERT_EQ(m.dof(), 4);

  const auto near = [](const Pose& a, const Pose& b) { return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff(); };
  EXPECT_LT(near(m.links[0].origin, kO1), 1e-15);
  EXPECT_LT(near(m.links[1].origin, kO2), 1e-15);
  EXPECT_LT(near(m.links[2].origin, kOElbow * kO3), 1e-15);
  EXPECT_LT(near(m.links[3].origin, kO4), 1e-15);
  EXPECT_LT(near(m.X_NS, kOFlange * options.X_tip_S), 1e-15);
  EXPECT_LT((m.links[1].axis - Vec3(0, 0, -1)).norm(), 1e-15);
  EXPECT_LT((m.links[2].axis - kAxis3).norm(), 1e-15);

  EXPECT_EQ(m.links[0].type, JointType::kRevolute);
  EXPECT_EQ(m.links[1].type, JointType::kRevolute);  // continuous
  EXPECT_EQ(m.links[2].type, JointType::kPrismatic);
  EXPECT_EQ(m.links[0].limits.q_min, -2.5);
  EXPECT_EQ(m.links[0].limits.q_max, 2.0);
  EXPECT_EQ(m.links[0].limits.dq_max, 1.5);
  EXPECT_EQ(m.links[0].limits.tau_max, 40.0);
  EXPECT_EQ(m.links[0].limits.ddq_max, kInf);
  EXPECT_EQ(m.links[1].limits.q_min, -kInf);  // continuous: no position limits
  EXPECT_EQ(m.links[1].limits.q_max, kInf);
  EXPECT_EQ(m.links[1].limits.dq_max, 2.0);
  EXPECT_EQ(m.links[1].limits.tau_max, 20.0);
  EXPECT_EQ(m.links[2].limits.q_max, 0.2);
  EXPECT_EQ(m.links[2].limits.tau_max, 100.0);

  // Inertials: link1 + camera; link2 + link2b (not the finger); link3; link4 + tool0 (not the payload).
  Mat3 I1;
  I1 << 0.02, 0.001, -0.002, 0.001, 0.03, 0.0015, -0.002, 0.0015, 0.01;
  const Body link1{2, {0.01, 0.02, 0.1}, {0.3, -0.2, 0.1}, I1};
  const Body camera{0.3, {0.01, 0, 0}, {0, 0, 0.4}, Diag(0.001, 0.002, 0.0015)};
  const Body link2{3, {0.2, 0, 0.01}, {0, 0.1, 0}, Diag(0.01, 0.05, 0.05)};
  Mat3 I2b = Diag(0.002, 0.003, 0.001);
  I2b(0, 1) = I2b(1, 0) = 0.0001;
  const Body link2b{0.5, {0, 0.01, 0.02}, {0.2, 0, -0.3}, I2b};
  const Body link3{1, {0.05, 0, 0}, {0, 0, 0}, Diag(0.001, 0.004, 0.004)};
  const Body link4{0.4, {0, 0, 0.03}, {0, 0, 0}, Diag(0.0004, 0.0004, 0.0002)};
  const Body tool0{0.2, {0, 0, 0.01}, {0.5, 0, 0}, Diag(0.0001, 0.0002, 0.0003)};
  const std::vector<std::vector<std::pair<Body, Pose>>> expected{
      {{link1, Pose::Identity()}, {camera, kOCamera}},
      {{link2, Pose::Identity()}, {link2b, kOElbow}},
      {{link3, Pose::Identity()}},
      {{link4, Pose::Identity()}, {tool0, kOFlange}},
  };
  for (std::size_t i = 0; i < expected.size(); ++i) {
    SCOPED_TRACE("link " + std::to_string(i));
    double mass;
    Vec3 com;
    Mat3 I;
    Combine(expected[i], mass, com, I);
    EXPECT_NEAR(m.links[i].mass, mass, 1e-14);
    EXPECT_LT((m.links[i].com - com).norm(), 1e-14);
    EXPECT_LT((m.links[i].inertia_com - I).cwiseAbs().maxCoeff(), 1e-14);
  }

  // Forward kinematics against the URDF origins multiplied by hand.
  const Robot robot(m);
  RobotData data;
  const std::vector<std::array<double, 4>> configurations{{0, 0, 0, 0}, {0.3, -1.1, 0.12, 0.7}, {-2, 2.5, 0.05, -0.9}};
  for (const auto& q4 : configurations) {
    JointVector q(4);
    q << q4[0], q4[1], q4[2], q4[3];
    const Pose expected_X_BS = kO1 * Rot(Vec3::UnitZ(), q[0]) * kO2 * Rot(-Vec3::UnitZ(), q[1]) * kOElbow * kO3 *
                               Trans(kAxis3 * q[2]) * kO4 * Rot(Vec3::UnitY(), q[3]) * kOFlange * options.X_tip_S;
    EXPECT_LT(near(robot.SensorPose(q, data), expected_X_BS), 1e-14) << "q = " << q.transpose();
  }
}

TEST(RobotLoaderUrdf, TipMayBeAJointAndBaseAnyLink) {
  const std::string path = WriteModel("toy_arm_tips.urdf", kToyUrdf);
  UrdfOptions by_link;
  by_link.tip = "tool0";
  UrdfOptions by_joint;
  by_joint.tip = "flange";  // its child link, tool0
  ExpectSameModel(LoadRobotUrdf(path, by_joint), LoadRobotUrdf(path, by_link));

  UrdfOptions from_link1 = by_link;
  from_link1.base_link = "link1";
  const RobotModel m = LoadRobotUrdf(path, from_link1);
  ASSERT_EQ(m.dof(), 3);
  EXPECT_LT((m.links[0].origin.matrix() - kO2.matrix()).cwiseAbs().maxCoeff(), 1e-15);

  UrdfOptions to_link3;
  to_link3.tip = "link3";
  const RobotModel short_arm = LoadRobotUrdf(path, to_link3);
  EXPECT_EQ(short_arm.dof(), 3);
  EXPECT_TRUE(short_arm.X_NS.isApprox(Pose::Identity()));
}

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

/// The URDF of a DH model: per row a moving joint into a bare joint link J_i, then a fixed joint to
/// the DH link frame L_i, which carries the inertial. Standard DH: joint at L_{i−1}, fixed part
/// Tz(d)·Tx(a)·Rx(α); modified: joint origin Rx(α_{i−1})·Tx(a_{i−1}), fixed part Tz(d_i). The sensor
/// is one more fixed joint.
std::string DhAsUrdf(const RobotModel& m) {
  const bool standard = m.convention == DhConvention::kStandard;
  std::string x = "<robot name=\"" + m.name + "_urdf\">\n  <link name=\"L0\"/>\n";
  for (std::size_t k = 0; k < m.links.size(); ++k) {
    const LinkParameters& l = m.links[k];
    const std::string i = std::to_string(k + 1), prev = std::to_string(k);
    const std::string joint_origin =
        standard ? "xyz=\"0 0 0\" rpy=\"0 0 " + Num(l.theta_offset) + "\""
                 : "xyz=\"" + Num(l.a) + " 0 0\" rpy=\"" + Num(l.alpha) + " 0 0\"";
    const std::string fixed_origin =
        standard ? "xyz=\"" + Num(l.a) + " 0 " + Num(l.d) + "\" rpy=\"" + Num(l.alpha) + " 0 0\""
                 : "xyz=\"0 0 " + Num(l.d) + "\" rpy=\"0 0 0\"";
    EXPECT_TRUE(standard || l.theta_offset == 0.0);
    x += "  <joint name=\"q" + i + "\" type=\"revolute\"><parent link=\"L" + prev + "\"/><child link=\"J" + i +
         "\"/><origin " + joint_origin + "/><axis xyz=\"0 0 1\"/><limit lower=\"" + Num(l.limits.q_min) +
         "\" upper=\"" + Num(l.limits.q_max) + "\" velocity=\"" + Num(l.limits.dq_max) + "\" effort=\"" +
         Num(l.limits.tau_max) + "\"/></joint>\n";
    x += "  <link name=\"J" + i + "\"/>\n";
    x += "  <joint name=\"f" + i + "\" type=\"fixed\"><parent link=\"J" + i + "\"/><child link=\"L" + i +
         "\"/><origin " + fixed_origin + "/></joint>\n";
    const Mat3& I = l.inertia_com;
    x += "  <link name=\"L" + i + "\"><inertial><origin xyz=\"" + Num(l.com.x()) + " " + Num(l.com.y()) + " " +
         Num(l.com.z()) + "\"/><mass value=\"" + Num(l.mass) + "\"/><inertia ixx=\"" + Num(I(0, 0)) + "\" ixy=\"" +
         Num(I(0, 1)) + "\" ixz=\"" + Num(I(0, 2)) + "\" iyy=\"" + Num(I(1, 1)) + "\" iyz=\"" + Num(I(1, 2)) +
         "\" izz=\"" + Num(I(2, 2)) + "\"/></inertial></link>\n";
  }
  const Vec3 p = m.X_NS.translation(), rpy = RpyFromRotation(m.X_NS.linear());
  x += "  <joint name=\"sensor_mount\" type=\"fixed\"><parent link=\"L" + std::to_string(m.links.size()) +
       "\"/><child link=\"sensor\"/><origin xyz=\"" + Num(p.x()) + " " + Num(p.y()) + " " + Num(p.z()) +
       "\" rpy=\"" + Num(rpy.x()) + " " + Num(rpy.y()) + " " + Num(rpy.z()) + "\"/></joint>\n";
  return x + "  <link name=\"sensor\"/>\n</robot>\n";
}

TEST(RobotLoaderUrdf, PresetsWrittenAsUrdfHaveTheSameKinematicsAndDynamics) {
  // Cross-checks the joint-origin chain (and the merging of fixed links' inertials) against the DH
  // chains: the same robot, two descriptions, one answer.
  for (const auto& name : RobotPresetNames()) {
    SCOPED_TRACE(name);
    const RobotModel dh = RobotPreset(name);
    // Joint-origin presets are URDF chains already, checked against KDL on the maker's URDF
    // (KdlOracleMakerUrdf.*, heft_oracle_tests).
    if (dh.convention == DhConvention::kJointOrigins) continue;
    const RobotModel urdf = LoadRobotUrdf(WriteModel(name + "_as.urdf", DhAsUrdf(dh)));
    ASSERT_EQ(urdf.dof(), dh.dof());
    const Robot a(dh), b(urdf);
    RobotData da, db;
    std::srand(7);
    for (int trial = 0; trial < 5; ++trial) {
      const JointVector q = JointVector::Random(dh.dof()) * 2.0;
      const JointVector dq = JointVector::Random(dh.dof());
      const JointVector ddq = JointVector::Random(dh.dof()) * 3.0;
      const Vec6 F_S = Vec6::Random() * 10.0;
      EXPECT_LT((a.SensorPose(q, da).matrix() - b.SensorPose(q, db).matrix()).cwiseAbs().maxCoeff(), 1e-14);
      JointVector ta, tb;
      a.InverseDynamics(q, dq, ddq, F_S, da, ta);
      b.InverseDynamics(q, dq, ddq, F_S, db, tb);
      EXPECT_LT((ta - tb).cwiseAbs().maxCoeff(), 1e-11 * (1.0 + ta.cwiseAbs().maxCoeff()))
          << ta.transpose() << "\n" << tb.transpose();
      const SensorKinematics sa = a.SensorMotionFromJointState(q, dq, ddq, da);
      const SensorKinematics sb = b.SensorMotionFromJointState(q, dq, ddq, db);
      EXPECT_LT((sa.a_BSo_S - sb.a_BSo_S).norm() + (sa.alpha_BS_S - sb.alpha_BS_S).norm() +
                    (sa.w_BS_S - sb.w_BS_S).norm() + (sa.g_S - sb.g_S).norm(),
                1e-12);
    }
  }
}

void ExpectUrdfError(const std::string& path, const UrdfOptions& options, const std::string& element,
                     const std::string& problem) {
  try {
    LoadRobotUrdf(path, options);
    ADD_FAILURE() << "no error; expected " << element;
  } catch (const RobotModelError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.field(), element) << msg;
    EXPECT_EQ(msg.rfind(path + ": " + element, 0), 0u) << msg;
    EXPECT_NE(msg.find(problem), std::string::npos) << msg;
  }
}

TEST(RobotLoaderUrdf, ErrorsNameTheFileAndTheElement) {
  const std::string path = WriteModel("toy_arm_errors.urdf", kToyUrdf);
  ExpectUrdfError(path, {}, "link 'base_link'", "3 leaves ('camera', 'finger', 'payload')");
  UrdfOptions o;
  o.tip = "nope";
  ExpectUrdfError(path, o, "tip 'nope'", "neither a link nor a joint");
  o.tip = "link1";
  o.base_link = "link3";
  ExpectUrdfError(path, o, "link 'link1'", "is not below base link 'link3'");
  o = {};
  o.base_link = "nowhere";
  ExpectUrdfError(path, o, "link 'nowhere'", "not a link");
  o = {};
  o.tip = "camera";
  o.base_link = "link2";  // camera hangs off link1
  ExpectUrdfError(path, o, "link 'camera'", "is not below");
  o = {};
  o.tip = "link2b";
  o.base_link = "link2";  // only a fixed joint in between
  ExpectUrdfError(path, o, "", "no revolute, continuous or prismatic joint");

  const std::string floating = WriteModel("floating.urdf", R"(<robot name="f">
  <link name="world"/><link name="body"/><link name="arm"/>
  <joint name="free_flyer" type="floating"><parent link="world"/><child link="body"/></joint>
  <joint name="j" type="revolute"><parent link="body"/><child link="arm"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>)");
  ExpectUrdfError(floating, {}, "joint 'free_flyer'", "floating joints are not supported");

  const std::string negative = WriteModel("negative_mass.urdf", R"(<robot name="n">
  <link name="base"/>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <link name="arm"><inertial><mass value="-2"/>
    <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
</robot>)");
  ExpectUrdfError(negative, {}, "joint 'j' (child link 'arm')", "mass': is negative");

  const std::string triangle = WriteModel("triangle.urdf", R"(<robot name="t">
  <link name="base"/>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <link name="arm"><inertial><origin xyz="0.03531 -0.21398 0.03386" rpy="0.3 -0.2 0.1"/><mass value="1.71"/>
    <inertia ixx="0.0248674" ixy="-0.00430651" ixz="-0.00067797" iyy="0.00485548" iyz="0.00457245" izz="0.02387827"/>
  </inertial></link>
</robot>)");
  ExpectUrdfError(triangle, {}, "joint 'j' (child link 'arm')", "inertia': is not a rigid body's");

  const std::string broken = WriteModel("broken.urdf", "<robot name=\"b\"><link name=\"a\"></robot>");
  ExpectUrdfError(broken, {}, "", "could not parse");
  ExpectUrdfError(heft::test::TestTmpPath("missing.urdf"), {}, "", "cannot open the file");
}

// ---------------------------------------------------------------------------------------------------------------------
// Presets

TEST(RobotLoaderPresets, LoadValidateAndHaveTheRightDof) {
  EXPECT_EQ(RobotPresetNames(), (std::vector<std::string>{"fr3", "gen3", "iiwa14", "iiwa7", "panda", "ur10e", "ur16e", "ur3e", "ur5e", "xarm6", "xarm7"}));
  const RobotModel ur = RobotPreset("ur5e");
  EXPECT_EQ(ur.dof(), 6);
  EXPECT_EQ(ur.convention, DhConvention::kStandard);
  const RobotModel panda = RobotPreset("panda");
  EXPECT_EQ(panda.dof(), 7);
  EXPECT_EQ(panda.convention, DhConvention::kModified);
  std::vector<RobotModel> all;
  for (const auto& name : RobotPresetNames()) all.push_back(RobotPreset(name));
  for (const RobotModel* m : {&ur, &panda}) all.push_back(*m);
  for (const RobotModel* m = all.data(); m != all.data() + all.size(); ++m) {
    EXPECT_NO_THROW(m->Validate()) << m->name;
    EXPECT_FALSE(m->source.empty());
    for (const auto& l : m->links) {
      EXPECT_GT(l.mass, 0.0);
      EXPECT_GT(l.inertia_com.trace(), 0.0);
      // The iiwa description's efforts are not KUKA's ratings (docs/robot_models.md): those presets have none.
      if (m->name != "iiwa7" && m->name != "iiwa14") EXPECT_LT(l.limits.tau_max, kInf) << m->name;
      EXPECT_LT(l.limits.dq_max, kInf);
    }
  }
  double ur_mass = 0;
  for (const auto& l : ur.links) ur_mass += l.mass;
  EXPECT_NEAR(ur_mass, 3.761 + 8.058 + 2.846 + 1.37 + 1.3 + 0.365, 1e-12);
  EXPECT_EQ(ur.links[1].com, Vec3(0.2125, 0, 0.11336));
  EXPECT_EQ(panda.links[3].mass, 3.587895);
  EXPECT_EQ(panda.links[3].limits.q_max, -0.0698);
  EXPECT_EQ(panda.links[6].limits.tau_max, 12.0);

  try {
    RobotPreset("kuka");
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("fr3, gen3, iiwa14, iiwa7, panda, ur10e, ur16e, ur3e, ur5e, xarm6, xarm7"), std::string::npos) << e.what();
  }
}

TEST(RobotLoaderPresets, Ur5eFlangeAtHome) {
  // Standard DH at q = 0: the arm stretched along −x, the wrist offsets along −y and −z:
  // x = a2 + a3, y = −(d4 + d6), z = d1 − d5; the flange's z points along −y of the base.
  const Robot robot(RobotPreset("ur5e"));
  RobotData data;
  const Pose X = robot.SensorPose(JointVector::Zero(6), data);
  EXPECT_LT((X.translation() - Vec3(-0.425 - 0.3922, -(0.1333 + 0.0996), 0.1625 - 0.0997)).norm(), 1e-14);
  EXPECT_LT((X.translation() - Vec3(-0.8172, -0.2329, 0.0628)).norm(), 1e-12);
  Mat3 R;
  R << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  EXPECT_LT((X.linear() - R).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(RobotLoaderPresets, PandaFlangeAtZero) {
  // Modified DH at q = 0: x = a4 + a5 + a7 = 0.088, z = d1 + d3 + d5 − 0.107 (z7 points down).
  const Robot robot(RobotPreset("panda"));
  RobotData data;
  const Pose X = robot.SensorPose(JointVector::Zero(7), data);
  EXPECT_LT((X.translation() - Vec3(0.088, 0, 0.333 + 0.316 + 0.384 - 0.107)).norm(), 1e-14);
  EXPECT_LT((X.translation() - Vec3(0.088, 0, 0.926)).norm(), 1e-12);
  Mat3 R;
  R << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  EXPECT_LT((X.linear() - R).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(RobotLoaderPresets, GravityTorquesAreFinite) {
  for (const auto& name : RobotPresetNames()) {
    const Robot robot(RobotPreset(name));
    RobotData data;
    JointVector G;
    JointVector q = JointVector::Constant(robot.dof(), 0.3);
    robot.GravityTorques(q, data, G);
    EXPECT_TRUE(G.allFinite()) << name;
    EXPECT_GT(G.norm(), 1.0) << name;
  }
}

// ---------------------------------------------------------------------------------------------------------------------
// LoadRobotModel

TEST(RobotLoaderDispatch, PresetsYamlAndUrdf) {
  ExpectSameModel(LoadRobotModel("ur5e"), RobotPreset("ur5e"));
  const std::string yaml = WriteModel("dispatch.YAML", kFullYaml);
  EXPECT_EQ(LoadRobotModel(yaml).name, "test_arm");
  const std::string urdf = WriteModel("dispatch.urdf", R"(<robot name="one">
  <link name="base"/><link name="arm"/>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>)");
  EXPECT_EQ(LoadRobotModel(urdf).dof(), 1);
  try {
    LoadRobotModel("robot.txt");
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("'robot.txt'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("fr3, gen3, iiwa14, iiwa7, panda, ur10e, ur16e, ur3e, ur5e, xarm6, xarm7"), std::string::npos) << msg;
  }
}

}  // namespace
}  // namespace heft
