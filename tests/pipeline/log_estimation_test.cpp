#include "heft/pipeline/log_estimation.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sstream>

#include "heft/io/csv_log.hpp"
#include "heft/io/result_json.hpp"
#include "heft/model/regressor.hpp"
#include "heft/sim/synthetic_log.hpp"
#include "heft/pipeline/auto_cutoff.hpp"
#include "heft/pipeline/estimation_session.hpp"
#include "heft/pipeline/sample_conditioner.hpp"
#include "heft/signal/spectrum.hpp"
#include "heft/signal/zero_phase_filter.hpp"
#include "heft/spatial/so3.hpp"
#include "heft/robot/robot_loader.hpp"
#include "heft/sim/payload_source.hpp"
#include "heft/sim/simulation.hpp"
#include "heft/sim/trajectory.hpp"
#include "support/joint_log.hpp"
#include "support/test_payloads.hpp"
#include "support/test_tmp.hpp"

namespace heft {
namespace {

/// A file of this test's own (tests/support/test_tmp.hpp).
using ::heft::test::TestTmpPath;

SyntheticLogOptions NoiseFree() {
  SyntheticLogOptions o;
  o.duration_s = 10.0;
  o.rate_hz = 500.0;
  o.sigma_force = o.sigma_torque = o.sigma_accel = o.sigma_gyro = o.sigma_angular_accel = 0.0;
  return o;
}

double RelativeInertiaError(const InertialParameters& p, const RigidPayload& truth) {
  return (p.inertia_com() - truth.I_Cm_S).norm() / truth.I_Cm_S.norm();
}

TEST(LogEstimation, NoiseFreeLogIsRecoveredTo1e8ByBothMethods) {
  std::mt19937_64 rng(61);
  const RigidPayload payload = test::RandomPayload(rng);
  const std::string log = TestTmpPath("noise_free.csv");
  WriteSyntheticLog(log, payload, NoiseFree());
  const Vector10d truth = test::ParametersOf(payload).vector();
  for (auto method : {EstimationMethod::kBatch, EstimationMethod::kRls}) {
    LogEstimationOptions o;
    o.method = method;
    const EstimationResult r = EstimateFromLog(log, o);
    EXPECT_LT((r.phi.vector() - truth).cwiseAbs().maxCoeff(), 1e-8) << ToString(method);
    EXPECT_EQ(r.samples_used, 5001u);
    EXPECT_EQ(r.samples_rejected, 0u);
    EXPECT_FALSE(r.filtered);
    EXPECT_TRUE(r.consistency.consistent());
    EXPECT_TRUE(r.excitation.full_rank());
  }
}

TEST(LogEstimation, NoiseFreeImuLogNeedsNoAngularAcceleration) {
  std::mt19937_64 rng(62);
  const RigidPayload payload = test::RandomPayload(rng);
  SyntheticLogOptions so = NoiseFree();
  so.imu_style = true;
  const std::string log = TestTmpPath("noise_free_imu.csv");
  WriteSyntheticLog(log, payload, so);
  const EstimationResult r = EstimateFromLog(log, {});
  EXPECT_TRUE(r.filtered);
  EXPECT_TRUE(r.derived_angular_acceleration);
  // Filtering is exact for the linear model; what is left is the central difference's error.
  EXPECT_NEAR(r.phi.mass(), payload.mass, 1e-6 * payload.mass);
  EXPECT_LT((r.phi.com() - payload.p_SoCm_S).norm(), 1e-6);
  EXPECT_LT(RelativeInertiaError(r.phi, payload), 1e-4);
  // The filter's fill and drain lose a few samples at the ends, and only there.
  EXPECT_EQ(r.samples_used + r.samples_filter_edge, 5001u);
  EXPECT_LT(r.samples_filter_edge, 100u);
}

TEST(LogEstimation, BiasIsEstimatedInTheLogsSignConvention) {
  std::mt19937_64 rng(63);
  const RigidPayload payload = test::RandomPayload(rng);
  SyntheticLogOptions so = NoiseFree();
  so.bias << 2.0, -1.0, 0.5, 0.04, -0.02, 0.03;
  for (double sign : {1.0, -1.0}) {
    so.wrench_sign = sign;
    const std::string log = TestTmpPath("bias.csv");
    WriteSyntheticLog(log, payload, so);
    LogEstimationOptions o;
    o.bias = true;
    o.wrench_sign = sign;
    const EstimationResult r = EstimateFromLog(log, o);
    ASSERT_TRUE(r.bias.has_value());
    EXPECT_LT((*r.bias - so.bias).cwiseAbs().maxCoeff(), 1e-8) << "sign " << sign;
    EXPECT_LT((r.phi.vector() - test::ParametersOf(payload).vector()).cwiseAbs().maxCoeff(), 1e-8);
  }
}

TEST(LogEstimation, WrongWrenchSignGivesANegativeMass) {
  std::mt19937_64 rng(64);
  const RigidPayload payload = test::RandomPayload(rng);
  SyntheticLogOptions so = NoiseFree();
  so.wrench_sign = -1.0;
  const std::string log = TestTmpPath("negative.csv");
  WriteSyntheticLog(log, payload, so);
  const EstimationResult wrong = EstimateFromLog(log, {});
  EXPECT_NEAR(wrong.phi.mass(), -payload.mass, 1e-8);
  EXPECT_FALSE(wrong.consistency.consistent());
  EXPECT_FALSE(wrong.warnings.empty());
  LogEstimationOptions o;
  o.wrench_sign = -1.0;
  EXPECT_NEAR(EstimateFromLog(log, o).phi.mass(), payload.mass, 1e-8);
}

TEST(LogEstimation, SkippedRowsChangeNoEstimate) {
  std::mt19937_64 rng(65);
  const RigidPayload payload = test::RandomPayload(rng);
  SyntheticLogOptions so;  // noisy
  so.duration_s = 4.0;
  const std::string clean = TestTmpPath("clean.csv");
  WriteSyntheticLog(clean, payload, so);
  // Insert bad rows: a text value, NaN, Inf, a duplicated and a backwards timestamp, too few fields.
  std::ifstream in(clean);
  const std::string dirty = TestTmpPath("dirty.csv");
  std::ofstream out(dirty);
  std::string line, previous;
  int n = 0, inserted = 0;
  while (std::getline(in, line)) {
    out << line << '\n';
    if (n > 0 && n % 400 == 0) {
      std::string bad = line;
      switch (inserted % 5) {
        case 0: bad = line.substr(0, line.find(',') + 1) + "abc" + line.substr(line.find(',', line.find(',') + 1)); break;
        case 1: bad = line.substr(0, line.find(',') + 1) + "nan" + line.substr(line.find(',', line.find(',') + 1)); break;
        case 2: bad = line.substr(0, line.find(',') + 1) + "inf" + line.substr(line.find(',', line.find(',') + 1)); break;
        case 3: bad = previous; break;  // time goes backwards
        case 4: bad = line.substr(0, line.rfind(',')); break;  // a field short
      }
      out << bad << '\n';
      out << line << '\n';  // a duplicated timestamp
      inserted += 1;
    }
    previous = line;
    ++n;
  }
  out.close();
  for (auto method : {EstimationMethod::kBatch, EstimationMethod::kRls}) {
    LogEstimationOptions o;
    o.method = method;
    const EstimationResult a = EstimateFromLog(clean, o);
    const EstimationResult b = EstimateFromLog(dirty, o);
    EXPECT_EQ(a.phi.vector(), b.phi.vector());  // bit for bit
    EXPECT_EQ(b.rows_skipped, 2u * inserted);
    EXPECT_EQ(b.samples_rejected, 2u * inserted);
    EXPECT_EQ(b.samples_used, a.samples_used);
  }
  LogEstimationOptions strict;
  strict.strict = true;
  EXPECT_THROW(EstimateFromLog(dirty, strict), LogFormatError);
}

TEST(LogEstimation, TraceRecordsTheEstimateOverTime) {
  std::mt19937_64 rng(66);
  const RigidPayload payload = test::RandomPayload(rng);
  const std::string log = TestTmpPath("trace_in.csv");
  WriteSyntheticLog(log, payload, NoiseFree());
  for (auto method : {EstimationMethod::kBatch, EstimationMethod::kRls}) {
    LogEstimationOptions o;
    o.method = method;
    o.trace_path = TestTmpPath("trace.csv");
    o.trace_interval_s = 0.1;
    (void)EstimateFromLog(log, o);
    std::ifstream trace(o.trace_path);
    std::string header, line, last;
    std::getline(trace, header);
    EXPECT_EQ(header,
              "t,m,mcx,mcy,mcz,Ixx,Ixy,Ixz,Iyy,Iyz,Izz,mass,cx,cy,cz,std_m,std_mcx,std_mcy,std_mcz,std_Ixx,std_Ixy,"
              "std_Ixz,std_Iyy,std_Iyz,std_Izz,std_mass,std_cx,std_cy,std_cz,res_fx,res_fy,res_fz,res_tx,res_ty,res_tz,"
              "condition_number");
    int rows = 0;
    std::vector<std::vector<std::string>> table;
    while (std::getline(trace, line)) {
      std::vector<std::string> fields;
      std::stringstream ss(line);
      std::string field;
      while (std::getline(ss, field, ',')) fields.push_back(field);
      table.push_back(fields);
      ++rows;
    }
    EXPECT_NEAR(rows, 100, 2);
    ASSERT_GE(table.size(), 10u);
    // The last row holds the final estimate.
    const std::vector<std::string>& last_row = table.back();
    ASSERT_EQ(last_row.size(), 36u);
    EXPECT_NEAR(std::stod(last_row[1]), payload.mass, 1e-6);
    // Noise-free: a-priori residuals vanish once the estimate has converged; the excitation's
    // condition number is finite and the mass's std shrinks as data come in.
    for (int c = 29; c < 35; ++c) EXPECT_LT(std::stod(last_row[static_cast<std::size_t>(c)]), 1e-6) << "column " << c;
    EXPECT_GT(std::stod(last_row[35]), 1.0);
    EXPECT_LT(std::stod(last_row[35]), 1e8);
    if (method == EstimationMethod::kRls) {
      const double early = std::stod(table[5][25]), late = std::stod(last_row[25]);
      EXPECT_GE(late, 0.0);
      EXPECT_LE(late, early);
    }
  }
}

TEST(LogEstimation, HeaderOnlyAndMissingFilesAreErrors) {
  const std::string header_only = TestTmpPath("header_only.csv");
  std::ofstream(header_only) << "t,fx,fy,fz,tx,ty,tz,sx,sy,sz,wx,wy,wz\n";
  try {
    (void)EstimateFromLog(header_only, {});
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no usable data rows"), std::string::npos) << e.what();
  }
  EXPECT_THROW(EstimateFromLog(TestTmpPath("does_not_exist.csv"), {}), LogFormatError);
  LogEstimationOptions bad;
  bad.forgetting = 0.0;
  EXPECT_THROW(EstimateFromLog(header_only, bad), std::invalid_argument);
}

TEST(SampleConditioner, FilteredSamplesObeyTheLinearModelExactly) {
  // G(F) = G(Y)·φ: with measured α and the filter on, the model holds to rounding error.
  std::mt19937_64 rng(67);
  const RigidPayload payload = test::RandomPayload(rng);
  const Vector10d phi = test::ParametersOf(payload).vector();
  SampleConditionerOptions o;
  o.filter = true;
  o.cutoff_hz = 5.0;
  o.rate_hz = 1000.0;
  SampleConditioner conditioner(o);
  ConditionedSample out;
  int ready = 0;
  double worst = 0.0, worst_derived = 0.0;
  SampleConditionerOptions od = o;
  od.derive_angular_acceleration = true;
  SampleConditioner derived(od);
  for (const auto& s : test::TrajectorySamples(payload, 3000, 1000.0, 8)) {
    LogSample in{s.t, s.wrench, s.motion.specific_force_S, s.motion.w_WS_S, s.motion.alpha_WS_S};
    if (conditioner.Push(in, out) == ConditionerStatus::kReady) {
      ++ready;
      worst = std::max(worst, (out.F - out.Y * phi).norm() / out.F.norm());
    }
    in.alpha_WS_S.setZero();  // must not be used
    if (derived.Push(in, out) == ConditionerStatus::kReady) {
      worst_derived = std::max(worst_derived, (out.F - out.Y * phi).norm() / out.F.norm());
    }
  }
  EXPECT_EQ(ready, 3000 - 3 * (conditioner.filter_length() - 1));
  EXPECT_LT(worst, 1e-12);
  EXPECT_LT(worst_derived, 1e-5);
  EXPECT_GT(worst_derived, 0.0);
}

/// The conditioner as it was before it filtered 12 signals: all 70 entries of [t − t0; F; vec(Y₀);
/// ω or α] through the cascade, here as twelve cascades of 6 channels (the filter works channel by
/// channel, so that is the same arithmetic), then α's terms added to the filtered Y₀.
class FullVectorConditioner {
 public:
  explicit FullVectorConditioner(const SampleConditionerOptions& o)
      : o_(o), clock_(o.gap_factor / o.rate_hz) {
    const int length = MovingAverageLengthForCutoff(o.cutoff_hz, o.rate_hz);
    for (int c = 0; c < 12; ++c) filters_.emplace_back(length);
  }
  bool Push(const LogSample& in, ConditionedSample& out) {
    using V = Eigen::Matrix<double, 72, 1>;
    if (clock_.Advance(in.t)) {
      for (auto& f : filters_) f.Reset();
      count_ = 0;
    }
    V x = V::Zero();
    x[0] = in.t - clock_.origin();
    x.segment<6>(1) = o_.wrench_sign * in.wrench;
    const Regressor10 Y0 = RigidRegressor(SensorMotion{in.specific_force_S, in.w_WS_S, Vec3::Zero()});
    x.segment<60>(7) = Eigen::Map<const Eigen::Matrix<double, 60, 1>>(Y0.data());
    x.segment<3>(67) = o_.derive_angular_acceleration ? in.w_WS_S : in.alpha_WS_S;
    V y;
    bool ready = true;
    for (int c = 0; c < 12; ++c) {
      Eigen::Matrix<double, 6, 1> yc;
      ready = filters_[static_cast<std::size_t>(c)].Push(x.segment<6>(6 * c), yc) && ready;
      y.segment<6>(6 * c) = yc;
    }
    if (!ready) return false;
    V center;
    Vec3 alpha;
    if (o_.derive_angular_acceleration) {
      window_[0] = window_[1];
      window_[1] = window_[2];
      window_[2] = y;
      if (count_ < 3) ++count_;
      if (count_ < 3) return false;
      const double dt = window_[2][0] - window_[0][0];
      if (!(dt > 0.0)) return false;
      alpha = (window_[2].segment<3>(67) - window_[0].segment<3>(67)) / dt;
      center = window_[1];
    } else {
      center = y;
      alpha = y.segment<3>(67);
    }
    out.t = center[0] + clock_.origin();
    out.F = center.segment<6>(1);
    out.Y = Eigen::Map<const Regressor10>(center.segment<60>(7).data());
    out.Y.block<3, 3>(0, kMcx) += Skew(alpha);
    out.Y.block<3, 6>(3, kIxx) += InertiaProductMatrix(alpha);
    return true;
  }

 private:
  SampleConditionerOptions o_;
  SegmentClock clock_;
  std::vector<MovingAverageCascade<6>> filters_;
  Eigen::Matrix<double, 72, 1> window_[3];
  int count_ = 0;
};

bool SameBits(const double* a, const double* b, std::size_t n) { return std::memcmp(a, b, n * sizeof(double)) == 0; }

TEST(SampleConditioner, FilteringTwelveSignalsGivesTheFilteredRegressorBitForBit) {
  // Noisy motion, a stretch at rest with ω exactly zero (signed zeros in the input), a gap that
  // restarts the filter; measured and derived α, both wrench signs.
  std::mt19937_64 rng(71);
  std::normal_distribution<double> noise(0.0, 1.0);
  const RigidPayload payload = test::RandomPayload(rng);
  std::vector<LogSample> log;
  for (const auto& s : test::TrajectorySamples(payload, 4000, 1000.0, 9)) {
    LogSample in{s.t, s.wrench, s.motion.specific_force_S, s.motion.w_WS_S, s.motion.alpha_WS_S};
    for (int c = 0; c < 6; ++c) in.wrench[c] += 0.05 * noise(rng);
    for (int c = 0; c < 3; ++c) {
      in.specific_force_S[c] += 0.02 * noise(rng);
      in.w_WS_S[c] += 0.005 * noise(rng);
      in.alpha_WS_S[c] += 0.5 * noise(rng);
    }
    const std::size_t k = log.size();
    if (k >= 1000 && k < 1500) {
      in.w_WS_S = Vec3(0.0, -0.0, k % 2 ? 0.0 : -0.0);
      in.alpha_WS_S = Vec3(-0.0, 0.0, 0.0);
      in.specific_force_S = Vec3(-0.0, 0.0, 9.81);
    }
    if (k >= 2500) in.t += 1.0;  // a gap
    log.push_back(in);
  }
  for (const bool derive : {false, true}) {
    for (const double sign : {1.0, -1.0}) {
      SampleConditionerOptions o;
      o.filter = true;
      o.derive_angular_acceleration = derive;
      o.wrench_sign = sign;
      o.cutoff_hz = 7.0;
      o.rate_hz = 1000.0;
      SampleConditioner conditioner(o);
      FullVectorConditioner reference(o);
      std::size_t ready = 0, same = 0;
      for (const LogSample& in : log) {
        ConditionedSample a, b;
        const bool got = conditioner.Push(in, a) == ConditionerStatus::kReady;
        ASSERT_EQ(got, reference.Push(in, b));
        if (!got) continue;
        ++ready;
        if (a.t == b.t && SameBits(a.Y.data(), b.Y.data(), 60) && SameBits(a.F.data(), b.F.data(), 6)) ++same;
      }
      EXPECT_EQ(conditioner.restarts(), 1u);
      EXPECT_GT(ready, 3000u) << "derive " << derive;
      EXPECT_EQ(same, ready) << "derive " << derive << ", sign " << sign;
    }
  }
}

TEST(SampleConditioner, GapRestartsTheFilter) {
  SampleConditionerOptions o;
  o.filter = true;
  o.cutoff_hz = 20.0;
  o.rate_hz = 100.0;
  SampleConditioner c(o);
  ConditionedSample out;
  LogSample s;
  s.specific_force_S = Vec3(0, 0, 9.81);
  for (int k = 0; k < 50; ++k) {
    s.t = 0.01 * k + (k >= 25 ? 1.0 : 0.0);  // a one-second gap at k = 25
    (void)c.Push(s, out);
  }
  EXPECT_EQ(c.restarts(), 1u);
  s.wrench[0] = std::nan("");
  EXPECT_EQ(c.Push(s, out), ConditionerStatus::kRejected);
}

/// A light, thin payload on a noisy, short log: least squares is often physically inconsistent.
RigidPayload ThinRod(std::mt19937_64& rng) {
  RigidPayload p;
  p.mass = 0.08;
  p.p_SoCm_S = test::RandomVec3(rng, 0.03);
  const double a = 0.006, h = 0.2;
  const Vec3 principal(p.mass / 12 * (a * a + h * h), p.mass / 12 * (a * a + h * h), p.mass / 12 * (2 * a * a));
  const Mat3 R = test::RandomRotation(rng);
  p.I_Cm_S = R * principal.asDiagonal() * R.transpose();
  p.I_Cm_S = (0.5 * (p.I_Cm_S + p.I_Cm_S.transpose())).eval();
  return p;
}

/// At the pipeline: whatever the estimator returns, the reported estimate is
/// physically consistent, for every method, with and without offsets, and has standard deviations.
TEST(LogEstimation, EveryMethodReportsAConsistentEstimateWithStd) {
  std::mt19937_64 rng(71);
  int raw_inconsistent = 0, runs = 0;
  for (int trial = 0; trial < 6; ++trial) {
    const RigidPayload payload = ThinRod(rng);
    SyntheticLogOptions so;
    so.duration_s = 2.0;
    so.rate_hz = 500.0;
    so.noise_seed = 500 + static_cast<std::uint64_t>(trial);
    so.motion.seed = 600 + static_cast<std::uint64_t>(trial);
    so.sigma_force = 0.5;
    so.sigma_torque = 0.02;
    const std::string log = TestTmpPath("thin_" + std::to_string(trial) + ".csv");
    WriteSyntheticLog(log, payload, so);
    for (const auto method : {EstimationMethod::kBatch, EstimationMethod::kRls, EstimationMethod::kRtls,
                              EstimationMethod::kKf}) {
      for (const bool bias : {false, true}) {
        LogEstimationOptions o;
        o.method = method;
        o.bias = bias;
        o.sigma_angular_acceleration = method == EstimationMethod::kRtls ? so.sigma_angular_accel : 0.0;
        const EstimationResult r = EstimateFromLog(log, o);
        ++runs;
        raw_inconsistent += !r.consistency.consistent();
        EXPECT_EQ(r.projection.projected, !r.consistency.consistent());
        EXPECT_TRUE(r.consistent_phi.CheckConsistency().consistent())
            << ToString(method) << ": " << r.consistent_phi.CheckConsistency().FailedSummary();
        EXPECT_TRUE(r.projection.converged);
        EXPECT_TRUE(r.uncertainty.available) << ToString(method);
        EXPECT_EQ(r.uncertainty.bias.has_value(), bias);
        EXPECT_EQ(r.method, method);
        if (!r.projection.projected) {
          EXPECT_EQ(r.consistent_phi, r.phi);
        }
      }
    }
  }
  std::printf("[ pipeline ] %d of %d raw estimates physically inconsistent; all %d reported estimates consistent\n",
              raw_inconsistent, runs, runs);
  EXPECT_GE(raw_inconsistent, runs / 4);  // the test must exercise the projection
}

TEST(LogEstimation, WrongWrenchSignIsReportedAsAConsistentProjection) {
  std::mt19937_64 rng(64);
  const RigidPayload payload = test::RandomPayload(rng);
  SyntheticLogOptions so = NoiseFree();
  so.wrench_sign = -1.0;
  const std::string log = TestTmpPath("negative_projected.csv");
  WriteSyntheticLog(log, payload, so);
  const EstimationResult r = EstimateFromLog(log, {});
  EXPECT_LT(r.phi.mass(), 0.0);
  EXPECT_TRUE(r.projection.projected);
  EXPECT_TRUE(r.consistent_phi.CheckConsistency().consistent());
  EXPECT_GT(r.projection.distance, 1e3);  // far: the warning tells the user
  bool warned = false;
  for (const auto& w : r.warnings) warned |= w.find("projection") != std::string::npos;
  EXPECT_TRUE(warned);
}

/// Counts, over Monte-Carlo runs, how often each reported 95 % interval (value ± 1.96 std) of mass,
/// the COM coordinates and the six inertia elements about the COM holds the truth; Check() prints
/// the shares and expects each within 90–98 %.
class IntervalCoverage {
 public:
  explicit IntervalCoverage(const RigidPayload& payload) {
    truth_ << payload.mass, payload.p_SoCm_S, ElementsFromInertia(payload.I_Cm_S);
  }
  void Add(const EstimationResult& r) {
    const PayloadUncertainty& u = r.uncertainty;
    Vector10d value, sd;
    value << r.consistent_phi.mass(), r.consistent_phi.com(), ElementsFromInertia(r.consistent_phi.inertia_com());
    sd << u.mass, u.com, ElementsFromInertia(u.inertia_com);
    for (int i = 0; i < 10; ++i) inside_[i] += std::abs(value[i] - truth_[i]) <= kZ95 * sd[i];
    ++runs_;
  }
  /// Prints the shares and, if `assert_band`, expects each in [90, 98] %; returns the lowest.
  double Check(bool assert_band = true) const {
    const char* names[10] = {"m", "cx", "cy", "cz", "Ixx", "Ixy", "Ixz", "Iyy", "Iyz", "Izz"};
    double lowest = 100.0;
    for (int i = 0; i < 10; ++i) {
      const double share = 100.0 * inside_[i] / runs_;
      lowest = std::min(lowest, share);
      std::printf("  %-4s %5.1f %%\n", names[i], share);
      if (assert_band) {
        EXPECT_GE(share, 90.0) << names[i];
        EXPECT_LE(share, 98.0) << names[i];
      }
    }
    return lowest;
  }

 private:
  Vector10d truth_;
  Eigen::Matrix<int, 10, 1> inside_ = Eigen::Matrix<int, 10, 1>::Zero();
  int runs_ = 0;
};

/// For wrench noise: 200 logs of one payload (2 s at 1 kHz, the README's
/// wrench noise 0.05 N, 0.0025 N·m, logged a, g, ω, α exact), each with its own noise seed. Each reported 95 % interval
/// (value ± 1.96 std) of mass, the COM coordinates and the six inertia elements about the COM must contain the truth in
/// 90–98 % of the runs.
TEST(LogEstimation, MonteCarloCoverageOf95PercentIntervals) {
  std::mt19937_64 rng(81);
  const RigidPayload payload = test::GripperClassPayload(rng);
  for (const bool bias : {false, true}) {
    const int runs = 200;
    IntervalCoverage coverage(payload);
    int projected = 0;
    std::string source;
    for (int run = 0; run < runs; ++run) {
      SyntheticLogOptions so;
      so.duration_s = 2.0;
      so.rate_hz = 1000.0;
      so.motion.seed = 5;
      so.noise_seed = 1000 + static_cast<std::uint64_t>(run);
      if (bias) so.bias << 0.8, -0.5, 0.3, 0.02, -0.01, 0.03;
      // Noise on the wrench only: least squares treats the regressor as exact. With the README's noise
      // on a, g, ω, α as well, batch least squares is biased by errors in variables (inertia and COM
      // errors of 2–4 std after 2 s; coverage 2–95 %); RTLS, told the motion noise, covers 94–97.5 %
      // (tests/estimation/rtls_test.cpp).
      so.sigma_accel = so.sigma_gyro = so.sigma_angular_accel = 0.0;
      const std::string log = TestTmpPath("coverage.csv");
      WriteSyntheticLog(log, payload, so);
      LogEstimationOptions o;
      o.bias = bias;
      const EstimationResult r = EstimateFromLog(log, o);
      ASSERT_TRUE(r.uncertainty.available);
      projected += r.projection.projected;
      source = r.uncertainty.source;
      coverage.Add(r);
    }
    std::printf("[ coverage ] %s, %d runs (%d projected), std from %s; 95 %% intervals holding the truth:\n",
                bias ? "16 parameters (offsets)" : "10 parameters", runs, projected, source.c_str());
    coverage.Check();
  }
}

// The same coverage behind the zero-phase low-pass (--cutoff) for the estimators without the block
// sandwich (RTLS, and KF with process noise): the filtered residuals are correlated, and their
// white-noise covariance, divided by the filter's Σh² (MovingAverageCascadeNoiseGain), must still
// hold the truth 90–98 % of the time. Without the division the intervals covered 10–30 %
// (docs/accuracy.md, filtered configurations).
TEST(LogEstimation, MonteCarloCoverageBehindTheLowPassWithoutTheBlockSandwich) {
  // RTLS, KF, and batch on a log too short for 30 blocks of 5·L samples (4 s: 29 blocks at 10 Hz),
  // whose model covariance treats the filtered samples as independent: each is divided by Σh².
  std::mt19937_64 rng(82);
  const RigidPayload payload = test::GripperClassPayload(rng);
  for (const EstimationMethod method : {EstimationMethod::kRtls, EstimationMethod::kKf, EstimationMethod::kBatch}) {
    const int runs = 200;
    IntervalCoverage coverage(payload);
    std::string source;
    for (int run = 0; run < runs; ++run) {
      SyntheticLogOptions so;
      so.duration_s = 4.0;
      so.rate_hz = 1000.0;
      so.motion.seed = 5;
      so.noise_seed = 3000 + static_cast<std::uint64_t>(run);
      so.sigma_accel = so.sigma_gyro = so.sigma_angular_accel = 0.0;
      const std::string log = TestTmpPath("coverage_lp.csv");
      WriteSyntheticLog(log, payload, so);
      LogEstimationOptions o;
      o.method = method;
      o.cutoff_hz = 10.0;
      if (method == EstimationMethod::kKf) {
        // A slowly drifting payload allowed (zero process noise would make it RLS and the sandwich).
        o.process_noise.mass = 1e-7;
        o.process_noise.first_moment = 1e-8;
        o.process_noise.inertia = 1e-9;
      }
      const EstimationResult r = EstimateFromLog(log, o);
      ASSERT_TRUE(r.uncertainty.available);
      source = r.uncertainty.source;
      coverage.Add(r);
    }
    EXPECT_NE(source.find("sum(h^2)"), std::string::npos) << source;
    if (method == EstimationMethod::kBatch) EXPECT_EQ(source.rfind("model covariance", 0), 0u) << source;
    std::printf("[ coverage ] %s behind a 10 Hz low-pass, %d runs, std from %s:\n", ToString(method), runs,
                source.c_str());
    coverage.Check();
  }
}

// Change detection through the log pipeline. The logs: heft's simulator moves
// a UR5e along one sum-of-sines trajectory, empty and with the pliers 15 cm out along the sensor's z
// (exact controller models, so the motion is continuous where the two runs are spliced), Nadeau et
// al.'s low noise, logged in joint space with q, q̇, q̈.
const double kSpliceT = 4.0;

RigidPayload Pliers() {
  Pose X_SG = Pose::Identity();
  X_SG.translation() = Vec3(0.0, 0.0, 0.15);
  return MountedPayload(FindWorkshopTool("Pliers"), X_SG);
}

/// `name` prefixed with the running test's name: CTest runs tests in parallel processes, and two
/// tests writing the same file would race.
std::string PerTestPath(const std::string& name) {
  return TestTmpPath(std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" + name);
}

/// Simulates 8 s of `payload` (seed `seed`) to `name`; `positions_only` drops dq and ddq.
std::string SimulatedJointLog(const std::string& name, const RigidPayload& payload, std::uint64_t seed,
                              bool positions_only = false) {
  const test::SinesTrajectory trajectory(6, 51, 8.0);
  SimulationOptions o;
  o.duration_s = 8.0;
  o.sensor = FtSensorPreset("nadeau-low");
  o.seed = seed;
  o.write_dq = o.write_ddq = !positions_only;
  const std::string path = PerTestPath(name);
  SimulateToLog(RobotPreset("ur5e"), payload, trajectory, o, path);
  return path;
}

/// Rows of `before` with t < kSpliceT, then the rows of `after`: a grasp at kSpliceT.
std::string Splice(const std::string& before, const std::string& after, const std::string& name) {
  std::ifstream a(before), b(after);
  const std::string path = PerTestPath(name);
  std::ofstream out(path);
  std::string la, lb;
  std::getline(a, la);
  std::getline(b, lb);
  EXPECT_EQ(la, lb);
  out << la << "\n";
  while (std::getline(a, la) && std::getline(b, lb)) out << (std::stod(la) < kSpliceT - 1e-9 ? la : lb) << "\n";
  return path;
}

const std::string& GraspLog() {
  static const std::string path =
      Splice(SimulatedJointLog("cd_empty.csv", RigidPayload{}, 1), SimulatedJointLog("cd_pliers.csv", Pliers(), 2),
             "cd_grasp.csv");
  return path;
}

LogEstimationOptions DetectingOptions() {
  LogEstimationOptions o;
  o.robot = RobotPreset("ur5e");
  o.detect_changes = true;
  return o;
}

void ExpectPliers(const EstimationResult& r, const std::string& label) {
  const RigidPayload truth = Pliers();
  const double mass_error = std::abs(r.consistent_phi.mass() - truth.mass) / truth.mass;
  const double com_error_mm = (r.consistent_phi.com() - truth.p_SoCm_S).norm() * 1e3;
  std::printf("  %s: mass %.3f %%, COM %.3f mm, %zu samples\n", label.c_str(), 100 * mass_error, com_error_mm,
              r.samples_used);
  EXPECT_LT(mass_error, 0.005) << label;  // the foundation's bounds: 0.5 %, 1 mm
  EXPECT_LT(com_error_mm, 1.0) << label;
}

/// A sensor-frame log of `moving` (5000 rows at 500 Hz) followed by `still_rows` rows standing still
/// where the motion ended (gravity along its last specific force), with `contact` added to the
/// force on rows k with k % 1000 in [500, 560) (a 6 % share of contact bursts), wrench noise σ.
std::string MovingThenStillLog(const std::string& name, const RigidPayload& payload, int still_rows,
                               const Vec3& contact, std::uint64_t seed, std::uint64_t noise_seed = 0) {
  const double sf = 0.05, st = 0.0025;
  const auto moving = test::TrajectorySamples(payload, 5000, 500.0, seed, sf, st, noise_seed ? noise_seed : seed + 1);
  const std::string path = TestTmpPath(name);
  LogWriter w(path);
  const Vec3 g(0.0, 0.0, -9.81);
  int k = 0;
  const auto write = [&](double t, Vec6 F, const SensorMotion& m) {
    if (k % 1000 >= 500 && k % 1000 < 560) F.head<3>() += contact;
    ++k;
    w.Write(t, F, m.specific_force_S + g, g, m.w_WS_S, m.alpha_WS_S);
  };
  for (const auto& s : moving) write(s.t, s.wrench, s.motion);
  SensorMotion still;
  still.specific_force_S = 9.81 * moving.back().motion.specific_force_S.normalized();
  const Vec6 F0 = PayloadWrench(payload, still);
  std::mt19937_64 rng(seed + 2);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (int i = 1; i <= still_rows; ++i) {
    Vec6 F = F0;
    for (int c = 0; c < 6; ++c) F[c] += noise(rng) * (c < 3 ? sf : st);
    write(moving.back().t + i / 500.0, F, still);
  }
  w.Close();
  return path;
}

TEST(LogEstimation, DirectionalForgettingKeepsTheInertiaStdThroughAStillPeriod) {
  // --method rls --forgetting 0.999 along 10 s of motion, then 60 s standing still (30 memories):
  // exponential forgetting reports the inertia's std climbing towards the prior's, directional keeps
  // what the motion determined (recursive_least_squares.hpp, ForgettingMode).
  std::mt19937_64 rng(81);
  const RigidPayload payload = test::RandomPayload(rng);
  const std::string moving = MovingThenStillLog("moving_only.csv", payload, 0, Vec3::Zero(), 30);
  const std::string still = MovingThenStillLog("moving_then_still.csv", payload, 30000, Vec3::Zero(), 30);
  LogEstimationOptions o;
  o.method = EstimationMethod::kRls;
  o.forgetting = 0.999;
  o.channel_sigma << 0.05, 0.05, 0.05, 0.0025, 0.0025, 0.0025;
  LogEstimationOptions d = o;
  d.forgetting_mode = ForgettingMode::kDirectional;
  const EstimationResult exp_moving = EstimateFromLog(moving, o), exp_still = EstimateFromLog(still, o);
  const EstimationResult dir_moving = EstimateFromLog(moving, d), dir_still = EstimateFromLog(still, d);
  EXPECT_EQ(exp_still.forgetting_mode, "exponential");
  EXPECT_EQ(dir_still.forgetting_mode, "directional");
  ASSERT_TRUE(exp_still.uncertainty.available && dir_still.uncertainty.available);
  const double exp_before = exp_moving.uncertainty.inertia_com.norm(), exp_after = exp_still.uncertainty.inertia_com.norm();
  const double dir_before = dir_moving.uncertainty.inertia_com.norm(), dir_after = dir_still.uncertainty.inertia_com.norm();
  std::printf("[ inertia std, Frobenius ] exponential %.3g -> %.3g kg m^2, directional %.3g -> %.3g kg m^2\n",
              exp_before, exp_after, dir_before, dir_after);
  EXPECT_GT(exp_after, 100.0 * exp_before);
  EXPECT_LT(dir_after, 1.5 * dir_before);
  EXPECT_LT(RelativeInertiaError(dir_still.consistent_phi, payload), 0.05);
  for (const EstimationResult* r : {&exp_still, &dir_still}) {
    EXPECT_TRUE(r->consistent_phi.CheckConsistency().consistent());
  }
}

TEST(LogEstimation, HuberDownWeightsContactBursts) {
  // 6 % of the rows carry a 20 N contact on the force: plain RLS takes it for payload, --huber 2.5
  // bounds its influence.
  std::mt19937_64 rng(82);
  const RigidPayload payload = test::RandomPayload(rng);
  const std::string log = MovingThenStillLog("contacts.csv", payload, 0, Vec3(12.0, -8.0, 14.0), 31);
  LogEstimationOptions o;
  o.method = EstimationMethod::kRls;
  o.channel_sigma << 0.05, 0.05, 0.05, 0.0025, 0.0025, 0.0025;
  LogEstimationOptions h = o;
  h.huber_threshold = 2.5;
  const EstimationResult plain = EstimateFromLog(log, o), huber = EstimateFromLog(log, h);
  EXPECT_EQ(huber.huber_threshold, 2.5);
  EXPECT_EQ(plain.huber_threshold, 0.0);
  const double plain_mass = std::abs(plain.consistent_phi.mass() - payload.mass) / payload.mass;
  const double huber_mass = std::abs(huber.consistent_phi.mass() - payload.mass) / payload.mass;
  const double plain_com = (plain.consistent_phi.com() - payload.p_SoCm_S).norm();
  const double huber_com = (huber.consistent_phi.com() - payload.p_SoCm_S).norm();
  std::printf("[ contacts ] mass error plain %.3g %%, huber %.3g %%; COM error plain %.3g mm, huber %.3g mm; "
              "reported mass std plain %.3g %%, huber %.3g %% (%s)\n",
              100 * plain_mass, 100 * huber_mass, 1e3 * plain_com, 1e3 * huber_com,
              100 * plain.uncertainty.mass / payload.mass, 100 * huber.uncertainty.mass / payload.mass,
              huber.uncertainty.source.c_str());
  EXPECT_LT(huber_mass, 0.1 * plain_mass);
  EXPECT_LT(huber_com, 0.1 * plain_com);
  EXPECT_TRUE(huber.consistent_phi.CheckConsistency().consistent());
}

TEST(LogEstimation, HuberMonteCarloCoverageOf95PercentIntervals) {
  // --huber's std (NoiseScale: Huber's factor on the Huber-weighted P) against 200 noise seeds of one
  // payload and motion, on clean logs and on logs with the contact bursts above. Clean: the std is
  // right (94–96.5 % when measured). With contacts Huber keeps a bias (its influence is bounded, not
  // zero: each clipped channel still pulls with k·σ) that the std does not contain: mass 70.5 %,
  // cy 61 %, cz 81.5 % when measured; the others 93–98.5 %. Reported, not asserted to the band; a
  // redescending weight would remove it (not built).
  std::mt19937_64 rng(84);
  const RigidPayload payload = test::RandomPayload(rng);
  for (const bool contacts : {false, true}) {
    IntervalCoverage coverage(payload);
    std::string source;
    for (int run = 0; run < 200; ++run) {
      const std::string log = MovingThenStillLog("huber_coverage.csv", payload, 0,
                                                 contacts ? Vec3(12.0, -8.0, 14.0) : Vec3::Zero(), 32,
                                                 2000 + static_cast<std::uint64_t>(run));
      LogEstimationOptions o;
      o.method = EstimationMethod::kRls;
      o.channel_sigma << 0.05, 0.05, 0.05, 0.0025, 0.0025, 0.0025;
      o.huber_threshold = 2.5;
      const EstimationResult r = EstimateFromLog(log, o);
      ASSERT_TRUE(r.uncertainty.available);
      source = r.uncertainty.source;
      coverage.Add(r);
    }
    std::printf("[ coverage ] rls --huber 2.5, %s, std from %s:\n", contacts ? "contact bursts on 6 % of rows" : "clean",
                source.c_str());
    const double lowest = coverage.Check(!contacts);
    // The bias stays below about 2 std here (for this payload and motion; HuberDownWeightsContactBursts
    // has 9.5 std on mass): the test fails if the down-weighting breaks.
    if (contacts) EXPECT_GT(lowest, 40.0);
  }
}

TEST(LogEstimation, DirectionalForgettingAndHuberAreForRlsOnly) {
  const std::string log = TestTmpPath("rls_only.csv");
  std::mt19937_64 rng(83);
  WriteSyntheticLog(log, test::RandomPayload(rng), NoiseFree());
  for (const auto method : {EstimationMethod::kBatch, EstimationMethod::kRtls, EstimationMethod::kKf}) {
    LogEstimationOptions o;
    o.method = method;
    o.huber_threshold = 2.5;
    EXPECT_THROW(
        {
          try {
            (void)EstimateFromLog(log, o);
          } catch (const std::invalid_argument& e) {
            EXPECT_NE(std::string(e.what()).find("--huber applies to --method rls"), std::string::npos) << e.what();
            throw;
          }
        },
        std::invalid_argument);
    o.huber_threshold = 0.0;
    o.forgetting_mode = ForgettingMode::kDirectional;
    EXPECT_THROW((void)EstimateFromLog(log, o), std::invalid_argument);
  }
  LogEstimationOptions o;
  o.method = EstimationMethod::kRls;
  o.huber_threshold = -1.0;
  EXPECT_THROW((void)EstimateFromLog(log, o), std::invalid_argument);
}

TEST(LogEstimationChangeDetection, GraspIsListedAndTheEstimateIsOfThePayloadAfterIt) {
  for (const EstimationMethod method : {EstimationMethod::kBatch, EstimationMethod::kRls}) {
    LogEstimationOptions o = DetectingOptions();
    o.method = method;
    const EstimationResult r = EstimateFromLog(GraspLog(), o);
    const std::string label = ToString(method);
    ASSERT_TRUE(r.change_detection.enabled);
    ASSERT_EQ(r.change_detection.changes.size(), 1u) << label;
    EXPECT_EQ(r.change_detection.changes_detected, 1u);
    const DetectedChange& c = r.change_detection.changes[0];
    std::printf("  %s: change at %.4f s (alarm %.4f s), %s, mass %.4f -> %.4f kg, COM after %.2f mm off\n",
                label.c_str(), c.t, c.t_alarm, std::string(ToString(c.change)).c_str(), c.mass_before, c.mass_after,
                c.com_after ? 1e3 * (*c.com_after - Pliers().p_SoCm_S).norm() : -1.0);
    EXPECT_EQ(c.change, PayloadChange::kGrasp);
    EXPECT_LT(std::abs(c.t - kSpliceT), 0.3);
    EXPECT_GE(c.t_alarm, kSpliceT - 1e-9);
    EXPECT_LT(c.t_alarm - kSpliceT, 0.3);
    EXPECT_LT(std::abs(c.mass_before), 0.005);
    EXPECT_FALSE(c.com_before.has_value() && c.mass_before <= 0.0);
    ASSERT_TRUE(c.com_after.has_value());
    EXPECT_LT((*c.com_after - Pliers().p_SoCm_S).norm(), 0.005);
    EXPECT_EQ(r.change_detection.estimate_from_t, c.t);
    // The estimate uses the rows from the change on only (the log has one row per ms).
    EXPECT_NEAR(static_cast<double>(r.samples_used), 1000.0 * (8.0 - c.t) + 1.0, 2.0) << label;
    EXPECT_EQ(r.rows_read, 8001u);
    ExpectPliers(r, label + " after the grasp");
  }
  // Without detection the same log gives a blend of empty and pliers: the check above can fail.
  LogEstimationOptions o = DetectingOptions();
  o.detect_changes = false;
  const EstimationResult blend = EstimateFromLog(GraspLog(), o);
  EXPECT_FALSE(blend.change_detection.enabled);
  EXPECT_GT(std::abs(blend.consistent_phi.mass() - Pliers().mass), 0.2 * Pliers().mass);
}

TEST(LogEstimationChangeDetection, SixteenParametersWithTheSensorOffsets) {
  LogEstimationOptions o = DetectingOptions();
  o.bias = true;
  const EstimationResult r = EstimateFromLog(GraspLog(), o);
  ASSERT_EQ(r.change_detection.changes.size(), 1u);
  EXPECT_LT(std::abs(r.change_detection.changes[0].t - kSpliceT), 0.3);
  EXPECT_EQ(r.change_detection.changes[0].change, PayloadChange::kGrasp);
  ExpectPliers(r, "16 parameters after the grasp");
  ASSERT_TRUE(r.bias.has_value());
  EXPECT_LT(r.bias->cwiseAbs().maxCoeff(), 0.02);  // nadeau-low has no offset
}

TEST(LogEstimationChangeDetection, OnePayloadListsNoChange) {
  const std::string log = SimulatedJointLog("cd_pliers.csv", Pliers(), 2);
  const EstimationResult r = EstimateFromLog(log, DetectingOptions());
  ASSERT_TRUE(r.change_detection.enabled);
  EXPECT_TRUE(r.change_detection.changes.empty());
  EXPECT_EQ(r.change_detection.changes_detected, 0u);
  EXPECT_LT(r.change_detection.max_statistic, r.change_detection.threshold);
  std::printf("  one payload: largest statistic %.2f, threshold %.2f\n", r.change_detection.max_statistic,
              r.change_detection.threshold);
  EXPECT_EQ(r.samples_used, 8001u);  // the whole log
  ExpectPliers(r, "one payload");
}

TEST(LogEstimationChangeDetection, FilteredLogsAreRefusedWithTheReason) {
  const std::string positions_only = SimulatedJointLog("cd_positions_only.csv", Pliers(), 3, true);
  const auto message = [](const std::string& path, const LogEstimationOptions& o) {
    try {
      (void)EstimateFromLog(path, o);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  const std::string m = message(positions_only, DetectingOptions());
  EXPECT_NE(m.find(positions_only), std::string::npos) << m;
  EXPECT_NE(m.find("change detection needs the motion derivatives"), std::string::npos) << m;
  EXPECT_NE(m.find("dq1..dqN and ddq1..ddqN"), std::string::npos) << m;
  // A log with the derivatives, but a filter asked for.
  LogEstimationOptions o = DetectingOptions();
  o.cutoff_hz = 20.0;
  const std::string c = message(GraspLog(), o);
  EXPECT_NE(c.find("--cutoff"), std::string::npos) << c;
  // Without detection both logs are estimated as before.
  o = DetectingOptions();
  o.detect_changes = false;
  EXPECT_NO_THROW((void)EstimateFromLog(positions_only, o));
  // A sensor-frame IMU log (no dw columns) is refused too.
  std::mt19937_64 rng(64);
  SyntheticLogOptions so = NoiseFree();
  so.imu_style = true;
  const std::string imu = TestTmpPath("cd_imu.csv");
  WriteSyntheticLog(imu, test::RandomPayload(rng), so);
  LogEstimationOptions io;
  io.detect_changes = true;
  EXPECT_NE(message(imu, io).find("dwx dwy dwz"), std::string::npos) << message(imu, io);
}


// --cutoff auto (AutoCutoffFromLog): the cutoff from the wrench's spectrum. The logs: heft's simulator
// moves a UR5e stop-and-go through random waypoints over 80 % of its joint ranges (the accuracy
// benchmark's "stop-and-go"), 20 s at 1 kHz, a workshop tool 15 cm out along the sensor z, sensor-frame
// log with Nadeau et al.'s high noise on wrench and motion.
std::string StopAndGoSensorLog(const std::string& tool, std::uint64_t seed) {
  Pose X_SG = Pose::Identity();
  X_SG.translation() = Vec3(0.0, 0.0, 0.15);
  const RobotModel model = RobotPreset("ur5e");
  SimulationOptions o;
  o.duration_s = 20.0;
  o.rate_hz = 1000.0;
  o.sensor = FtSensorPreset("nadeau-high");
  o.seed = seed;
  o.frame = LogFrame::kSensor;
  const std::string path = PerTestPath(tool + ".csv");
  SimulateToLog(model, MountedPayload(FindWorkshopTool(tool), X_SG), StopAndGoTrajectory::Random(model, 16, seed, {}, 0.8),
                o, path);
  return path;
}

TEST(LogEstimation, AutoCutoffSitsAtTheWrenchBandAndBeatsTheFixedFiveHertzAlongStopAndGo) {
  // The moves last seconds, so the wrench's band is about 1 Hz: the auto cutoff lies there, well below
  // the fixed 5 Hz of the accuracy benchmark's stated rule, and lets through less of the regressor's
  // noise. Measured on 10 tools before this test was written (heft simulate, 6 waypoints): auto 0.73-
  // 1.10 Hz, median inertia error 7.7 % against 11.0 % at 5 Hz, lower for every tool. Here, 5 tools.
  const Pose X_SG = [] {
    Pose p = Pose::Identity();
    p.translation() = Vec3(0.0, 0.0, 0.15);
    return p;
  }();
  std::vector<double> auto_errors, fixed_errors;
  std::uint64_t seed = 11;
  for (const char* tool : {"Hammer", "Pliers", "Hacksaw", "Rubber Mallet", "Socket Wrench"}) {
    const std::string log = StopAndGoSensorLog(tool, seed++);
    const RigidPayload truth = MountedPayload(FindWorkshopTool(tool), X_SG);
    LogEstimationOptions o;
    o.auto_cutoff = true;
    const AutoCutoffChoice choice = AutoCutoffFromLog(log, o);
    const EstimationResult a = EstimateFromLog(log, o);
    EXPECT_TRUE(a.filtered);
    ASSERT_TRUE(a.auto_cutoff.has_value());
    EXPECT_EQ(a.auto_cutoff->set_by, CutoffSetBy::kBand) << tool;
    EXPECT_EQ(a.auto_cutoff->segments, 3) << tool;  // 8 s segments, half-overlapping, in 20 s
    EXPECT_NEAR(a.auto_cutoff->resolution_hz, 1000.0 / 8192, 1e-12);
    EXPECT_DOUBLE_EQ(a.auto_cutoff->band_hz, choice.band_hz);
    EXPECT_GT(a.filter_cutoff_hz, 0.3) << tool;
    EXPECT_LT(a.filter_cutoff_hz, 3.0) << tool;
    // The filter's length is the one for the band (odd lengths: its −3 dB point within a few %).
    EXPECT_NEAR(a.filter_cutoff_hz / choice.band_hz, 1.0, 0.03) << tool;
    LogEstimationOptions f;
    f.cutoff_hz = 5.0;
    const EstimationResult b = EstimateFromLog(log, f);
    EXPECT_FALSE(b.auto_cutoff.has_value());
    auto_errors.push_back(RelativeInertiaError(a.consistent_phi, truth));
    fixed_errors.push_back(RelativeInertiaError(b.consistent_phi, truth));
    std::printf("  %-14s auto %.2f Hz (%s): inertia %.1f %%; 5 Hz: %.1f %%\n", tool, a.filter_cutoff_hz,
                a.auto_cutoff->channel >= 0 ? "band" : "none", 100 * auto_errors.back(), 100 * fixed_errors.back());
  }
  std::sort(auto_errors.begin(), auto_errors.end());
  std::sort(fixed_errors.begin(), fixed_errors.end());
  EXPECT_LT(auto_errors[2], fixed_errors[2]);
}

// The automatic cutoff as it was chosen before the log was read once for it: every segment length's
// spectrum streamed (WelchSpectrum::Push, which spectrum_test.cpp holds to the former arithmetic to
// the last bit), the longest with three segments read, else the longest with one; its band turned
// into the cutoff by AutoCutoffFromBand, the rule the read-once choice applies.
AutoCutoffChoice CutoffFromEveryLength(const std::string& log) {
  LogReader reader(log);
  std::vector<LogSample> samples;
  LogSample s;
  while (reader.Next(s)) samples.push_back(s);
  std::vector<double> steps;
  for (std::size_t i = 1; i < std::min<std::size_t>(samples.size(), 257); ++i) {
    if (samples[i].t > samples[i - 1].t) steps.push_back(samples[i].t - samples[i - 1].t);
  }
  std::nth_element(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2), steps.end());
  const double rate = 1.0 / steps[steps.size() / 2];
  int longest = 16;
  while (longest < 8.0 * rate && longest < (1 << 20)) longest *= 2;
  std::vector<WelchSpectrum> spectra;
  for (int L = longest; L >= 16; L /= 2) spectra.emplace_back(6, L, rate);
  for (const LogSample& x : samples) {
    for (WelchSpectrum& w : spectra) w.Push(x.wrench.data());
  }
  const WelchSpectrum* chosen = nullptr;
  for (const int wanted : {3, 1}) {
    for (const WelchSpectrum& w : spectra) {
      if (chosen == nullptr && w.segments() >= wanted) chosen = &w;
    }
  }
  EXPECT_NE(chosen, nullptr) << log;
  if (chosen == nullptr) return {};
  return AutoCutoffFromBand(FindSignalBand(*chosen, 10.0), samples.size(), rate);
}

TEST(LogEstimation, AutoCutoffReadOnceChoosesAsEverySpectrumLengthDidAndEstimatesAsTwoPasses) {
  // Logs from 0.1 s to 33 s at 100 Hz to 2 kHz (so every segment length from 16 rows to 8 s is the
  // one read, with one to many segments), noisy and noise-free, and a simulated stop-and-go log:
  // the choice from the one spectrum taken from the rows in memory is the former choice exactly, and
  // the estimate from the kept samples (EstimateFromLog's single read) is the one a pass over the
  // file behind that cutoff gives, to the last bit.
  std::mt19937_64 rng(79);
  std::vector<std::string> logs;
  int k = 0;
  for (const double rate : {100.0, 1000.0, 2000.0}) {
    for (const double duration : {0.1, 0.5, 2.0, 8.3, 16.4, 20.0, 33.0}) {
      if (rate * duration < 40) continue;
      SyntheticLogOptions so = (k % 3 == 2) ? NoiseFree() : SyntheticLogOptions{};
      so.rate_hz = rate;
      so.duration_s = duration;
      so.noise_seed = 100 + static_cast<std::uint64_t>(k);
      logs.push_back(PerTestPath("once_" + std::to_string(k++) + ".csv"));
      WriteSyntheticLog(logs.back(), test::RandomPayload(rng), so);
    }
  }
  logs.push_back(StopAndGoSensorLog("Hammer", 17));
  std::set<double> resolutions;
  for (const std::string& log : logs) {
    const AutoCutoffChoice before = CutoffFromEveryLength(log);
    LogEstimationOptions asked;
    asked.auto_cutoff = true;
    const AutoCutoffChoice now = AutoCutoffFromLog(log, asked);
    EXPECT_EQ(now.cutoff_hz, before.cutoff_hz) << log;
    EXPECT_EQ(now.band_hz, before.band_hz) << log;
    EXPECT_EQ(now.channel, before.channel) << log;
    EXPECT_EQ(now.resolution_hz, before.resolution_hz) << log;
    EXPECT_EQ(now.segments, before.segments) << log;
    EXPECT_EQ(now.set_by, before.set_by) << log;
    resolutions.insert(now.resolution_hz);
    LogEstimationOptions by_default;
    by_default.auto_cutoff_by_default = true;
    EstimationResult once = EstimateFromLog(log, by_default);
    ASSERT_TRUE(once.auto_cutoff.has_value()) << log;
    EXPECT_EQ(once.auto_cutoff->cutoff_hz, before.cutoff_hz) << log;
    EXPECT_EQ(once.auto_cutoff->band_hz, before.band_hz) << log;
    EXPECT_EQ(once.auto_cutoff->channel, before.channel) << log;
    EXPECT_EQ(once.auto_cutoff->segments, before.segments) << log;
    LogEstimationOptions fixed;
    fixed.cutoff_hz = once.auto_cutoff->cutoff_hz;
    EstimationResult passes = EstimateFromLog(log, fixed);
    EXPECT_FALSE(passes.auto_cutoff.has_value());
    passes.auto_cutoff = once.auto_cutoff;
    passes.warnings = once.warnings;
    EXPECT_EQ(ResultToJson(once), ResultToJson(passes)) << log;
  }
  EXPECT_GE(resolutions.size(), 6u);  // many segment lengths and rates were the one read
}

TEST(LogEstimation, ReadOnceEstimatesAlikeWithTheSpectrumBesideTheParseOrAfterIt) {
  // EstimateFromLog's single read of a long log (room for 65 536 rows or more) takes the spectrum on
  // a second thread from the rows as they are kept, and gives that up (the spectrum is then taken
  // after the parse) when the rows outgrow the room the first 1024 rows' bytes suggested. The same
  // samples written three ways (plain; the first rows' fields padded with blanks to about twice
  // their length, so the room is about half the rows and the thread stops when it is full; the last
  // rows padded, so the room is far too large) give the same result, to the last bit.
  std::mt19937_64 rng(83);
  SyntheticLogOptions so;
  so.rate_hz = 1000.0;
  so.duration_s = 140.0;  // 140 000 rows: the thread's length (8192 rows, the longest) has three segments
  so.noise_seed = 5;
  const std::string plain = PerTestPath("beside_plain.csv");
  WriteSyntheticLog(plain, test::RandomPayload(rng), so);
  std::vector<std::string> lines;
  {
    std::ifstream in(plain);
    for (std::string line; std::getline(in, line);) lines.push_back(line);
  }
  std::size_t first_row = 0;
  while (first_row < lines.size() && !(lines[first_row].size() > 0 && (std::isdigit(static_cast<unsigned char>(lines[first_row][0])) || lines[first_row][0] == '-'))) {
    ++first_row;
  }
  ASSERT_GT(lines.size(), first_row + 139000);
  const auto padded = [&](const std::string& name, std::size_t from, std::size_t to, std::size_t width) {
    const std::string path = PerTestPath(name);
    std::ofstream out(path);
    const std::string blanks(width, ' ');
    for (std::size_t i = 0; i < lines.size(); ++i) {
      std::string line = lines[i];
      if (i >= first_row + from && i < first_row + to) {
        std::string wide;
        for (const char c : line) wide += c == ',' ? "," + blanks : std::string(1, c);
        line = wide;
      }
      out << line << '\n';
    }
    return path;
  };
  const std::string head_wide = padded("beside_head_wide.csv", 0, 1100, lines[first_row].size() / 15);
  const std::string tail_wide = padded("beside_tail_wide.csv", 1100, lines.size(), 40);
  LogEstimationOptions by_default;
  by_default.auto_cutoff_by_default = true;
  const auto json = [&](const std::string& path) {
    const EstimationResult r = EstimateFromLog(path, by_default);
    EXPECT_TRUE(r.auto_cutoff.has_value()) << path;
    if (r.auto_cutoff) EXPECT_GE(r.auto_cutoff->segments, 3) << path;
    std::string text = ResultToJson(r);
    for (std::size_t at; (at = text.find(path)) != std::string::npos;) text.replace(at, path.size(), "LOG");
    return text;
  };
  const std::string expected = json(plain);
  EXPECT_EQ(json(head_wide), expected);
  EXPECT_EQ(json(tail_wide), expected);
}

TEST(LogEstimation, AutoCutoffRefusesWhatItCannotDo) {
  const std::string log = PerTestPath("auto_short.csv");
  SyntheticLogOptions so = NoiseFree();
  so.duration_s = 0.05;  // 26 rows at 500 Hz
  WriteSyntheticLog(log, RigidPayload{}, so);
  LogEstimationOptions o;
  o.auto_cutoff = true;
  try {
    (void)EstimateFromLog(log, o);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("at least 32 usable rows"), std::string::npos) << e.what();
  }
  LogEstimationOptions both = o;
  both.cutoff_hz = 5.0;
  EXPECT_THROW(ValidateLogEstimationOptions(both), std::invalid_argument);
  // A stream has no spectrum before its first sample.
  EXPECT_THROW(EstimationSession(o, StreamLayout{}, "stream"), std::invalid_argument);
}

TEST(LogEstimation, AutoCutoffOnANoiseFreeLogFiltersLittleAndChangesNothing) {
  // Without noise the wrench's floor is the CSV's rounding, so the band reaches far up the motion's
  // harmonics (the wrench holds products of the pose's 0.1-1 Hz sines): above the motion's own sines;
  // and whatever is cut, the filtered model holds exactly, so the estimate is the noise-free one.
  std::mt19937_64 rng(71);
  const RigidPayload payload = test::RandomPayload(rng);
  const std::string log = PerTestPath("auto_noise_free.csv");
  WriteSyntheticLog(log, payload, NoiseFree());
  LogEstimationOptions o;
  o.auto_cutoff = true;
  const EstimationResult r = EstimateFromLog(log, o);
  ASSERT_TRUE(r.auto_cutoff.has_value());
  EXPECT_GT(r.filter_cutoff_hz, 1.0);  // above the motion's own sines (0.1-1 Hz)
  std::printf("  auto cutoff on the noise-free log: %.2f Hz (%s)\n", r.filter_cutoff_hz,
              std::string(ToString(r.auto_cutoff->set_by)).c_str());
  EXPECT_LT((r.phi.vector() - test::ParametersOf(payload).vector()).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(LogEstimation, AutoCutoffByDefaultWhereTheLogCarriesItsDerivatives) {
  // heft estimate's default (auto_cutoff_by_default): the automatic cutoff for a log with dw*, the
  // same estimate as asking for it; nothing where the detector or a cutoff in Hz rules it out; the
  // derivation's 10 Hz where α must be derived; unfiltered with a warning where the log is too short.
  std::mt19937_64 rng(73);
  const RigidPayload payload = test::RandomPayload(rng);
  SyntheticLogOptions so;  // noisy, with dw*
  so.duration_s = 10.0;
  const std::string log = PerTestPath("default_auto.csv");
  WriteSyntheticLog(log, payload, so);
  LogEstimationOptions asked;
  asked.auto_cutoff = true;
  const EstimationResult a = EstimateFromLog(log, asked);
  LogEstimationOptions by_default;
  by_default.auto_cutoff_by_default = true;
  const EstimationResult d = EstimateFromLog(log, by_default);
  ASSERT_TRUE(a.auto_cutoff && d.auto_cutoff);
  EXPECT_FALSE(a.auto_cutoff->by_default);
  EXPECT_TRUE(d.auto_cutoff->by_default);
  EXPECT_TRUE(d.filtered);
  EXPECT_EQ(d.filter_cutoff_hz, a.filter_cutoff_hz);
  EXPECT_EQ(d.phi.vector(), a.phi.vector());
  // The library's default options: no filter.
  const EstimationResult none = EstimateFromLog(log, LogEstimationOptions{});
  EXPECT_FALSE(none.filtered);
  EXPECT_FALSE(none.auto_cutoff.has_value());
  // A cutoff in Hz wins; the change detector keeps the log unfiltered.
  LogEstimationOptions fixed = by_default;
  fixed.cutoff_hz = 5.0;
  const EstimationResult f = EstimateFromLog(log, fixed);
  EXPECT_TRUE(f.filtered);
  EXPECT_FALSE(f.auto_cutoff.has_value());
  EXPECT_NEAR(f.filter_cutoff_hz, 5.0, 0.3);
  // With the change detector (which runs unfiltered), the estimate behind the same cutoff: without
  // a change, the same estimate.
  LogEstimationOptions detect = by_default;
  detect.detect_changes = true;
  const EstimationResult c = EstimateFromLog(log, detect);
  ASSERT_TRUE(c.change_detection.enabled);
  ASSERT_TRUE(c.change_detection.changes.empty());
  EXPECT_TRUE(c.filtered);
  ASSERT_TRUE(c.auto_cutoff.has_value());
  EXPECT_EQ(c.phi.vector(), d.phi.vector());
  // An IMU-style log (no dw*): α derived through the default 10 Hz filter, as without the flag.
  SyntheticLogOptions imu = so;
  imu.imu_style = true;
  const std::string imu_log = PerTestPath("default_auto_imu.csv");
  WriteSyntheticLog(imu_log, payload, imu);
  const EstimationResult i = EstimateFromLog(imu_log, by_default);
  EXPECT_TRUE(i.filtered);
  EXPECT_FALSE(i.auto_cutoff.has_value());
  EXPECT_EQ(i.filter_cutoff_hz, EstimateFromLog(imu_log, LogEstimationOptions{}).filter_cutoff_hz);
  // Too short for a spectrum: estimated unfiltered, and said so.
  SyntheticLogOptions tiny = so;
  tiny.duration_s = 0.05;
  tiny.rate_hz = 500.0;  // 26 rows
  const std::string short_log = PerTestPath("default_auto_short.csv");
  WriteSyntheticLog(short_log, payload, tiny);
  const EstimationResult t = EstimateFromLog(short_log, by_default);
  EXPECT_FALSE(t.filtered);
  EXPECT_FALSE(t.auto_cutoff.has_value());
  bool warned = false;
  for (const std::string& w : t.warnings) warned = warned || w.find("estimated unfiltered") != std::string::npos;
  EXPECT_TRUE(warned);
  EXPECT_EQ(t.phi.vector(), EstimateFromLog(short_log, LogEstimationOptions{}).phi.vector());
}

}  // namespace
}  // namespace heft
