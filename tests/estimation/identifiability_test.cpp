#include "heft/estimation/identifiability.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <stdexcept>
#include <string>

#include "heft/estimation/batch_least_squares.hpp"
#include "heft/estimation/recursive_least_squares.hpp"
#include "heft/io/csv_log.hpp"
#include "heft/io/result_json.hpp"
#include "heft/model/regressor.hpp"
#include "heft/model/rigid_payload.hpp"
#include "heft/sim/synthetic_log.hpp"
#include "heft/pipeline/estimation_session.hpp"
#include "heft/pipeline/log_estimation.hpp"
#include "support/test_payloads.hpp"
#include "support/test_tmp.hpp"

namespace heft {
namespace {

constexpr double kSigmaForce = 0.05, kSigmaTorque = 0.0025;  // N, N·m

Vec6 ChannelSigma() { return (Vec6() << kSigmaForce, kSigmaForce, kSigmaForce, kSigmaTorque, kSigmaTorque, kSigmaTorque).finished(); }

template <int N>
struct Fit {
  Eigen::VectorXd theta;
  Eigen::MatrixXd covariance;
  Eigen::MatrixXd information;
};

/// Batch least squares over (motion, wrench) pairs: θ, its covariance (a pseudo-inverse: zero
/// variance along unexcited directions) and the information Σ YᵀWY with the true weights.
template <int N, class Samples>
Fit<N> BatchFit(const Samples& samples) {
  BatchLeastSquaresOptions o;
  o.channel_sigma = ChannelSigma();
  BatchLeastSquares<N> batch(o);
  ParamMatrix<N> info = ParamMatrix<N>::Zero();
  const Vec6 w = ChannelSigma().cwiseAbs2().cwiseInverse();
  for (const auto& [motion, wrench] : samples) {
    RegressorMatrix<N> Y;
    Regressor<N>(motion, Y);
    EXPECT_EQ(batch.Update(Y, wrench), UpdateStatus::kOk);
    info.noalias() += Y.transpose() * w.asDiagonal() * Y;
  }
  const BatchSolution<N> s = batch.Solve();
  return {s.theta, s.covariance, info};
}

/// A rich motion (random smooth trajectory, test_payloads.hpp), noisy wrench.
std::vector<std::pair<SensorMotion, Vec6>> RichSamples(const RigidPayload& payload, std::size_t count,
                                                       const Vec6& bias = Vec6::Zero()) {
  std::vector<std::pair<SensorMotion, Vec6>> out;
  for (const auto& s : test::TrajectorySamples(payload, count, 1000.0, 17, kSigmaForce, kSigmaTorque, 23, bias)) {
    out.emplace_back(s.motion, s.wrench);
  }
  return out;
}

/// Rotation about the sensor's z only, z along the vertical (gravity fixed in S): ω = (0, 0, w(t)).
std::vector<std::pair<SensorMotion, Vec6>> RotationAboutZ(const RigidPayload& payload, std::size_t count) {
  std::mt19937_64 rng(31);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<std::pair<SensorMotion, Vec6>> out;
  for (std::size_t k = 0; k < count; ++k) {
    const double t = static_cast<double>(k) / 1000.0;
    const double a1 = 2 * M_PI * 0.3, a2 = 2 * M_PI * 0.7;
    SensorMotion m;
    m.specific_force_S = Vec3(0.0, 0.0, 9.81);
    m.w_WS_S = Vec3(0.0, 0.0, 1.5 * std::sin(a1 * t) + 0.8 * std::sin(a2 * t));
    m.alpha_WS_S = Vec3(0.0, 0.0, 1.5 * a1 * std::cos(a1 * t) + 0.8 * a2 * std::cos(a2 * t));
    Vec6 f = PayloadWrench(payload, m);
    for (int i = 0; i < 6; ++i) f[i] += ChannelSigma()[i] * g(rng);
    out.emplace_back(m, f);
  }
  return out;
}

/// A payload with the COM off every axis and a full inertia tensor.
RigidPayload OffsetPayload() {
  RigidPayload p;
  p.mass = 1.6;
  p.p_SoCm_S = Vec3(0.03, -0.02, 0.09);
  p.I_Cm_S << 0.012, 0.001, -0.0015, 0.001, 0.010, 0.0008, -0.0015, 0.0008, 0.007;
  return p;
}

const IdentifiedQuantity& FindIdentifiability(const IdentifiabilityReport& r, const std::string& name) {
  for (const IdentifiedQuantity& q : r.quantities) {
    if (q.name == name) return q;
  }
  throw std::runtime_error("no quantity " + name);
}

void PrintIdentifiability(const IdentifiabilityReport& r) {
  for (const IdentifiedQuantity& q : r.quantities) {
    std::printf("  %-4s %-7s std %.3g relative %.3g (tolerance %.3g) excited %d determined %d\n", q.name.c_str(),
                q.group.c_str(), q.std, q.relative, q.tolerance, q.excited, q.determined);
  }
  std::printf("  summary: %s\n", r.summary.c_str());
}

TEST(Identifiability, RotationAboutOneAxisLeavesTheRightElementsNotExcited) {
  // ω along the sensor's z, gravity along it too: the wrench does not depend on m·cz, Ixx, Ixy,
  // Iyy about So (worked out in the model: f = m·s + α×h + ω×(ω×h) and τ = h×s + I·α + ω×(I·ω)
  // involve only m, hx, hy, Ixz, Iyz, Izz). About the COM, I_Cm = I_So − m(|c|²1 − c·cᵀ): cz then
  // also leaves Ixz = Ixz_So + m·cx·cz and Iyz undetermined; mass, cx, cy and Izz are determined.
  const RigidPayload payload = OffsetPayload();
  const Fit<10> fit = BatchFit<10>(RotationAboutZ(payload, 20000));
  IdentifiabilityTolerances tol;
  tol.inertia_relative = 0.05;  // 20 s of this motion: Izz to a few tenths of a percent
  const IdentifiabilityReport r = AssessIdentifiability(fit.theta, fit.covariance, fit.information, tol);
  PrintIdentifiability(r);
  ASSERT_TRUE(r.available);
  EXPECT_FALSE(r.all_determined);
  const std::set<std::string> not_excited = {"cz", "Ixx", "Ixy", "Ixz", "Iyy", "Iyz"};
  for (const IdentifiedQuantity& q : r.quantities) {
    const bool expect_excited = not_excited.count(q.name) == 0;
    EXPECT_EQ(q.excited, expect_excited) << q.name;
    EXPECT_EQ(q.determined, expect_excited) << q.name;
  }
  // The batch covariance is a pseudo-inverse (zero along the unexcited directions); the report's
  // std of cz must not inherit that zero.
  EXPECT_GT(FindIdentifiability(r, "cz").std, 1.0);
  // The poorly excited directions span exactly m·cz, Ixx, Ixy, Iyy about So.
  std::set<std::string> named;
  for (const ExcitationDirection& d : r.poorly_excited) {
    for (const auto& [name, weight] : d.components) named.insert(name);
  }
  EXPECT_EQ(r.poorly_excited.size(), 4u);
  EXPECT_EQ(named, (std::set<std::string>{"mcz", "Ixx", "Ixy", "Iyy"}));
  EXPECT_NE(r.summary.find("cz, Ixx, Ixy, Ixz, Iyy, Iyz not yet excited"), std::string::npos) << r.summary;
  EXPECT_EQ(r.summary.rfind("mass known to", 0), 0u) << r.summary;
}

TEST(Identifiability, RichTrajectoryIsAllDeterminedAndTheStdIsHonest) {
  // 20 s at 1 kHz of a random smooth motion: every quantity within the default tolerances (0.1 % of
  // the mass, 0.1 mm, 1 % of |I_Cm|), no poorly excited direction; and the errors are within 4 std
  // (the std the flags are based on is the real uncertainty, not a number that merely happens to be small).
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 3; ++trial) {
    const RigidPayload payload = test::GripperClassPayload(rng);
    const Fit<10> fit = BatchFit<10>(RichSamples(payload, 20000));
    const IdentifiabilityReport r = AssessIdentifiability(fit.theta, fit.covariance, fit.information);
    PrintIdentifiability(r);
    ASSERT_TRUE(r.available);
    EXPECT_TRUE(r.all_determined);
    EXPECT_TRUE(r.poorly_excited.empty());
    EXPECT_NE(r.summary.find(": all determined"), std::string::npos) << r.summary;
    Vector10d truth;
    truth << payload.mass, payload.p_SoCm_S, ElementsFromInertia(payload.I_Cm_S);
    for (int i = 0; i < 10; ++i) {
      const IdentifiedQuantity& q = r.quantities[static_cast<std::size_t>(i)];
      EXPECT_LT(std::abs(q.value - truth[i]), 4.0 * q.std) << q.name;
    }
  }
}

TEST(Identifiability, TolerancesSwitchTheFlags) {
  std::mt19937_64 rng(6);
  const RigidPayload payload = test::GripperClassPayload(rng);
  const Fit<10> fit = BatchFit<10>(RichSamples(payload, 5000));
  const IdentifiabilityReport base = AssessIdentifiability(fit.theta, fit.covariance, fit.information);
  const double mass = FindIdentifiability(base, "mass").relative, ixy = FindIdentifiability(base, "Ixy").relative;
  double com_max = 0.0, inertia_max = 0.0;
  for (const IdentifiedQuantity& q : base.quantities) {
    if (q.group == "com") com_max = std::max(com_max, q.relative);
    if (q.group == "inertia") inertia_max = std::max(inertia_max, q.relative);
  }
  IdentifiabilityTolerances tight;
  tight.mass_relative = 0.5 * mass;
  tight.com = 0.999 * com_max;
  tight.inertia_relative = 0.999 * inertia_max;
  const IdentifiabilityReport a = AssessIdentifiability(fit.theta, fit.covariance, fit.information, tight);
  EXPECT_FALSE(FindIdentifiability(a, "mass").determined);
  EXPECT_TRUE(FindIdentifiability(a, "mass").excited);  // excited, just not yet precise enough
  EXPECT_FALSE(a.all_determined);
  int com_determined = 0, inertia_determined = 0;
  for (const IdentifiedQuantity& q : a.quantities) {
    com_determined += q.group == "com" && q.determined;
    inertia_determined += q.group == "inertia" && q.determined;
  }
  EXPECT_EQ(com_determined, 2);      // the worst coordinate alone misses
  EXPECT_EQ(inertia_determined, 5);  // the worst element alone misses
  EXPECT_NE(a.summary.find("not yet within tolerance"), std::string::npos) << a.summary;
  IdentifiabilityTolerances loose;
  loose.mass_relative = 2.0 * mass;
  loose.com = 1.001 * com_max;
  loose.inertia_relative = std::max(2.0 * ixy, 1.001 * inertia_max);
  const IdentifiabilityReport b = AssessIdentifiability(fit.theta, fit.covariance, fit.information, loose);
  PrintIdentifiability(b);
  EXPECT_TRUE(b.all_determined);
  // The COM in % of the payload's size, when it is known.
  loose.payload_size = 0.2;
  const IdentifiabilityReport c = AssessIdentifiability(fit.theta, fit.covariance, fit.information, loose);
  EXPECT_NEAR(c.com_relative_to_size, com_max / 0.2, 1e-15);
  EXPECT_NE(c.summary.find("% of its size"), std::string::npos) << c.summary;
}

TEST(Identifiability, DoesNotDependOnTheInformationScale) {
  // The information only gives directions and their relative strength; the covariance the scale.
  const RigidPayload payload = OffsetPayload();
  const Fit<10> fit = BatchFit<10>(RotationAboutZ(payload, 5000));
  const IdentifiabilityReport a = AssessIdentifiability(fit.theta, fit.covariance, fit.information);
  const IdentifiabilityReport b = AssessIdentifiability(fit.theta, fit.covariance, 1e6 * fit.information);
  ASSERT_EQ(a.quantities.size(), b.quantities.size());
  for (std::size_t i = 0; i < a.quantities.size(); ++i) {
    EXPECT_NEAR(a.quantities[i].std, b.quantities[i].std, 1e-6 * a.quantities[i].std) << a.quantities[i].name;
    EXPECT_EQ(a.quantities[i].determined, b.quantities[i].determined);
  }
  EXPECT_EQ(a.summary, b.summary);
}

TEST(Identifiability, OffsetsAreReportedWithTheSixteenParameterModel) {
  std::mt19937_64 rng(7);
  const RigidPayload payload = test::GripperClassPayload(rng);
  const Vec6 bias = (Vec6() << 0.8, -0.5, 0.3, 0.02, -0.01, 0.03).finished();
  const Fit<16> fit = BatchFit<16>(RichSamples(payload, 20000, bias));
  const IdentifiabilityReport r = AssessIdentifiability(fit.theta, fit.covariance, fit.information);
  PrintIdentifiability(r);
  ASSERT_TRUE(r.available);
  ASSERT_EQ(r.quantities.size(), 16u);
  for (int i = 0; i < 6; ++i) {
    const IdentifiedQuantity& q = r.quantities[static_cast<std::size_t>(10 + i)];
    EXPECT_EQ(q.group, "bias");
    EXPECT_LT(std::abs(q.value - bias[i]), 4.0 * q.std) << q.name;
    EXPECT_TRUE(q.determined) << q.name;
  }
  // A gentle rotation about z only cannot separate the force offsets from m·s and the torque offsets
  // from h×s with a fixed gravity: bfz and mass, btx/bty and mcy/mcx go together.
  std::vector<std::pair<SensorMotion, Vec6>> z = RotationAboutZ(payload, 5000);
  for (auto& [m, f] : z) f += bias;
  const Fit<16> weak = BatchFit<16>(z);
  const IdentifiabilityReport w = AssessIdentifiability(weak.theta, weak.covariance, weak.information);
  PrintIdentifiability(w);
  EXPECT_FALSE(FindIdentifiability(w, "mass").excited);
  EXPECT_FALSE(FindIdentifiability(w, "bfz").excited);
  EXPECT_NE(w.summary.find("mass"), std::string::npos);
}

TEST(Identifiability, UnavailableAndBadTolerancesAreExplained) {
  const Eigen::VectorXd theta = Eigen::VectorXd::Zero(10);
  const IdentifiabilityReport r =
      AssessIdentifiability(theta, Eigen::MatrixXd::Identity(10, 10), Eigen::MatrixXd::Identity(10, 10));
  EXPECT_FALSE(r.available);
  EXPECT_NE(r.summary.find("mass is not positive"), std::string::npos) << r.summary;
  Eigen::VectorXd t2 = Eigen::VectorXd::Zero(10);
  t2[kMass] = 1.0;
  EXPECT_FALSE(AssessIdentifiability(t2, Eigen::MatrixXd(), Eigen::MatrixXd::Identity(10, 10)).available);
  IdentifiabilityTolerances bad;
  bad.com = 0.0;
  try {
    (void)AssessIdentifiability(t2, Eigen::MatrixXd::Identity(10, 10), Eigen::MatrixXd::Identity(10, 10), bad);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("com"), std::string::npos) << e.what();
  }
}

/// A file of this test's own (tests/support/test_tmp.hpp).
using ::heft::test::TestTmpPath;

TEST(Identifiability, EveryMethodsResultAndItsJsonCarryIt) {
  // heft estimate's result (and so heft live's periodic lines, the same session Result) carry the
  // report, and the JSON writes it under `identifiability` with the sentence under `summary`.
  std::mt19937_64 rng(8);
  const RigidPayload payload = test::GripperClassPayload(rng);
  SyntheticLogOptions so;
  so.duration_s = 4.0;
  so.rate_hz = 1000.0;
  const std::string log = TestTmpPath("rich.csv");
  WriteSyntheticLog(log, payload, so);
  for (const EstimationMethod method :
       {EstimationMethod::kBatch, EstimationMethod::kRls, EstimationMethod::kRtls, EstimationMethod::kKf}) {
    for (const bool bias : {false, true}) {
      LogEstimationOptions o;
      o.method = method;
      o.bias = bias;
      const EstimationResult r = EstimateFromLog(log, o);
      ASSERT_TRUE(r.identifiability.available) << ToString(method) << " " << r.identifiability.summary;
      EXPECT_EQ(r.identifiability.quantities.size(), bias ? 16u : 10u);
      // The std behind the flags is the reported one (`std`), for the excited quantities.
      EXPECT_NEAR(r.identifiability.quantities[0].std, r.uncertainty.mass, 1e-9 * r.uncertainty.mass);
      EXPECT_NEAR(r.identifiability.quantities[3].std, r.uncertainty.com.z(), 1e-9 * r.uncertainty.com.z());
      const nlohmann::json j = nlohmann::json::parse(ResultToJson(r));
      ASSERT_TRUE(j.contains("identifiability"));
      EXPECT_EQ(j["identifiability"]["summary"].get<std::string>(), r.identifiability.summary);
      EXPECT_EQ(j["identifiability"]["quantities"].size(), bias ? 16u : 10u);
      EXPECT_EQ(j["identifiability"]["all_determined"].get<bool>(), r.identifiability.all_determined);
      std::printf("%s%s: %s\n", ToString(method), bias ? " --bias" : "", r.identifiability.summary.c_str());
    }
  }
}

TEST(Identifiability, SessionResultMidStreamSaysWhatIsNotYetDetermined) {
  // The periodic result of a live session after 0.5 s and after 4 s of the same stream: the early
  // one has fewer quantities determined, never more.
  std::mt19937_64 rng(9);
  const RigidPayload payload = test::GripperClassPayload(rng);
  SyntheticLogOptions so;
  so.duration_s = 4.0;
  so.rate_hz = 1000.0;
  const std::string log = TestTmpPath("stream.csv");
  WriteSyntheticLog(log, payload, so);
  LogReader reader(log);
  LogEstimationOptions o;
  o.method = EstimationMethod::kRls;
  EstimationSession session(o, StreamLayout::Of(reader), log);
  LogSample sample;
  int early = -1;
  std::string early_summary;
  while (reader.Next(sample)) {
    session.Push(sample);
    if (early < 0 && sample.t >= 0.5) {
      const EstimationResult r = session.Result({});
      early = 0;
      for (const IdentifiedQuantity& q : r.identifiability.quantities) early += q.determined;
      early_summary = r.identifiability.summary;
    }
  }
  const EstimationResult r = session.Result({});
  int late = 0;
  for (const IdentifiedQuantity& q : r.identifiability.quantities) late += q.determined;
  std::printf("after 0.5 s: %d determined: %s\nafter 4 s: %d determined: %s\n", early, early_summary.c_str(), late,
              r.identifiability.summary.c_str());
  EXPECT_GE(early, 0);
  EXPECT_LE(early, late);
  EXPECT_FALSE(r.identifiability.summary.empty());
}

}  // namespace
}  // namespace heft
