// heft on measured logs (tests/data, each with its licence and README): what can be checked without
// ground truth — the halves of a log against each other, the methods against each other, two
// independent recordings of one payload against each other, what the log cannot determine, and which
// diagnostics fire. docs/real_data.md reports the numbers.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "cli/cli_support.hpp"

namespace {

using nlohmann::json;

// The KUKA LBR Med 14 / ATI Gamma logs (Zenodo 11096791, CC BY 4.0): the sensor reports the
// payload's pull, so every run needs --wrench-sign -1 (README.md there).
std::string Kuka(const std::string& file) {
  return std::string(HEFT_REAL_DATA_DIR) + "/kuka_lbr_med_ati_gamma/" + file;
}

json Estimate(const std::string& log, const std::string& options, const std::string& tag) {
  const std::string out = Tmp("real_" + tag + ".json");
  std::filesystem::remove(out);
  const CliRun r = Heft("estimate " + log + " " + options + " -q -o " + out);
  EXPECT_EQ(r.code, 0) << tag << ": " << r.out;
  std::ifstream f(out);
  if (!f) {
    ADD_FAILURE() << tag << ": no result file: " << r.out;
    return json::object();
  }
  return json::parse(f);
}

// Writes the log's rows with lo <= t < hi (comments and header kept) to a temporary file.
std::string Slice(const std::string& log, double lo, double hi, const std::string& tag) {
  std::ifstream in(log);
  const std::string path = Tmp("real_" + tag + ".csv");
  std::ofstream out(path);
  std::string line;
  bool header = false;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || !header) {
      header = header || (!line.empty() && line[0] != '#');
      out << line << '\n';
      continue;
    }
    const double t = std::stod(line.substr(0, line.find(',')));
    if (t >= lo && t < hi) out << line << '\n';
  }
  return path;
}

// The static poses without their dwx dwy dwz columns (the first 16 fields, t .. wz), as a log
// would come from a logger that writes the gyro only.
std::string StaticWithoutDw(int poses, const std::string& tag) {
  std::ifstream in(Kuka("static_24_poses.csv"));
  const std::string path = Tmp("real_" + tag + ".csv");
  std::ofstream out(path);
  std::string line;
  int rows = -1;  // the header is row -1
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (rows++ >= poses) break;
    std::size_t cut = std::string::npos, from = 0;
    for (int field = 0; field < 16; ++field, from = cut + 1) {  // cut: the comma after field 16
      cut = line.find(',', from);
      if (cut == std::string::npos) break;
    }
    out << line.substr(0, cut) << '\n';
  }
  return path;
}

std::vector<std::string> Codes(const json& j) {
  std::vector<std::string> codes;
  for (const auto& d : j.value("diagnostics", json::array())) codes.push_back(d.value("code", ""));
  return codes;
}

bool Has(const json& j, const std::string& code) {
  for (const auto& c : Codes(j)) {
    if (c == code) return true;
  }
  return false;
}

std::string RemedyOf(const json& j, const std::string& code) {
  for (const auto& d : j.value("diagnostics", json::array())) {
    if (d.value("code", "") == code) return d.value("remedy", "") + " " + d.value("message", "");
  }
  return {};
}

// |a − b| within the two estimates' combined 95 % interval (z95 · sqrt(σa² + σb²)), for the mass
// and each COM component.
void ExpectAgree(const json& a, const json& b, const std::string& what, bool with_com = true) {
  const double z = a["std"].value("z95", 1.96);
  const double dm = std::abs(a["mass"].get<double>() - b["mass"].get<double>());
  const double sm = std::hypot(a["std"]["mass"].get<double>(), b["std"]["mass"].get<double>());
  EXPECT_LE(dm, z * sm) << what << ": mass " << a["mass"] << " vs " << b["mass"];
  if (!with_com) return;
  for (int k = 0; k < 3; ++k) {
    const double dc = std::abs(a["com"][k].get<double>() - b["com"][k].get<double>());
    const double sc = std::hypot(a["std"]["com"][k].get<double>(), b["std"]["com"][k].get<double>());
    EXPECT_LE(dc, z * sc) << what << ": com[" << k << "] " << a["com"][k] << " vs " << b["com"][k];
  }
}

// The identifiability entry of one quantity ("mass", "cx", "Ixx", "bfx" ...).
json Quantity(const json& j, const std::string& name) {
  for (const auto& q : j.at("identifiability").at("quantities")) {
    if (q.value("name", "") == name) return q;
  }
  ADD_FAILURE() << "no identifiability entry for " << name;
  return json::object();
}

const char* kStatic = "--wrench-sign -1 --bias --cutoff none";  // one row per pose: no filter across them
const char* kMoving = "--wrench-sign -1 --bias";

TEST(RealData, StaticPosesUseEveryRowAndFitTheWeight) {
  const json j = Estimate(Kuka("static_24_poses.csv"), kStatic, "static");
  EXPECT_EQ(j.value("samples_used", 0), 24);
  EXPECT_GT(j.value("mass", 0.0), 0.0);
  // The readings span 18 N (fz from 0.8 to 19.1 N); with offsets and the payload's weight the fit
  // leaves what the poses repeat to: a tenth of a newton, a few mN·m.
  for (int k = 0; k < 3; ++k) {
    EXPECT_LT(j["residual_rms"]["force"][k].get<double>(), 0.25) << k;
    EXPECT_LT(j["residual_rms"]["torque"][k].get<double>(), 0.01) << k;
  }
  // Static poses say nothing of the inertia.
  for (const char* q : {"Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz"}) EXPECT_FALSE(Quantity(j, q).value("determined", true)) << q;
  // None of these applies to a clean static calibration.
  for (const char* code : {"wrench_sign", "offset_missing", "stuck", "saturation", "time"}) {
    EXPECT_FALSE(Has(j, code)) << code << ": " << RemedyOf(j, code);
  }
}

TEST(RealData, StaticPosesHalvesAgree) {
  const json a = Estimate(Slice(Kuka("static_24_poses.csv"), 0, 12, "static_a"), kStatic, "static_a");
  const json b = Estimate(Slice(Kuka("static_24_poses.csv"), 12, 24, "static_b"), kStatic, "static_b");
  ExpectAgree(a, b, "poses 0-11 vs 12-23");
}

TEST(RealData, TheTurnsMassAgreesWithTheStaticPoses) {
  // Two recordings of one payload on one day, independent but for the sensor: 24 static poses,
  // and a half turn with the accelerometer. (Their COMs: docs/real_data.md.)
  const json poses = Estimate(Kuka("static_24_poses.csv"), kStatic, "static_ref");
  const json turn = Estimate(Kuka("baseline_imu.csv"), kMoving, "turn_batch");
  ExpectAgree(poses, turn, "static poses vs the turn", /*with_com=*/false);
}

TEST(RealData, MethodsAgreeOnTheTurn) {
  const json batch = Estimate(Kuka("baseline_imu.csv"), kMoving + std::string(" --method batch"), "m_batch");
  const json rls = Estimate(Kuka("baseline_imu.csv"), kMoving + std::string(" --method rls"), "m_rls");
  const json kf = Estimate(Kuka("baseline_imu.csv"), kMoving + std::string(" --method kf"), "m_kf");
  ExpectAgree(batch, rls, "batch vs rls");
  ExpectAgree(batch, kf, "batch vs kf");
  ExpectAgree(rls, kf, "rls vs kf");
}

TEST(RealData, RepeatedRunsAgree) {
  // The same half turn twice: undisturbed, and with hammer taps on the robot's body.
  const json calm = Estimate(Kuka("baseline_imu.csv"), kMoving, "run1");
  const json taps = Estimate(Kuka("vibrations_imu.csv"), kMoving, "run2");
  ExpectAgree(calm, taps, "run 1 vs run 2");
}

// The rms of each force column of a `heft compensate` output.
std::vector<double> ForceRms(const std::string& csv) {
  std::ifstream in(csv);
  std::string line;
  std::vector<std::string> names;
  std::vector<double> sum(3, 0.0);
  std::vector<int> col(3, -1);
  long rows = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> fields;
    std::stringstream ss(line);
    for (std::string f; std::getline(ss, f, ',');) fields.push_back(f);
    if (names.empty()) {
      names = fields;
      for (int k = 0; k < 3; ++k) {
        for (std::size_t i = 0; i < names.size(); ++i) {
          if (names[i] == std::string("f") + "xyz"[k]) col[k] = static_cast<int>(i);
        }
      }
      continue;
    }
    for (int k = 0; k < 3; ++k) sum[k] += std::pow(std::stod(fields.at(col[k])), 2);
    ++rows;
  }
  for (double& v : sum) v = rows > 0 ? std::sqrt(v / rows) : -1.0;
  return sum;
}

TEST(RealData, CompensatingAnotherRunLeavesTheContact) {
  // The payload and offsets from run 1, removed from run 2 (the same turn with taps on the robot)
  // and from run 3 (taps and a hand on the tool). The payload's weight swings fx by 18 N over the
  // turn; what remains of run 2 is a few tenths of a newton, while the hand stands out.
  const std::string payload = Tmp("real_payload.json");
  ASSERT_EQ(Heft("estimate " + Kuka("baseline_imu.csv") + " " + kMoving + " -q -o " + payload).code, 0);
  std::vector<double> rms[2];
  const char* runs[2] = {"vibrations_imu.csv", "contact_imu.csv"};
  for (int r = 0; r < 2; ++r) {
    const std::string out = Tmp(std::string("real_contact_") + runs[r]);
    const CliRun c = Heft("compensate " + Kuka(runs[r]) + " --payload " + payload + " --bias -q -o " + out);
    ASSERT_EQ(c.code, 0) << c.out;
    rms[r] = ForceRms(out);
  }
  for (int k = 0; k < 3; ++k) EXPECT_LT(rms[0][k], 0.3) << "run 2, f" << "xyz"[k];
  EXPECT_GT(rms[1][0], 10 * rms[0][0]) << "run 3 fx " << rms[1][0] << " vs run 2 " << rms[0][0];
}

TEST(RealData, OnePoseHeldDoesNotDetermineTheMass) {
  // One orientation: the payload's weight and the force offset are one direction of the data.
  const json j = Estimate(Kuka("at_rest.csv"), kMoving, "at_rest");
  const json q = Quantity(j, "mass");
  EXPECT_FALSE(q.value("excited", true));
  EXPECT_FALSE(q.value("determined", true));
  // A real sensor at rest: its readings change (1σ 0.02–0.08 N), nothing is stuck or saturated.
  EXPECT_FALSE(Has(j, "stuck")) << RemedyOf(j, "stuck");
  EXPECT_FALSE(Has(j, "saturation")) << RemedyOf(j, "saturation");
}

// What heft must say (the diagnostics); the DISABLED_ ones it does not say yet.

TEST(RealData, AWrongWrenchSignIsNamed) {
  const std::pair<const char*, const char*> runs[] = {{"static_24_poses.csv", "--bias --cutoff none"},
                                                      {"baseline_imu.csv", "--bias"}};
  for (const auto& [log, options] : runs) {
    const json j = Estimate(Kuka(log), options, std::string("sign_") + log);
    EXPECT_TRUE(Has(j, "wrench_sign")) << log;
    EXPECT_NE(RemedyOf(j, "wrench_sign").find("--wrench-sign"), std::string::npos) << log;
  }
}

// Static poses (the static-pose path): without --bias the offset fit of the same poses removes the
// residual (24 poses: fx 9.08 N -> 0.13 N rms; one pose: fz 10.2 N -> 0.075 N against its scatter).
TEST(RealData, MissingOffsetsAreNamed) {
  const json j = Estimate(Kuka("static_24_poses.csv"), "--wrench-sign -1 --cutoff none", "nobias");
  EXPECT_TRUE(Has(j, "offset_missing"));
  EXPECT_NE(RemedyOf(j, "offset_missing").find("--bias"), std::string::npos);
  EXPECT_FALSE(Has(j, "model_misfit"));
  EXPECT_FALSE(Has(j, "wrench_sign"));
}

TEST(RealData, OnePoseWithoutOffsetsIsNamed) {
  // Without --bias one pose gives 1.85 kg (the 24 poses: 0.93 kg) and leaves 1.0 N in fy and
  // 10.2 N in fz that constant offsets would remove.
  const json j = Estimate(Kuka("at_rest.csv"), "--wrench-sign -1", "at_rest_nobias");
  EXPECT_TRUE(Has(j, "offset_missing"));
  EXPECT_NE(RemedyOf(j, "offset_missing").find("--bias"), std::string::npos);
  EXPECT_FALSE(Has(j, "model_misfit"));
}

TEST(RealData, StaticPosesWithoutDerivativesAreUsedAsPoses) {
  // The same poses as a logger without dw* writes them: every row is still an independent pose
  // (no low-pass across them), also when there are only seven.
  const json dw = Estimate(Kuka("static_24_poses.csv"), kStatic, "static_dw");
  const json all = Estimate(StaticWithoutDw(24, "static_nodw"), "--wrench-sign -1 --bias", "static_nodw");
  EXPECT_EQ(all.value("samples_used", 0), 24);
  ExpectAgree(dw, all, "with and without dw*");
  const json seven = Estimate(StaticWithoutDw(7, "static_nodw7"), "--wrench-sign -1 --bias", "static_nodw7");
  EXPECT_EQ(seven.value("samples_used", 0), 7);
}

TEST(RealData, AHandOnTheToolIsLoud) {
  const json j = Estimate(Kuka("contact_imu.csv"), kMoving, "contact");
  EXPECT_TRUE(Has(j, "model_misfit"));
}

// No false alarm on the real logs estimated right (sign and offsets): the static poses, the pose
// held, the turn and the turn with taps on the robot raise none of the codes below. Not in the list:
// not_excited (one pose does not bound the mass, the turn not the inertia: true) and offset_drift,
// which fires on the turns (their residual trends over the single sweep; docs/real_data.md).
TEST(RealData, CleanLogsRaiseNoFalseAlarm) {
  const std::pair<const char*, const char*> runs[] = {{"static_24_poses.csv", kStatic},
                                                      {"at_rest.csv", kMoving},
                                                      {"baseline_imu.csv", kMoving},
                                                      {"vibrations_imu.csv", kMoving}};
  for (const auto& [log, options] : runs) {
    const json j = Estimate(Kuka(log), options, std::string("clean_") + log);
    for (const char* code : {"wrench_sign", "offset_missing", "model_misfit", "stuck", "saturation", "time",
                             "projection_large"}) {
      EXPECT_FALSE(Has(j, code)) << log << ": " << code << ": " << RemedyOf(j, code);
    }
  }
}

// The turn's halves give 0.938 and 0.925 kg (its first and second 1080 samples), far beyond the
// model covariance's 0.0014 kg: the accelerometer's unknown lever arm. heft says so and widens the
// mass std by the halves' spread (to about 0.007 kg); the 24 static poses' 0.932 kg is inside.
TEST(RealData, TheTurnsHalvesDisagreeAndSaySo) {
  for (const char* log : {"baseline_imu.csv", "baseline.csv"}) {
    const json j = Estimate(Kuka(log), kMoving, std::string("halves_") + log);
    EXPECT_TRUE(Has(j, "halves_disagree")) << log;
    EXPECT_GT(j["std"]["mass"].get<double>(), 0.004) << log;
  }
}

TEST(RealData, DISABLED_MissingAccelerationIsAMisfit) {
  // baseline.csv has gravity but not the sensor origin's acceleration: fx's residual is 0.4 N
  // against a noise of 0.035 N at rest. Main's model_misfit does not fire on it (the turning
  // wrench's own high-frequency content is large).
  const json j = Estimate(Kuka("baseline.csv"), kMoving, "no_accel");
  EXPECT_TRUE(Has(j, "model_misfit"));
  EXPECT_NE(RemedyOf(j, "model_misfit").find("fx"), std::string::npos);
}

// Disabled: the halves' masses (0.9402 ± 0.0024, 0.9239 ± 0.0030 kg) are 4.3 combined std apart.
// Each half's 1066 samples make fewer than the block sandwich's 50 blocks (model covariance); the
// sandwich with its Newey–West terms forced onto their 24 blocks still leaves 3.5 std: the model
// (the accelerometer's unknown lever arm), not the std, is what is missing (docs/real_data.md).
TEST(RealData, DISABLED_HalvesOfTheTurnAgree) {
  const json a = Estimate(Slice(Kuka("baseline_imu.csv"), 0, 3.13, "turn_a"), kMoving, "turn_a");
  const json b = Estimate(Slice(Kuka("baseline_imu.csv"), 3.13, 1e9, "turn_b"), kMoving, "turn_b");
  ExpectAgree(a, b, "first vs second half of the turn");
}

}  // namespace
