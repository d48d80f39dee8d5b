// Checkpointable state: every stateful stage of the estimation pipeline, saved after k samples and
// restored into a fresh object built with the same options, continues bit for bit as the
// uninterrupted object does; the checkpoint file refuses every corruption and truncation, and is
// replaced atomically.
#include "heft/io/state_archive.hpp"
#include "heft/io/output_file.hpp"

#include <gtest/gtest.h>

#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "heft/estimation/batch_least_squares.hpp"
#include "heft/estimation/change_detection.hpp"
#include "heft/estimation/parameter_kalman_filter.hpp"
#include "heft/estimation/parameter_uncertainty.hpp"
#include "heft/estimation/recursive_least_squares.hpp"
#include "heft/estimation/recursive_total_least_squares.hpp"
#include "heft/model/regressor.hpp"
#include "heft/model/rigid_payload.hpp"
#include "heft/pipeline/joint_conditioner.hpp"
#include "heft/pipeline/sample_conditioner.hpp"
#include "heft/robot/robot_loader.hpp"
#include "heft/signal/zero_phase_filter.hpp"
#include "support/joint_log.hpp"
#include "support/test_payloads.hpp"
#include "support/test_tmp.hpp"

namespace heft {
namespace {

using Bytes = std::vector<std::uint8_t>;

/// Records a value (also a temporary) into an output stream.
template <class T>
void Put(StateWriter& out, const T& value) {
  out.Value(value);
}

/// A file of this test's own (tests/support/test_tmp.hpp).
std::string Tmp(const std::string& name) {
  return heft::test::TestTmpPath(name);
}

// ---------------------------------------------------------------------------------------------
// The resume harness. `make()` builds a fresh object with fixed options; `step(object, i, out)`
// feeds sample i and records everything it returned into `out` (bit-exact). For each k: feed k
// samples, save, restore into a fresh object, feed the rest to both the saved object and the
// restored one; their outputs and final states must equal each other and the uninterrupted run's.
// `stateless`: the object keeps no per-sample state (an unfiltered conditioner), so saving it after
// k samples need not differ from a fresh one.

template <class Make, class Step>
void ExpectResumeIsBitIdentical(const std::string& label, Make make, std::size_t n, const std::vector<std::size_t>& ks,
                                Step step, bool stateless = false) {
  auto reference = make();
  StateWriter reference_out;
  for (std::size_t i = 0; i < n; ++i) step(reference, i, reference_out);
  const Bytes reference_state = SaveState(reference);
  const Bytes fresh_state = SaveState(make());

  for (const std::size_t k : ks) {
    SCOPED_TRACE(label + ", checkpoint after " + std::to_string(k) + " of " + std::to_string(n) + " samples");
    ASSERT_LE(k, n);
    auto original = make();
    StateWriter prefix_out;
    for (std::size_t i = 0; i < k; ++i) step(original, i, prefix_out);
    const Bytes saved = SaveState(original);
    if (k > 0 && !stateless) {
      // The state did change (so the comparisons below can fail).
      EXPECT_NE(saved, fresh_state);
    }

    auto restored = make();
    RestoreState(saved, restored, label);
    EXPECT_EQ(SaveState(restored), saved);

    StateWriter original_out, restored_out;
    for (std::size_t i = k; i < n; ++i) {
      step(original, i, original_out);
      step(restored, i, restored_out);
    }
    EXPECT_EQ(restored_out.bytes(), original_out.bytes());
    Bytes resumed = prefix_out.bytes();
    resumed.insert(resumed.end(), restored_out.bytes().begin(), restored_out.bytes().end());
    EXPECT_EQ(resumed, reference_out.bytes());
    EXPECT_EQ(SaveState(restored), reference_state);
    EXPECT_EQ(SaveState(original), reference_state);
  }
}

// ---------------------------------------------------------------------------------------------
// Streams.

RigidPayload PayloadA() {
  std::mt19937_64 rng(11);
  return test::GripperClassPayload(rng);
}
RigidPayload PayloadB() {
  std::mt19937_64 rng(12);
  return test::GripperClassPayload(rng);
}

/// A sensor-frame log of payload A (noise at nadeau-low: 0.05 N, 0.0025 N·m, plus a small offset),
/// with a gap of 30 missing samples after sample `gap_at` and one non-finite sample at `nan_at`.
std::vector<LogSample> SensorLogStateArchive(std::size_t n, std::size_t gap_at, std::size_t nan_at) {
  Vec6 bias;
  bias << 0.3, -0.2, 0.1, 0.01, 0.02, -0.01;
  const auto samples = test::TrajectorySamples(PayloadA(), n + 30, 1000.0, 5, 0.05, 0.0025, 17, bias);
  std::vector<LogSample> log;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (i > gap_at && i <= gap_at + 30) continue;
    LogSample s;
    s.t = samples[i].t;
    s.wrench = samples[i].wrench;
    s.specific_force_S = samples[i].motion.specific_force_S;
    s.w_WS_S = samples[i].motion.w_WS_S;
    s.alpha_WS_S = samples[i].motion.alpha_WS_S;
    log.push_back(s);
  }
  log.resize(n);
  log[nan_at].wrench[2] = std::numeric_limits<double>::quiet_NaN();
  return log;
}

template <int N>
struct Regressed {
  double t;
  RegressorMatrix<N> Y;
  Vec6 F;
};

/// (t, Y, F) of SensorLogStateArchive's samples with logged α (no filter), the NaN sample included.
template <int N>
std::vector<Regressed<N>> RegressedLog(std::size_t n) {
  const auto log = SensorLogStateArchive(n, n / 2, n / 3);
  std::vector<Regressed<N>> out(log.size());
  for (std::size_t i = 0; i < log.size(); ++i) {
    out[i].t = log[i].t;
    Regressor<N>(SensorMotion{log[i].specific_force_S, log[i].w_WS_S, log[i].alpha_WS_S}, out[i].Y);
    out[i].F = log[i].wrench;
  }
  return out;
}

void Record(StateWriter& out, ConditionerStatus status, const ConditionedSample& s) {
  out.Value(status);
  if (status == ConditionerStatus::kReady) {
    out.Value(s.t);
    out.Value(s.Y);
    out.Value(s.F);
  }
}

// ---------------------------------------------------------------------------------------------
// Per class.

TEST(StateArchive, MovingAverageCascadeResumesBitIdenticallyInsideAndAfterItsFill) {
  const int length = 9;  // fill: 3·(L−1) = 24 pushes
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise;
  std::vector<Eigen::Matrix<double, 6, 1>> inputs(300);
  for (auto& v : inputs) v = Eigen::Matrix<double, 6, 1>::NullaryExpr([&] { return noise(rng); });
  ExpectResumeIsBitIdentical(
      "MovingAverageCascade<6>", [&] { return MovingAverageCascade<6>(length); }, inputs.size(),
      {0, 1, 5, 9, 23, 24, 25, 27, 100, 299, 300},
      [&](MovingAverageCascade<6>& f, std::size_t i, StateWriter& out) {
        Eigen::Matrix<double, 6, 1> y;
        bool ready = f.Push(inputs[i], y);
        out.Value(ready);
        if (ready) out.Value(y);
        if (i == 150) f.Reset();  // a restart, then a second fill
      });
}

TEST(StateArchive, SampleConditionerResumesBitIdenticallyThroughFillGapAndRejection) {
  const std::size_t n = 1200, gap_at = 600, nan_at = 400;
  const auto log = SensorLogStateArchive(n, gap_at, nan_at);
  struct Case {
    std::string name;
    SampleConditionerOptions options;
  };
  SampleConditionerOptions imu;
  imu.derive_angular_acceleration = true;
  imu.cutoff_hz = 20.0;
  SampleConditionerOptions filtered;
  filtered.filter = true;
  filtered.wrench_sign = -1.0;
  SampleConditionerOptions plain;
  for (const Case& c : {Case{"derived alpha", imu}, Case{"filtered", filtered}, Case{"unfiltered", plain}}) {
    const SampleConditioner probe(c.options);
    const auto fill = static_cast<std::size_t>(3 * (probe.filter_length() - 1));
    // Inside the first fill, at its end, around the rejection, right after the gap (the sample
    // after gap_at starts a new segment) and inside the second fill, and at the end.
    const std::vector<std::size_t> ks = {0,          1,          fill / 2,       fill,           fill + 1,
                                         fill + 2,   fill + 3,   nan_at,         nan_at + 1,     gap_at + 1,
                                         gap_at + 2, gap_at + 5, gap_at + fill,  gap_at + fill + 3, n};
    std::size_t ready = 0;
    ExpectResumeIsBitIdentical(
        "SampleConditioner " + c.name, [&] { return SampleConditioner(c.options); }, n, ks,
        [&](SampleConditioner& sc, std::size_t i, StateWriter& out) {
          ConditionedSample s;
          const ConditionerStatus status = sc.Push(log[i], s);
          ready += status == ConditionerStatus::kReady;
          Record(out, status, s);
          Put(out, sc.restarts());
          Put(out, sc.pending());
        },
        !c.options.filter && !c.options.derive_angular_acceleration);
    SampleConditioner check(c.options);
    ConditionedSample s;
    for (const auto& x : log) (void)check.Push(x, s);
    if (check.filtering()) {
      EXPECT_EQ(check.restarts(), 1U) << c.name;  // the gap was seen
    }
    EXPECT_GT(ready, 0U);
  }
}

TEST(StateArchive, JointSampleConditionerResumesBitIdenticallyThroughFillAndGap) {
  const Robot robot(RobotPreset("ur5e"));
  const RigidPayload payload = PayloadA();
  const test::JointTrajectory trajectory(robot.dof(), 4);
  RobotData data;
  std::mt19937_64 rng(8);
  std::normal_distribution<double> noise;
  const std::size_t n = 900, gap_at = 500;
  std::vector<LogSample> log;
  for (std::size_t i = 0; log.size() < n; ++i) {
    if (i > gap_at && i <= gap_at + 20) continue;  // a gap
    LogSample s;
    s.t = 1e-3 * static_cast<double>(i);
    trajectory.Evaluate(s.t, s.q, s.dq, s.ddq);
    const SensorKinematics kin = robot.SensorMotionFromJointState(s.q, s.dq, s.ddq, data, false);
    s.wrench = PayloadWrench(payload, kin.motion());
    for (int c = 0; c < 6; ++c) s.wrench[c] += (c < 3 ? 0.05 : 0.0025) * noise(rng);
    for (int j = 0; j < robot.dof(); ++j) s.q[j] += 1e-5 * noise(rng);
    log.push_back(s);
  }
  JointConditionerOptions positions_only;  // derives q̇ and q̈: the filter runs
  positions_only.cutoff_hz = 25.0;
  JointConditionerOptions logged;  // q, q̇, q̈ logged, no filter
  logged.have_dq = logged.have_ddq = true;
  for (const auto& named : {std::pair{"positions only", positions_only}, std::pair{"logged", logged}}) {
    const std::string name = named.first;
    const JointConditionerOptions options = named.second;
    const JointSampleConditioner probe(robot, options);
    const auto fill = static_cast<std::size_t>(3 * (probe.filter_length() - 1));
    ExpectResumeIsBitIdentical(
        std::string("JointSampleConditioner ") + name, [&] { return JointSampleConditioner(robot, options); }, n,
        {0, 1, fill / 2, fill, fill + 2, fill + 3, 300, gap_at + 1, gap_at + 3, gap_at + fill + 2, n},
        [&](JointSampleConditioner& jc, std::size_t i, StateWriter& out) {
          ConditionedSample s;
          Record(out, jc.Push(log[i], s), s);
          Put(out, jc.q());
          Put(out, jc.dq());
          Put(out, jc.ddq());
          Put(out, jc.restarts());
        });
  }
}

template <int N>
void CheckEstimators() {
  const std::size_t n = 1500;
  const auto log = RegressedLog<N>(n);
  const std::vector<std::size_t> ks = {0, 1, 7, n / 3, n / 3 + 1, n / 2 + 1, n - 1, n};
  const std::string tag = "<" + std::to_string(N) + ">";

  ExpectResumeIsBitIdentical(
      "BatchLeastSquares" + tag, [] { return BatchLeastSquares<N>(); }, n, ks,
      [&](BatchLeastSquares<N>& e, std::size_t i, StateWriter& out) {
        Put(out, e.Update(log[i].Y, log[i].F));
        if (i % 100 == 99 || i + 1 == n) {
          ParamVector<N> theta = e.Estimate();
          out.Value(theta);
          BatchSolution<N> solution = e.Solve();
          out.Value(solution.theta);
          out.Value(solution.covariance);
          out.Value(solution.channel_sigma);
        }
      });

  RecursiveLeastSquaresOptions rls;
  rls.forgetting = 0.999;
  ExpectResumeIsBitIdentical(
      "RecursiveLeastSquares" + tag, [&] { return RecursiveLeastSquares<N>(rls); }, n, ks,
      [&](RecursiveLeastSquares<N>& e, std::size_t i, StateWriter& out) {
        Put(out, e.Update(log[i].Y, log[i].F));
        Put(out, e.theta());
        if (i % 250 == 0) {
          ParamMatrix<N> P = e.covariance();
          out.Value(P);
        }
      });

  RecursiveTotalLeastSquaresOptions rtls;
  rtls.channel_sigma << 0.05, 0.05, 0.05, 0.0025, 0.0025, 0.0025;
  rtls.sigma_specific_force = 0.025;
  rtls.sigma_angular_velocity = 0.005;
  rtls.sigma_angular_acceleration = 0.25;
  rtls.iterations = 2;
  ExpectResumeIsBitIdentical(
      "RecursiveTotalLeastSquares" + tag, [&] { return RecursiveTotalLeastSquares<N>(rtls); }, n, ks,
      [&](RecursiveTotalLeastSquares<N>& e, std::size_t i, StateWriter& out) {
        Put(out, e.Update(log[i].Y, log[i].F));
        Put(out, e.theta());
        if (i % 250 == 0) {
          ParamMatrix<N> P = e.covariance();
          double mu = e.noise_ratio();
          out.Value(P);
          out.Value(mu);
        }
      });

  ParameterKalmanFilterOptions kf;
  kf.process_noise.mass = 1e-3;
  kf.process_noise.first_moment = 1e-4;
  kf.process_noise.inertia = 1e-5;
  kf.process_noise.force_bias = 1e-2;
  kf.process_noise.torque_bias = 1e-3;
  ExpectResumeIsBitIdentical(
      "ParameterKalmanFilter" + tag, [&] { return ParameterKalmanFilter<N>(kf); }, n, ks,
      [&](ParameterKalmanFilter<N>& e, std::size_t i, StateWriter& out) {
        const double dt = i == 0 ? 0.0 : log[i].t - log[i - 1].t;
        Put(out, e.Update(log[i].Y, log[i].F, dt));
        Put(out, e.theta());
      });

  // Initial block length 4: the 128 blocks fill after 512 samples and merge (length 8, then 16).
  const ParamVector<N> theta = BatchLeastSquares<N>().Estimate();  // zeros: any fixed θ will do
  Vec6 sigma;
  sigma << 0.05, 0.05, 0.05, 0.0025, 0.0025, 0.0025;
  ExpectResumeIsBitIdentical(
      "BlockCovariance" + tag, [] { return BlockCovariance<N>(4); }, n,
      {0, 1, 4, 5, 511, 512, 513, 1000, 1023, 1024, 1025, n},
      [&](BlockCovariance<N>& e, std::size_t i, StateWriter& out) {
        if (!log[i].F.allFinite()) return;  // only samples an estimator accepts
        e.Update(log[i].Y, log[i].F);
        Put(out, e.blocks());
        Put(out, e.block_samples());
        if (i % 200 == 0 || i + 1 == n) {
          ParamMatrix<N> cov = e.Covariance(theta + ParamVector<N>::Constant(0.1), sigma);
          out.Value(cov);
        }
      });
}

TEST(StateArchive, EstimatorsResumeBitIdenticallyWithTenParameters) { CheckEstimators<kNumInertialParams>(); }
TEST(StateArchive, EstimatorsResumeBitIdenticallyWithSixteenParameters) { CheckEstimators<kNumBiasedParams>(); }

TEST(StateArchive, ChangeDetectorResumesBitIdenticallyAcrossADetectedPayloadSwap) {
  // 6 s at 1 kHz: payload A, then payload B from t = 3 s (same motion, other noise).
  const std::size_t n = 6000, swap_at = 3000;
  const auto a = test::TrajectorySamples(PayloadA(), n, 1000.0, 21, 0.05, 0.0025, 31);
  const auto b = test::TrajectorySamples(PayloadB(), n, 1000.0, 21, 0.05, 0.0025, 32);
  std::vector<Regressed<kNumInertialParams>> log(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto& s = i < swap_at ? a[i] : b[i];
    log[i].t = s.t;
    RigidRegressor(s.motion, log[i].Y);
    log[i].F = s.wrench;
  }
  log[4500].F[0] = std::numeric_limits<double>::infinity();  // one rejected sample
  ChangeDetectorOptions options;
  options.buffer_samples = 500;
  options.max_events = 4;

  // Where the phases change, from an uninterrupted run.
  ChangeDetector<kNumInertialParams> probe(options);
  std::size_t calibrating = 0, monitoring = 0, alarm = 0, classified = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const ChangeDetectorStep step = probe.Update(log[i].t, log[i].Y, log[i].F);
    if (!calibrating && probe.phase() == DetectorPhase::kCalibrating) calibrating = i;
    if (!monitoring && probe.phase() == DetectorPhase::kMonitoring) monitoring = i;
    if (!alarm && step.change_detected) alarm = i;
    if (!classified && step.change_classified) classified = i;
  }
  ASSERT_EQ(probe.changes_detected(), 1U);
  ASSERT_EQ(probe.events().size(), 1U);
  EXPECT_EQ(probe.events()[0].kind, PayloadChange::kSwap);
  ASSERT_GT(calibrating, 0U);
  ASSERT_GT(monitoring, calibrating);
  ASSERT_GE(alarm, swap_at);
  ASSERT_GT(classified, alarm);
  std::printf("[          ] detector: calibrating at %zu, monitoring at %zu, alarm at %zu, classified at %zu\n",
              calibrating, monitoring, alarm, classified);

  ExpectResumeIsBitIdentical(
      "ChangeDetector<10>", [&] { return ChangeDetector<kNumInertialParams>(options); }, n,
      {0, 1, calibrating / 2, calibrating, calibrating + 1, monitoring, monitoring + 1, swap_at, alarm - 1, alarm,
       alarm + 1, (alarm + classified) / 2, classified, classified + 1, 4500, 4501, n},
      [&](ChangeDetector<kNumInertialParams>& d, std::size_t i, StateWriter& out) {
        const ChangeDetectorStep step = d.Update(log[i].t, log[i].Y, log[i].F);
        out.Value(step.status);
        out.Value(step.change_detected);
        out.Value(step.change_classified);
        double g = d.statistic(), z = d.last_energy();
        out.Value(g);
        out.Value(z);
        Put(out, d.theta());
        Put(out, d.events());
      });
}

// ---------------------------------------------------------------------------------------------
// The archive itself.

TEST(StateArchive, DoublesAreStoredBitExact) {
  std::vector<double> values = {0.0,
                                -0.0,
                                std::numeric_limits<double>::denorm_min(),
                                -std::numeric_limits<double>::max(),
                                std::numeric_limits<double>::infinity(),
                                std::nan("0x5a5a"),
                                0.1,
                                1.0 / 3.0};
  StateWriter w;
  w.Value(values);
  std::vector<double> back;
  StateReader r(w.bytes());
  r.Value(back);
  r.ExpectEnd();
  ASSERT_EQ(back.size(), values.size());
  EXPECT_EQ(std::memcmp(back.data(), values.data(), values.size() * sizeof(double)), 0);
}

struct Mixed {
  int i = -7;
  std::size_t n = 12345678901234ULL;
  bool flag = true;
  DetectorPhase phase = DetectorPhase::kMonitoring;
  std::string text = "grasp";
  std::optional<Vec6> maybe = Vec6::LinSpaced(6, 1.0, 6.0);
  std::optional<double> none;
  JointVector q = JointVector::LinSpaced(6, -1.0, 1.0);
  Eigen::Array<double, 2, 3> arr = Eigen::Array<double, 2, 3>::Constant(2.5);
  std::vector<std::string> words = {"a", "", "ccc"};
  template <class Archive>
  void VisitState(Archive& ar) {
    ar.Tag("Mixed");
    ar.Value(i);
    ar.Value(n);
    ar.Value(flag);
    ar.Value(phase);
    ar.Value(text);
    ar.Value(maybe);
    ar.Value(none);
    ar.Value(q);
    ar.Value(arr);
    ar.Value(words);
  }
};

TEST(StateArchive, EveryValueKindRoundTrips) {
  const Mixed original;
  Mixed copy;
  copy.i = 0;
  copy.n = 0;
  copy.flag = false;
  copy.phase = DetectorPhase::kConverging;
  copy.text.clear();
  copy.maybe.reset();
  copy.none = 3.0;
  copy.q.resize(2);
  copy.arr.setZero();
  copy.words.clear();
  RestoreState(SaveState(original), copy);
  EXPECT_EQ(copy.i, original.i);
  EXPECT_EQ(copy.n, original.n);
  EXPECT_EQ(copy.flag, original.flag);
  EXPECT_EQ(copy.phase, original.phase);
  EXPECT_EQ(copy.text, original.text);
  ASSERT_TRUE(copy.maybe.has_value());
  EXPECT_EQ(*copy.maybe, *original.maybe);
  EXPECT_FALSE(copy.none.has_value());
  EXPECT_EQ(copy.q, original.q);
  EXPECT_TRUE((copy.arr == original.arr).all());
  EXPECT_EQ(copy.words, original.words);
}

template <class F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const CheckpointError& e) {
    return e.what();
  }
  return "";
}

TEST(StateArchive, ALayoutMismatchIsReportedWhereItOccurs) {
  RecursiveLeastSquares<kNumInertialParams> rls10;
  RecursiveLeastSquares<kNumBiasedParams> rls16;
  BatchLeastSquares<kNumInertialParams> batch;
  const Bytes bytes10 = SaveState(rls10);

  std::string e = ErrorOf([&] { RestoreState(bytes10, rls16, "ckpt.bin"); });
  EXPECT_NE(e.find("ckpt.bin"), std::string::npos) << e;
  EXPECT_NE(e.find("RecursiveLeastSquares"), std::string::npos) << e;
  EXPECT_NE(e.find("10x10 matrix where the object has 16x16"), std::string::npos) << e;

  e = ErrorOf([&] { RestoreState(bytes10, batch, "ckpt.bin"); });
  EXPECT_NE(e.find("expected section 'BatchLeastSquares', found section 'RecursiveLeastSquares'"), std::string::npos)
      << e;

  Bytes shorter(bytes10.begin(), bytes10.end() - 3);
  e = ErrorOf([&] { RestoreState(shorter, rls10, "ckpt.bin"); });
  EXPECT_NE(e.find("the end of the data"), std::string::npos) << e;

  Bytes longer = bytes10;
  longer.push_back(0);
  e = ErrorOf([&] { RestoreState(longer, rls10, "ckpt.bin"); });
  EXPECT_NE(e.find("1 bytes after the last value"), std::string::npos) << e;

  // A filter of another length: the ring's size is checked.
  MovingAverageCascade<3> f5(5), f7(7);
  e = ErrorOf([&] { RestoreState(SaveState(f5), f7, "ckpt.bin"); });
  EXPECT_NE(e.find("a vector of 5 elements where the object has 7"), std::string::npos) << e;

  // A detector with fewer event slots refuses more events than it can hold without allocating.
  ChangeDetectorOptions few;
  few.max_events = 0;
  ChangeDetector<kNumInertialParams> d(few);
  EXPECT_NO_THROW(RestoreState(SaveState(ChangeDetector<kNumInertialParams>()), d));
  few.buffer_samples = 10;
  ChangeDetector<kNumInertialParams> small(few);
  e = ErrorOf([&] { RestoreState(SaveState(ChangeDetector<kNumInertialParams>()), small, "ckpt.bin"); });
  EXPECT_NE(e.find("a vector of 2000 elements where the object has 10"), std::string::npos) << e;
}

TEST(StateArchive, RestoredInvariantsAreChecked) {
  // A payload whose values break an invariant (here a ring head past the ring) is refused, even
  // with a valid layout: a crafted checkpoint cannot make Push index out of bounds.
  MovingAverageCascade<3> f(5);
  Bytes bytes = SaveState(f);
  // Layout: tag (1 + 20), then per stage: ring (8 + 5·(8 + 24)), sum (8 + 24), count (4), head (4).
  const std::size_t head_at = 1 + 20 + 8 + 5 * 32 + 32 + 4;
  ASSERT_LT(head_at + 4, bytes.size());
  const int bad_head = 5;
  std::memcpy(bytes.data() + head_at, &bad_head, 4);
  const std::string e = ErrorOf([&] { RestoreState(bytes, f, "ckpt.bin"); });
  EXPECT_NE(e.find("head in [0, L)"), std::string::npos) << e;
}

// ---------------------------------------------------------------------------------------------
// Checkpoint files.

Bytes ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}
void WriteAll(const std::string& path, const Bytes& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

CheckpointFailure FailureOf(const std::function<void()>& f, std::string* message = nullptr) {
  try {
    f();
  } catch (const CheckpointError& e) {
    if (message) *message = e.what();
    return e.failure();
  }
  ADD_FAILURE() << "no CheckpointError";
  return CheckpointFailure::kState;
}

TEST(Checkpoint, Crc32HasTheStandardCheckValue) {
  const std::string s = "123456789";
  EXPECT_EQ(Crc32(std::span(reinterpret_cast<const std::uint8_t*>(s.data()), s.size())), 0xCBF43926U);
  EXPECT_EQ(Crc32({}), 0U);
}

TEST(Checkpoint, RoundTripOfARealStateThroughAFile) {
  const std::string path = Tmp("round_trip.ckpt");
  const auto log = RegressedLog<kNumInertialParams>(400);
  RecursiveLeastSquares<kNumInertialParams> a, b;
  for (std::size_t i = 0; i < 200; ++i) (void)a.Update(log[i].Y, log[i].F);
  const Bytes state = SaveState(a);
  WriteCheckpointFile(path, "method=rls;n=10", state);
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  const Bytes back = ReadCheckpointFile(path, "method=rls;n=10");
  EXPECT_EQ(back, state);
  RestoreState(back, b, path);
  for (std::size_t i = 200; i < 400; ++i) {
    ASSERT_EQ(a.Update(log[i].Y, log[i].F), b.Update(log[i].Y, log[i].F));
  }
  EXPECT_EQ(a.theta(), b.theta());
  // Size: header + fingerprint + payload + CRC.
  EXPECT_EQ(ReadAll(path).size(), 8 + 4 + 4 + 15 + 8 + state.size() + 4);
  // Empty payload and fingerprint are legal.
  WriteCheckpointFile(path, "", {});
  EXPECT_TRUE(ReadCheckpointFile(path, "").empty());
}

TEST(Checkpoint, EverySingleByteCorruptionIsRefused) {
  const std::string path = Tmp("corrupt.ckpt");
  Bytes payload(40);
  for (std::size_t i = 0; i < payload.size(); ++i) payload[i] = static_cast<std::uint8_t>(37 * i + 1);
  const std::string fingerprint = "method=rls;forgetting=0x1.ff7ced916872bp-1";
  const Bytes file = EncodeCheckpoint(fingerprint, payload);
  ASSERT_EQ(DecodeCheckpoint(file, fingerprint, "x"), payload);
  // Every position, every one of the 255 wrong values (in memory) …
  std::size_t refused = 0;
  for (std::size_t at = 0; at < file.size(); ++at) {
    for (int x = 1; x < 256; ++x) {
      Bytes bad = file;
      bad[at] ^= static_cast<std::uint8_t>(x);
      try {
        (void)DecodeCheckpoint(bad, fingerprint, "x");
        ADD_FAILURE() << "accepted a corruption at byte " << at << " (xor " << x << ")";
      } catch (const CheckpointError&) {
        ++refused;
      }
    }
  }
  EXPECT_EQ(refused, file.size() * 255);
  // … and every position through the file, with the path and a reason in the message.
  for (std::size_t at = 0; at < file.size(); ++at) {
    Bytes bad = file;
    bad[at] ^= 0x20;
    WriteAll(path, bad);
    std::string message;
    const CheckpointFailure f = FailureOf([&] { (void)ReadCheckpointFile(path, fingerprint); }, &message);
    EXPECT_NE(message.find(path), std::string::npos) << message;
    if (at < 8) {
      EXPECT_EQ(f, CheckpointFailure::kNotACheckpoint) << at << ": " << message;
    } else if (at < 12) {
      EXPECT_EQ(f, CheckpointFailure::kVersion) << at << ": " << message;
    } else if (at >= 16 + fingerprint.size() + 8 && at < file.size() - 4) {
      // The payload: only the checksum can tell.
      EXPECT_EQ(f, CheckpointFailure::kCorrupted) << at << ": " << message;
      EXPECT_NE(message.find("CRC-32 mismatch"), std::string::npos) << message;
    }
  }
  std::printf("[          ] %zu corruptions of a %zu-byte checkpoint refused\n", refused, file.size());
}

TEST(Checkpoint, EveryTruncationIsRefused) {
  const std::string path = Tmp("truncated.ckpt");
  Bytes payload(33, 0xAB);
  WriteCheckpointFile(path, "fp", payload);
  const Bytes file = ReadAll(path);
  for (std::size_t length = 0; length < file.size(); ++length) {
    WriteAll(path, Bytes(file.begin(), file.begin() + static_cast<std::ptrdiff_t>(length)));
    std::string message;
    EXPECT_EQ(FailureOf([&] { (void)ReadCheckpointFile(path, "fp"); }, &message), CheckpointFailure::kTruncated)
        << length << ": " << message;
    EXPECT_NE(message.find(path), std::string::npos) << message;
    EXPECT_NE(message.find("truncated"), std::string::npos) << message;
  }
  // A longer file (an appended byte) is refused too.
  Bytes longer = file;
  longer.push_back(0);
  WriteAll(path, longer);
  EXPECT_EQ(FailureOf([&] { (void)ReadCheckpointFile(path, "fp"); }), CheckpointFailure::kCorrupted);
}

TEST(Checkpoint, MissingForeignOtherVersionAndOtherOptionsAreRefusedByReason) {
  const std::string path = Tmp("reasons.ckpt");
  std::filesystem::remove(path);
  std::string message;
  EXPECT_EQ(FailureOf([&] { (void)ReadCheckpointFile(path, "fp"); }, &message), CheckpointFailure::kMissing);
  EXPECT_NE(message.find(path + ": no such file"), std::string::npos) << message;

  WriteCheckpointFile(path, "method=rls", Bytes{1, 2, 3});
  EXPECT_EQ(FailureOf([&] { (void)ReadCheckpointFile(path, "method=kf"); }, &message), CheckpointFailure::kFingerprint);
  EXPECT_NE(message.find("fingerprint 'method=rls', expected 'method=kf'"), std::string::npos) << message;

  // Version 2 with a valid checksum.
  Bytes v2 = EncodeCheckpoint("method=rls", Bytes{1, 2, 3});
  v2[8] = 2;
  const std::uint32_t crc = Crc32(std::span<const std::uint8_t>(v2.data(), v2.size() - 4));
  std::memcpy(v2.data() + v2.size() - 4, &crc, 4);
  WriteAll(path, v2);
  EXPECT_EQ(FailureOf([&] { (void)ReadCheckpointFile(path, "method=rls"); }, &message), CheckpointFailure::kVersion);
  EXPECT_NE(message.find("format version 2, this build reads version 1"), std::string::npos) << message;

  WriteAll(path, Bytes{'t', ',', 'f', 'x', '\n', '0', ',', '1', '\n'});
  EXPECT_EQ(FailureOf([&] { (void)ReadCheckpointFile(path, "method=rls"); }, &message),
            CheckpointFailure::kNotACheckpoint);
  EXPECT_NE(message.find("not a heft checkpoint"), std::string::npos) << message;
}

/// `--resume` from a huge file: a 2 GB file is refused from its size before a
/// byte is read, and an endless stream (/dev/zero) after the 64 MiB a checkpoint may take, not after
/// the memory is full.
TEST(Checkpoint, AHugeFileOrAnEndlessStreamIsRefusedWithoutReadingItAll) {
  const std::string huge = Tmp("huge.ckpt");
  {
    std::ofstream(huge).put('x');
    std::filesystem::resize_file(huge, std::uintmax_t{2} << 30);  // sparse: no disk used
  }
  std::string message;
  EXPECT_EQ(FailureOf([&] { (void)ReadCheckpointFile(huge, "fp"); }, &message), CheckpointFailure::kNotACheckpoint);
  EXPECT_NE(message.find(huge), std::string::npos) << message;
  EXPECT_NE(message.find("larger than 67108864 bytes"), std::string::npos) << message;
  std::filesystem::remove(huge);

  message.clear();
  EXPECT_EQ(FailureOf([&] { (void)ReadCheckpointFile("/dev/zero", "fp"); }, &message),
            CheckpointFailure::kNotACheckpoint);
  EXPECT_NE(message.find("/dev/zero"), std::string::npos) << message;
  EXPECT_NE(message.find("larger than 67108864 bytes"), std::string::npos) << message;
}

TEST(Checkpoint, AFailedWriteLeavesTheOldCheckpoint) {
  const std::string path = Tmp("atomic.ckpt");
  std::filesystem::remove_all(path + ".tmp");
  WriteCheckpointFile(path, "fp", Bytes{1, 2, 3});
  WriteCheckpointFile(path, "fp", Bytes{4, 5, 6});  // replaces
  EXPECT_EQ(ReadCheckpointFile(path, "fp"), (Bytes{4, 5, 6}));

  // The write fails part-way (a file-size limit, in a child: EFBIG with SIGXFSZ ignored): refused,
  // old file intact, no temporary left.
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::signal(SIGXFSZ, SIG_IGN);
    const rlimit limit{1000, 1000};
    ::setrlimit(RLIMIT_FSIZE, &limit);
    std::string why;
    const CheckpointFailure f = FailureOf([&] { WriteCheckpointFile(path, "fp", Bytes(5000, 7)); }, &why);
    ::_exit(f == CheckpointFailure::kIo && why.find(path) != std::string::npos &&
                    why.find("File too large") != std::string::npos
                ? 0
                : 1);
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "status " << status;
  EXPECT_EQ(ReadCheckpointFile(path, "fp"), (Bytes{4, 5, 6}));
  for (const auto& e : std::filesystem::directory_iterator(std::filesystem::path(path).parent_path())) {
    EXPECT_NE(e.path().string().rfind(OutputTemporaryPrefix(path), 0), 0u) << e.path();
  }
  std::string message;

  // A missing directory.
  const std::string nowhere = Tmp("no_such_dir/x.ckpt");
  EXPECT_EQ(FailureOf([&] { WriteCheckpointFile(nowhere, "fp", Bytes{1}); }, &message), CheckpointFailure::kIo);
  EXPECT_NE(message.find("no_such_dir/x.ckpt"), std::string::npos) << message;

  // A read-only directory (meaningless for root, who may write anyway).
  if (::geteuid() != 0) {
    const std::string dir = Tmp("read_only_dir");
    std::filesystem::create_directories(dir);
    WriteCheckpointFile(dir + "/c.ckpt", "fp", Bytes{1, 2});
    ::chmod(dir.c_str(), 0555);
    EXPECT_EQ(FailureOf([&] { WriteCheckpointFile(dir + "/c.ckpt", "fp", Bytes{3}); }), CheckpointFailure::kIo);
    ::chmod(dir.c_str(), 0755);
    EXPECT_EQ(ReadCheckpointFile(dir + "/c.ckpt", "fp"), (Bytes{1, 2}));
  }
}

TEST(Checkpoint, KilledWhileWritingLeavesTheOldOrTheNewCheckpoint) {
  // A child rewrites the checkpoint in a loop (payloads of 64 KiB of one repeated byte, so a torn
  // file would show) and reports its first completed write through a pipe; the parent then
  // SIGKILLs it after a random delay, 20 times, and reads the file each time.
  const std::string path = Tmp("killed.ckpt");
  WriteCheckpointFile(path, "fp", Bytes(65536, 0));
  std::mt19937_64 rng(2024);
  std::uniform_int_distribution<int> delay_us(0, 20000);
  for (int round = 0; round < 20; ++round) {
    int ready[2];
    ASSERT_EQ(::pipe(ready), 0);
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      ::close(ready[0]);
      for (unsigned g = 1;; ++g) {
        try {
          WriteCheckpointFile(path, "fp", Bytes(65536, static_cast<std::uint8_t>(g % 255 + 1)));
        } catch (...) {
          ::_exit(2);
        }
        if (g == 1) {
          const char c = 1;
          if (::write(ready[1], &c, 1) != 1) ::_exit(3);
        }
      }
    }
    ::close(ready[1]);
    char c = 0;
    const bool wrote = ::read(ready[0], &c, 1) == 1;  // blocks until the first write completed
    ::close(ready[0]);
    ::usleep(static_cast<useconds_t>(delay_us(rng)));
    ::kill(child, SIGKILL);
    int status = 0;
    ::waitpid(child, &status, 0);
    ASSERT_TRUE(wrote && WIFSIGNALED(status)) << "the writer failed (exit " << WEXITSTATUS(status) << ")";
    Bytes payload;
    ASSERT_NO_THROW(payload = ReadCheckpointFile(path, "fp")) << "round " << round;
    ASSERT_EQ(payload.size(), 65536U);
    EXPECT_NE(payload[0], 0) << "round " << round;  // at least the child's first write replaced it
    EXPECT_EQ(std::count(payload.begin(), payload.end(), payload[0]), 65536) << "round " << round;
  }
}

}  // namespace
}  // namespace heft
