// Built-in robot models, and LoadRobotModel's dispatch. docs/robot_models.md lists the sources.

#include <algorithm>
#include <array>
#include <cctype>
#include <filesystem>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "heft/inertia/inertial_parameters.hpp"
#include "heft/robot/robot_loader.hpp"

namespace heft {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kInf = JointLimits::kInf;

/// Inertia about the COM of a uniform solid cylinder of mass m, radius r and length L whose axis is
/// link-frame axis `axis` (0 = x, 1 = y, 2 = z): m·r²/2 about the axis, m·(3r² + L²)/12 across it.
Mat3 SolidCylinderInertia(double m, double r, double L, int axis) {
  const double across = m * (3.0 * r * r + L * L) / 12.0;
  Mat3 I = Mat3::Identity() * across;
  I(axis, axis) = 0.5 * m * r * r;
  return I;
}

/// The preset `name`: its links base to tip, their joints named `joint_names` (as the maker's ROS driver publishes
/// them), the sensor at `X_NS` in the last link's frame; `source` says where the numbers come from.
RobotModel PresetModel(const std::string& name, DhConvention convention, std::vector<std::string> joint_names,
                       std::vector<LinkParameters> links, const Pose& X_NS, const std::string& source) {
  return RobotModel{.name = name, .convention = convention, .links = std::move(links), .X_NS = X_NS, .source = source,
                    .joint_names = std::move(joint_names)};
}

/// A link in DH form: its row (a, α, d) of the maker's DH table, its mass, COM and inertia about the COM in the
/// link's DH frame, and its joint's limits.
LinkParameters DhLink(double a, double alpha, double d, double mass, const Vec3& com, const Mat3& inertia_com,
                      const JointLimits& limits) {
  return LinkParameters{
      .a = a, .alpha = alpha, .d = d, .mass = mass, .com = com, .inertia_com = inertia_com, .limits = limits};
}

// ---------------------------------------------------------------------------------------------------------------------
// UR5e.
// Kinematics (standard DH), masses and centres of mass: Universal Robots, "DH Parameters for calculations of
// kinematics and dynamics", UR5e table: https://www.universal-robots.com/articles/ur/application-installation/
// dh-parameters-for-calculations-of-kinematics-and-dynamics/
// The centres of mass are in the DH frame of each link. UR publishes no inertia tensors for the UR5e (the article
// calls them negligible at this size), so each link's inertia here is an APPROXIMATION: a uniform solid cylinder
// centred at UR's COM, with heft's nominal (not UR's) sizes below — links 1, 4, 5 and 6 as actuator housings along
// the z axis of their DH frame, links 2 and 3 (upper arm, forearm) as tubes along x of length |a|.
// Limits: ±2π (±360°) position range and π rad/s (180°/s) on every joint, from UR's UR5e technical specification
// (e-Series user manual); torque limits 150 N·m (base, shoulder, elbow) and 28 N·m (wrists), UR's "Max. joint
// torques" article. UR publishes no acceleration limits: left infinite.
struct UrLink {
  double a, alpha, d;
  double mass;
  Vec3 com;
  double radius, length;  // approximating cylinder (m)
  int axis;               // its axis in the link frame
  double tau_max;
};

RobotModel Ur5e() {
  const std::array<UrLink, 6> rows{{
      {0.0, kPi / 2, 0.1625, 3.761, Vec3(0, -0.02561, 0.00193), 0.060, 0.135, 2, 150.0},
      {-0.425, 0.0, 0.0, 8.058, Vec3(0.2125, 0, 0.11336), 0.045, 0.425, 0, 150.0},
      {-0.3922, 0.0, 0.0, 2.846, Vec3(0.15, 0.0, 0.0265), 0.035, 0.3922, 0, 150.0},
      {0.0, kPi / 2, 0.1333, 1.37, Vec3(0, -0.0018, 0.01634), 0.045, 0.120, 2, 28.0},
      {0.0, -kPi / 2, 0.0997, 1.3, Vec3(0, 0.0018, 0.01634), 0.045, 0.120, 2, 28.0},
      {0.0, 0.0, 0.0996, 0.365, Vec3(0, 0, -0.001159), 0.045, 0.040, 2, 28.0},
  }};
  std::vector<LinkParameters> links;
  for (const UrLink& r : rows) {
    links.push_back(DhLink(r.a, r.alpha, r.d, r.mass, r.com, SolidCylinderInertia(r.mass, r.radius, r.length, r.axis),
                           {-2.0 * kPi, 2.0 * kPi, kPi, kInf, r.tau_max}));
  }
  // The joint names as Universal Robots' ROS 2 driver (Universal_Robots_ROS2_Driver, ur_description) publishes them;
  // the sensor at the tool flange (DH frame 6).
  return PresetModel(
      "ur5e", DhConvention::kStandard,
      {"shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"},
      std::move(links), Pose::Identity(),
      "preset ur5e: Universal Robots, 'DH Parameters for calculations of kinematics and dynamics' (UR5e: DH, masses, "
      "COMs); inertias approximated by solid cylinders; limits from the UR5e technical specification");
}

// ---------------------------------------------------------------------------------------------------------------------
// Franka Emika Panda.
// Kinematics: Franka's modified (Craig) DH table, https://frankaemika.github.io/docs/control_parameters.html
// ("Denavit-Hartenberg parameters"); row i holds a_{i−1}, α_{i−1}, d_i. The flange is d = 0.107 m along z7 (the
// table's "Flange" row, which has a = 0, α = 0, θ = 0): X_NS = Tz(0.107) and nothing else (no hand rotation).
// Dynamics: C. Gaz, M. Cognetti, A. Oliva, P. Robuffo Giordano, A. De Luca, "Dynamic identification of the Franka
// Emika Panda robot with retrieval of feasible parameters using penalty-based optimization", IEEE RA-L 4(4), 2019,
// supplementary material tables VIII–IX (also in github.com/marcocognetti/FrankaEmikaPandaDynModel): mass, COM in
// the DH link frame, inertia about the COM in link axes. Link 7 is the arm without a hand. Link 1's COM along its
// joint axis (z1) does not enter the dynamics and cannot be identified: the paper gives 0, kept here.
// Limits: Franka's "Limits for Panda" table (same page): q_min/q_max, dq_max, ddq_max, tau_max.
struct PandaLink {
  double a, alpha, d;
  double mass;
  Vec3 com;
  std::array<double, 6> inertia;  // ixx, ixy, ixz, iyy, iyz, izz about the COM (kg·m²)
  double q_min, q_max, dq_max, ddq_max, tau_max;
};

RobotModel Panda() {
  const std::array<PandaLink, 7> rows{{
      {0.0, 0.0, 0.333, 4.970684, Vec3(3.875e-03, 2.081e-03, 0.0),
       {7.0337e-01, -1.3900e-04, 6.7720e-03, 7.0661e-01, 1.9169e-02, 9.1170e-03},
       -2.8973, 2.8973, 2.1750, 15.0, 87.0},
      {0.0, -kPi / 2, 0.0, 0.646926, Vec3(-3.141e-03, -2.872e-02, 3.495e-03),
       {7.9620e-03, -3.9250e-03, 1.0254e-02, 2.8110e-02, 7.0400e-04, 2.5995e-02},
       -1.7628, 1.7628, 2.1750, 7.5, 87.0},
      {0.0, kPi / 2, 0.316, 3.228604, Vec3(2.7518e-02, 3.9252e-02, -6.6502e-02),
       {3.7242e-02, -4.7610e-03, -1.1396e-02, 3.6155e-02, -1.2805e-02, 1.0830e-02},
       -2.8973, 2.8973, 2.1750, 10.0, 87.0},
      {0.0825, kPi / 2, 0.0, 3.587895, Vec3(-5.317e-02, 1.04419e-01, 2.7454e-02),
       {2.5853e-02, 7.7960e-03, -1.3320e-03, 1.9552e-02, 8.6410e-03, 2.8323e-02},
       -3.0718, -0.0698, 2.1750, 12.5, 87.0},
      {-0.0825, -kPi / 2, 0.384, 1.225946, Vec3(-1.1953e-02, 4.1065e-02, -3.8437e-02),
       {3.5549e-02, -2.1170e-03, -4.0370e-03, 2.9474e-02, 2.2900e-04, 8.6270e-03},
       -2.8973, 2.8973, 2.6100, 15.0, 12.0},
      {0.0, kPi / 2, 0.0, 1.666555, Vec3(6.0149e-02, -1.4117e-02, -1.0517e-02),
       {1.9640e-03, 1.0900e-04, -1.1580e-03, 4.3540e-03, 3.4100e-04, 5.4330e-03},
       -0.0175, 3.7525, 2.6100, 20.0, 12.0},
      {0.088, kPi / 2, 0.0, 7.35522e-01, Vec3(1.0517e-02, -4.252e-03, 6.1597e-02),
       {1.2516e-02, -4.2800e-04, -1.1960e-03, 1.0027e-02, -7.4100e-04, 4.8150e-03},
       -2.8973, 2.8973, 2.6100, 20.0, 12.0},
  }};
  std::vector<LinkParameters> links;
  for (const PandaLink& r : rows) {
    links.push_back(DhLink(r.a, r.alpha, r.d, r.mass, r.com,
                           InertiaFromElements(Eigen::Matrix<double, 6, 1>(r.inertia.data())),
                           {r.q_min, r.q_max, r.dq_max, r.ddq_max, r.tau_max}));
  }
  Pose flange = Pose::Identity();
  flange.translation() = Vec3(0.0, 0.0, 0.107);  // along z7
  // The joint names as franka_ros / franka_ros2 (franka_description) publish them.
  return PresetModel("panda", DhConvention::kModified,
                     {"panda_joint1", "panda_joint2", "panda_joint3", "panda_joint4", "panda_joint5", "panda_joint6",
                      "panda_joint7"},
                     std::move(links), flange,
                     "preset panda: Franka Emika modified DH and 'Limits for Panda' (frankaemika.github.io/docs/"
                     "control_parameters.html); link dynamics from Gaz et al., IEEE RA-L 2019");
}

// ---------------------------------------------------------------------------------------------------------------------
// Presets in joint-origin (URDF) form: the makers' descriptions, number for number. Each row is one moving joint of the
// maker's URDF: its <origin> in the previous moving link's frame (xyz, rpy with R = Rz(yaw)·Ry(pitch)·Rx(roll)), its
// <axis>, and the child link's <inertial> (mass; COM at origin xyz; inertia about the COM in the frame rotated by
// origin rpy) and <limit>. tests/data/robots/<name>.urdf holds the same chain, expanded from the maker's files, and
// tests/robot/kdl_oracle_test.cpp checks every preset against KDL on that URDF.
struct UrdfJointRow {
  const char* preset;             // the preset whose joint it is
  Vec3 xyz, rpy;                  // joint origin in the previous link frame (m, rad)
  Vec3 axis;                      // unit axis in the joint frame
  double mass;                    // child link (kg)
  Vec3 com, inertia_rpy;          // <inertial><origin> (m, rad)
  std::array<double, 6> inertia;  // ixx, ixy, ixz, iyy, iyz, izz about the COM, inertial frame (kg·m²)
  double q_min, q_max, dq_max, tau_max;
};

/// Rz(yaw)·Ry(pitch)·Rx(roll), URDF's rpy.
Mat3 RpyRotation(const Vec3& rpy) {
  return (Eigen::AngleAxisd(rpy.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Vec3::UnitY()) *
          Eigen::AngleAxisd(rpy.x(), Vec3::UnitX()))
      .toRotationMatrix();
}

Pose RpyPose(const Vec3& xyz, const Vec3& rpy) {
  Pose X = Pose::Identity();
  X.linear() = RpyRotation(rpy);
  X.translation() = xyz;
  return X;
}

const std::vector<UrdfJointRow>& UrdfJointRows();

/// The kJointOrigins preset `name` from its rows of UrdfJointRows(), its URDF joints named `joint_names`; the sensor
/// at `X_NS` in the last moving link's frame.
RobotModel JointOriginModel(const std::string& name, std::vector<std::string> joint_names, const Pose& X_NS,
                            const std::string& source) {
  std::vector<LinkParameters> links;
  for (const UrdfJointRow& r : UrdfJointRows()) {
    if (name != r.preset) continue;
    const Mat3 R = RpyRotation(r.inertia_rpy);
    const Mat3 inertia = InertiaFromElements(Eigen::Matrix<double, 6, 1>(r.inertia.data()));
    links.push_back(LinkParameters{.origin = RpyPose(r.xyz, r.rpy),
                                   .axis = r.axis,
                                   .mass = r.mass,
                                   .com = r.com,
                                   .inertia_com = R * inertia * R.transpose(),
                                   .limits = {r.q_min, r.q_max, r.dq_max, kInf, r.tau_max}});
  }
  return PresetModel(name, DhConvention::kJointOrigins, std::move(joint_names), std::move(links), X_NS, source);
}

// ---------------------------------------------------------------------------------------------------------------------
// Universal Robots UR3e, UR10e, UR16e.
// Source: Universal Robots' ROS 2 description, github.com/UniversalRobots/Universal_Robots_ROS2_Description (BSD-3-Clause),
// commit 2221ec0f720fb1af99339eb891639b499b62f1da: urdf/ur_macro.xacro with config/<model>/default_kinematics.yaml
// (joint origins), physical_parameters.yaml (masses, COMs, inertia rotations and tensors) and joint_limits.yaml
// (position, velocity and effort limits; "!degrees" values converted to radians). The base frame B is the URDF's
// base_link_inertia, which is also its `base` link: UR's controller base frame (DH frame 0 of UR's published DH
// table). The sensor is at tool0, reached from wrist_3_link by the fixed joints wrist_3-flange (rpy 0 −π/2 −π/2) and
// flange-tool0 (rpy π/2 0 π/2). The joint origins are UR's DH table (a, d, α) of the article cited for the UR5e, as
// calibration-style numbers (roll 1.570796327 and ~1e-11 m offsets): they agree with that table to 1e-9.
// The UR3e's inertia tensors in that file are cylinder approximations (the file's own radii); UR10e and UR16e carry
// full tensors. The joint names are the URDF's, which UR's ROS 2 driver publishes (without a tf_prefix). Acceleration
// limits are not given (has_acceleration_limits: false): infinite. The UR3e's wrist 3 has no
// position limit (a continuous joint).
constexpr double kUrRoll = 1.570796327;       // default_kinematics.yaml's roll of the upper arm and wrist 2
constexpr double kUrWrist3Roll = 1.570796326589793;
constexpr double kHalfPi = 1.570796326794897;  // physical_parameters.yaml's inertia rotations

Pose UrToolFlange() {
  return RpyPose(Vec3::Zero(), Vec3(0.0, -kPi / 2.0, -kPi / 2.0)) *
         RpyPose(Vec3::Zero(), Vec3(kPi / 2.0, 0.0, kPi / 2.0));
}

std::vector<std::string> UrJointNames() {
  return {"shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"};
}

std::string UrSource(const std::string& model) {
  std::string s = "preset ";
  s += model;
  s += ": Universal Robots' ROS 2 description (github.com/UniversalRobots/Universal_Robots_ROS2_Description@2221ec0, "
       "BSD-3-Clause), config/";
  s += model;
  s += "/{default_kinematics,physical_parameters,joint_limits}.yaml; base = base_link_inertia, sensor = tool0";
  return s;
}

RobotModel Ur3e() {
  return JointOriginModel("ur3e", UrJointNames(), UrToolFlange(), UrSource("ur3e"));
}

RobotModel Ur10e() {
  return JointOriginModel("ur10e", UrJointNames(), UrToolFlange(), UrSource("ur10e"));
}

RobotModel Ur16e() {
  return JointOriginModel("ur16e", UrJointNames(), UrToolFlange(), UrSource("ur16e"));
}

// ---------------------------------------------------------------------------------------------------------------------
// Franka Research 3.
// Source: Franka Robotics' description, github.com/frankaemika/franka_description (Apache-2.0, © 2023 Franka Robotics
// GmbH), commit b299b39d9692bfae795184df32a98ce7778d56af: robots/common/franka_arm.xacro with robots/fr3/
// kinematics.yaml (joint origins), inertials.yaml (masses, COMs, inertia tensors; link 7 without a hand) and
// joint_limits.yaml (position, velocity, effort). B is fr3_link0 (the robot's base); the sensor is fr3_link8, the
// flange, 0.107 m along z7 (kinematics.yaml's joint8), with no hand and no hand rotation. The joint origins are
// Franka's modified DH table (the same as the Panda's). Acceleration limits are not in the description: infinite.
RobotModel Fr3() {
  const Pose flange = RpyPose(Vec3(0, 0, 0.107), Vec3::Zero());
  return JointOriginModel("fr3",
                          {"fr3_joint1", "fr3_joint2", "fr3_joint3", "fr3_joint4", "fr3_joint5", "fr3_joint6",
                           "fr3_joint7"},
                          flange,
                          "preset fr3: Franka Robotics' franka_description (github.com/frankaemika/"
                          "franka_description@b299b39, Apache-2.0), robots/fr3/{kinematics,inertials,"
                          "joint_limits}.yaml; base = fr3_link0, sensor = fr3_link8 (the flange, no hand)");
}

// ---------------------------------------------------------------------------------------------------------------------
// KUKA LBR iiwa 7 R800 and LBR iiwa 14 R820.
// KUKA publishes no URDF. Source: the lbr_fri_ros2_stack's description (github.com/lbr-stack/lbr_fri_ros2_stack,
// Apache-2.0), commit 218d723f817c61314988833611effddc5333ca6c: lbr_description/urdf/<model>/<model>_description.xacro
// (joint origins and axes; link inertials "extracted via fusion2urdf" from a CAD model, not KUKA's identified values)
// and joint_limits.yaml (position and velocity limits in degrees, converted as the xacro does: value·π/180). Its test
// lbr_model_specifications.py gives the same position and velocity limits as KUKA's specifications (xpert.kuka.com).
// B is lbr_link_0 (the robot's base); the sensor is lbr_link_ee, 0.035 m along z7 from link 7's frame: the output
// flange without a media flange (0.091 + 0.035 = 0.126 m from axis 6, KUKA's dimension). Torque limits: the
// description's 200 N·m on every joint is not KUKA's rating, so it is not used: tau_max is left infinite, like the
// acceleration limits, which the description does not give.
std::vector<std::string> LbrJointNames() {
  return {"lbr_A1", "lbr_A2", "lbr_A3", "lbr_A4", "lbr_A5", "lbr_A6", "lbr_A7"};
}

std::string LbrSource(const std::string& model) {
  std::string s = "preset ";
  s += model;
  s += ": lbr_fri_ros2_stack's lbr_description (github.com/lbr-stack/lbr_fri_ros2_stack@218d723, Apache-2.0), urdf/";
  s += model;
  s += "; base = lbr_link_0, sensor = lbr_link_ee (the flange); inertials from CAD; no torque limits";
  return s;
}

RobotModel Iiwa7() {
  return JointOriginModel("iiwa7", LbrJointNames(), RpyPose(Vec3(0, 0, 0.035), Vec3::Zero()),
                          LbrSource("iiwa7"));
}

RobotModel Iiwa14() {
  return JointOriginModel("iiwa14", LbrJointNames(), RpyPose(Vec3(0, 0, 0.035), Vec3::Zero()),
                          LbrSource("iiwa14"));
}

// ---------------------------------------------------------------------------------------------------------------------
// Kinova Gen3, 7 DoF.
// Source: Kinova's ROS 2 description, github.com/Kinovarobotics/ros2_kortex (BSD-3-Clause, © 2018 Kinova inc.), commit
// 1fdbef345954b326627dc3792981e18e2221450b: kortex_description/arms/gen3/7dof/urdf/gen3_macro.xacro with prefix "",
// vision false (the bracelet without the vision module) and use_external_cable false (joints 1, 3, 5 and 7
// continuous): joint origins, inertials, velocity and effort limits. B is base_link; the sensor is end_effector_link
// (the fixed joint end_effector from bracelet_link), Kinova's tool frame at the interface module. The description's
// angles are rounded (3.1416, 1.5708 rad), so its kinematics differ from Kinova's DH table (user guide) by about
// 1e-5 rad; the preset is the description. Acceleration limits are not given: infinite.
RobotModel Gen3() {
  const Pose tool = RpyPose(Vec3(0, 0, -0.0615250000000001), Vec3(3.14159265358979, 1.09937075168372E-32, 0));
  return JointOriginModel("gen3", {"joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6", "joint_7"},
                          tool,
                          "preset gen3: Kinova's ros2_kortex (github.com/Kinovarobotics/ros2_kortex@1fdbef3, "
                          "BSD-3-Clause), kortex_description/arms/gen3/7dof/urdf/gen3_macro.xacro (no vision module); "
                          "base = base_link, sensor = end_effector_link");
}

// ---------------------------------------------------------------------------------------------------------------------
// UFACTORY xArm 6 and xArm 7.
// Source: UFACTORY's ROS 2 description, github.com/xArm-Developer/xarm_ros2 (BSD-3-Clause, © 2018 UFACTORY Inc.),
// branch humble at commit 5109131e7870c7d6e1075042d531e659d072cdb0: xarm_description/urdf/<model>/<model>.urdf.xacro
// with prefix "" and the macro's default joint limits (as <model>_robot_macro.xacro uses them with limited false), its
// default inertial file config/link_inertial/xarm6_type6_HT_BR2.yaml or xarm7_type7_HT_BR2.yaml, and
// config/kinematics/default/<model>_default_kinematics.yaml: joint origins, inertials, position, velocity and effort
// limits. (The repository's master branch carries older inertials whose xArm 6 links 2 and 3 violate the triangle
// inequality of principal moments, which no rigid body can: RobotModel::Validate refuses them.) B is link_base; the
// sensor is the last link's frame (link6 or link7: the tool flange; the master branch's link_eef is the identity
// from it). The description's angles are rounded (1.5708 rad); the preset is the description. Acceleration limits
// are not given: infinite.
std::string XarmSource(const std::string& model) {
  std::string s = "preset ";
  s += model;
  s += ": UFACTORY's xarm_ros2 (github.com/xArm-Developer/xarm_ros2@5109131, branch humble, BSD-3-Clause), "
       "xarm_description/urdf/";
  s += model;
  s += " with its default inertial and kinematics files; base = link_base, sensor = link";
  s += model == "xarm6" ? "6" : "7";
  s += " (the flange)";
  return s;
}

RobotModel Xarm6() {
  return JointOriginModel("xarm6", {"joint1", "joint2", "joint3", "joint4", "joint5", "joint6"}, Pose::Identity(),
                          XarmSource("xarm6"));
}

RobotModel Xarm7() {
  return JointOriginModel("xarm7", {"joint1", "joint2", "joint3", "joint4", "joint5", "joint6", "joint7"},
                          Pose::Identity(), XarmSource("xarm7"));
}

/// Every joint-origin preset's moving joints in one table, preset by preset, base to tip (the row layout is
/// UrdfJointRow's; each preset's source is given above its function).
const std::vector<UrdfJointRow>& UrdfJointRows() {
  static const std::vector<UrdfJointRow> rows{
      // ur3e
      {"ur3e", Vec3(0, 0, 0.15185), Vec3(0, 0, 0), Vec3::UnitZ(), 1.98, Vec3(0, 0, -0.02), Vec3(0, 0, 0),
       {0.008093166666666665, 0, 0, 0.008093166666666665, 0, 0.005625}, -2 * kPi, 2 * kPi, kPi, 54.0},
      {"ur3e", Vec3(0, 0, 0), Vec3(kUrRoll, 0, 0), Vec3::UnitZ(), 3.4445, Vec3(-0.11355, 0, 0.1157),
       Vec3(0, kHalfPi, 0), {0.021728491912499998, 0, 0, 0.021728491912499998, 0, 0.00961875}, -2 * kPi, 2 * kPi, kPi,
       54.0},
      {"ur3e", Vec3(-0.24355, 0, 0), Vec3(0, 0, 0), Vec3::UnitZ(), 1.437, Vec3(-0.1632, 0, 0.0238), Vec3(0, kHalfPi, 0),
       {0.006544570199999999, 0, 0, 0.006544570199999999, 0, 0.00354375}, -kPi, kPi, kPi, 28.0},
      {"ur3e", Vec3(-0.2132, 0, 0.13105), Vec3(0, 0, 0), Vec3::UnitZ(), 0.871, Vec3(0, -0.01, 0), Vec3(0, 0, 0),
       {0.0020849999999999996, 0, 0, 0.0020849999999999996, 0, 0.00225}, -2 * kPi, 2 * kPi, 2 * kPi, 9.0},
      {"ur3e", Vec3(0, -0.08535, -1.750557762378351e-11), Vec3(kUrRoll, 0, 0), Vec3::UnitZ(), 0.805, Vec3(0, 0.01, 0),
       Vec3(0, 0, 0), {0.0020849999999999996, 0, 0, 0.0020849999999999996, 0, 0.00225}, -2 * kPi, 2 * kPi, 2 * kPi,
       9.0},
      {"ur3e", Vec3(0, 0.0921, -1.8890025766262e-11), Vec3(kUrWrist3Roll, kPi, kPi), Vec3::UnitZ(), 0.261,
       Vec3(0, 0, -0.02), Vec3(0, 0, 0), {0.00013626666666666665, 0, 0, 0.00013626666666666665, 0, 0.0001792}, -kInf,
       kInf, 2 * kPi, 9.0},
      // ur10e
      {"ur10e", Vec3(0, 0, 0.1807), Vec3(0, 0, 0), Vec3::UnitZ(), 7.369, Vec3(0.021, -0.027, 0), Vec3(kHalfPi, 0, 0),
       {0.03408, 0.00002, -0.00425, 0.03529, 0.00008, 0.02156}, -2 * kPi, 2 * kPi, 2 * kPi / 3, 330.0},
      {"ur10e", Vec3(0, 0, 0), Vec3(kUrRoll, 0, 0), Vec3::UnitZ(), 13.051, Vec3(-0.2327, 0, 0.158), Vec3(0, 0, 0),
       {0.02814, 0.00005, -0.01561, 0.77068, 0.00002, 0.76943}, -2 * kPi, 2 * kPi, 2 * kPi / 3, 330.0},
      {"ur10e", Vec3(-0.6127, 0, 0), Vec3(0, 0, 0), Vec3::UnitZ(), 3.989, Vec3(-0.33155, 0, 0.068), Vec3(0, 0, 0),
       {0.01014, 0.00008, 0.00916, 0.30928, 0.0, 0.30646}, -kPi, kPi, kPi, 150.0},
      {"ur10e", Vec3(-0.57155, 0, 0.17415), Vec3(0, 0, 0), Vec3::UnitZ(), 2.1, Vec3(0, -0.018, 0.007),
       Vec3(kHalfPi, 0, 0), {0.00296, -0.00001, 0.0, 0.00222, -0.00024, 0.00258}, -2 * kPi, 2 * kPi, kPi, 54.0},
      {"ur10e", Vec3(0, -0.11985, -2.458164590756244e-11), Vec3(kUrRoll, 0, 0), Vec3::UnitZ(), 1.98,
       Vec3(0, 0.018, -0.007), Vec3(-kHalfPi, 0, 0), {0.00296, -0.00001, 0.0, 0.00222, -0.00024, 0.00258}, -2 * kPi,
       2 * kPi, kPi, 54.0},
      {"ur10e", Vec3(0, 0.11655, -2.390480459346185e-11), Vec3(kUrWrist3Roll, kPi, kPi), Vec3::UnitZ(), 0.615,
       Vec3(0, 0, -0.026), Vec3(0, 0, 0), {0.00040, 0.0, 0.0, 0.00041, 0.0, 0.00034}, -2 * kPi, 2 * kPi, kPi, 54.0},
      // ur16e
      {"ur16e", Vec3(0, 0, 0.1807), Vec3(0, 0, 0), Vec3::UnitZ(), 7.369, Vec3(0, -0.030, -0.016), Vec3(kHalfPi, 0, 0),
       {0.03351, 0.00002, -0.00001, 0.03374, 0.00374, 0.02100}, -2 * kPi, 2 * kPi, 2 * kPi / 3, 330.0},
      {"ur16e", Vec3(0, 0, 0), Vec3(kUrRoll, 0, 0), Vec3::UnitZ(), 10.450, Vec3(-0.1764, 0, 0.16), Vec3(0, 0, 0),
       {0.02796, -0.00010, -0.00720, 0.47558, 0.00003, 0.47635}, -2 * kPi, 2 * kPi, 2 * kPi / 3, 330.0},
      {"ur16e", Vec3(-0.4784, 0, 0), Vec3(0, 0, 0), Vec3::UnitZ(), 4.321, Vec3(-0.166, 0, 0.065), Vec3(0, 0, 0),
       {0.01091, 0.00006, 0.01012, 0.12060, 0.00001, 0.11714}, -kPi, kPi, kPi, 150.0},
      {"ur16e", Vec3(-0.36, 0, 0.17415), Vec3(0, 0, 0), Vec3::UnitZ(), 2.180, Vec3(0, -0.011, -0.009),
       Vec3(kHalfPi, 0, 0), {0.00609, -0.00001, 0.0, 0.00245, 0.00083, 0.00579}, -2 * kPi, 2 * kPi, kPi, 54.0},
      {"ur16e", Vec3(0, -0.11985, -2.458164590756244e-11), Vec3(kUrRoll, 0, 0), Vec3::UnitZ(), 2.033,
       Vec3(0, 0.012, -0.018), Vec3(-kHalfPi, 0, 0), {0.00389, -0.00001, 0.0, 0.00219, -0.00045, 0.00363}, -2 * kPi,
       2 * kPi, kPi, 54.0},
      {"ur16e", Vec3(0, 0.11655, -2.390480459346185e-11), Vec3(kUrWrist3Roll, kPi, kPi), Vec3::UnitZ(), 0.907,
       Vec3(0, 0, -0.044), Vec3(0, 0, 0), {0.00117, 0.0, 0.0, 0.00118, 0.0, 0.00084}, -2 * kPi, 2 * kPi, kPi, 54.0},
      // fr3
      {"fr3", Vec3(0, 0, 0.333), Vec3(0, 0, 0), Vec3(0, 0, 1), 2.9274653454,
       Vec3(0.0000004128, -0.0181251324, -0.0386035970), Vec3(0, 0, 0),
       {0.023927316485107913, 1.3317903455714081e-05, -0.00011404774918616684,
        0.0224821613275756, -0.0019950320628240115, 0.006350098258530016},
       -2.7437, 2.7437, 2.62, 87.0},
      {"fr3", Vec3(0, 0, 0), Vec3(-1.570796326794897, 0, 0), Vec3(0, 0, 1), 2.9355370338,
       Vec3(0.0031828864, -0.0743221644, 0.0088146084), Vec3(0, 0, 0),
       {0.041938946257609425, 0.00020257331521090626, 0.004077784227179924,
        0.02514514885014724, -0.0042252158006570156, 0.06170214472888839},
       -1.7837, 1.7837, 2.62, 87.0},
      {"fr3", Vec3(0, -0.316, 0), Vec3(1.570796326794897, 0, 0), Vec3(0, 0, 1), 2.2449013699,
       Vec3(0.0407015686, -0.0048200565, -0.0289730823), Vec3(0, 0, 0),
       {0.02410142547240885, 0.002404694559042109, -0.002856269270114313,
        0.01974053266708178, -0.002104212683891874, 0.019044494482244823},
       -2.9007, 2.9007, 2.62, 87.0},
      {"fr3", Vec3(0.0825, 0, 0), Vec3(1.570796326794897, 0, 0), Vec3(0, 0, 1), 2.6155955791,
       Vec3(-0.0459100965, 0.0630492960, -0.0085187868), Vec3(0, 0, 0),
       {0.03452998321913202, 0.01322552265982813, 0.01015142998484113,
        0.028881621933049058, -0.0009762833870704552, 0.04125471171146641},
       -3.0421, -0.1518, 2.62, 87.0},
      {"fr3", Vec3(-0.0825, 0.384, 0), Vec3(-1.570796326794897, 0, 0), Vec3(0, 0, 1), 2.3271207594,
       Vec3(-0.0016039605, 0.0292536262, -0.0972965990), Vec3(0, 0, 0),
       {0.051610278463662895, -0.005715173387783472, -0.0035673167625872135,
        0.04787729713371481, 0.010673985108535986, 0.016423625579357254},
       -2.8065, 2.8065, 5.26, 12.0},
      {"fr3", Vec3(0, 0, 0), Vec3(1.570796326794897, 0, 0), Vec3(0, 0, 1), 1.8170376524,
       Vec3(0.0597131221, -0.0410294666, -0.0101692726), Vec3(0, 0, 0),
       {0.005412333594383447, 0.006193456360285834, 0.0014219289306117652,
        0.014058329545509979, -0.0013140753741120031, 0.016080817924212554},
       0.5445, 4.5169, 4.18, 12.0},
      {"fr3", Vec3(0.088, 0, 0), Vec3(1.570796326794897, 0, 0), Vec3(0, 0, 1), 0.6271432862,
       Vec3(0.0045225817, 0.0086261921, -0.0161633251), Vec3(0, 0, 0),
       {0.00021092389150104718, -2.433299114461931e-05, 4.564480393778983e-05,
        0.00017718568002411474, 8.744070223226438e-05, 5.993190599659971e-05},
       -3.0159, 3.0159, 5.26, 12.0},
      // iiwa7
      {"iiwa7", Vec3(0.0, 0.0, 0.1475), Vec3(0, 0, 0), Vec3(0.0, 0.0, 1.0), 3.394011,
       Vec3(0.0, -0.034819, 0.123299), Vec3(0, 0, 0),
       {0.021383, 0.0, 0.0, 0.020403, 0.003797, 0.007563},
       -2.9670597283903604, 2.9670597283903604, 1.710422666954443, kInf},
      {"iiwa7", Vec3(0.0, -0.0105, 0.1925), Vec3(0, 0, 0), Vec3(0.0, 1.0, 0.0), 4.031991,
       Vec3(0.0, 0.039793, 0.086944), Vec3(0, 0, 0),
       {0.031697, 0.0, 0.0, 0.03008, 0.005889, 0.009666},
       -2.0943951023931953, 2.0943951023931953, 1.710422666954443, kInf},
      {"iiwa7", Vec3(0.0, 0.0105, 0.2075), Vec3(0, 0, 0), Vec3(0.0, 0.0, 1.0), 3.394011,
       Vec3(0.0, 0.034819, 0.123299), Vec3(0, 0, 0),
       {0.021383, 0.0, 0.0, 0.020403, -0.003797, 0.007563},
       -2.9670597283903604, 2.9670597283903604, 1.7453292519943295, kInf},
      {"iiwa7", Vec3(0.0, 0.0105, 0.1925), Vec3(0, 0, 0), Vec3(0.0, -1.0, 0.0), 4.031989,
       Vec3(0.0, -0.039793, 0.086944), Vec3(0, 0, 0),
       {0.031695, 0.0, 0.0, 0.030079, -0.005889, 0.009665},
       -2.0943951023931953, 2.0943951023931953, 2.2689280275926285, kInf},
      {"iiwa7", Vec3(0.0, -0.0105, 0.2075), Vec3(0, 0, 0), Vec3(0.0, 0.0, 1.0), 1.529239,
       Vec3(0.0, -0.029824, 0.076267), Vec3(0, 0, 0),
       {0.008485, 0.0, 0.0, 0.007136, 0.002806, 0.003848},
       -2.9670597283903604, 2.9670597283903604, 2.443460952792061, kInf},
      {"iiwa7", Vec3(0.0, -0.0707, 0.1925), Vec3(0, 0, 0), Vec3(0.0, 1.0, 0.0), 2.403626,
       Vec3(0.0, 0.07102, 0.00495), Vec3(0, 0, 0),
       {0.007067, 0.0, 0.0, 0.006804, 0.000311, 0.004629},
       -2.0943951023931953, 2.0943951023931953, 3.141592653589793, kInf},
      {"iiwa7", Vec3(0.0, 0.0707, 0.091), Vec3(0, 0, 0), Vec3(0.0, 0.0, 1.0), 0.259474,
       Vec3(3.0000e-06, -2.0000e-06, 1.3782e-02), Vec3(0, 0, 0),
       {0.000171, 0.0, 0.0, 0.000171, 0.0, 0.000299},
       -3.0543261909900763, 3.0543261909900763, 3.141592653589793, kInf},
      // iiwa14
      {"iiwa14", Vec3(0.0, 0.0, 0.1475), Vec3(0, 0, 0), Vec3(0.0, 0.0, 1.0), 5.289529,
       Vec3(0.0, -0.033795, 0.132404), Vec3(0, 0, 0),
       {0.042462, 0.0, 0.0, 0.042838, 0.006341, 0.01587},
       -2.9670597283903604, 2.9670597283903604, 1.4835298641951802, kInf},
      {"iiwa14", Vec3(0.0, -0.01, 0.2125), Vec3(0, 0, 0), Vec3(0.0, 1.0, 0.0), 5.688888,
       Vec3(0.000136, 0.047548, 0.076322), Vec3(0, 0, 0),
       {0.055182, -3.3e-05, 5.6e-05, 0.053983, 0.010034, 0.016523},
       -2.0943951023931953, 2.0943951023931953, 1.4835298641951802, kInf},
      {"iiwa14", Vec3(0.0, 0.01, 0.228), Vec3(0, 0, 0), Vec3(0.0, 0.0, 1.0), 3.461245,
       Vec3(0.0, 0.034913, 0.123108), Vec3(0, 0, 0),
       {0.02172, 0.0, 0.0, 0.02073, -0.003845, 0.007701},
       -2.9670597283903604, 2.9670597283903604, 1.7453292519943295, kInf},
      {"iiwa14", Vec3(0.0, 0.0105, 0.192), Vec3(0, 0, 0), Vec3(0.0, -1.0, 0.0), 4.122995,
       Vec3(0.0, -0.039793, 0.086944), Vec3(0, 0, 0),
       {0.03241, 0.0, 0.0, 0.030758, -0.006022, 0.009883},
       -2.0943951023931953, 2.0943951023931953, 1.3089969389957472, kInf},
      {"iiwa14", Vec3(0.0, -0.0105, 0.2075), Vec3(0, 0, 0), Vec3(0.0, 0.0, 1.0), 1.563756,
       Vec3(0.0, -0.029824, 0.076267), Vec3(0, 0, 0),
       {0.008677, 0.0, 0.0, 0.007297, 0.002869, 0.003935},
       -2.9670597283903604, 2.9670597283903604, 2.2689280275926285, kInf},
      {"iiwa14", Vec3(0.0, -0.0707, 0.1925), Vec3(0, 0, 0), Vec3(0.0, 1.0, 0.0), 2.457878,
       Vec3(0.0, 0.07102, 0.00495), Vec3(0, 0, 0),
       {0.007227, 0.0, 0.0, 0.006958, 0.000318, 0.004734},
       -2.0943951023931953, 2.0943951023931953, 2.356194490192345, kInf},
      {"iiwa14", Vec3(0.0, 0.0707, 0.091), Vec3(0, 0, 0), Vec3(0.0, 0.0, 1.0), 0.265331,
       Vec3(3.0000e-06, -2.0000e-06, 1.3782e-02), Vec3(0, 0, 0),
       {0.000175, 0.0, 0.0, 0.000175, 0.0, 0.000306},
       -3.0543261909900763, 3.0543261909900763, 2.356194490192345, kInf},
      // gen3
      {"gen3", Vec3(0, 0, 0.15643), Vec3(3.1416, 2.7629E-18, -4.9305E-36), Vec3(0, 0, 1), 1.3773,
       Vec3(-2.3E-05, -0.010364, -0.07336), Vec3(0, 0, 0),
       {0.00457, 1E-06, 2E-06, 0.004831, 0.000448, 0.001409},
       -kInf, kInf, 1.3963, 39},
      {"gen3", Vec3(0, 0.005375, -0.12838), Vec3(1.5708, 2.1343E-17, -1.1102E-16), Vec3(0, 0, 1), 1.1636,
       Vec3(-4.4E-05, -0.09958, -0.013278), Vec3(0, 0, 0),
       {0.011088, 5E-06, 0, 0.001072, -0.000691, 0.011255},
       -2.24, 2.24, 1.3963, 39},
      {"gen3", Vec3(0, -0.21038, -0.006375), Vec3(-1.5708, 1.2326E-32, -2.9122E-16), Vec3(0, 0, 1), 1.1636,
       Vec3(-4.4E-05, -0.006641, -0.117892), Vec3(0, 0, 0),
       {0.010932, 0, -7E-06, 0.011127, 0.000606, 0.001043},
       -kInf, kInf, 1.3963, 39},
      {"gen3", Vec3(0, 0.006375, -0.21038), Vec3(1.5708, -6.6954E-17, -1.6653E-16), Vec3(0, 0, 1), 0.9302,
       Vec3(-1.8E-05, -0.075478, -0.015006), Vec3(0, 0, 0),
       {0.008147, -1E-06, 0, 0.000631, -0.0005, 0.008316},
       -2.57, 2.57, 1.3963, 39},
      {"gen3", Vec3(0, -0.20843, -0.006375), Vec3(-1.5708, 2.2204E-16, -6.373E-17), Vec3(0, 0, 1), 0.6781,
       Vec3(1E-06, -0.009432, -0.063883), Vec3(0, 0, 0),
       {0.001596, 0, 0, 0.001607, 0.000256, 0.000399},
       -kInf, kInf, 1.2218, 9},
      {"gen3", Vec3(0, 0.00017505, -0.10593), Vec3(1.5708, 9.2076E-28, -8.2157E-15), Vec3(0, 0, 1), 0.6781,
       Vec3(1E-06, -0.045483, -0.00965), Vec3(0, 0, 0),
       {0.001641, 0, 0, 0.00041, -0.000278, 0.001641},
       -2.09, 2.09, 1.2218, 9},
      {"gen3", Vec3(0, -0.10593, -0.00017505), Vec3(-1.5708, -5.5511E-17, 9.6396E-17), Vec3(0, 0, 1), 0.364,
       Vec3(-9.3E-05, 0.000132, -0.022905), Vec3(0, 0, 0),
       {0.000214, 0, 1E-06, 0.000223, -2E-06, 0.00024},
       -kInf, kInf, 1.2218, 9},
      // xarm6
      {"xarm6", Vec3(0.0, 0.0, 0.267), Vec3(0.0, 0.0, 0.0), Vec3(0, 0, 1), 2.3814,
       Vec3(0.00022, 0.02951, -0.0124), Vec3(0, 0, 0),
       {0.0058562, -1.79e-05, 3.55e-06, 0.0050316, -0.000888336, 0.003536652},
       -6.283185307179586, 6.283185307179586, 3.14, 50.0},
      {"xarm6", Vec3(0.0, 0.0, 0.0), Vec3(-1.5708, 0.0, 0.0), Vec3(0, 0, 1), 2.2675,
       Vec3(0.03881, -0.22783, 0.03496), Vec3(0, 0, 0),
       {0.028315776, 0.005, 0.00066546, 0.0058, -0.0045741, 0.0273447},
       -2.059, 2.0944, 3.14, 50.0},
      {"xarm6", Vec3(0.0535, -0.2845, 0.0), Vec3(0.0, 0.0, 0.0), Vec3(0, 0, 1), 1.875,
       Vec3(0.07041, 0.11631, 0.0107), Vec3(0, 0, 0),
       {0.0063483, -0.0015397, 0.00096858, 0.00379758, 0.00186567, 0.00595768},
       -3.927, 0.19198, 3.14, 32.0},
      {"xarm6", Vec3(0.0775, 0.3425, 0.0), Vec3(-1.5708, 0.0, 0.0), Vec3(0, 0, 1), 1.3192,
       Vec3(-0.00018, 0.01798, -0.02291), Vec3(0, 0, 0),
       {0.004896, -6.925e-06, -1.418e-05, 0.00445694, -0.00023186, 0.00134332},
       -6.283185307179586, 6.283185307179586, 3.14, 32.0},
      {"xarm6", Vec3(0.0, 0.0, 0.0), Vec3(1.5708, 0.0, 0.0), Vec3(0, 0, 1), 1.33854,
       Vec3(0.0651, 0.03096, 0.00315), Vec3(0, 0, 0),
       {0.00146378, -0.000450624, 0.000284306, 0.00184192, 0.000130866, 0.002333524},
       -1.69297, 3.141592653589793, 3.14, 32.0},
      {"xarm6", Vec3(0.076, 0.097, 0.0), Vec3(-1.5708, 0.0, 0.0), Vec3(0, 0, 1), 0.17,
       Vec3(0.0, -0.00677, -0.01098), Vec3(0, 0, 0),
       {9.3e-05, -0.0, -0.0, 5.87e-05, -3.6e-06, 0.000132},
       -6.283185307179586, 6.283185307179586, 3.14, 20.0},
      // xarm7
      {"xarm7", Vec3(0.0, 0.0, 0.267), Vec3(0.0, 0.0, 0.0), Vec3(0, 0, 1), 2.382,
       Vec3(-0.0002, 0.02905, -0.01233), Vec3(0, 0, 0),
       {0.0056905, -1.579e-05, 5.125e-06, 0.0049566, -0.000873378, 0.003316654},
       -6.283185307179586, 6.283185307179586, 3.14, 50.0},
      {"xarm7", Vec3(0.0, 0.0, 0.0), Vec3(-1.5708, 0.0, 0.0), Vec3(0, 0, 1), 1.869,
       Vec3(0.00022, -0.12856, 0.01735), Vec3(0, 0, 0),
       {0.0095989, 1.541e-06, 5.56e-06, 0.00382472, -0.00317156, 0.007565669},
       -2.059, 2.0944, 3.14, 50.0},
      {"xarm7", Vec3(0.0, -0.293, 0.0), Vec3(1.5708, 0.0, 0.0), Vec3(0, 0, 1), 1.6383,
       Vec3(0.0466, -0.02463, -0.00768), Vec3(0, 0, 0),
       {0.00310955, 0.00030837, -0.00058453, 0.00264483, 0.000338893, 0.0026624},
       -6.283185307179586, 6.283185307179586, 3.14, 30.0},
      {"xarm7", Vec3(0.0525, 0.0, 0.0), Vec3(1.5708, 0.0, 0.0), Vec3(0, 0, 1), 1.7269,
       Vec3(0.07047, -0.11575, 0.012), Vec3(0, 0, 0),
       {0.005889, 0.00137112, 0.00088143, 0.00359703, -0.001762155, 0.00543244},
       -0.19198, 3.927, 3.14, 30.0},
      {"xarm7", Vec3(0.0775, -0.3425, 0.0), Vec3(1.5708, 0.0, 0.0), Vec3(0, 0, 1), 1.3203,
       Vec3(-0.00032, 0.01604, -0.026), Vec3(0, 0, 0),
       {0.00534665, 1.5117e-05, -3.69e-07, 0.0049779, -0.00022132, 0.0013624},
       -6.283185307179586, 6.283185307179586, 3.14, 30.0},
      {"xarm7", Vec3(0.0, 0.0, 0.0), Vec3(1.5708, 0.0, 0.0), Vec3(0, 0, 1), 1.325,
       Vec3(0.06469, 0.03278, 0.02141), Vec3(0, 0, 0),
       {0.0014745, -0.000488, 0.0002953, 0.0019037, 0.00014749, 0.0023652},
       -1.69297, 3.141592653589793, 3.14, 20.0},
      {"xarm7", Vec3(0.076, 0.097, 0.0), Vec3(-1.5708, 0.0, 0.0), Vec3(0, 0, 1), 0.17,
       Vec3(0.0, -0.00677, -0.01098), Vec3(0, 0, 0),
       {9.3e-05, -0.0, -0.0, 5.87e-05, -3.6e-06, 0.000132},
       -6.283185307179586, 6.283185307179586, 3.14, 20.0},
  };
  return rows;
}

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string PresetList() {
  std::string out;
  for (const auto& n : RobotPresetNames()) out += (out.empty() ? "" : ", ") + n;
  return out;
}

using PresetFactory = RobotModel (*)();
struct PresetEntry {
  const char* name;
  PresetFactory make;
};
/// Every preset, by name in alphabetical order.
constexpr std::array<PresetEntry, 11> kPresets{{
    {"fr3", &Fr3},
    {"gen3", &Gen3},
    {"iiwa14", &Iiwa14},
    {"iiwa7", &Iiwa7},
    {"panda", &Panda},
    {"ur10e", &Ur10e},
    {"ur16e", &Ur16e},
    {"ur3e", &Ur3e},
    {"ur5e", &Ur5e},
    {"xarm6", &Xarm6},
    {"xarm7", &Xarm7},
}};

}  // namespace

std::vector<std::string> RobotPresetNames() {
  std::vector<std::string> names;
  for (const PresetEntry& p : kPresets) names.emplace_back(p.name);
  return names;
}

RobotModel RobotPreset(const std::string& name) {
  RobotModel m;
  const auto it = std::find_if(kPresets.begin(), kPresets.end(), [&](const PresetEntry& p) { return name == p.name; });
  if (it != kPresets.end()) {
    m = it->make();
  } else {
    throw std::invalid_argument("unknown robot preset '" + name + "' (presets: " + PresetList() + ")");
  }
  m.Validate();
  return m;
}

RobotModel LoadRobotModel(const std::string& spec) {
  const auto names = RobotPresetNames();
  if (std::find(names.begin(), names.end(), spec) != names.end()) return RobotPreset(spec);
  const std::string ext = Lower(std::filesystem::path(spec).extension().string());
  if (ext == ".yaml" || ext == ".yml") return LoadRobotYaml(spec);
  if (ext == ".urdf") return LoadRobotUrdf(spec);
  throw std::invalid_argument("robot '" + spec + "' is neither a preset (" + PresetList() +
                              ") nor a file ending in .yaml, .yml or .urdf");
}

}  // namespace heft
