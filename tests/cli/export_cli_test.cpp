// heft export as a user runs it: each target to standard output or a file, a frame pose, a result
// JSON with a covariance (std in the YAML), and the errors: a missing file or field (exit 1, file and
// field named), an unknown target or a malformed --frame-pose (exit 2).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "cli_support.hpp"
#include "heft/estimation/estimation_result.hpp"
#include "heft/inertia/converters.hpp"
#include "heft/io/result_json.hpp"
#include "heft/spatial/so3.hpp"

namespace {

// A payload whose six inertia elements all differ (so the order of every target shows).
constexpr double kMass = 1.3;
const heft::Vec3 kCom(0.012, -0.034, 0.091);

heft::Mat3 Inertia() {
  heft::Mat3 I;
  I << 0.0061, 0.00042, -0.00027, 0.00042, 0.0049, 0.00013, -0.00027, 0.00013, 0.0037;
  return I;
}

std::string PayloadJson(const std::string& name) {
  const std::string path = Tmp("export_" + name);
  const heft::Mat3 I = Inertia();
  std::ofstream out(path);
  out.precision(17);
  out << "{\"mass\": " << kMass << ", \"com\": [" << kCom.x() << ", " << kCom.y() << ", " << kCom.z()
      << "], \"inertia_com\": [[" << I(0, 0) << ", " << I(0, 1) << ", " << I(0, 2) << "], [" << I(1, 0) << ", "
      << I(1, 1) << ", " << I(1, 2) << "], [" << I(2, 0) << ", " << I(2, 1) << ", " << I(2, 2) << "]]}\n";
  return path;
}

std::string ExportText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<double> Numbers(const std::string& text) {
  std::vector<double> out;
  const std::regex number(R"([-+]?[0-9]*\.?[0-9]+([eE][-+]?[0-9]+)?)");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), number); it != std::sregex_iterator(); ++it) {
    out.push_back(std::strtod(it->str().c_str(), nullptr));
  }
  return out;
}

TEST(ExportCli, UrScriptLineOnStandardOutputInTheManualsOrder) {
  const CliRun r = Heft("export " + PayloadJson("ur.json") + " --to ur");
  ASSERT_EQ(r.code, 0) << r.out;
  const std::size_t at = r.out.find("set_target_payload(");
  ASSERT_NE(at, std::string::npos) << r.out;
  const std::vector<double> v = Numbers(r.out.substr(at + std::string("set_target_payload(").size()));
  const heft::Mat3 I = Inertia();
  EXPECT_EQ(v, (std::vector<double>{kMass, kCom.x(), kCom.y(), kCom.z(), I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2),
                                    I(1, 2)}));
}

TEST(ExportCli, FramePoseMovesTheUrdfInertialWrittenToAFile) {
  const std::string out = Tmp("export_pose.urdf.xml");
  std::remove(out.c_str());
  const CliRun r = Heft("export " + PayloadJson("pose.json") + " --to urdf --frame-pose 0.01,0.02,0.1,0.3,-0.4,2.0 -o " + out);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find(out), std::string::npos) << r.out;
  const heft::UrdfInertial u = heft::ParseUrdfInertialXml(ExportText(out));
  const heft::Mat3 R = heft::RotationFromRpy(heft::Vec3(0.3, -0.4, 2.0));
  const heft::Vec3 c_T = R * kCom + heft::Vec3(0.01, 0.02, 0.1);
  const heft::Mat3 I_T = R * Inertia() * R.transpose();
  EXPECT_EQ(u.mass, kMass);
  EXPECT_LT((u.xyz - c_T).norm(), 1e-15);
  EXPECT_EQ(u.rpy, heft::Vec3::Zero());
  const double tol = 1e-15 * I_T.cwiseAbs().maxCoeff();
  EXPECT_NEAR(u.ixx, I_T(0, 0), tol);
  EXPECT_NEAR(u.ixy, I_T(0, 1), tol);
  EXPECT_NEAR(u.ixz, I_T(0, 2), tol);
  EXPECT_NEAR(u.iyy, I_T(1, 1), tol);
  EXPECT_NEAR(u.iyz, I_T(1, 2), tol);
  EXPECT_NEAR(u.izz, I_T(2, 2), tol);
}

TEST(ExportCli, EveryTargetWritesItsForm) {
  const std::string in = PayloadJson("all.json");
  const std::vector<std::pair<std::string, std::string>> targets = {
      {"urdf", "<inertia ixx="}, {"mujoco", "diaginertia="}, {"pinocchio", "\"dynamic_parameters\""},
      {"ur", "set_target_payload("}, {"franka", "\"F_x_Cload\""}, {"yaml", "inertia_origin:"}};
  for (const auto& [target, marker] : targets) {
    const CliRun r = Heft("export " + in + " --to " + target);
    EXPECT_EQ(r.code, 0) << target << ": " << r.out;
    EXPECT_NE(r.out.find(marker), std::string::npos) << target << ": " << r.out;
  }
  // JSON targets are valid JSON on standard output, nothing else.
  for (const char* target : {"pinocchio", "franka"}) {
    const CliRun r = Heft(std::string("export ") + in + " --to " + target);
    nlohmann::json j;
    EXPECT_NO_THROW(j = nlohmann::json::parse(r.out)) << r.out;
    EXPECT_TRUE(j.is_object()) << target;
  }
}

TEST(ExportCli, ResultJsonWithCovarianceCarriesStdIntoTheYaml) {
  heft::EstimationResult result;
  result.method = heft::EstimationMethod::kBatch;
  result.phi = heft::InertialParameters::FromMassComInertia(kMass, kCom, Inertia());
  result.consistent_phi = result.phi;
  heft::Vector10d sd;
  sd << 2e-3, 1e-5, 1e-5, 2e-5, 3e-6, 1e-6, 1e-6, 3e-6, 1e-6, 2e-6;
  result.covariance = Eigen::MatrixXd(sd.cwiseAbs2().asDiagonal());
  result.uncertainty = heft::PropagateUncertainty(result.phi.vector(), result.covariance, "test covariance");
  const std::string path = Tmp("export_result.json");
  heft::WriteResultJson(path, result);
  const CliRun same = Heft("export " + path + " --to yaml");
  ASSERT_EQ(same.code, 0) << same.out;
  EXPECT_NE(same.out.find("source: \"test covariance\""), std::string::npos) << same.out;
  const CliRun moved = Heft("export " + path + " --to yaml --frame-pose 0,0,0.05,0,0,0.5");
  ASSERT_EQ(moved.code, 0) << moved.out;
  EXPECT_NE(moved.out.find("propagated to the target frame"), std::string::npos) << moved.out;
  EXPECT_EQ(moved.out.find("std: null"), std::string::npos) << moved.out;
  // A payload file without std or covariance: the YAML says so.
  const CliRun none = Heft("export " + PayloadJson("nostd.json") + " --to yaml");
  EXPECT_NE(none.out.find("std: null"), std::string::npos) << none.out;
}

TEST(ExportCli, BadInputIsNamed) {
  const CliRun missing = Heft("export " + Tmp("export_does_not_exist.json") + " --to ur");
  EXPECT_EQ(missing.code, 1);
  EXPECT_NE(missing.out.find("export_does_not_exist.json"), std::string::npos) << missing.out;

  const std::string no_inertia = Tmp("export_no_inertia.json");
  std::ofstream(no_inertia) << "{\"mass\": 1.0, \"com\": [0, 0, 0.1]}\n";
  const CliRun field = Heft("export " + no_inertia + " --to mujoco");
  EXPECT_EQ(field.code, 1);
  EXPECT_NE(field.out.find(no_inertia), std::string::npos) << field.out;
  EXPECT_NE(field.out.find("'inertia_com'"), std::string::npos) << field.out;

  const CliRun target = Heft("export " + PayloadJson("bad_target.json") + " --to sdf");
  EXPECT_EQ(target.code, 2) << target.out;

  const CliRun pose = Heft("export " + PayloadJson("bad_pose.json") + " --to ur --frame-pose 0,0,0.1,0,zero,0");
  EXPECT_EQ(pose.code, 2) << pose.out;
  EXPECT_NE(pose.out.find("'zero'"), std::string::npos) << pose.out;
  const CliRun short_pose = Heft("export " + PayloadJson("short_pose.json") + " --to ur --frame-pose 0,0,0.1");
  EXPECT_EQ(short_pose.code, 2) << short_pose.out;
}

// A covariance with a negative variance is no covariance: refused with the file and the field (it
// printed every std as 0); so is a negative std.
TEST(ExportCli, ACovarianceWithANegativeVarianceIsRefused) {
  heft::EstimationResult result;
  result.method = heft::EstimationMethod::kBatch;
  result.phi = heft::InertialParameters::FromMassComInertia(kMass, kCom, Inertia());
  result.consistent_phi = result.phi;
  heft::Vector10d var;
  var << 4e-6, 1e-10, 1e-10, 4e-10, 9e-12, 1e-12, 1e-12, 9e-12, 1e-12, 4e-12;
  result.covariance = Eigen::MatrixXd(var.asDiagonal());
  const std::string path = Tmp("export_negvar.json");
  heft::WriteResultJson(path, result);
  nlohmann::json j = nlohmann::json::parse(std::ifstream(path));
  j["std"] = nullptr;  // the std comes from the covariance
  std::ofstream(path) << j.dump();
  const CliRun good = Heft("export " + path + " --to yaml");
  ASSERT_EQ(good.code, 0) << good.out;
  j["covariance"][3][3] = -4e-10;
  std::ofstream(path) << j.dump();
  const CliRun bad = Heft("export " + path + " --to yaml");
  EXPECT_EQ(bad.code, 1) << bad.out;
  EXPECT_NE(bad.out.find(path + ": field 'covariance[3][3]': negative variance"), std::string::npos) << bad.out;
  EXPECT_EQ(bad.out.find("std:"), std::string::npos) << bad.out;

  nlohmann::json k = nlohmann::json::parse(ExportText(PayloadJson("negstd_base.json")));
  k["std"] = {{"mass", -0.01}, {"com", {0.001, 0.001, 0.001}},
              {"inertia_com", {{1e-5, 1e-6, 1e-6}, {1e-6, 1e-5, 1e-6}, {1e-6, 1e-6, 1e-5}}}};
  const std::string negstd = Tmp("export_negstd.json");
  std::ofstream(negstd) << k.dump();
  const CliRun ns = Heft("export " + negstd + " --to yaml");
  EXPECT_EQ(ns.code, 1) << ns.out;
  EXPECT_NE(ns.out.find(negstd + ": field 'std.mass': negative"), std::string::npos) << ns.out;
}


TEST(ExportCli, IntoAModelWritesTheWholeModelWithThePayloadAttached) {
  const std::string in = PayloadJson("into.json");
  const std::string urdf = Tmp("export_arm.urdf"), mjcf = Tmp("export_arm.xml");
  {
    std::ofstream(urdf) << "<robot name=\"arm\">\n  <link name=\"base_link\"/>\n  <link name=\"tool0\"/>\n"
                           "  <joint name=\"j\" type=\"fixed\"><parent link=\"base_link\"/><child link=\"tool0\"/></joint>\n"
                           "</robot>\n";
    std::ofstream(mjcf) << "<mujoco model=\"arm\">\n  <worldbody>\n    <body name=\"flange\" pos=\"0 0 0.4\"/>\n"
                           "  </worldbody>\n</mujoco>\n";
  }
  const std::string out_urdf = Tmp("export_arm_with_payload.urdf");
  const CliRun u = Heft("export " + in + " --to urdf --into " + urdf + " --parent tool0 --name gripper -o " + out_urdf);
  ASSERT_EQ(u.code, 0) << u.out;
  const std::string text = ExportText(out_urdf);
  EXPECT_NE(text.find("<robot name=\"arm\">"), std::string::npos) << text;
  EXPECT_NE(text.find("<link name=\"gripper\">"), std::string::npos) << text;
  EXPECT_NE(text.find("<parent link=\"tool0\"/>"), std::string::npos) << text;
  EXPECT_EQ(heft::ParseUrdfInertialXml(text).mass, kMass);
  // The model file itself is not changed.
  EXPECT_EQ(ExportText(urdf).find("gripper"), std::string::npos);

  const CliRun m = Heft("export " + in + " --to mujoco --into " + mjcf + " --parent flange");
  ASSERT_EQ(m.code, 0) << m.out;
  EXPECT_NE(m.out.find("<body name=\"flange\" pos=\"0 0 0.4\">\n<!-- heft export"), std::string::npos) << m.out;
  EXPECT_NE(m.out.find("<body name=\"payload\">"), std::string::npos) << m.out;
  EXPECT_NE(m.out.find("</body>\n  </worldbody>"), std::string::npos) << m.out;
}

TEST(ExportCli, ModelOptionsAreCheckedAndAMissingParentNamesTheFile) {
  const std::string in = PayloadJson("into_bad.json");
  const std::string mjcf = Tmp("export_bad.xml");
  std::ofstream(mjcf) << "<mujoco><worldbody><body name=\"flange\"/></worldbody></mujoco>\n";
  struct Case {
    std::string args, says;
    int code;
  };
  const std::vector<Case> cases = {
      {"--to ur --into " + mjcf, "--into, --parent and --name are for --to urdf or mujoco", 2},
      {"--to mujoco --into " + mjcf, "--into needs --parent", 2},
      {"--to mujoco --parent flange", "--parent needs --into", 2},
      {"--to mujoco --into " + mjcf + " --parent wrist", mjcf + ": no body named 'wrist'", 1},
      {"--to mujoco --into " + mjcf + " --parent flange --name flange", "a body named 'flange' exists already", 1},
      {"--to urdf --into " + Tmp("no_such.urdf") + " --parent tool0", "cannot open (--into)", 1},
      {"--to mujoco --into " + mjcf + " --parent flange -o " + mjcf, "is the input", 1},
  };
  for (const Case& c : cases) {
    const CliRun r = Heft("export " + in + " " + c.args);
    EXPECT_EQ(r.code, c.code) << c.args << ": " << r.out;
    EXPECT_NE(r.out.find(c.says), std::string::npos) << c.args << ": " << r.out;
  }
}

}  // namespace
