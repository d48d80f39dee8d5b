// Proves that the per-sample path — regressor, both estimators' Update for 10 and 16 parameters,
// and the sample conditioner — allocates nothing: a counting malloc (which every operator new and
// Eigen allocation goes through), plus Eigen's own run-time check (EIGEN_RUNTIME_NO_MALLOC) for
// the code inlined here, around thousands of calls.
// Eigen checks malloc only through eigen_assert, which NDEBUG (release builds) turns off.
#undef NDEBUG
#define EIGEN_RUNTIME_NO_MALLOC
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <random>

#include "heft/estimation/batch_least_squares.hpp"
#include "heft/pipeline/estimation_session.hpp"
#include "heft/estimation/change_detection.hpp"
#include "heft/estimation/parameter_kalman_filter.hpp"
#include "heft/estimation/recursive_least_squares.hpp"
#include "heft/estimation/recursive_total_least_squares.hpp"
#include "heft/estimation/static_poses.hpp"
#include "heft/model/regressor.hpp"
#include "heft/pipeline/joint_conditioner.hpp"
#include "heft/pipeline/sample_conditioner.hpp"
#include "heft/robot/robot.hpp"
#include "heft/sim/arm_simulator.hpp"
#include "heft/sim/compliant_payload.hpp"
#include "heft/sim/motion_sensors.hpp"
#include "heft/sim/trajectory.hpp"
#include "support/test_payloads.hpp"

namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};
}  // namespace

#if defined(__SANITIZE_ADDRESS__)
// Under AddressSanitizer (scripts/sanitize.sh) the sanitizer owns malloc and free, so they cannot be
// replaced here; its allocator hook sees every heap allocation instead, operator new included.
// Declared here: GCC's libasan exports it, but GCC ships no <sanitizer/allocator_interface.h>.
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*, std::size_t),
                                                        void (*free_hook)(const volatile void*));
namespace {
void CountMalloc(const volatile void*, std::size_t) {
  if (g_counting) ++g_allocations;
}
void IgnoreFree(const volatile void*) {}
const int g_hooks_installed = __sanitizer_install_malloc_and_free_hooks(CountMalloc, IgnoreFree);
}  // namespace
#else
// glibc's allocator entry points; replacing malloc itself in the executable catches every heap
// allocation: operator new, Eigen's aligned_malloc and C code alike.
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* malloc(std::size_t size) {
  if (g_counting) ++g_allocations;
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  if (g_counting) ++g_allocations;
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  if (g_counting) ++g_allocations;
  return __libc_realloc(p, size);
}
}
#endif

namespace heft {
namespace {

/// Counts allocations inside a scope, with Eigen's malloc check armed.
class NoAllocationScope {
 public:
  NoAllocationScope() {
    g_allocations = 0;
    g_counting = true;
    Eigen::internal::set_is_malloc_allowed(false);
  }
  ~NoAllocationScope() {
    Eigen::internal::set_is_malloc_allowed(true);
    g_counting = false;
  }
  long count() const { return g_allocations.load(); }
};

TEST(NoAllocation, TheCounterSeesAnAllocation) {
  // The instrument itself must work, or every other test here would pass vacuously.
  long count = 0;
  int* p = nullptr;
  {
    NoAllocationScope scope;
    p = new int(3);
    count = scope.count();
  }
  EXPECT_EQ(count, 1);
  delete p;
  Eigen::MatrixXd dynamic;
  {
    NoAllocationScope scope;
    Eigen::internal::set_is_malloc_allowed(true);  // Eigen would abort; we want to see the count
    dynamic.resize(20, 20);
    count = scope.count();
  }
  EXPECT_EQ(count, 1);
}

template <int N, typename Estimator>
void RunWithoutAllocation(Estimator& estimator) {
  std::mt19937_64 rng(71);
  const RigidPayload payload = test::RandomPayload(rng);
  const auto samples = test::TrajectorySamples(payload, 5000, 1000.0, 3, 0.05, 0.0025);
  RegressorMatrix<N> Y;
  long accepted = 0;
  {
    NoAllocationScope scope;
    for (const auto& s : samples) {
      Regressor<N>(s.motion, Y);
      accepted += estimator.Update(Y, s.wrench) == UpdateStatus::kOk;
    }
    // Rejections are on the per-sample path too.
    Vec6 bad = samples[0].wrench;
    bad[0] = std::nan("");
    for (int k = 0; k < 100; ++k) accepted -= estimator.Update(Y, bad) != UpdateStatus::kOk;
    EXPECT_EQ(scope.count(), 0);
  }
  EXPECT_EQ(accepted, 5000 - 100);
}

TEST(NoAllocation, BatchUpdate10) {
  BatchLeastSquares<10> e;
  RunWithoutAllocation<10>(e);
}
TEST(NoAllocation, BatchUpdate16) {
  BatchLeastSquares<16> e;
  RunWithoutAllocation<16>(e);
}
TEST(NoAllocation, RlsUpdate10) {
  RecursiveLeastSquares<10> e;
  RunWithoutAllocation<10>(e);
}
TEST(NoAllocation, RlsUpdate16) {
  RecursiveLeastSquaresOptions o;
  o.forgetting = 0.999;
  RecursiveLeastSquares<16> e(o);
  RunWithoutAllocation<16>(e);
}

TEST(NoAllocation, RlsUpdate16DirectionalForgetting) {
  RecursiveLeastSquaresOptions o;
  o.forgetting = 0.999;
  o.forgetting_mode = ForgettingMode::kDirectional;
  RecursiveLeastSquares<16> e(o);
  RunWithoutAllocation<16>(e);
}

/// RecursiveLeastSquares<16>::UpdateHuber (k = 2.5) behind the Update that RunWithoutAllocation calls.
struct HuberRls16 {
  RecursiveLeastSquares<16> rls;
  UpdateStatus Update(const Regressor16& Y, const Vec6& F) noexcept { return rls.UpdateHuber(Y, F, 2.5); }
};
TEST(NoAllocation, RlsUpdateHuber16) {
  HuberRls16 e;
  RunWithoutAllocation<16>(e);
}

RecursiveTotalLeastSquaresOptions NoisyRegressorOptions() {
  RecursiveTotalLeastSquaresOptions o;
  o.sigma_specific_force = 0.05;
  o.sigma_angular_velocity = 0.01;
  o.sigma_angular_acceleration = 1.0;
  return o;
}
TEST(NoAllocation, RtlsUpdate10) {
  RecursiveTotalLeastSquares<10> e(NoisyRegressorOptions());
  RunWithoutAllocation<10>(e);
}
TEST(NoAllocation, RtlsUpdate16) {
  auto o = NoisyRegressorOptions();
  o.forgetting = 0.999;
  o.iterations = 3;
  RecursiveTotalLeastSquares<16> e(o);
  RunWithoutAllocation<16>(e);
}
TEST(NoAllocation, RtlsCovarianceAndNoiseRatio) {
  std::mt19937_64 rng(74);
  RecursiveTotalLeastSquares<16> e(NoisyRegressorOptions());
  for (const auto& s : test::TrajectorySamples(test::RandomPayload(rng), 500, 100.0, 2)) {
    (void)e.Update(BiasedRegressor(s.motion), s.wrench);
  }
  NoAllocationScope scope;
  const ParamMatrix<16> P = e.covariance();
  const double mu = e.noise_ratio();
  EXPECT_EQ(scope.count(), 0);
  EXPECT_TRUE(P.allFinite());
  EXPECT_TRUE(std::isfinite(mu));
}

/// The Kalman filter's Update takes dt; the same per-sample run otherwise.
template <int N>
struct KalmanAtFixedRate {
  ParameterKalmanFilter<N> filter;
  UpdateStatus Update(const RegressorMatrix<N>& Y, const Vec6& F) noexcept { return filter.Update(Y, F, 1e-3); }
};
ParameterKalmanFilterOptions DriftingOptions() {
  ParameterKalmanFilterOptions o;
  o.process_noise = {1e-3, 1e-4, 1e-5, 0.02, 0.001};  // the prediction step runs on every block
  return o;
}
/// The solve when read (information_solve.hpp): Update, Solve and every accessor that may solve,
/// in a pattern that leaves samples pending, solves full blocks, and reads mid-block.
template <int N, typename Estimator, typename UpdateFn>
void ReadWhileUpdatingWithoutAllocation(Estimator& estimator, UpdateFn update) {
  std::mt19937_64 rng(73);
  const auto samples = test::TrajectorySamples(test::RandomPayload(rng), 3000, 1000.0, 5, 0.05, 0.0025);
  RegressorMatrix<N> Y;
  double sink = 0.0;
  {
    NoAllocationScope scope;
    for (std::size_t k = 0; k < samples.size(); ++k) {
      Regressor<N>(samples[k].motion, Y);
      ASSERT_EQ(update(estimator, Y, samples[k].wrench), UpdateStatus::kOk);
      if (k % 37 == 0) sink += estimator.theta()[0];
      if (k % 101 == 0) sink += estimator.covariance()(0, 0) + estimator.information()(0, 0);
      if (k % 53 == 0) sink += static_cast<double>(estimator.samples_used() + estimator.samples_rejected());
      if (k % 71 == 0) ASSERT_EQ(estimator.Solve(), UpdateStatus::kOk);
    }
    EXPECT_EQ(scope.count(), 0);
  }
  EXPECT_TRUE(std::isfinite(sink));
  EXPECT_EQ(estimator.samples_used(), samples.size());
}
TEST(NoAllocation, RlsSolveWhenRead) {
  const auto update = [](auto& e, const auto& Y, const Vec6& F) { return e.Update(Y, F); };
  RecursiveLeastSquaresOptions o;
  o.forgetting = 0.999;
  RecursiveLeastSquares<10> e10(o);
  ReadWhileUpdatingWithoutAllocation<10>(e10, update);
  RecursiveLeastSquares<16> e16;
  ReadWhileUpdatingWithoutAllocation<16>(e16, update);
  RecursiveLeastSquares<16> huber(o);
  ReadWhileUpdatingWithoutAllocation<16>(huber, [](auto& e, const auto& Y, const Vec6& F) { return e.UpdateHuber(Y, F, 2.5); });
}
TEST(NoAllocation, KalmanSolveWhenRead) {
  ParameterKalmanFilter<10> still;
  ReadWhileUpdatingWithoutAllocation<10>(still, [](auto& e, const auto& Y, const Vec6& F) { return e.Update(Y, F, 1e-3); });
  ParameterKalmanFilter<16> drifting(DriftingOptions());
  ReadWhileUpdatingWithoutAllocation<16>(drifting, [](auto& e, const auto& Y, const Vec6& F) { return e.Update(Y, F, 1e-3); });
}

TEST(NoAllocation, KalmanUpdate10) {
  KalmanAtFixedRate<10> e{ParameterKalmanFilter<10>(DriftingOptions())};
  RunWithoutAllocation<10>(e);
}
TEST(NoAllocation, KalmanUpdate16) {
  KalmanAtFixedRate<16> e{ParameterKalmanFilter<16>(DriftingOptions())};
  RunWithoutAllocation<16>(e);
  NoAllocationScope scope;
  const ParamMatrix<16> P = e.filter.covariance();
  EXPECT_EQ(scope.count(), 0);
  EXPECT_TRUE(P.allFinite());
}

/// The change detector on one payload, then another: converging, calibrating, monitoring, the
/// alarm, the restart's replay of the buffer and the classification all inside the scope.
template <int N>
void ChangeDetectorWithoutAllocation() {
  std::mt19937_64 rng(75);
  const RigidPayload a = test::GripperClassPayload(rng), b = test::GripperClassPayload(rng);
  const auto before = test::TrajectorySamples(a, 3000, 1000.0, 4, 0.05, 0.0025, 11);
  const auto after = test::TrajectorySamples(b, 3000, 1000.0, 4, 0.05, 0.0025, 12);
  ChangeDetector<N> detector;
  RegressorMatrix<N> Y;
  long rejected = 0;
  {
    NoAllocationScope scope;
    double t = 0.0;
    for (const auto* samples : {&before, &after}) {
      for (const auto& s : *samples) {
        Regressor<N>(s.motion, Y);
        (void)detector.Update(t, Y, s.wrench);
        t += 1e-3;
      }
    }
    Vec6 bad = before[0].wrench;
    bad[0] = std::nan("");
    for (int k = 0; k < 100; ++k) rejected += detector.Update(t, Y, bad).status != UpdateStatus::kOk;
    EXPECT_EQ(scope.count(), 0);
  }
  EXPECT_EQ(rejected, 100);
  ASSERT_EQ(detector.changes_detected(), 1u);  // the restart path ran
  EXPECT_GT(detector.events()[0].samples_replayed, 0u);
  EXPECT_NE(detector.events()[0].kind, PayloadChange::kPending);  // and the classification
}
TEST(NoAllocation, ChangeDetector10) { ChangeDetectorWithoutAllocation<10>(); }
TEST(NoAllocation, ChangeDetector16) { ChangeDetectorWithoutAllocation<16>(); }

// The whole per-sample path of heft live with --detect-changes: EstimationSession::Push through the
// stuck-reading monitor, the conditioner, the change detector and the estimators, across a payload
// change whose alarm restarts every estimator from the detector's buffer (restart_on_change).
TEST(NoAllocation, EstimationSessionPushAcrossAChangeThatRestartsTheEstimate) {
  std::mt19937_64 rng(72);
  const RigidPayload first = test::RandomPayload(rng);
  RigidPayload second = first;
  second.mass += 0.5;
  std::vector<LogSample> samples;
  for (const RigidPayload& p : {first, second}) {
    const double t0 = samples.empty() ? 0.0 : samples.back().t + 0.001;
    for (const auto& s : test::TrajectorySamples(p, 4000, 1000.0, 3, 0.05, 0.0025, samples.size() + 5)) {
      LogSample l;
      l.t = t0 + s.t;
      l.wrench = s.wrench;
      l.specific_force_S = s.motion.specific_force_S;
      l.w_WS_S = s.motion.w_WS_S;
      l.alpha_WS_S = s.motion.alpha_WS_S;
      samples.push_back(l);
    }
  }
  for (const auto method : {EstimationMethod::kRls, EstimationMethod::kBatch}) {
    LogEstimationOptions o;
    o.method = method;
    o.detect_changes = true;
    o.restart_on_change = true;
    StreamLayout layout;
    layout.has_angular_acceleration = true;
    EstimationSession session(o, layout, "memory");
    std::size_t k = 0;
    for (; k < EstimationSession::kRateSamples + 10; ++k) session.Push(samples[k]);  // starts the chain (allocates)
    {
      NoAllocationScope scope;
      for (; k < samples.size(); ++k) session.Push(samples[k]);
      EXPECT_EQ(scope.count(), 0) << ToString(method);
    }
    const EstimationResult r = session.Result({});
    ASSERT_EQ(r.change_detection.changes.size(), 1u);
    EXPECT_NEAR(r.change_detection.estimate_from_t, samples[4000].t, 0.05);
    EXPECT_NEAR(r.phi.mass(), second.mass, 0.01 * second.mass);
  }
}

// The per-sample path with the offset drift model (--bias-drift: the 22-parameter accumulators and
// the residual-trend bins of the offset_drift test).
TEST(NoAllocation, EstimationSessionPushWithTheOffsetDriftModel) {
  std::mt19937_64 rng(74);
  const RigidPayload payload = test::RandomPayload(rng);
  std::vector<LogSample> samples;
  for (const auto& s : test::TrajectorySamples(payload, 6000, 1000.0, 3, 0.05, 0.0025, 9)) {
    LogSample l;
    l.t = s.t;
    l.wrench = s.wrench + Vec6::Constant(0.1 * s.t);
    l.specific_force_S = s.motion.specific_force_S;
    l.w_WS_S = s.motion.w_WS_S;
    l.alpha_WS_S = s.motion.alpha_WS_S;
    samples.push_back(l);
  }
  LogEstimationOptions o;
  o.bias = o.bias_drift = true;
  StreamLayout layout;
  layout.has_angular_acceleration = true;
  EstimationSession session(o, layout, "memory");
  std::size_t k = 0;
  for (; k < EstimationSession::kRateSamples + 10; ++k) session.Push(samples[k]);  // starts the chain (allocates)
  {
    NoAllocationScope scope;
    for (; k < samples.size(); ++k) session.Push(samples[k]);
    EXPECT_EQ(scope.count(), 0);
  }
  const EstimationResult r = session.Result({});
  ASSERT_TRUE(r.bias_drift.has_value());
  EXPECT_NEAR(r.bias_drift->rate[2], 0.1, 0.01);
}

TEST(NoAllocation, BatchEstimateForTraces) {
  std::mt19937_64 rng(72);
  BatchLeastSquares<16> e;
  for (const auto& s : test::TrajectorySamples(test::RandomPayload(rng), 500, 100.0, 2)) {
    (void)e.Update(BiasedRegressor(s.motion), s.wrench);
  }
  NoAllocationScope scope;
  const Vector16d theta = e.Estimate();
  EXPECT_EQ(scope.count(), 0);
  EXPECT_TRUE(theta.allFinite());
}

TEST(NoAllocation, SampleConditionerWithFilterAndDerivative) {
  std::mt19937_64 rng(73);
  const auto samples = test::TrajectorySamples(test::RandomPayload(rng), 5000, 1000.0, 3);
  SampleConditionerOptions o;
  o.derive_angular_acceleration = true;
  SampleConditioner conditioner(o);
  ConditionedSample out;
  int ready = 0;
  NoAllocationScope scope;
  for (const auto& s : samples) {
    const LogSample in{s.t, s.wrench, s.motion.specific_force_S, s.motion.w_WS_S, Vec3::Zero()};
    ready += conditioner.Push(in, out) == ConditionerStatus::kReady;
  }
  EXPECT_EQ(scope.count(), 0);
  EXPECT_GT(ready, 4800);
}

}  // namespace
}  // namespace heft

namespace heft {
namespace {

RobotModel SevenJointArm() {
  RobotModel m;
  m.convention = DhConvention::kModified;
  const double a[7] = {0, 0, 0, 0.0825, -0.0825, 0, 0.088};
  const double d[7] = {0.333, 0, 0.316, 0, 0.384, 0, 0};
  const double alpha[7] = {0, -1.5707963267948966, 1.5707963267948966, 1.5707963267948966, -1.5707963267948966,
                           1.5707963267948966, 1.5707963267948966};
  for (int i = 0; i < 7; ++i) {
    LinkParameters l;
    l.a = a[i];
    l.d = d[i];
    l.alpha = alpha[i];
    l.mass = 1.0 + i;
    l.com = Vec3(0.01, 0.02, -0.03);
    l.inertia_com = Vec3(0.01, 0.02, 0.015).asDiagonal();
    m.links.push_back(l);
  }
  return m;
}

TEST(NoAllocation, RobotKinematicsAndDynamics) {
  const Robot robot(SevenJointArm());
  RobotData data;
  JointVector q = JointVector::Constant(7, 0.3), dq = JointVector::Constant(7, -0.2), ddq = JointVector::Constant(7, 0.5);
  JointVector tau;
  JointMatrix M;
  Jacobian J;
  double sink = 0.0;
  NoAllocationScope scope;
  for (int k = 0; k < 1000; ++k) {
    q[k % 7] += 1e-3;
    sink += robot.SensorMotionFromJointState(q, dq, ddq, data).alpha_BS_S.x();
    robot.InverseDynamics(q, dq, ddq, Vec6::Constant(0.1), data, tau);
    robot.MassMatrix(q, data, M);
    robot.SensorJacobian(q, data, J);
    sink += tau[0] + M(1, 1) + J(0, 0);
  }
  EXPECT_EQ(scope.count(), 0);
  EXPECT_TRUE(std::isfinite(sink));
}

TEST(NoAllocation, JointSpacePathFromLogSampleToEstimatorUpdate) {
  const Robot robot(SevenJointArm());
  JointConditionerOptions o;  // positions only: filter and derivatives on
  JointSampleConditioner conditioner(robot, o);
  RecursiveLeastSquares<16> rls;
  LogSample in;
  in.q.setZero(7);
  ConditionedSample out;
  int updates = 0;
  NoAllocationScope scope;
  for (int k = 0; k < 3000; ++k) {
    in.t = k * 1e-3;
    for (int j = 0; j < 7; ++j) in.q[j] = 0.5 * std::sin(0.7 * in.t * (j + 1));
    in.wrench << 1, 2, 3, 0.1, 0.2, 0.3;
    if (conditioner.Push(in, out) == ConditionerStatus::kReady) {
      Regressor16 Y;
      Y.leftCols<10>() = out.Y;
      Y.rightCols<6>().setIdentity();
      updates += rls.Update(Y, out.F) == UpdateStatus::kOk;
    }
  }
  EXPECT_EQ(scope.count(), 0);
  EXPECT_GT(updates, 2900);
}

// The simulator's per-step pieces: trajectories, the compliant item, the sensor models and a whole
// RK4 step of the arm (which a hardware-in-the-loop user would run at the sensor's rate).
TEST(NoAllocation, SimulatorStepTrajectoriesAndSensorModels) {
  const RobotModel model = SevenJointArm();
  FourierSpec spec;
  spec.dof = 7;
  FourierTrajectory fourier = FourierTrajectory::Random(spec, JointVector::Zero(7), 3);
  std::vector<JointVector> waypoints{JointVector::Zero(7), JointVector::Constant(7, 0.4), JointVector::Constant(7, -0.2)};
  const StopAndGoTrajectory stop_and_go(model, waypoints);
  const SineTrajectory sine(JointVector::Zero(7), 6, 0.3, 1.0, 10.0, 2.0);

  CompliantPayload item;
  item.tool = RigidPayload{0.5, Vec3(0, 0, 0.05), Vec3(1e-3, 1e-3, 5e-4).asDiagonal()};
  item.pivot_S = Vec3(0, 0, 0.1);
  item.mass = 0.3;
  item.com_A = Vec3(0, 0, -0.06);
  item.inertia_com = Vec3(4e-4, 4e-4, 1e-4).asDiagonal();
  item.stiffness = 2.0 * Mat3::Identity();
  item.damping = 0.02 * Mat3::Identity();
  ArmSimulator arm(model, item, WithPayload(model, item.RigidAtRest()), ComputedTorqueGains::CriticallyDamped(7, 20.0),
                   1000.0);
  arm.Start([&fourier](double t, JointVector& q, JointVector& dq, JointVector& ddq) { fourier.Evaluate(t, q, dq, ddq); });

  EncoderModel encoder(EncoderPreset("abs-20bit", 7), 5);
  ImuModel imu(ImuPreset("bmi088"), 6);
  ImuReading imu_reading;
  JointVector q, dq, ddq, q_read;
  double sink = 0.0;
  NoAllocationScope scope;
  for (int k = 0; k < 1000; ++k) {
    const double t = 0.01 * k;
    fourier.Evaluate(t, q, dq, ddq);
    sink += q[0] + ddq[6];
    stop_and_go.Evaluate(t, q, dq, ddq);
    sine.Evaluate(t, q, dq, ddq);
    sink += q[6];
    if (!arm.Step()) break;
    const CompliantDynamics d = EvaluateCompliant(item, arm.state().item, arm.state().sensor);
    sink += d.F_S[2] + arm.state().F_S[0];
    if (encoder.Sample(arm.state().q, q_read)) sink += q_read[0];
    if (imu.Sample(arm.state().t, arm.state().sensor, imu_reading)) sink += imu_reading.w_WI_I.x();
  }
  EXPECT_EQ(scope.count(), 0);
  EXPECT_TRUE(std::isfinite(sink));
}

}  // namespace
}  // namespace heft

#include "heft/pipeline/compensation.hpp"

namespace heft {
namespace {

// Payload compensation's per-sample path: the conditioner (filtering, deriving α), then the
// compensator's contact and std from a 16×16 covariance, and the raw-reading form.
TEST(NoAllocation, PayloadCompensationPerSample) {
  std::mt19937_64 rng(79);
  const RigidPayload payload = test::RandomPayload(rng);
  const auto samples = test::TrajectorySamples(payload, 5000, 1000.0, 3, 0.05, 0.0025);
  CompensationPayload p;
  p.phi = test::ParametersOf(payload);
  p.bias = Vec6::Constant(0.1);
  p.covariance = Eigen::MatrixXd::Identity(16, 16) * 1e-6;
  const PayloadCompensator compensator(p, {1.0, true});
  SampleConditionerOptions o;
  o.derive_angular_acceleration = true;
  SampleConditioner conditioner(o);
  ConditionedSample conditioned;
  CompensatedSample out;
  Vec6 sum = Vec6::Zero(), raw_sum = Vec6::Zero(), contact;
  int ready = 0;
  {
    NoAllocationScope scope;
    LogSample in;
    for (const auto& s : samples) {
      in.t = s.t;
      in.wrench = s.wrench;
      in.specific_force_S = s.motion.specific_force_S;
      in.w_WS_S = s.motion.w_WS_S;
      if (conditioner.Push(in, conditioned) == ConditionerStatus::kReady) {
        compensator.Compensate(conditioned, out);
        sum += out.contact;
        ++ready;
      }
      compensator.Compensate(s.wrench, RigidRegressor(s.motion), contact);
      raw_sum += contact;
    }
    EXPECT_EQ(scope.count(), 0);
  }
  EXPECT_GT(ready, 4800);
  // No contact in these samples: what is left is the noise minus the subtracted bias.
  EXPECT_LT((raw_sum / 5000.0 + Vec6::Constant(0.1)).cwiseAbs().maxCoeff(), 0.01);
  EXPECT_LT((sum / ready + Vec6::Constant(0.1)).cwiseAbs().maxCoeff(), 0.01);
  EXPECT_GT(out.std.minCoeff(), 0.0);
}

// StaticPoseEstimator::Update on the per-sample path: rows within a pose (Welford), rows that close
// a pose and open the next, and rejected rows.
template <int N>
void StaticPosesWithoutAllocation() {
  std::mt19937_64 rng(73);
  std::normal_distribution<double> normal(0.0, 1.0);
  StaticPoseEstimator<N> estimator;
  const Vec3 directions[4] = {Vec3(0, 0, 9.81), Vec3(9.81, 0, 0), Vec3(0, 9.81, 0), Vec3(0, 6.94, 6.94)};
  long accepted = 0, rejected = 0;
  {
    NoAllocationScope scope;
    for (int k = 0; k < 4000; ++k) {
      const Vec3 s = directions[(k / 100) % 4] + 0.02 * Vec3(normal(rng), normal(rng), normal(rng));
      Vec6 F;
      F << 1.5 * s, 0.1, -0.2, 0.05;
      accepted += estimator.Update(s, F) == UpdateStatus::kOk;
      if (k % 40 == 0) {
        Vec6 bad = F;
        bad[2] = std::nan("");
        rejected += estimator.Update(s, bad) != UpdateStatus::kOk;
      }
    }
    EXPECT_EQ(scope.count(), 0);
  }
  EXPECT_EQ(accepted, 4000);
  EXPECT_EQ(rejected, 100);
  EXPECT_EQ(estimator.poses(), 40u);
  EXPECT_NEAR(estimator.Solve().theta[kMass], 1.5, 1e-3);
}
TEST(NoAllocation, StaticPoseUpdate10) { StaticPosesWithoutAllocation<10>(); }
TEST(NoAllocation, StaticPoseUpdate16) { StaticPosesWithoutAllocation<16>(); }

// The static-pose chain of EstimationSession::Push (--static): the health monitor, the specific
// force (logged, or from the robot's kinematics at q) and StaticPoseEstimator, with and without
// offsets.
TEST(NoAllocation, EstimationSessionPushOfStaticPoses) {
  const RobotModel model = SevenJointArm();
  const Robot robot(model);
  RobotData data;
  for (const bool joint : {false, true}) {
    for (const bool bias : {false, true}) {
      LogEstimationOptions o;
      o.static_poses = true;
      o.bias = bias;
      StreamLayout layout;
      if (joint) {
        o.robot = model;
        layout.joint_count = 7;
      }
      EstimationSession session(o, layout, "memory");
      std::vector<LogSample> samples;
      const JointVector zero = JointVector::Zero(7);
      for (int k = 0; k < 3000; ++k) {
        LogSample l;
        l.t = k * 1e-3;
        JointVector q = JointVector::Constant(7, 0.3 * (k / 500));
        const Vec3 s = robot.SensorMotionFromJointState(q, zero, zero, data, false).motion().specific_force_S;
        if (joint) {
          l.q = q;
          l.dq = zero;
          l.ddq = zero;
        } else {
          l.specific_force_S = s;
        }
        l.wrench << 1.2 * s, 0.05, -0.02, 0.01;
        samples.push_back(l);
      }
      std::size_t k = 0;
      for (; k < EstimationSession::kRateSamples + 10; ++k) session.Push(samples[k]);  // starts the chain (allocates)
      {
        NoAllocationScope scope;
        for (; k < samples.size(); ++k) session.Push(samples[k]);
        EXPECT_EQ(scope.count(), 0) << "joint " << joint << " bias " << bias;
      }
      const EstimationResult r = session.Result({});
      EXPECT_TRUE(r.static_poses.enabled);
      EXPECT_NEAR(r.phi.mass(), 1.2, 1e-6) << "joint " << joint << " bias " << bias;
    }
  }
}

}  // namespace
}  // namespace heft
