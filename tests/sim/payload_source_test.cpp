// Payload sources: the embedded workshop tools against the data file, mounting, payload JSON files.
#include "heft/sim/payload_source.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "heft/inertia/inertial_parameters.hpp"
#include "support/test_tmp.hpp"

namespace heft {
namespace {

/// A file of this test's own (tests/support/test_tmp.hpp).
using ::heft::test::TestTmpPath;

void WritePayloadSource(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

TEST(WorkshopTools, EmbeddedTableMatchesTheDataFile) {
  std::ifstream in(HEFT_SOURCE_DIR "/data/workshop_tools.json");
  ASSERT_TRUE(in.good());
  const nlohmann::json j = nlohmann::json::parse(in);
  const auto& tools = j.at("tools");
  ASSERT_EQ(tools.size(), WorkshopTools().size());
  ASSERT_EQ(WorkshopTools().size(), 20u);
  for (std::size_t i = 0; i < tools.size(); ++i) {
    const WorkshopTool& t = WorkshopTools()[i];
    EXPECT_EQ(t.name, tools[i].at("name").get<std::string>());
    EXPECT_EQ(t.mass, tools[i].at("mass").get<double>());
    for (int r = 0; r < 3; ++r) {
      EXPECT_EQ(t.com_M[r], tools[i].at("com_wrt_mesh")[r].get<double>());
      for (int c = 0; c < 3; ++c) EXPECT_EQ(t.inertia_com_M(r, c), tools[i].at("inertia_wrt_com")[r][c].get<double>());
    }
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) EXPECT_EQ(t.X_MG.matrix()(r, c), tools[i].at("grasp_wrt_mesh")[r][c].get<double>());
    }
  }
}

TEST(WorkshopTools, EveryToolIsPhysicallyConsistentOnceMounted) {
  for (const WorkshopTool& t : WorkshopTools()) {
    const RigidPayload p = MountedPayload(t);
    const auto report = InertialParameters::FromMassComInertia(p.mass, p.p_SoCm_S, p.I_Cm_S).CheckConsistency(1e-12);
    EXPECT_TRUE(report.consistent()) << t.name << ": " << report.FailedSummary();
  }
}

TEST(WorkshopTools, MountingPutsTheGraspFrameAtTheGivenPose) {
  const WorkshopTool& t = FindWorkshopTool("adjustable-wrench");
  EXPECT_EQ(t.name, "Adjustable Wrench");
  // With X_SG = identity the COM in S is the COM in the grasp frame: X_MG⁻¹·c_M.
  const RigidPayload at_sensor = MountedPayload(t);
  EXPECT_LT((at_sensor.p_SoCm_S - t.X_MG.inverse() * t.com_M).norm(), 1e-15);
  // A grasp 10 cm along z and turned about x: the COM moves with it, the inertia turns.
  Pose X_SG = Pose::Identity();
  X_SG.translation() = Vec3(0, 0, 0.1);
  X_SG.linear() = Eigen::AngleAxisd(0.7, Vec3::UnitX()).toRotationMatrix();
  const RigidPayload mounted = MountedPayload(t, X_SG);
  EXPECT_LT((mounted.p_SoCm_S - X_SG * at_sensor.p_SoCm_S).norm(), 1e-15);
  EXPECT_LT((mounted.I_Cm_S - X_SG.linear() * at_sensor.I_Cm_S * X_SG.linear().transpose()).norm(), 1e-15);
  EXPECT_NEAR(mounted.I_Cm_S.trace(), t.inertia_com_M.trace(), 1e-15);
}

TEST(WorkshopTools, UnknownNameListsTheTools) {
  try {
    FindWorkshopTool("spanner");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'spanner'"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("Vise Grip"), std::string::npos);
  }
}

TEST(PayloadJson, RoundTripsExactly) {
  const RigidPayload p = MountedPayload(FindWorkshopTool("Hammer"));
  const std::string path = TestTmpPath("hammer.json");
  WritePayloadSource(path, PayloadToJson(p, "Hammer"));
  const RigidPayload back = LoadPayloadJson(path);
  EXPECT_EQ(back.mass, p.mass);
  EXPECT_EQ(back.p_SoCm_S, p.p_SoCm_S);
  EXPECT_LT((back.I_Cm_S - p.I_Cm_S).cwiseAbs().maxCoeff(), 1e-20);
  const RigidPayload resolved = ResolvePayload(path);
  EXPECT_EQ(resolved.mass, p.mass);
}

TEST(PayloadJson, AcceptsTheSixElementInertia) {
  const std::string path = TestTmpPath("six.json");
  WritePayloadSource(path, R"({"mass": 1.5, "com": [0, 0, 0.05], "inertia_com": [0.01, 0, 0, 0.02, 0, 0.015]})");
  const RigidPayload p = LoadPayloadJson(path);
  EXPECT_EQ(p.I_Cm_S(1, 1), 0.02);
  EXPECT_EQ(p.I_Cm_S(2, 2), 0.015);
}

TEST(PayloadJson, ErrorsNameTheFileAndTheField) {
  const auto message = [](const std::string& name, const std::string& text) {
    const std::string path = TestTmpPath(name);
    WritePayloadSource(path, text);
    try {
      LoadPayloadJson(path);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string good_inertia = R"("inertia_com": [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]])";
  EXPECT_NE(message("nomass.json", R"({"com": [0, 0, 0], )" + good_inertia + "}").find("nomass.json: field 'mass': missing"),
            std::string::npos);
  EXPECT_NE(message("textmass.json", R"({"mass": "heavy", "com": [0, 0, 0], )" + good_inertia + "}")
                .find("field 'mass': expected a number"),
            std::string::npos);
  EXPECT_NE(message("negmass.json", R"({"mass": -1, "com": [0, 0, 0], )" + good_inertia + "}")
                .find("field 'mass': must be positive"),
            std::string::npos);
  EXPECT_NE(message("com.json", R"({"mass": 1, "com": [0, 0], )" + good_inertia + "}").find("field 'com'"),
            std::string::npos);
  EXPECT_NE(message("row.json", R"({"mass": 1, "com": [0, 0, 0], "inertia_com": [[0.01, 0, 0], [0, 0.01], [0, 0, 0.01]]})")
                .find("field 'inertia_com[1]'"),
            std::string::npos);
  EXPECT_NE(message("triangle.json",
                    R"({"mass": 1, "com": [0, 0, 0], "inertia_com": [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.05]]})")
                .find("field 'inertia_com': not physically consistent"),
            std::string::npos);
  EXPECT_NE(message("bad.json", "{ mass: 1 ").find("bad.json: not valid JSON"), std::string::npos);
  EXPECT_NE(message("missing-dir/none.json", "").find("cannot open"), std::string::npos);
}

// Found by fuzz/fuzz_payload_json (fuzz/regressions/payload_json/number_out_of_range_json): a number
// beyond double's range makes nlohmann::json throw out_of_range (406), not parse_error; it escaped
// as an undocumented exception type instead of the runtime_error naming the file.
TEST(PayloadJson, NumberBeyondDoubleIsAnErrorNamingTheFile) {
  const std::string path = TestTmpPath("huge.json");
  WritePayloadSource(path, R"({"mass": 1e999, "com": [0, 0, 0], "inertia_com": [0.01, 0, 0, 0.01, 0, 0.01]})");
  try {
    LoadPayloadJson(path);
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": not valid JSON"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace heft
