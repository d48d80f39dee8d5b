// heft export, format by format, each read back by its target's own parser where one exists:
// URDF through urdfdom, MJCF through MuJoCo 2.2's compiler (mj_loadXML; the inertia rebuilt from
// body_inertia and body_iquat), Pinocchio's 10-vector through the parallel-axis theorem, URScript
// and libfranka's setLoad by parsing the numbers back against the documented order, YAML through
// yaml-cpp. The test payload's six inertia elements all differ, so any swap of two shows. The
// frame-pose tests check the moved payload against physics computed in the sensor frame (the gravity
// wrench moved to the target origin, the angular momentum about the COM), not against the
// export's own formula.

#include "heft/io/export.hpp"
#include "heft/io/model_export.hpp"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>
#include <urdf_parser/urdf_parser.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <regex>
#include <string>
#include <vector>

#include "heft/estimation/estimation_result.hpp"
#include "heft/io/result_json.hpp"
#include "heft/spatial/so3.hpp"
#include "support/test_tmp.hpp"

namespace heft {
namespace {

/// A file of this test's own (tests/support/test_tmp.hpp).
std::string Tmp(const std::string& name) {
  return heft::test::TestTmpPath(name);
}

void Write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

/// 1.7 kg, COM off every axis, inertia about the COM with all six elements different.
ExportPayload TestPayload() {
  ExportPayload p;
  p.mass = 1.7;
  p.com = Vec3(0.031, -0.047, 0.113);
  const Mat3 R = RotationFromRpy(Vec3(0.3, -0.5, 0.9));
  p.inertia_com = R * Vec3(0.011, 0.017, 0.023).asDiagonal() * R.transpose();
  p.inertia_com = (0.5 * (p.inertia_com + p.inertia_com.transpose())).eval();
  return p;
}

/// The pose of S in the target frame T used throughout: a general rotation and an offset.
Pose TestFramePose() {
  Pose X = Pose::Identity();
  X.linear() = RotationFromRpy(Vec3(0.4, -0.2, 1.1));
  X.translation() = Vec3(0.02, -0.01, 0.15);
  return X;
}

/// The payload in T computed here, directly from the definition (COM moved, inertia rotated).
void ExpectedInT(const ExportPayload& p, const Pose& X, Vec3& c_T, Mat3& I_T) {
  c_T = X.linear() * p.com + X.translation();
  I_T = X.linear() * p.inertia_com * X.linear().transpose();
}

double Scale(const Mat3& I) { return I.cwiseAbs().maxCoeff(); }

std::string Sci(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

TEST(ExportTestPayload, AllSixInertiaElementsDiffer) {
  const Mat3 I = TestPayload().inertia_com;
  const std::vector<double> e = {I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2)};
  for (std::size_t i = 0; i < e.size(); ++i) {
    for (std::size_t k = i + 1; k < e.size(); ++k) EXPECT_GT(std::abs(e[i] - e[k]), 1e-4 * Scale(I)) << i << " " << k;
  }
}

TEST(ExportTarget, NamesRoundTripAndUnknownNamesAreListed) {
  for (const char* name : {"urdf", "mujoco", "pinocchio", "ur", "franka", "yaml"}) {
    EXPECT_EQ(ToString(ParseExportTarget(name)), name);
  }
  try {
    ParseExportTarget("sdf");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'sdf'"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("pinocchio"), std::string::npos);
  }
}

TEST(ExportFramePose, ParsesXyzRpyAndNamesBadItems) {
  const Pose X = ParseFramePose("0.02,-0.01,0.15,0.4,-0.2,1.1");
  EXPECT_TRUE(X.isApprox(TestFramePose(), 1e-15));
  EXPECT_THROW(ParseFramePose("1,2,3"), std::invalid_argument);
  try {
    ParseFramePose("0,0,0,0,x,0");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'x'"), std::string::npos) << e.what();
  }
}

/// A one-link URDF around the exported <inertial>, parsed by urdfdom.
urdf::InertialSharedPtr UrdfdomInertial(const std::string& inertial_xml) {
  const std::string xml = "<?xml version=\"1.0\"?>\n<robot name=\"heft_export\">\n<link name=\"payload\">\n" +
                          inertial_xml + "</link>\n</robot>\n";
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(xml);
  if (!model) return nullptr;
  return model->getLink("payload")->inertial;
}

void CheckUrdf(const ExportPayload& in_T, const Vec3& c_T, const Mat3& I_T) {
  const urdf::InertialSharedPtr u = UrdfdomInertial(ExportUrdf(in_T));
  ASSERT_TRUE(u);
  EXPECT_EQ(u->mass, in_T.mass);
  EXPECT_NEAR(u->origin.position.x, c_T.x(), 1e-15);
  EXPECT_NEAR(u->origin.position.y, c_T.y(), 1e-15);
  EXPECT_NEAR(u->origin.position.z, c_T.z(), 1e-15);
  double qx, qy, qz, qw;
  u->origin.rotation.getQuaternion(qx, qy, qz, qw);
  EXPECT_EQ(qw, 1.0);  // the inertia is given in the link frame's axes
  const double tol = 1e-15 * Scale(I_T);
  EXPECT_NEAR(u->ixx, I_T(0, 0), tol);
  EXPECT_NEAR(u->ixy, I_T(0, 1), tol);
  EXPECT_NEAR(u->ixz, I_T(0, 2), tol);
  EXPECT_NEAR(u->iyy, I_T(1, 1), tol);
  EXPECT_NEAR(u->iyz, I_T(1, 2), tol);
  EXPECT_NEAR(u->izz, I_T(2, 2), tol);
}

TEST(ExportUrdf, UrdfdomReadsBackMassComAndInertiaAboutTheCom) {
  const ExportPayload p = TestPayload();
  CheckUrdf(p, p.com, p.inertia_com);
  Vec3 c_T;
  Mat3 I_T;
  ExpectedInT(p, TestFramePose(), c_T, I_T);
  CheckUrdf(p.Transformed(TestFramePose()), c_T, I_T);
}

/// MuJoCo's compiled body 1 of an MJCF holding `inertial_xml`: mass, COM, inertia R·diag·Rᵀ.
bool MujocoInertial(const std::string& inertial_xml, const std::string& name, double& mass, Vec3& ipos, Mat3& I,
                    std::string& error) {
  const std::string path = Tmp(name + ".xml");
  Write(path, "<mujoco model=\"heft_export\">\n<worldbody>\n<body name=\"payload\" pos=\"0 0 0\">\n<freejoint/>\n" +
                  inertial_xml + "</body>\n</worldbody>\n</mujoco>\n");
  char err[1000] = "";
  mjModel* m = mj_loadXML(path.c_str(), nullptr, err, sizeof err);
  if (!m) {
    error = err;
    return false;
  }
  mass = m->body_mass[1];
  ipos = Vec3(m->body_ipos[3], m->body_ipos[4], m->body_ipos[5]);
  mjtNum R[9];
  mju_quat2Mat(R, m->body_iquat + 4);  // the principal frame in the body frame, row-major
  Mat3 Rm;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) Rm(r, c) = R[3 * r + c];
  }
  I = Rm * Vec3(m->body_inertia[3], m->body_inertia[4], m->body_inertia[5]).asDiagonal() * Rm.transpose();
  mj_deleteModel(m);
  return true;
}

TEST(ExportMujoco, MujocoCompilesTheInertialBackToTheSameBody) {
  const ExportPayload p = TestPayload();
  Vec3 c_T;
  Mat3 I_T;
  ExpectedInT(p, TestFramePose(), c_T, I_T);
  const ExportPayload in_T = p.Transformed(TestFramePose());
  double mass = 0;
  Vec3 ipos;
  Mat3 I;
  std::string error;
  ASSERT_TRUE(MujocoInertial(ExportMujoco(in_T), "mujoco", mass, ipos, I, error)) << error;
  EXPECT_EQ(mass, p.mass);
  EXPECT_LT((ipos - c_T).norm(), 1e-15);
  // MuJoCo's compiler diagonalises fullinertia with its iterative mju_eig3, whose tolerance leaves up
  // to ~1e-6 relative error in the compiled inertia (tests/support/mujoco_payload_sim.cpp measured
  // 3e-11 … 7e-7 on random payloads); a wrong element order is off by >10 % (next test).
  const double err = (I - I_T).cwiseAbs().maxCoeff() / Scale(I_T);
  EXPECT_LT(err, 1e-6) << "MuJoCo's inertia\n" << I << "\nexpected\n" << I_T;
  RecordProperty("mujoco_inertia_rel_error", Sci(err));
}

TEST(ExportMujoco, TheOracleSeesAWrongElementOrder) {
  // The same inertial with fullinertia in URDF's order (xx xy xz yy yz zz): MuJoCo either rejects it
  // or compiles a different body, so the test above could fail.
  const ExportPayload p = TestPayload();
  const Mat3& I = p.inertia_com;
  char buf[512];
  std::snprintf(buf, sizeof buf, "<inertial pos=\"%.17g %.17g %.17g\" mass=\"%.17g\" fullinertia=\"%.17g %.17g %.17g %.17g %.17g %.17g\"/>\n",
                p.com.x(), p.com.y(), p.com.z(), p.mass, I(0, 0), I(0, 1), I(0, 2), I(1, 1), I(1, 2), I(2, 2));
  double mass = 0;
  Vec3 ipos;
  Mat3 I_mj;
  std::string error;
  if (MujocoInertial(buf, "mujoco_wrong_order", mass, ipos, I_mj, error)) {
    EXPECT_GT((I_mj - I).cwiseAbs().maxCoeff() / Scale(I), 0.1);
  } else {
    EXPECT_FALSE(error.empty());
  }
}

TEST(ExportPinocchio, TheTenVectorRebuildsTheInertiaByTheParallelAxisTheorem) {
  const ExportPayload p = TestPayload();
  Vec3 c_T;
  Mat3 I_T;
  ExpectedInT(p, TestFramePose(), c_T, I_T);
  const nlohmann::json j = nlohmann::json::parse(ExportPinocchio(p.Transformed(TestFramePose())));
  const std::vector<std::string> order = j.at("order");
  EXPECT_EQ(order, (std::vector<std::string>{"m", "mc_x", "mc_y", "mc_z", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz"}));
  const std::vector<double> v = j.at("dynamic_parameters");
  ASSERT_EQ(v.size(), 10u);
  // Pinocchio's order (Inertia::toDynamicParameters): Symmetric3 storage xx, xy, yy, xz, yz, zz.
  const double m = v[0];
  const Vec3 c = Vec3(v[1], v[2], v[3]) / m;
  Mat3 I_origin;
  I_origin << v[4], v[5], v[7], v[5], v[6], v[8], v[7], v[8], v[9];
  const Mat3 I_com = I_origin - m * (c.squaredNorm() * Mat3::Identity() - c * c.transpose());
  EXPECT_EQ(m, p.mass);
  EXPECT_LT((c - c_T).norm(), 1e-15);
  const double err = (I_com - I_T).cwiseAbs().maxCoeff() / Scale(I_T);
  EXPECT_LT(err, 1e-13);
  RecordProperty("pinocchio_inertia_rel_error", Sci(err));
}

std::vector<double> NumbersIn(const std::string& text) {
  std::vector<double> out;
  const std::regex number(R"([-+]?[0-9]*\.?[0-9]+([eE][-+]?[0-9]+)?)");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), number); it != std::sregex_iterator(); ++it) {
    out.push_back(std::strtod(it->str().c_str(), nullptr));
  }
  return out;
}

TEST(ExportUr, SetTargetPayloadInTheManualsOrder) {
  const ExportPayload p = TestPayload();
  const std::string text = ExportUrScript(p);
  const std::string line = text.substr(text.find("set_target_payload("));
  EXPECT_EQ(line.back(), '\n');
  const std::string arguments = line.substr(line.find('('));
  EXPECT_EQ(arguments.find_first_of("eE"), std::string::npos) << "no exponents in URScript: " << line;
  const std::regex form(R"(set_target_payload\(([^,]+), \[([^\]]+)\], \[([^\]]+)\]\)\n)");
  std::smatch parts;
  ASSERT_TRUE(std::regex_match(line, parts, form)) << line;
  const std::vector<double> m = NumbersIn(parts[1].str()), cog = NumbersIn(parts[2].str()), in = NumbersIn(parts[3].str());
  ASSERT_EQ(m.size(), 1u);
  ASSERT_EQ(cog.size(), 3u);
  ASSERT_EQ(in.size(), 6u);
  const Mat3& I = p.inertia_com;
  // Shortest round-trip decimals: the numbers come back bit for bit.
  EXPECT_EQ(m[0], p.mass);
  EXPECT_EQ(cog, (std::vector<double>{p.com.x(), p.com.y(), p.com.z()}));
  EXPECT_EQ(in, (std::vector<double>{I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2)}));
}

TEST(ExportUr, RefusesWhatTheControllerWouldRefuse) {
  ExportPayload p = TestPayload();
  p.inertia_com *= 1e4;  // elements above UR's 133 kg·m²
  EXPECT_THROW(ExportUrScript(p), std::domain_error);
  p = TestPayload();
  p.mass = 0.0;
  EXPECT_THROW(ExportUrScript(p), std::domain_error);
}

TEST(ExportFranka, SetLoadArgumentsAndDeskFieldsColumnMajor) {
  const ExportPayload p = TestPayload();
  Vec3 c_T;
  Mat3 I_T;
  ExpectedInT(p, TestFramePose(), c_T, I_T);
  const nlohmann::json j = nlohmann::json::parse(ExportFranka(p.Transformed(TestFramePose())));
  const nlohmann::json& s = j.at("setLoad");
  EXPECT_EQ(s.at("load_mass").get<double>(), p.mass);
  const std::vector<double> x = s.at("F_x_Cload"), L = s.at("load_inertia");
  ASSERT_EQ(x.size(), 3u);
  ASSERT_EQ(L.size(), 9u);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(x[static_cast<std::size_t>(i)], c_T[i], 1e-15);
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 3; ++r) EXPECT_NEAR(L[static_cast<std::size_t>(3 * c + r)], I_T(r, c), 1e-15 * Scale(I_T)) << r << c;
  }
  const nlohmann::json& d = j.at("desk");
  EXPECT_EQ(d.at("mass"), s.at("load_mass"));
  EXPECT_EQ(d.at("centerOfMass"), s.at("F_x_Cload"));
  EXPECT_EQ(d.at("inertia"), s.at("load_inertia"));
  const FrankaLoad f = ToFrankaLoad(p);
  EXPECT_EQ(f.load_inertia[1], p.inertia_com(1, 0));  // column 0, row 1
  EXPECT_EQ(f.load_inertia[5], p.inertia_com(2, 1));  // column 1, row 2
}

TEST(ExportYaml, YamlCppReadsBackEveryQuantity) {
  ExportPayload p = TestPayload();
  const Pose X = TestFramePose();
  Vec3 c_T;
  Mat3 I_T;
  ExpectedInT(p, X, c_T, I_T);
  const YAML::Node y = YAML::Load(ExportYaml(p.Transformed(X)));
  EXPECT_EQ(y["mass"].as<double>(), p.mass);
  const double tol = 1e-15 * Scale(I_T);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(y["com"][i].as<double>(), c_T[i], 1e-15);
    EXPECT_NEAR(y["pose_of_sensor_frame"]["xyz"][i].as<double>(), X.translation()[i], 1e-15);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(y["inertia_com"][i][k].as<double>(), I_T(i, k), tol);
  }
  const Vec3 rpy(y["pose_of_sensor_frame"]["rpy"][0].as<double>(), y["pose_of_sensor_frame"]["rpy"][1].as<double>(),
                 y["pose_of_sensor_frame"]["rpy"][2].as<double>());
  EXPECT_LT((RotationFromRpy(rpy) - X.linear()).cwiseAbs().maxCoeff(), 1e-14);
  const Mat3 I_origin = I_T + p.mass * (c_T.squaredNorm() * Mat3::Identity() - c_T * c_T.transpose());
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(y["inertia_origin"][i][k].as<double>(), I_origin(i, k), 1e-13 * Scale(I_origin));
  }
  EXPECT_TRUE(y["std"].IsNull());
  // Exponents carry a decimal point, so YAML 1.1 readers take them for floats too.
  p.inertia_com *= 1e-6;
  const std::string text = ExportYaml(p);
  EXPECT_EQ(std::regex_search(text, std::regex(R"((^|[^0-9.])[0-9]+e[-+])")), false) << text;
}

TEST(ExportFrame, RotatedFrameMovesTheGravityWrenchAndRotatesTheAngularMomentum) {
  const ExportPayload p = TestPayload();
  const Pose X = TestFramePose();
  const Mat3 R = X.linear();
  const ExportPayload in_T = p.Transformed(X);
  const Vec3 g_T(0.3, -1.2, -9.7);
  // In S: the payload's weight f_S = m·g_S acts at the COM: torque about So c_S × f_S. The same
  // wrench about To in T: force R·f_S, torque R·τ_S + p_TS × (R·f_S).
  const Vec3 g_S = R.transpose() * g_T;
  const Vec3 f_S = p.mass * g_S;
  const Vec3 tau_S = p.com.cross(f_S);
  const Vec3 tau_T_expected = R * tau_S + X.translation().cross(R * f_S);
  const Vec3 tau_T_export = in_T.com.cross(in_T.mass * g_T);
  EXPECT_LT((tau_T_export - tau_T_expected).norm(), 1e-14 * tau_S.norm() + 1e-15);
  // Angular momentum about the COM: L_T = R·L_S for ω_T = R·ω_S; kinetic energy is invariant.
  const Vec3 w_T(0.7, -0.4, 1.9);
  const Vec3 w_S = R.transpose() * w_T;
  const Vec3 L_S = p.inertia_com * w_S;
  EXPECT_LT((in_T.inertia_com * w_T - R * L_S).norm(), 1e-15 * L_S.norm() * 10);
  EXPECT_NEAR(w_T.dot(in_T.inertia_com * w_T), w_S.dot(L_S), 1e-14 * w_S.dot(L_S));
  // And heft's pseudo-inertia transform (the same body about To) agrees with the export.
  const InertialParameters phi_T = p.Parameters().Transformed(X);
  EXPECT_LT((phi_T.com() - in_T.com).norm(), 1e-15);
  EXPECT_LT((phi_T.inertia_com() - in_T.inertia_com).cwiseAbs().maxCoeff(), 1e-13 * Scale(p.inertia_com));
  // The composition: exporting S → T twice equals one export with X·X.
  const ExportPayload twice = in_T.Transformed(X);
  EXPECT_LT((twice.com - (X * X) * p.com).norm(), 1e-15);
  EXPECT_TRUE(twice.X_TS.isApprox(X * X, 1e-15));
}

ParamMatrix<kNumInertialParams> RandomCovariance(unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  ParamMatrix<kNumInertialParams> B;
  for (int i = 0; i < kNumInertialParams; ++i) {
    for (int k = 0; k < kNumInertialParams; ++k) B(i, k) = n(rng);
  }
  Vector10d scale;
  scale << 1e-3, 1e-4, 1e-4, 1e-4, 1e-5, 1e-6, 1e-6, 1e-5, 1e-6, 1e-5;
  return scale.asDiagonal() * (B * B.transpose() / kNumInertialParams) * scale.asDiagonal();
}

TEST(ExportStd, CovarianceIsCarriedIntoTheTargetFrame) {
  ExportPayload p = TestPayload();
  p.covariance = RandomCovariance(7);
  const PayloadUncertainty u_S = PropagateUncertainty(p.Parameters().vector(), *p.covariance);
  ASSERT_TRUE(u_S.available);
  // A quarter turn about z (plus an offset): x_T = −y_S, y_T = x_S, so the standard deviations of the
  // COM and of the inertia elements are those of S, permuted: a check that needs no formula of heft's.
  Pose X = Pose::Identity();
  X.linear() = RotZ(M_PI / 2);
  X.translation() = Vec3(0.05, -0.02, 0.1);
  const ExportPayload in_T = p.Transformed(X);
  ASSERT_TRUE(in_T.std.has_value());
  const PayloadUncertainty& u = *in_T.std;
  const double tol = 1e-9;
  EXPECT_NEAR(u.mass, u_S.mass, tol * u_S.mass);
  EXPECT_NEAR(u.com.x(), u_S.com.y(), tol * u_S.com.y());
  EXPECT_NEAR(u.com.y(), u_S.com.x(), tol * u_S.com.x());
  EXPECT_NEAR(u.com.z(), u_S.com.z(), tol * u_S.com.z());
  const Mat3& s = u_S.inertia_com;
  EXPECT_NEAR(u.inertia_com(0, 0), s(1, 1), tol * s(1, 1));
  EXPECT_NEAR(u.inertia_com(1, 1), s(0, 0), tol * s(0, 0));
  EXPECT_NEAR(u.inertia_com(2, 2), s(2, 2), tol * s(2, 2));
  EXPECT_NEAR(u.inertia_com(0, 1), s(0, 1), tol * s(0, 1));
  EXPECT_NEAR(u.inertia_com(0, 2), s(1, 2), tol * s(1, 2));
  EXPECT_NEAR(u.inertia_com(1, 2), s(0, 2), tol * s(0, 2));
  // The YAML carries them.
  const YAML::Node y = YAML::Load(ExportYaml(in_T));
  ASSERT_TRUE(y["std"].IsMap());
  EXPECT_EQ(y["std"]["com"][0].as<double>(), u.com.x());
  // Without a covariance, element-wise std cannot be rotated: dropped, unless the frame stays S.
  ExportPayload q = TestPayload();
  q.std = u_S;
  EXPECT_FALSE(q.Transformed(X).std.has_value());
  EXPECT_TRUE(q.Transformed(Pose::Identity()).std.has_value());
}

TEST(ExportLoad, ReadsTheResultJsonThatEstimateWrites) {
  const ExportPayload p = TestPayload();
  EstimationResult r;
  r.method = EstimationMethod::kBatch;
  r.phi = p.Parameters();
  r.consistent_phi = r.phi;
  r.covariance = RandomCovariance(3);
  r.uncertainty = PropagateUncertainty(r.phi.vector(), r.covariance, "test");
  const std::string path = Tmp("result.json");
  WriteResultJson(path, r);
  const ExportPayload in = LoadExportPayload(path);
  EXPECT_NEAR(in.mass, p.mass, 1e-15);
  EXPECT_LT((in.com - p.com).norm(), 1e-15);
  EXPECT_LT((in.inertia_com - p.inertia_com).cwiseAbs().maxCoeff(), 1e-15);
  ASSERT_TRUE(in.covariance.has_value());
  EXPECT_EQ(*in.covariance, r.covariance);
  ASSERT_TRUE(in.std.has_value());
  EXPECT_EQ(in.std->mass, r.uncertainty.mass);
  EXPECT_EQ(in.std->com, r.uncertainty.com);
  EXPECT_EQ(in.std->source, "test");
}

void ExpectLoadError(const std::string& name, const std::string& json, const std::string& field) {
  const std::string path = Tmp(name);
  Write(path, json);
  try {
    LoadExportPayload(path);
    FAIL() << "no exception for " << name;
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find("'" + field + "'"), std::string::npos) << what;
  }
}

TEST(ExportLoad, BadInputNamesTheFileAndTheField) {
  const std::string inertia = R"("inertia_com": [[0.01, 0, 0], [0, 0.02, 0], [0, 0, 0.025]])";
  ExpectLoadError("no_com.json", R"({"mass": 1.0, )" + inertia + "}", "com");
  ExpectLoadError("no_mass.json", R"({"com": [0, 0, 0.1], )" + inertia + "}", "mass");
  ExpectLoadError("null_com.json", R"({"mass": 1.0, "com": null, )" + inertia + "}", "com");
  ExpectLoadError("bad_std.json", R"({"mass": 1.0, "com": [0, 0, 0.1], )" + inertia + R"(, "std": {"com": [0, 0, 0]}})",
                  "std.mass");
  ExpectLoadError("bad_cov.json",
                  R"({"mass": 1.0, "com": [0, 0, 0.1], )" + inertia + R"(, "covariance": [[1, 2], [3, 4]]})", "covariance");
}


// ---- The payload in a whole model (heft/io/model_export.hpp): loaded back by urdfdom and MuJoCo.

const char* kTwoLinkUrdf = R"(<?xml version="1.0"?>
<robot name="arm">
  <!-- <link name="tool0"/> in a comment is not a link -->
  <link name="base_link"/>
  <link name="tool0"/>
  <joint name="flange" type="fixed">
    <parent link="base_link"/>
    <child link="tool0"/>
    <origin xyz="0 0 0.5" rpy="0 0 0"/>
  </joint>
</robot>
)";

TEST(ExportModel, UrdfdomLoadsTheRobotWithThePayloadLinkOnAFixedJoint) {
  const ExportPayload p = TestPayload().Transformed(TestFramePose());
  ModelPlacement where;
  where.name = "gripper_payload";
  where.parent = "tool0";
  const std::string out = AttachToUrdf(kTwoLinkUrdf, "arm.urdf", p, where);
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(out);
  ASSERT_TRUE(model);
  const urdf::LinkConstSharedPtr link = model->getLink("gripper_payload");
  ASSERT_TRUE(link && link->inertial);
  const urdf::JointConstSharedPtr joint = model->getJoint("gripper_payload_joint");
  ASSERT_TRUE(joint);
  EXPECT_EQ(joint->type, urdf::Joint::FIXED);
  EXPECT_EQ(joint->parent_link_name, "tool0");
  EXPECT_EQ(joint->child_link_name, "gripper_payload");
  EXPECT_EQ(joint->parent_to_joint_origin_transform.position.x, 0.0);
  EXPECT_EQ(joint->parent_to_joint_origin_transform.position.z, 0.0);
  const urdf::Inertial& u = *link->inertial;
  EXPECT_EQ(u.mass, p.mass);
  EXPECT_NEAR(u.origin.position.x, p.com.x(), 1e-15);
  EXPECT_NEAR(u.origin.position.y, p.com.y(), 1e-15);
  EXPECT_NEAR(u.origin.position.z, p.com.z(), 1e-15);
  const Mat3& I = p.inertia_com;
  const double tol = 1e-15 * Scale(I);
  EXPECT_NEAR(u.ixx, I(0, 0), tol);
  EXPECT_NEAR(u.ixy, I(0, 1), tol);
  EXPECT_NEAR(u.ixz, I(0, 2), tol);
  EXPECT_NEAR(u.iyy, I(1, 1), tol);
  EXPECT_NEAR(u.iyz, I(1, 2), tol);
  EXPECT_NEAR(u.izz, I(2, 2), tol);
  // The rest of the robot is as it was.
  EXPECT_TRUE(model->getLink("base_link"));
  EXPECT_TRUE(model->getJoint("flange"));
}

TEST(ExportModel, UrdfAttachRefusesAMissingParentAndATakenName) {
  const ExportPayload p = TestPayload();
  ModelPlacement where;
  where.parent = "flange_link";
  try {
    (void)AttachToUrdf(kTwoLinkUrdf, "arm.urdf", p, where);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("arm.urdf: no link 'flange_link'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("tool0"), std::string::npos) << e.what();
  }
  where.parent = "tool0";
  where.name = "base_link";
  EXPECT_THROW((void)AttachToUrdf(kTwoLinkUrdf, "arm.urdf", p, where), std::invalid_argument);
  where.name = "a\"b";
  EXPECT_THROW((void)AttachToUrdf(kTwoLinkUrdf, "arm.urdf", p, where), std::invalid_argument);
  EXPECT_THROW((void)AttachToUrdf("<robot name='x'>", "bad.urdf", p, ModelPlacement{}), std::invalid_argument);
}

/// The MuJoCo model `xml` compiled: the body `name`'s parent body name, mass, COM in its frame and
/// inertia about the COM (R·diag·Rᵀ from body_iquat, body_inertia).
struct MujocoBody {
  std::string parent;
  double mass = 0.0;
  Vec3 ipos = Vec3::Zero();
  Mat3 inertia = Mat3::Zero();
  Vec3 pos = Vec3::Zero();
};
bool CompileMujocoBody(const std::string& xml, const std::string& file, const std::string& name, MujocoBody& out,
                       std::string& error) {
  const std::string path = Tmp(file);
  Write(path, xml);
  char err[1000] = "";
  mjModel* m = mj_loadXML(path.c_str(), nullptr, err, sizeof err);
  if (!m) {
    error = err;
    return false;
  }
  const int b = mj_name2id(m, mjOBJ_BODY, name.c_str());
  if (b < 0) {
    error = "no body " + name;
    mj_deleteModel(m);
    return false;
  }
  const char* parent = mj_id2name(m, mjOBJ_BODY, m->body_parentid[b]);
  out.parent = parent ? parent : "world";
  out.mass = m->body_mass[b];
  out.ipos = Vec3(m->body_ipos[3 * b], m->body_ipos[3 * b + 1], m->body_ipos[3 * b + 2]);
  out.pos = Vec3(m->body_pos[3 * b], m->body_pos[3 * b + 1], m->body_pos[3 * b + 2]);
  mjtNum R[9];
  mju_quat2Mat(R, m->body_iquat + 4 * b);
  Mat3 Rm;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) Rm(r, c) = R[3 * r + c];
  }
  out.inertia = Rm * Vec3(m->body_inertia[3 * b], m->body_inertia[3 * b + 1], m->body_inertia[3 * b + 2]).asDiagonal() *
                Rm.transpose();
  mj_deleteModel(m);
  return true;
}

TEST(ExportModel, MujocoCompilesTheAttachedBodyToTheSameInertiaTo1e9) {
  const ExportPayload p = TestPayload().Transformed(TestFramePose());
  const std::string model = R"(<mujoco model="arm">
  <!-- <body name="flange"> in a comment is not a body -->
  <worldbody>
    <body name="link1" pos="0 0 0.3">
      <joint type="hinge" axis="0 0 1"/>
      <geom type="capsule" size="0.03 0.1" mass="1"/>
      <body name="flange" pos="0 0 0.2"/>
    </body>
  </worldbody>
</mujoco>
)";
  for (const std::string parent : {"flange", "link1", "world"}) {
    ModelPlacement where;
    where.parent = parent;
    const std::string out = AttachToMujoco(model, "arm.xml", p, where);
    MujocoBody body;
    std::string error;
    ASSERT_TRUE(CompileMujocoBody(out, "attached_" + parent + ".xml", "payload", body, error)) << error << "\n" << out;
    EXPECT_EQ(body.parent, parent);
    EXPECT_EQ(body.mass, p.mass);
    EXPECT_LT((body.ipos - p.com).norm(), 1e-15);
    EXPECT_EQ(body.pos, Vec3::Zero());
    const double err = (body.inertia - p.inertia_com).cwiseAbs().maxCoeff() / Scale(p.inertia_com);
    EXPECT_LT(err, 1e-9) << "MuJoCo's inertia\n" << body.inertia << "\nexpected\n" << p.inertia_com;
    RecordProperty("mujoco_attached_inertia_rel_error_" + parent, Sci(err));
  }
}

TEST(ExportModel, MujocoAttachRefusesAMissingParentATakenNameAndAnUnendedTag) {
  const ExportPayload p = TestPayload();
  const std::string model = "<mujoco><worldbody><body name=\"a\"/></worldbody></mujoco>";
  ModelPlacement where;
  where.parent = "flange";
  try {
    (void)AttachToMujoco(model, "m.xml", p, where);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("m.xml: no body named 'flange'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("named bodies: a"), std::string::npos) << e.what();
  }
  where.parent = "a";
  where.name = "a";
  EXPECT_THROW((void)AttachToMujoco(model, "m.xml", p, where), std::invalid_argument);
  where.name = "payload";
  EXPECT_THROW((void)AttachToMujoco("<mujoco><worldbody><body name=\"a\"", "m.xml", p, where), std::invalid_argument);
  // Self-closing parent: becomes an element holding the payload.
  const std::string out = AttachToMujoco(model, "m.xml", p, where);
  MujocoBody body;
  std::string error;
  ASSERT_TRUE(CompileMujocoBody(out, "selfclosing.xml", "payload", body, error)) << error << "\n" << out;
  EXPECT_EQ(body.parent, "a");
}

TEST(ExportModel, TheBodyFragmentsPrincipalAxesAreAProperRotation) {
  // A payload whose inertia has two equal moments, one on the physical set's boundary (A + B = C, a
  // flat disk: MuJoCo refuses it if rounding breaks the equality), a sphere.
  for (const Vec3& d : {Vec3(0.01, 0.01, 0.02), Vec3(0.03, 0.02, 0.01), Vec3(0.02, 0.02, 0.02)}) {
    ExportPayload p = TestPayload();
    const Mat3 R = RotationFromRpy(Vec3(-1.2, 0.7, 2.9));
    p.inertia_com = R * d.asDiagonal() * R.transpose();
    const std::string model = "<mujoco><worldbody><body name=\"f\"/></worldbody></mujoco>";
    ModelPlacement where;
    where.parent = "f";
    MujocoBody body;
    std::string error;
    ASSERT_TRUE(CompileMujocoBody(AttachToMujoco(model, "m.xml", p, where), "axes.xml", "payload", body, error)) << error;
    EXPECT_LT((body.inertia - p.inertia_com).cwiseAbs().maxCoeff() / Scale(p.inertia_com), 1e-12) << d.transpose();
  }
  // Off the physical set: refused, not written for MuJoCo to refuse.
  ExportPayload bad = TestPayload();
  bad.inertia_com = Vec3(0.01, 0.01, 0.03).asDiagonal();
  EXPECT_THROW((void)ExportMujocoBody(bad), std::domain_error);
}

}  // namespace
}  // namespace heft
