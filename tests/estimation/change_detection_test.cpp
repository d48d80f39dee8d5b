// Change detection: a grasp, a release and a 2 cm shift of the object are
// detected within 0.3 s in simulation, with no false alarm in 10 minutes of one payload.
//
// The runs: heft's simulator moves a UR5e along a sum-of-sines trajectory under computed-torque
// control at 1 kHz; the payload changes at given times (a fresh ArmSimulator carrying the new
// payload continues from the arm's state, the controller is never told); the F/T sensor model adds
// Nadeau et al.'s noise. The detector gets the exact sensor motion (what a joint-space log with
// logged q, q̇, q̈ gives) and the noisy wrench. The threshold's false-alarm bound is checked on its
// own by Monte Carlo on synthetic data with known Gaussian noise.
#include "heft/estimation/change_detection.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "estimation/small_products.hpp"
#include "heft/inertia/inertial_parameters.hpp"
#include "heft/io/csv_log.hpp"
#include "heft/pipeline/joint_conditioner.hpp"
#include "heft/model/regressor.hpp"
#include "heft/robot/robot_loader.hpp"
#include "heft/sim/arm_simulator.hpp"
#include "heft/sim/ft_sensor.hpp"
#include "heft/sim/payload_source.hpp"
#include "heft/sim/simulation.hpp"
#include "support/joint_log.hpp"
#include "support/test_payloads.hpp"
#include "support/test_tmp.hpp"

namespace heft {
namespace {

/// From `t_start` on, the arm carries `payload`.
struct Segment {
  double t_start;
  RigidPayload payload;
};

/// Simulates a UR5e carrying the segments' payloads in turn along a sum-of-sines trajectory (seed
/// `seed`) for `duration` s at 1 kHz, and calls on_sample(t, motion, reading) for every F/T reading.
template <class OnSample>
void SimulateSegments(const std::vector<Segment>& segments, double duration, const FtSensorSpec& sensor_spec,
                      std::uint64_t seed, OnSample&& on_sample) {
  const RobotModel robot = RobotPreset("ur5e");
  const test::SinesTrajectory trajectory(6, seed, duration);
  const JointReference reference = [&trajectory](double t, JointVector& q, JointVector& dq, JointVector& ddq) {
    trajectory.Evaluate(t, q, dq, ddq);
  };
  const double rate = 1000.0;
  const ComputedTorqueGains gains = ComputedTorqueGains::CriticallyDamped(6, 20.0);
  const RobotModel controller = WithPayload(robot, segments.front().payload);  // never told of a change
  FtSensorModel sensor(sensor_spec, seed + 1000);
  auto sim = std::make_unique<ArmSimulator>(robot, segments.front().payload, controller, gains, rate);
  sim->Start(reference);
  std::size_t segment = 0;
  const auto steps = static_cast<std::size_t>(std::llround(duration * rate));
  Vec6 reading;
  for (std::size_t k = 0; k <= steps; ++k) {
    if (segment + 1 < segments.size() && sim->state().t >= segments[segment + 1].t_start - 1e-9) {
      ++segment;
      auto next = std::make_unique<ArmSimulator>(robot, segments[segment].payload, controller, gains, rate);
      next->Start(reference, sim->state().t, sim->state().q, sim->state().dq);
      sim = std::move(next);
    }
    const ArmState& s = sim->state();
    if (sensor.Sample(s.t, s.F_S, reading)) on_sample(s.t, s.sensor, reading);
    if (k < steps) {
      ASSERT_TRUE(sim->Step()) << "dynamics failed at t = " << s.t;
    }
  }
}

RigidPayload Tool(const std::string& name, const Vec3& grasp) {
  Pose X_SG = Pose::Identity();
  X_SG.translation() = grasp;
  return MountedPayload(FindWorkshopTool(name), X_SG);
}

const Vec3 kGrasp{0.0, 0.0, 0.15};  // a gripper's fingertips, 15 cm out along the sensor's z

struct Truth {
  double t;  // the change's time (s)
  PayloadChange kind;
};

/// Runs the detector over a simulated scenario; returns the detector and, for each segment, the
/// estimate just before the next segment starts (or at the end).
struct ScenarioResult {
  ChangeDetector<kNumInertialParams> detector;
  std::vector<Vector10d> theta_at_segment_end;
  std::size_t rejected = 0;
};

/// How the detector sees the sensor's motion.
enum class MotionChangeDetection {
  kExact,  ///< as a joint-space log with logged q, q̇, q̈ gives it
  kNoisy,  ///< as a sensor-frame log gives it: the preset's accelerometer and α noise added
};

/// The motion a sensor-frame log would carry: `motion` with the preset's white noise on the
/// specific force and the angular acceleration (heft simulate --frame sensor does the same).
class MotionNoise {
 public:
  MotionNoise(const FtSensorSpec& spec, std::uint64_t seed) : spec_(spec), rng_(seed) {}
  SensorMotion operator()(const SensorMotion& motion) {
    SensorMotion m = motion;
    for (int i = 0; i < 3; ++i) m.specific_force_S[i] += spec_.sigma_accel * normal_(rng_);
    for (int i = 0; i < 3; ++i) m.alpha_WS_S[i] += spec_.sigma_angular_accel * normal_(rng_);
    return m;
  }

 private:
  FtSensorSpec spec_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

ScenarioResult RunScenario(const std::vector<Segment>& segments, double duration, const std::string& sensor,
                           std::uint64_t seed, const ChangeDetectorOptions& options = {},
                           MotionChangeDetection seen = MotionChangeDetection::kExact) {
  ScenarioResult out{ChangeDetector<kNumInertialParams>(options), {}, 0};
  std::size_t next = 1;
  Regressor10 Y;
  MotionNoise noise(FtSensorPreset(sensor), seed + 2000);
  SimulateSegments(segments, duration, FtSensorPreset(sensor), seed,
                   [&](double t, const SensorMotion& motion, const Vec6& reading) {
                     if (next < segments.size() && t >= segments[next].t_start - 1e-9) {
                       out.theta_at_segment_end.push_back(out.detector.theta());
                       ++next;
                     }
                     RigidRegressor(seen == MotionChangeDetection::kNoisy ? noise(motion) : motion, Y);
                     if (out.detector.Update(t, Y, reading).status != UpdateStatus::kOk) ++out.rejected;
                   });
  out.theta_at_segment_end.push_back(out.detector.theta());
  return out;
}

/// The grasp / shift / shift / release scenario of the hammer (0.69 kg).
std::vector<Segment> HammerScenario() {
  return {{0.0, RigidPayload{}},
          {4.0, Tool("Hammer", kGrasp)},
          {9.0, Tool("Hammer", kGrasp + Vec3(0.02, 0.0, 0.0))},    // slipped 2 cm sideways
          {14.0, Tool("Hammer", kGrasp + Vec3(0.02, 0.0, 0.02))},  // pulled 2 cm out of the fingers
          {19.0, RigidPayload{}}};
}
const std::vector<Truth> kHammerTruth = {{4.0, PayloadChange::kGrasp},
                                         {9.0, PayloadChange::kShift},
                                         {14.0, PayloadChange::kShift},
                                         {19.0, PayloadChange::kRelease}};

void ExpectDetected(const ChangeDetector<kNumInertialParams>& detector, const std::vector<Truth>& truth,
                    double max_delay_s, const std::string& label) {
  ASSERT_EQ(detector.changes_detected(), truth.size()) << label;
  ASSERT_EQ(detector.events().size(), truth.size()) << label;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const ChangeEvent<kNumInertialParams>& e = detector.events()[i];
    const double delay = e.t_alarm - truth[i].t;
    std::printf("  %s change %zu (%s at %.3f s): estimated t %.4f s, alarm after %.1f ms, classified %s after "
                "%.0f ms, mass %.4f -> %.4f kg, %zu samples replayed\n",
                label.c_str(), i, std::string(ToString(truth[i].kind)).c_str(), truth[i].t, e.t, delay * 1e3,
                std::string(ToString(e.kind)).c_str(), (e.t_classified - truth[i].t) * 1e3, e.mass_before,
                e.mass_after, e.samples_replayed);
    EXPECT_GE(delay, -1e-9) << label << " change " << i;
    EXPECT_LT(delay, max_delay_s) << label << " change " << i;
    EXPECT_LE(e.t, e.t_alarm);
    EXPECT_LT(std::abs(e.t - truth[i].t), 0.02) << label << " change " << i << ": estimated change time";
    EXPECT_EQ(e.kind, truth[i].kind) << label << " change " << i;
  }
}

void ExpectEstimateMatches(const Vector10d& theta, const RigidPayload& truth, const std::string& label) {
  const InertialParameters estimate(theta);
  if (truth.mass == 0.0) {
    EXPECT_LT(std::abs(estimate.mass()), 0.002) << label;  // 2 g
    return;
  }
  const double mass_error = std::abs(estimate.mass() - truth.mass) / truth.mass;
  const double com_error_mm = (estimate.com() - truth.p_SoCm_S).norm() * 1e3;
  std::printf("  %s: mass %.3f %%, COM %.3f mm\n", label.c_str(), 100 * mass_error, com_error_mm);
  EXPECT_LT(mass_error, 0.005) << label;   // the foundation's bounds: 0.5 %, 1 mm
  EXPECT_LT(com_error_mm, 1.0) << label;
}

TEST(ChangeDetection, ThresholdFromTheFalseAlarmRateHoldsByMonteCarlo) {
  // Lorden's bound: with the CUSUM of log-likelihood ratios, the mean number of samples to a false
  // alarm is at least e^h. Here h = ln(1 s · 1 kHz): at least 1000 samples between false alarms on
  // average. Synthetic data: random motions, a fixed payload, Gaussian wrench noise of known σ,
  // so z is exactly χ²(6) up to the learned noise and the estimate's uncertainty.
  std::mt19937_64 rng(5);
  const RigidPayload payload = test::GripperClassPayload(rng);
  const Vector10d phi = test::ParametersOf(payload).vector();
  Vec6 sigma;
  sigma << 0.05, 0.05, 0.05, 0.0025, 0.0025, 0.0025;
  // Motions drawn independently per sample have no bandwidth, so this runs the detector with the
  // noise learned from the residuals and its estimate unfiltered (the defaults need a motion
  // sampled fast against its bandwidth; the next test checks them).
  ChangeDetectorOptions o;
  o.false_alarm_interval_s = 1.0;
  o.calibration_s = 10.0;  // the noise to ~1.4 %: the bound is about the test, not the learning
  o.recalibrate_after_change = false;
  o.noise_model = ResidualNoiseModel::kFromResiduals;
  o.estimate_cutoff_hz = 0.0;
  ChangeDetector<kNumInertialParams> detector(o);
  EXPECT_NEAR(detector.threshold(), std::log(1000.0), 1e-12);
  std::normal_distribution<double> normal(0.0, 1.0);
  Regressor10 Y;
  std::size_t monitored = 0;
  const std::size_t total = 1500000;
  for (std::size_t k = 0; k < total; ++k) {
    RigidRegressor(test::RandomMotion(rng), Y);
    Vec6 F = Y * phi;
    for (int c = 0; c < 6; ++c) F[c] += sigma[c] * normal(rng);
    if (detector.phase() == DetectorPhase::kMonitoring) ++monitored;
    ASSERT_EQ(detector.Update(1e-3 * static_cast<double>(k), Y, F).status, UpdateStatus::kOk);
  }
  const double alarms = static_cast<double>(detector.changes_detected());
  const double arl = static_cast<double>(monitored) / std::max(alarms, 1.0);
  std::printf("  %zu monitored samples, %.0f false alarms: mean run length %.0f samples (bound e^h = 1000)\n",
              monitored, alarms, arl);
  ASSERT_GT(alarms, 30.0);  // enough for the estimate to mean something (std ≲ 18 %)
  EXPECT_GE(arl, 1000.0);
  // … and not absurdly conservative: the bound is within an order of magnitude of the truth.
  EXPECT_LT(arl, 10000.0);
  // The learned noise is the simulated one.
  for (int c = 0; c < 6; ++c) {
    EXPECT_NEAR(std::sqrt(detector.noise_covariance()(c, c)) / sigma[c], 1.0, 0.05) << "channel " << c;
  }
}

/// A smooth synthetic motion of the sensor: each component of s, ω and α a sum of two sines of
/// 0.1–1.5 Hz with random phases, of an arm's magnitudes (s about g plus 6 m/s², ω 1 rad/s, α
/// 3 rad/s²). Not one rigid body's motion (α is not ω̇), which the regressor does not need.
class SmoothSyntheticMotion {
 public:
  explicit SmoothSyntheticMotion(std::mt19937_64& rng) {
    std::uniform_real_distribution<double> frequency(0.1, 1.5), phase(0.0, 2.0 * std::numbers::pi);
    for (int c = 0; c < 9; ++c) {
      for (int j = 0; j < 2; ++j) {
        omega_[c][j] = 2.0 * std::numbers::pi * frequency(rng);
        phase_[c][j] = phase(rng);
      }
    }
  }
  SensorMotion operator()(double t) const {
    const double amplitude[3] = {6.0, 1.0, 3.0};
    double v[9];
    for (int c = 0; c < 9; ++c) {
      v[c] = 0.5 * amplitude[c / 3] * (std::sin(omega_[c][0] * t + phase_[c][0]) + std::sin(omega_[c][1] * t + phase_[c][1]));
    }
    SensorMotion m;
    m.specific_force_S = Vec3(v[0], v[1], v[2] + 9.81);
    m.w_WS_S = Vec3(v[3], v[4], v[5]);
    m.alpha_WS_S = Vec3(v[6], v[7], v[8]);
    return m;
  }

 private:
  double omega_[9][2];
  double phase_[9][2];
};

TEST(ChangeDetection, WrenchMotionJacobianAndRegressorMotionAgreeWithTheRegressor) {
  // Y·θ is linear in s and α at fixed ω: Y(s + δs, ω, α + δα)·θ − Y(s, ω, α)·θ = G(θ)·[δs; δα]
  // exactly, and the regressor carries s and α recoverably.
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const SensorMotion m = test::RandomMotion(rng);
    Vec6 delta;
    for (int i = 0; i < 6; ++i) delta[i] = normal(rng);
    SensorMotion moved = m;
    moved.specific_force_S += delta.head<3>();
    moved.alpha_WS_S += delta.tail<3>();
    const Vector10d theta = test::ParametersOf(test::GripperClassPayload(rng)).vector();
    const Vec6 change = RigidRegressor(moved) * theta - RigidRegressor(m) * theta;
    const Vec6 predicted = WrenchMotionJacobian<kNumInertialParams>(theta) * delta;
    EXPECT_LT((change - predicted).norm(), 1e-12 * (1.0 + change.norm())) << "trial " << trial;
    Vector16d theta16;
    theta16 << theta, normal(rng), normal(rng), normal(rng), normal(rng), normal(rng), normal(rng);
    const Vec6 change16 = BiasedRegressor(moved) * theta16 - BiasedRegressor(m) * theta16;
    EXPECT_LT((change16 - WrenchMotionJacobian<kNumBiasedParams>(theta16) * delta).norm(), 1e-12 * (1.0 + change16.norm()));
    Vec6 carried;
    carried << m.specific_force_S, m.alpha_WS_S;
    EXPECT_LT((RegressorMotion<kNumInertialParams>(RigidRegressor(m)) - carried).norm(), 1e-12 * carried.norm());
    EXPECT_LT((RegressorMotion<kNumBiasedParams>(BiasedRegressor(m)) - carried).norm(), 1e-12 * carried.norm());
  }
}

TEST(ChangeDetection, ThresholdHoldsByMonteCarloWithANoisyRegressorAndTheDefaults) {
  // The defaults: the residual's covariance modelled from the second differences of wrench, s and
  // α, and the detector's estimate behind its low-pass. A smooth motion whose logged s and α carry
  // white noise (nadeau-low's 0.025 m/s² and 0.25 rad/s², as a sensor-frame log), a fixed payload,
  // nadeau-low's wrench noise. Lorden's bound with h = ln(1 s · 1 kHz): at least 1000 samples between
  // false alarms on average. (This stationary motion does not show what the defaults remove: the
  // former detector's false alarms came as the estimate converged along a changing excitation; the
  // ten-minute arm simulation below shows them.)
  std::mt19937_64 rng(6);
  const SmoothSyntheticMotion motion(rng);
  const RigidPayload payload = test::GripperClassPayload(rng);
  const Vector10d phi = test::ParametersOf(payload).vector();
  const FtSensorSpec spec = FtSensorPreset("nadeau-low");
  ChangeDetectorOptions o;
  o.false_alarm_interval_s = 1.0;
  o.calibration_s = 10.0;  // as above: the bound is about the test, not the learning
  o.recalibrate_after_change = false;
  ChangeDetector<kNumInertialParams> detector(o);
  std::normal_distribution<double> normal(0.0, 1.0);
  MotionNoise motion_noise(spec, 7);
  Regressor10 Y;
  std::size_t monitored = 0;
  const std::size_t total = 1000000;
  for (std::size_t k = 0; k < total; ++k) {
    const double t = 1e-3 * static_cast<double>(k);
    const SensorMotion truth = motion(t);
    Vec6 F = RigidRegressor(truth) * phi;
    for (int c = 0; c < 6; ++c) F[c] += spec.noise_sigma[c] * normal(rng);
    RigidRegressor(motion_noise(truth), Y);
    if (detector.phase() == DetectorPhase::kMonitoring) ++monitored;
    ASSERT_EQ(detector.Update(t, Y, F).status, UpdateStatus::kOk);
  }
  const double alarms = static_cast<double>(detector.changes_detected());
  const double arl = static_cast<double>(monitored) / std::max(alarms, 1.0);
  std::printf("  defaults: %zu monitored samples, %.0f false alarms: mean run length %.0f samples (bound e^h = 1000)\n",
              monitored, alarms, arl);
  ASSERT_GT(alarms, 30.0);
  EXPECT_GE(arl, 1000.0);
  EXPECT_LT(arl, 10000.0);
  // The measured noise of wrench, s and α is the simulated one.
  const auto& U = detector.signal_noise_covariance();
  for (int c = 0; c < 12; ++c) {
    const double sigma = c < 6 ? spec.noise_sigma[c] : (c < 9 ? spec.sigma_accel : spec.sigma_angular_accel);
    EXPECT_NEAR(std::sqrt(U(c, c)) / sigma, 1.0, 0.05) << "signal " << c;
  }
}

TEST(ChangeDetection, GraspShiftsAndReleaseDetectedWithin300msAtNadeauLow) {
  const std::vector<Segment> segments = HammerScenario();
  const ScenarioResult r = RunScenario(segments, 23.0, "nadeau-low", 21);
  EXPECT_EQ(r.rejected, 0u);
  std::printf("  threshold h = %.2f\n", r.detector.threshold());
  ExpectDetected(r.detector, kHammerTruth, 0.3, "nadeau-low");
  ASSERT_EQ(r.theta_at_segment_end.size(), segments.size());
  for (std::size_t i = 0; i < segments.size(); ++i) {
    ExpectEstimateMatches(r.theta_at_segment_end[i], segments[i].payload, "segment " + std::to_string(i));
  }
}

TEST(ChangeDetection, GraspShiftsAndReleaseAtNadeauHigh) {
  // Four times the noise (0.2 N, 0.01 N·m): the hammer's changes are still far above it.
  const std::vector<Segment> segments = HammerScenario();
  const ScenarioResult r = RunScenario(segments, 23.0, "nadeau-high", 22);
  ExpectDetected(r.detector, kHammerTruth, 0.3, "nadeau-high");
}

TEST(ChangeDetection, NoFalseAlarmInTenMinutesOfOnePayload) {
  const RigidPayload hammer = Tool("Hammer", kGrasp);
  const ScenarioResult r = RunScenario({{0.0, hammer}}, 600.0, "nadeau-low", 23);
  EXPECT_EQ(r.rejected, 0u);
  EXPECT_EQ(r.detector.samples_used(), 600001u);
  std::printf("  600 s: %zu alarms; largest CUSUM statistic %.2f of threshold %.2f\n", r.detector.changes_detected(),
              r.detector.max_statistic(), r.detector.threshold());
  EXPECT_EQ(r.detector.changes_detected(), 0u);
  EXPECT_EQ(r.detector.phase(), DetectorPhase::kMonitoring);
  ExpectEstimateMatches(r.theta_at_segment_end.back(), hammer, "after 600 s");
}

// The same scenarios as a sensor-frame log gives them: the regressor built from the motion with
// the preset's accelerometer and α noise. Unfiltered and with the noise learned from the residuals
// the detector false-alarmed here (its own estimate's errors-in-variables bias, and the residual's
// variance growing as the estimate's inertia converges); the last test shows that on the same data.
TEST(ChangeDetection, GraspShiftsAndReleaseWithNoisyMotionAtNadeauLow) {
  const std::vector<Segment> segments = HammerScenario();
  const ScenarioResult r = RunScenario(segments, 23.0, "nadeau-low", 24, {}, MotionChangeDetection::kNoisy);
  EXPECT_EQ(r.rejected, 0u);
  ExpectDetected(r.detector, kHammerTruth, 0.3, "nadeau-low, noisy motion");
  ASSERT_EQ(r.theta_at_segment_end.size(), segments.size());
  for (std::size_t i = 0; i < segments.size(); ++i) {
    ExpectEstimateMatches(r.theta_at_segment_end[i], segments[i].payload, "segment " + std::to_string(i));
  }
}

TEST(ChangeDetection, GraspShiftsAndReleaseWithNoisyMotionAtNadeauHigh) {
  const ScenarioResult r = RunScenario(HammerScenario(), 23.0, "nadeau-high", 25, {}, MotionChangeDetection::kNoisy);
  ExpectDetected(r.detector, kHammerTruth, 0.3, "nadeau-high, noisy motion");
}

TEST(ChangeDetection, NoFalseAlarmInTenMinutesOfOnePayloadWithNoisyMotionAtNadeauHigh) {
  const RigidPayload hammer = Tool("Hammer", kGrasp);
  ChangeDetectorOptions former;
  former.noise_model = ResidualNoiseModel::kFromResiduals;
  former.estimate_cutoff_hz = 0.0;
  ChangeDetector<kNumInertialParams> detector, before(former);
  MotionNoise noise(FtSensorPreset("nadeau-high"), 2026);
  Regressor10 Y;
  SimulateSegments({{0.0, hammer}}, 600.0, FtSensorPreset("nadeau-high"), 26,
                   [&](double t, const SensorMotion& motion, const Vec6& reading) {
                     RigidRegressor(noise(motion), Y);
                     ASSERT_EQ(detector.Update(t, Y, reading).status, UpdateStatus::kOk);
                     ASSERT_EQ(before.Update(t, Y, reading).status, UpdateStatus::kOk);
                   });
  std::printf("  600 s: %zu alarms; largest CUSUM statistic %.2f of threshold %.2f; noise from residuals and "
              "unfiltered: %zu alarms\n",
              detector.changes_detected(), detector.max_statistic(), detector.threshold(), before.changes_detected());
  EXPECT_EQ(detector.samples_used(), 600001u);
  EXPECT_EQ(detector.changes_detected(), 0u);
  EXPECT_EQ(detector.phase(), DetectorPhase::kMonitoring);
  EXPECT_GT(before.changes_detected(), 0u);
  const InertialParameters estimate(detector.theta());
  EXPECT_LT(std::abs(estimate.mass() - hammer.mass) / hammer.mass, 0.005);
  EXPECT_LT((estimate.com() - hammer.p_SoCm_S).norm(), 1e-3);
}

/// All 20 tools, from the heaviest (0.72 kg) to the ruler (9 g): grasp at 3 s, a 2 cm sideways
/// shift at 6 s, release at 9 s, the motion as the detector sees it `seen`. What is detectable
/// follows from the design, not from this data: the CUSUM's increment has a positive mean once the
/// change's mean whitened residual energy λ̄ = mean |Y·Δφ|²_R⁻¹ exceeds 6·(κ·ln κ/(κ − 1) − 1) = 2.3
/// (κ = 2); at λ̄ ≥ 4 the expected delay is h/(λ̄/4 − 0.58) ≤ 50 samples. R is the residual's true
/// covariance: the sensor's noise, plus with noisy motion the regressor's part G(φ)·Σ_m·G(φ)ᵀ for
/// the payload before the change. λ̄ is computed here from the true payloads over the 0.3 s after
/// each change; every change with λ̄ ≥ 4 must be detected within 0.3 s and classified right.
/// Smaller ones are reported.
void EveryToolGraspedShiftedAndReleased(MotionChangeDetection seen) {
  const FtSensorSpec spec = FtSensorPreset("nadeau-low");
  Mat6 motion_noise = Mat6::Zero();
  if (seen == MotionChangeDetection::kNoisy) {
    motion_noise.diagonal() << Vec3::Constant(spec.sigma_accel * spec.sigma_accel),
        Vec3::Constant(spec.sigma_angular_accel * spec.sigma_angular_accel);
  }
  const std::vector<double> times = {3.0, 6.0, 9.0};
  const std::vector<PayloadChange> kinds = {PayloadChange::kGrasp, PayloadChange::kShift, PayloadChange::kRelease};
  int required = 0, met = 0;
  double worst_delay = 0.0;
  for (const WorkshopTool& tool : WorkshopTools()) {
    const RigidPayload held = MountedPayload(tool, Pose(Eigen::Translation3d(kGrasp)));
    const RigidPayload shifted = MountedPayload(tool, Pose(Eigen::Translation3d(kGrasp + Vec3(0.02, 0.0, 0.0))));
    const std::vector<Segment> segments = {{0.0, RigidPayload{}}, {3.0, held}, {6.0, shifted}, {9.0, RigidPayload{}}};
    std::vector<Vector10d> phi;
    for (const Segment& s : segments) phi.push_back(test::ParametersOf(s.payload).vector());
    Eigen::LLT<Mat6> whiten[3];
    for (int c = 0; c < 3; ++c) {
      const Mat6 G = WrenchMotionJacobian<kNumInertialParams>(phi[c]);
      whiten[c].compute(Mat6(spec.noise_sigma.cwiseAbs2().asDiagonal()) + G * motion_noise * G.transpose());
    }
    double lambda[3] = {0, 0, 0};
    ChangeDetector<kNumInertialParams> detector;
    MotionNoise noise(spec, 131);
    Regressor10 Y;
    SimulateSegments(segments, 10.0, spec, 31, [&](double t, const SensorMotion& motion, const Vec6& reading) {
      RigidRegressor(motion, Y);
      for (int c = 0; c < 3; ++c) {
        if (t >= times[c] - 1e-9 && t < times[c] + 0.3 - 1e-9) {
          Vec6 mean = Y * (phi[c + 1] - phi[c]);
          whiten[c].matrixL().solveInPlace(mean);
          lambda[c] += mean.squaredNorm() / 300.0;
        }
      }
      if (seen == MotionChangeDetection::kNoisy) RigidRegressor(noise(motion), Y);
      ASSERT_EQ(detector.Update(t, Y, reading).status, UpdateStatus::kOk);
    });
    std::printf("  %-18s %6.1f g:", tool.name.c_str(), 1e3 * tool.mass);
    for (int c = 0; c < 3; ++c) {
      const ChangeEvent<kNumInertialParams>* found = nullptr;
      for (const auto& e : detector.events()) {
        if (e.t_alarm >= times[c] - 1e-9 && e.t_alarm < times[c] + 0.3) found = &e;
      }
      std::printf("  %s λ̄ %8.1f ", std::string(ToString(kinds[c])).c_str(), lambda[c]);
      if (found) {
        std::printf("%5.1f ms %-7s", 1e3 * (found->t_alarm - times[c]), std::string(ToString(found->kind)).c_str());
      } else {
        std::printf("  not detected  ");
      }
      if (lambda[c] >= 4.0) {
        ++required;
        EXPECT_TRUE(found != nullptr) << tool.name << " " << ToString(kinds[c]) << ", lambda " << lambda[c];
        if (found) {
          EXPECT_EQ(found->kind, kinds[c]) << tool.name << " " << ToString(kinds[c]);
          EXPECT_LT(std::abs(found->t - times[c]), 0.02) << tool.name << " " << ToString(kinds[c]);
          if (found->kind == kinds[c]) ++met;
          worst_delay = std::max(worst_delay, found->t_alarm - times[c]);
        }
      }
    }
    std::printf("\n");
    EXPECT_LE(detector.changes_detected(), 3u) << tool.name;  // nothing but the three changes
  }
  std::printf("  %d of %d changes with lambda >= 4 detected and classified; slowest %.1f ms\n", met, required,
              1e3 * worst_delay);
}

TEST(ChangeDetection, EveryWorkshopToolGraspedShiftedAndReleasedAtNadeauLow) {
  EveryToolGraspedShiftedAndReleased(MotionChangeDetection::kExact);
}

TEST(ChangeDetection, EveryWorkshopToolGraspedShiftedAndReleasedWithNoisyMotionAtNadeauLow) {
  EveryToolGraspedShiftedAndReleased(MotionChangeDetection::kNoisy);
}

TEST(ChangeDetection, SixteenParametersWithASensorOffsetClassifyTheGraspByMass) {
  // With the offsets estimated, an offset is not mistaken for a held mass.
  FtSensorSpec spec = FtSensorPreset("nadeau-low");
  spec.bias << 1.5, -0.7, 3.0, 0.05, -0.02, 0.1;
  ChangeDetector<kNumBiasedParams> detector;
  const std::vector<Segment> segments = {{0.0, RigidPayload{}}, {4.0, Tool("Pliers", kGrasp)}};
  Regressor16 Y;
  SimulateSegments(segments, 7.0, spec, 41, [&](double t, const SensorMotion& motion, const Vec6& reading) {
    BiasedRegressor(motion, Y);
    ASSERT_EQ(detector.Update(t, Y, reading).status, UpdateStatus::kOk);
  });
  ASSERT_EQ(detector.events().size(), 1u);
  const auto& e = detector.events()[0];
  EXPECT_LT(e.t_alarm - 4.0, 0.3);
  EXPECT_EQ(e.kind, PayloadChange::kGrasp);
  EXPECT_LT(std::abs(e.mass_before), 0.005);
  const Vector16d theta = detector.theta();
  EXPECT_NEAR(theta[kMass], segments[1].payload.mass, 0.005 * segments[1].payload.mass);
  EXPECT_LT((theta.tail<6>() - spec.bias).cwiseAbs().maxCoeff(), 0.02);
}

/// A file of this test's own (tests/support/test_tmp.hpp).
std::string Tmp(const std::string& name) {
  return heft::test::TestTmpPath(name);
}

/// Runs a joint-space log through LogReader → JointSampleConditioner → ChangeDetector, as
/// EstimateFromLog would.
ChangeDetector<kNumInertialParams> DetectInLog(const std::string& path, const RobotModel& model, bool logged_rates) {
  const Robot robot(model);
  LogReaderOptions ro;
  ro.joint_count = 6;
  LogReader reader(path, ro);
  JointConditionerOptions co;
  co.have_dq = logged_rates && reader.has_joint_velocities();
  co.have_ddq = logged_rates && reader.has_joint_accelerations();
  JointSampleConditioner conditioner(robot, co);
  ChangeDetector<kNumInertialParams> detector;
  LogSample in;
  ConditionedSample out;
  while (reader.Next(in)) {
    if (conditioner.Push(in, out) != ConditionerStatus::kReady) continue;
    EXPECT_EQ(detector.Update(out.t, out.Y, out.F).status, UpdateStatus::kOk);
  }
  return detector;
}

TEST(ChangeDetection, GraspInASplicedJointSpaceLogThroughTheLogPipeline) {
  // Two heft simulate runs along the same trajectory, empty and with the pliers (exact controller
  // models: both arms track the reference to ~1e-11 rad, so the motion is continuous at the splice),
  // spliced at 4 s; read back as a joint-space log with q, q̇, q̈, conditioned through the UR5e's
  // kinematics as `heft estimate --robot ur5e` does.
  const RobotModel robot = RobotPreset("ur5e");
  const test::SinesTrajectory trajectory(6, 51, 8.0);
  SimulationOptions o;
  o.duration_s = 8.0;
  o.sensor = FtSensorPreset("nadeau-low");
  o.seed = 1;
  SimulateToLog(robot, RigidPayload{}, trajectory, o, Tmp("empty.csv"));
  o.seed = 2;
  const RigidPayload pliers = Tool("Pliers", kGrasp);
  SimulateToLog(robot, pliers, trajectory, o, Tmp("pliers.csv"));
  {
    std::ifstream a(Tmp("empty.csv")), b(Tmp("pliers.csv"));
    std::ofstream out(Tmp("grasp.csv"));
    std::string la, lb;
    std::getline(a, la);
    std::getline(b, lb);
    ASSERT_EQ(la, lb);
    out << la << "\n";
    while (std::getline(a, la) && std::getline(b, lb)) out << (std::stod(la) < 4.0 - 1e-9 ? la : lb) << "\n";
  }
  const ChangeDetector<kNumInertialParams> d = DetectInLog(Tmp("grasp.csv"), robot, true);
  ExpectDetected(d, {{4.0, PayloadChange::kGrasp}}, 0.3, "spliced log");
  ExpectEstimateMatches(d.theta(), pliers, "after the grasp");
}

TEST(ChangeDetection, RejectedSamplesLeaveTheDetectorUnchanged) {
  // Twin detectors on the same samples; one also gets bad samples, in every phase and inside a
  // CUSUM run. Afterwards both agree bit for bit.
  // The defaults (noise model from second differences, low-passed estimate) on a smooth motion
  // with noisy s and α.
  std::mt19937_64 rng(8);
  const RigidPayload a = test::GripperClassPayload(rng), b = test::GripperClassPayload(rng);
  const SmoothSyntheticMotion smooth(rng);
  MotionNoise motion_noise(FtSensorPreset("nadeau-low"), 9);
  ChangeDetector<kNumInertialParams> clean, dirty;
  std::normal_distribution<double> normal(0.0, 1.0);
  Regressor10 Y;
  std::size_t bad = 0;
  bool saw_run = false;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t k = 0; k < 6000; ++k) {
    const double t = 1e-3 * static_cast<double>(k);
    const SensorMotion motion = smooth(t);
    RigidRegressor(motion_noise(motion), Y);
    Vec6 F = PayloadWrench(k < 4000 ? a : b, motion);
    for (int c = 0; c < 3; ++c) F[c] += 0.05 * normal(rng);
    for (int c = 3; c < 6; ++c) F[c] += 0.0025 * normal(rng);
    const bool in_run = dirty.statistic() > 0.0;
    if (k % 97 == 0 || (in_run && !saw_run)) {
      saw_run = saw_run || in_run;
      Regressor10 Ybad = Y;
      Vec6 Fbad = F;
      if (bad % 3 == 0) Fbad[4] = nan;
      if (bad % 3 == 1) Ybad(2, 7) = nan;
      if (bad % 3 == 2) Fbad[0] = 1e9;
      const double g = dirty.statistic();
      const Vector10d theta = dirty.theta();
      const DetectorPhase phase = dirty.phase();
      const ChangeDetectorStep step = dirty.Update(t, Ybad, Fbad);
      EXPECT_NE(step.status, UpdateStatus::kOk);
      EXPECT_FALSE(step.change_detected);
      EXPECT_EQ(dirty.statistic(), g);
      EXPECT_EQ(dirty.theta(), theta);
      EXPECT_EQ(dirty.phase(), phase);
      ++bad;
    }
    const ChangeDetectorStep s1 = clean.Update(t, Y, F);
    const ChangeDetectorStep s2 = dirty.Update(t, Y, F);
    ASSERT_EQ(s1.status, UpdateStatus::kOk);
    ASSERT_EQ(s2.status, UpdateStatus::kOk);
    ASSERT_EQ(s1.change_detected, s2.change_detected) << "k = " << k;
  }
  EXPECT_TRUE(saw_run);
  EXPECT_EQ(dirty.samples_rejected(), bad);
  EXPECT_EQ(dirty.samples_used(), clean.samples_used());
  EXPECT_EQ(dirty.theta(), clean.theta());
  EXPECT_EQ(dirty.statistic(), clean.statistic());
  EXPECT_EQ(dirty.noise_covariance(), clean.noise_covariance());
  EXPECT_EQ(dirty.signal_noise_covariance(), clean.signal_noise_covariance());
  EXPECT_EQ(dirty.noise_scale(), clean.noise_scale());
  ASSERT_EQ(clean.events().size(), 1u);  // the swap at sample 4000
  ASSERT_EQ(dirty.events().size(), 1u);
  EXPECT_EQ(dirty.events()[0].t, clean.events()[0].t);
  EXPECT_EQ(clean.events()[0].kind, PayloadChange::kSwap);
}

TEST(ChangeDetection, BadOptionsAreRefusedByName) {
  const auto message = [](const ChangeDetectorOptions& o) {
    try {
      ChangeDetector<kNumInertialParams> d(o);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  ChangeDetectorOptions o;
  o.design_inflation = 1.0;
  EXPECT_NE(message(o).find("design_inflation"), std::string::npos) << message(o);
  o = {};
  o.channel_sigma[3] = 0.0;
  EXPECT_NE(message(o).find("channel_sigma[3]"), std::string::npos) << message(o);
  o = {};
  o.calibration_s = 0.001;
  EXPECT_NE(message(o).find("calibration_s"), std::string::npos) << message(o);
  o = {};
  o.false_alarm_interval_s = 1e-4;  // shorter than a sample at 1 kHz
  EXPECT_NE(message(o).find("false_alarm_interval_s"), std::string::npos) << message(o);
  o = {};
  o.buffer_samples = 0;
  EXPECT_NE(message(o).find("buffer_samples"), std::string::npos) << message(o);
  o = {};
  o.sample_rate_hz = std::numeric_limits<double>::infinity();
  EXPECT_NE(message(o).find("sample_rate_hz"), std::string::npos) << message(o);
  o = {};
  o.estimate_cutoff_hz = 500.0;  // half the rate
  EXPECT_NE(message(o).find("estimate_cutoff_hz"), std::string::npos) << message(o);
  o.estimate_cutoff_hz = -1.0;
  EXPECT_NE(message(o).find("estimate_cutoff_hz"), std::string::npos) << message(o);
  o = {};
  o.noise_model = static_cast<ResidualNoiseModel>(7);
  EXPECT_NE(message(o).find("noise_model"), std::string::npos) << message(o);
  o = {};
  o.estimate_cutoff_hz = 0.0;  // no filter is allowed
  EXPECT_EQ(message(o), "no exception");
  EXPECT_EQ(message(ChangeDetectorOptions{}), "no exception");
}

// The detector's two per-sample products against Eigen's general products: equal to rounding (the
// sums run in another order), relative to the products' scale.
TEST(ChangeDetectorProducts, EqualTheGeneralProductsTo1e12) {
  std::mt19937 rng(17);
  std::normal_distribution<double> n(0.0, 1.0);
  double worst_sandwich = 0.0, worst_gram = 0.0;
  for (int it = 0; it < 2000; ++it) {
    Eigen::Matrix<double, 12, 12> B;
    for (int i = 0; i < 144; ++i) B.data()[i] = n(rng) * std::pow(10.0, 2.0 * n(rng));
    const Eigen::Matrix<double, 12, 12> S = B * B.transpose();
    Mat6 G;
    for (int i = 0; i < 36; ++i) G.data()[i] = n(rng) * std::pow(10.0, n(rng));
    Eigen::Matrix<double, 6, 12> A;
    A << Mat6::Identity(), -G;
    const Mat6 general = A * S * A.transpose();
    const double scale = (A.cwiseAbs() * S.cwiseAbs() * A.cwiseAbs().transpose()).maxCoeff();
    worst_sandwich = std::max(worst_sandwich, (detail::IdentityMinusGSandwich(S, G) - general).cwiseAbs().maxCoeff() / scale);

    Eigen::Matrix<double, 10, 10> C;
    for (int i = 0; i < 100; ++i) C.data()[i] = n(rng);
    const Eigen::Matrix<double, 10, 10> info = C * C.transpose() + 0.1 * Eigen::Matrix<double, 10, 10>::Identity();
    detail::EquilibratedFactor<10> factor;
    ASSERT_TRUE(factor.Compute(info));
    Regressor10 Y;
    for (int i = 0; i < 60; ++i) Y.data()[i] = n(rng) * std::pow(10.0, n(rng));
    Eigen::Matrix<double, 10, 6> X = factor.d.asDiagonal() * Y.transpose();
    factor.llt.matrixL().solveInPlace(X);
    const Mat6 gram = X.transpose() * X;
    const double gscale = gram.diagonal().maxCoeff();
    worst_gram = std::max(worst_gram,
                          (detail::WhitenedGram<10>(Y, factor.d, factor.llt.matrixLLT()) - gram).cwiseAbs().maxCoeff() / gscale);
  }
  EXPECT_LT(worst_sandwich, 1e-12);
  EXPECT_LT(worst_gram, 1e-12);
  EXPECT_GT(worst_sandwich + worst_gram, 0.0);  // the order does differ: not the same code twice
}

}  // namespace
}  // namespace heft
