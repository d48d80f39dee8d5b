#include "heft/pipeline/estimation_session.hpp"
#include "heft/signal/zero_phase_filter.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "heft/estimation/batch_least_squares.hpp"
#include "heft/estimation/bounded_estimation.hpp"
#include "heft/estimation/change_detection.hpp"
#include "heft/estimation/consistent_estimation.hpp"
#include "heft/estimation/identifiability.hpp"
#include "heft/estimation/offset_drift.hpp"
#include "heft/estimation/parameter_kalman_filter.hpp"
#include "heft/estimation/parameter_uncertainty.hpp"
#include "heft/estimation/recursive_estimator.hpp"
#include "heft/estimation/recursive_least_squares.hpp"
#include "heft/estimation/recursive_total_least_squares.hpp"
#include "heft/estimation/static_poses.hpp"
#include "heft/model/regressor.hpp"
#include "heft/io/csv_log.hpp"
#include "heft/io/output_file.hpp"
#include "heft/io/state_archive.hpp"
#include "heft/io/trace_writer.hpp"
#include "heft/pipeline/joint_conditioner.hpp"
#include "heft/pipeline/sample_conditioner.hpp"
#include "heft/robot/robot.hpp"
#include "log_health.hpp"

namespace heft {

bool RowIsStill(const LogSample& sample, const StreamLayout& layout, const StillLimits& limits) noexcept {
  if (layout.joint_count > 0) {
    if (!layout.has_joint_velocities) return true;  // judged between rows (DetectStaticLog)
    return sample.dq.size() == 0 || sample.dq.cwiseAbs().maxCoeff() <= limits.angular_velocity;
  }
  return sample.w_WS_S.cwiseAbs().maxCoeff() <= limits.angular_velocity;
}

StreamLayout StreamLayout::Of(const LogReader& reader) noexcept {
  StreamLayout l;
  l.joint_count = reader.joint_count();
  l.has_angular_acceleration = reader.has_angular_acceleration();
  l.has_joint_velocities = reader.has_joint_velocities();
  l.has_joint_accelerations = reader.has_joint_accelerations() && reader.has_joint_velocities();
  return l;
}

namespace {

constexpr int kBlocksPerFilterLength = 5;  // block length of the sandwich covariance, in filter lengths


/// How Finish obtained the reported covariance, which decides what it still needs: a block sandwich
/// measures the residuals' correlation behind the low-pass; the others treat the samples as
/// independent, and are divided by the filter's Σh².
enum class CovarianceKind {
  kBlockSandwich,    ///< BlockCovariance's sandwich (batch; RLS without forgetting; the drift model)
  kModel,            ///< the model's, too few samples for blocks
  kRtlsSandwich,     ///< RecursiveTotalLeastSquares::covariance
  kRecursiveScaled,  ///< the RLS / Kalman filter's P times the residuals' noise scale
};

template <int N>
void ToParameterRegressor(const Regressor10& Y10, RegressorMatrix<N>& Y) noexcept {
  if constexpr (N == kNumInertialParams) {
    Y = Y10;
  } else {
    Y.template leftCols<kNumInertialParams>() = Y10;
    Y.template rightCols<kNumBiasParams>().setIdentity();
  }
}

template <int N>
DetectedChange ToDetectedChange(const ChangeEvent<N>& e) {
  DetectedChange c;
  c.t = e.t;
  c.t_run_start = e.t_run_start;
  c.t_alarm = e.t_alarm;
  c.t_classified = e.t_classified;
  c.change = e.kind;
  c.mass_before = e.mass_before;
  c.mass_after = e.mass_after;
  c.sigma_mass_before = e.sigma_mass_before;
  c.sigma_mass_after = e.sigma_mass_after;
  if (e.mass_before > 0.0) c.com_before = Vec3(e.theta_before.template segment<3>(kMcx) / e.mass_before);
  if (e.kind != PayloadChange::kPending && e.mass_after > 0.0) {
    c.com_after = Vec3(e.theta_after.template segment<3>(kMcx) / e.mass_after);
  }
  c.samples_replayed = e.samples_replayed;
  return c;
}



/// The radius (m) of the ball over which heft spreads the mass of a payload whose inertia the log
/// does not determine: the reported inertia is then the least the mass and COM allow (a point mass)
/// plus that of a 1 mm ball, 0.4·m·ρ² per axis — negligible against any real payload's, and a
/// margin that keeps the value strictly consistent through a round trip of the result JSON.
constexpr double kUndeterminedInertiaRadius = 1e-3;

/// θ with the inertia about the COM raised by a ball of kUndeterminedInertiaRadius (m > 0 only).
template <int N>
ParamVector<N> WithInertiaMargin(ParamVector<N> theta) noexcept {
  const double m = theta[kMass];
  if (!(m > 0.0)) return theta;
  const double ball = 0.4 * m * kUndeterminedInertiaRadius * kUndeterminedInertiaRadius;
  theta[kIxx] += ball;
  theta[kIyy] += ball;
  theta[kIzz] += ball;
  return theta;
}

/// The batch fit with the specific force's sign flipped against the motion's: the regressor's
/// s-columns (the mass in the force rows, the first moment in the torque rows) negated, the ω- and
/// α-columns kept. A log whose s has the wrong sign (gravity's pull opposite to what the motion
/// says) fits it as well as a right log fits the plain model; a log with the wrench negated fits −φ
/// in the plain model, not this one. From the batch's per-channel sums: row c of the flipped model is
/// D_c·y_c, D_c = diag(±1), so its sums are D_c·A_c·D_c and D_c·b_c. Weighted first by `sigma` (the
/// plain fit's residuals), then by its own. Returns the geometric mean over the six channels of its
/// residual sum of squares over the plain fit's (the likelihood ratio of the two models with each
/// channel's noise fitted: below 1 the flipped model explains the data better), and its mass.
template <int N>
std::pair<double, double> FlippedSpecificForceFit(const BatchLeastSquares<N>& batch, const ParamVector<N>& plain,
                                                  const Vec6& sigma) noexcept {
  ParamVector<N> d_force = ParamVector<N>::Ones(), d_torque = ParamVector<N>::Ones();
  d_force[kMass] = -1.0;
  for (int i = kMcx; i < kMcx + 3; ++i) d_torque[i] = -1.0;
  const auto rss = [&](const ParamVector<N>& t, int c) {
    return std::max(0.0, batch.channel_sum_squares()[c] - 2.0 * t.dot(batch.channel_rhs(c)) +
                             t.dot(batch.channel_information(c) * t));
  };
  const double n = std::max(1.0, static_cast<double>(batch.samples_used()));
  Vec6 weight_sigma = sigma;
  ParamVector<N> flipped = ParamVector<N>::Zero();
  Vec6 rss_flipped = Vec6::Zero();
  for (int round = 0; round < 2; ++round) {
    ParamMatrix<N> A = ParamMatrix<N>::Zero();
    ParamVector<N> b = ParamVector<N>::Zero();
    for (int c = 0; c < 6; ++c) {
      const double s = std::max(weight_sigma[c], 1e-300);
      const ParamVector<N>& d = c < 3 ? d_force : d_torque;
      A += (d.asDiagonal() * batch.channel_information(c) * d.asDiagonal()) / (s * s);
      b += d.cwiseProduct(batch.channel_rhs(c)) / (s * s);
    }
    flipped = SolveNormalEquations<N>(A, b, batch.options().rank_tolerance).theta;
    for (int c = 0; c < 6; ++c) {
      rss_flipped[c] = rss((c < 3 ? d_force : d_torque).cwiseProduct(flipped), c);  // as plain parameters of row c
      weight_sigma[c] = std::sqrt(rss_flipped[c] / n);
    }
  }
  double log_ratio = 0.0;
  for (int c = 0; c < 6; ++c) {
    log_ratio += std::log(std::max(rss_flipped[c], 1e-300) / std::max(rss(plain, c), 1e-300)) / 6.0;
  }
  return {std::exp(log_ratio), flipped[kMass]};
}

/// θ without its components along the poorly excited directions of `information` (equilibrated
/// units, √(λ/λ_max) < weak): the minimum-norm value of what the log does not bound.
template <int N>
ParamVector<N> WithoutPoorlyExcited(const ParamVector<N>& theta, const ParamMatrix<N>& information, double weak) {
  const ParamMatrix<N> A = 0.5 * (information + information.transpose());
  const double max_diag = std::max(A.diagonal().maxCoeff(), 1e-300);
  ParamVector<N> d;
  for (int i = 0; i < N; ++i) d[i] = 1.0 / std::sqrt(std::max(A(i, i), 1e-30 * max_diag));
  const ParamMatrix<N> As = d.asDiagonal() * A * d.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<ParamMatrix<N>> eig(As);
  const double lmax = std::max(eig.eigenvalues()[N - 1], 1e-300);
  ParamVector<N> ts = theta.cwiseQuotient(d);
  for (int k = 0; k < N; ++k) {
    if (std::sqrt(std::max(eig.eigenvalues()[k], 0.0) / lmax) >= weak) continue;
    const ParamVector<N> u = eig.eigenvectors().col(k);
    ts -= u * u.dot(ts);
  }
  return d.cwiseProduct(ts);
}


/// not_excited: every group of quantities the log does not bound (identifiability: a quantity not
/// excited, i.e. a poorly excited direction moves it beyond its tolerance or its std exceeds its
/// physical bound), with what to do about it. Static poses never bound the inertia: that is said
/// as information, not as a warning.
void AddNotExcitedDiagnostics(EstimationResult& r) {
  const IdentifiabilityReport& id = r.identifiability;
  if (!id.available) return;
  const bool static_poses = r.static_poses.enabled;
  for (const char* group : {"mass", "com", "inertia", "bias"}) {
    const std::string names = id.Unbounded(group);
    if (names.empty()) continue;
    Diagnostic d;
    d.code = std::string(kDiagnosticNotExcited);
    for (std::size_t start = 0; start < names.size();) {
      const std::size_t comma = names.find(", ", start);
      d.channels.push_back(names.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
      start = comma == std::string::npos ? names.size() : comma + 2;
    }
    const std::string what = std::string(group) == "com" ? "centre of mass" : std::string(group) == "bias" ? "offsets" : group;
    if (static_poses && std::string(group) == "inertia") {
      d.severity = DiagnosticSeverity::kInfo;
      d.message = "static poses determine mass, centre of mass and offsets, not the inertia (" + names +
                  "): it is reported as the least inertia the mass and centre of mass allow, with determined: false";
      d.remedy = "estimate the inertia from a log that rotates the payload about every axis (heft excite proposes one)";
    } else if (static_poses) {
      d.severity = DiagnosticSeverity::kWarning;
      d.message = "the " + std::to_string(r.static_poses.poses) + " static pose(s) do not bound the " + what + " (" +
                  names + "): too few poses, or gravity along too similar directions in the sensor frame";
      d.remedy = "hold four or more poses with gravity along clearly different sensor axes (heft poses --robot R -n 6 "
                 "proposes them)";
    } else {
      // A moving log that bounds mass and centre of mass but not the inertia (a light tool along
      // slow moves: the inertia's torque below the noise) is information, as for static poses; an
      // unbounded mass, centre of mass or offset is a warning.
      d.severity = std::string(group) == "inertia" ? DiagnosticSeverity::kInfo : DiagnosticSeverity::kWarning;
      d.message = "the motion does not bound the " + what + " (" + names +
                  "): along its poorly excited directions, or with motion at the motion sensors' noise level, its "
                  "std exceeds what the payload can be; it is reported at the minimum-norm consistent value with "
                  "determined: false";
      d.remedy = "record a log that rotates and accelerates the payload about every axis well above the sensors' noise "
                 "(heft excite proposes one), or hold static poses for mass and centre of mass alone";
    }
    r.diagnostics.push_back(std::move(d));
  }
}

/// With --bounds, --prior or --shape: the reported estimate becomes InteriorEstimate's from the
/// unconstrained θ and the likelihood of its reported covariance (its pseudo-inverse as the
/// information; `information` where the covariance is not available), with the standard deviations
/// and identifiability of the new estimate — with a prior those of the Laplace posterior, the
/// covariance (A + γ·∇²D)⁺ — and, with bounds, bounds_exclude_com when the unconstrained centre of
/// mass lies outside them by more than 3 std.
template <int N>
void ApplyBounds(const std::optional<BoundingVolume>& bounds_opt, const std::optional<PseudoInertiaPrior>& prior,
                 const ParamVector<N>& theta, const ParamMatrix<N>& covariance, const ParamMatrix<N>& information,
                 const std::string& covariance_source, double wrench_sign, EstimationResult& result) {
  const bool have_covariance = covariance.allFinite() && covariance.diagonal().maxCoeff() > 0.0;
  ParamMatrix<N> A = information;
  if (have_covariance) {
    A = SolveNormalEquations<N>(covariance, ParamVector<N>::Zero(), kDefaultRankTolerance).inverse;
    if (!A.allFinite()) A = information;
  }
  const InteriorSolution<N> s = InteriorEstimate<N>(theta, A, bounds_opt, InteriorEstimateOptions{}, prior);
  ConsistencyProjection& p = result.projection;
  p.bounds = bounds_opt ? bounds_opt->ToString() : std::string();
  p.projected = !s.unchanged;
  p.distance = std::sqrt(s.chi_square);
  p.iterations = s.iterations;
  p.converged = s.converged;
  p.regularized = false;
  p.margin = s.margin;
  p.bounds_margin = s.bounds_margin;
  p.chi_square = s.chi_square;
  p.riemannian_distance = s.riemannian_distance;
  if (prior) {
    p.prior = prior->source;
    p.prior_weight_rule = s.prior_weight_by_evidence ? std::string("evidence") : prior->weight_rule;
    p.prior_weight = s.prior_weight;
    p.prior_log_evidence = s.log_evidence;
    p.prior_divergence = s.prior_divergence;
    p.prior_distance = s.prior_distance;
  }
  const Mat4 J_hat = result.phi.PseudoInertia();
  const double jn = J_hat.norm();
  const Vector10d phi = s.theta.template head<kNumInertialParams>();
  p.relative_distance = jn > 0 ? (InertialParameters(phi).PseudoInertia() - J_hat).norm() / jn
                               : std::numeric_limits<double>::infinity();
  result.consistent_phi = InertialParameters(phi);
  if constexpr (N == kNumBiasedParams) result.bias = Vec6(wrench_sign * s.theta.template tail<kNumBiasParams>());
  if (have_covariance && prior) {
    ParamMatrix<N> posterior_information = A;
    posterior_information.template topLeftCorner<kNumInertialParams, kNumInertialParams>() += s.prior_information;
    ParamMatrix<N> posterior = posterior_information;
    posterior = SolveNormalEquations<N>(posterior, ParamVector<N>::Zero(), kDefaultRankTolerance).inverse;
    if (posterior.allFinite()) {
      result.uncertainty = PropagateUncertainty(s.theta, posterior,
                                                covariance_source + "; Laplace posterior with the " + prior->source);
      // What the motion excites is the data's (their information); the std are the posterior's.
      result.identifiability = AssessIdentifiability(s.theta, posterior, information);
    } else {
      result.uncertainty = PropagateUncertainty(s.theta, covariance, covariance_source);
      result.identifiability = AssessIdentifiability(s.theta, covariance, information);
    }
  } else if (have_covariance) {
    // Where a constraint is active the std stays the unconstrained spread, propagated at the moved
    // estimate: it ignores what the constraint cuts (docs/accuracy.md measures it), and says so.
    result.uncertainty = PropagateUncertainty(
        s.theta, covariance,
        s.unchanged ? covariance_source
                    : covariance_source +
                          "; a constraint is active (the estimate was moved inside the physical set or the bounds): "
                          "the unconstrained estimate's spread at the moved estimate, not the constrained posterior's");
    result.identifiability = AssessIdentifiability(s.theta, covariance, information);
  }
  if (!bounds_opt) return;
  const BoundingVolume& bounds = *bounds_opt;

  // The centre of mass the data support: the unconstrained one, with its std by the delta method.
  const double m = theta[kMass];
  if (!(m > 0.0) || !have_covariance) return;
  const Vec3 c = theta.template segment<3>(kMcx) / m;
  Eigen::Matrix<double, 3, N> G = Eigen::Matrix<double, 3, N>::Zero();  // ∂c/∂θ
  for (int i = 0; i < 3; ++i) {
    G(i, kMass) = -c[i] / m;
    G(i, kMcx + i) = 1.0 / m;
  }
  const Mat3 Cc = G * covariance * G.transpose();
  const Vec3 u = (c - bounds.center).cwiseQuotient(bounds.half_extents);
  // Excess beyond the bounds in normalised units and its std: per axis for a box, radially for an ellipsoid.
  double excess = 0.0, sigma = 0.0;
  int axis = -1;
  if (bounds.kind == BoundingVolume::Kind::kBox) {
    for (int i = 0; i < 3; ++i) {
      const double e = std::abs(u[i]) - 1.0;
      const double si = std::sqrt(std::max(Cc(i, i), 0.0)) / bounds.half_extents[i];
      if (e > 0.0 && (axis < 0 || e / std::max(si, 1e-300) > excess / std::max(sigma, 1e-300))) {
        excess = e;
        sigma = si;
        axis = i;
      }
    }
  } else {
    const double r = u.norm();
    if (r > 1.0) {
      const Vec3 grad = u.cwiseQuotient(bounds.half_extents) / r;  // ∂r/∂c
      excess = r - 1.0;
      sigma = std::sqrt(std::max(grad.dot(Cc * grad), 0.0));
      axis = 3;
    }
  }
  if (axis < 0 || !(excess > 3.0 * sigma)) return;
  Diagnostic d;
  d.code = std::string(kDiagnosticBoundsExcludeCom);
  d.severity = DiagnosticSeverity::kWarning;
  d.channels = {"com"};
  char buf[600];
  const Vec3 sc = Cc.diagonal().cwiseMax(0.0).cwiseSqrt();
  if (axis < 3) {
    const char* names = "xyz";
    std::snprintf(buf, sizeof buf,
                  "the centre of mass the data support, (%.4g, %.4g, %.4g) m +- (%.2g, %.2g, %.2g), lies outside the "
                  "--bounds box along %c by %.3g m (%.1f std): the bounds exclude it, and the reported estimate is "
                  "held inside them at (%.4g, %.4g, %.4g) m",
                  c.x(), c.y(), c.z(), sc.x(), sc.y(), sc.z(), names[axis], excess * bounds.half_extents[axis],
                  excess / std::max(sigma, 1e-300), result.consistent_phi.com().x(), result.consistent_phi.com().y(),
                  result.consistent_phi.com().z());
  } else {
    std::snprintf(buf, sizeof buf,
                  "the centre of mass the data support, (%.4g, %.4g, %.4g) m +- (%.2g, %.2g, %.2g), lies outside the "
                  "--bounds ellipsoid (%.3g of its size from the centre, %.1f std beyond its surface): the bounds "
                  "exclude it, and the reported estimate is held inside them at (%.4g, %.4g, %.4g) m",
                  c.x(), c.y(), c.z(), sc.x(), sc.y(), sc.z(), 1.0 + excess, excess / std::max(sigma, 1e-300),
                  result.consistent_phi.com().x(), result.consistent_phi.com().y(), result.consistent_phi.com().z());
  }
  d.message = buf;
  d.remedy = "check --bounds against the payload's placement (sensor frame, metres: " + bounds.ToString() +
             "), or estimate without --bounds";
  result.diagnostics.push_back(std::move(d));
}

/// halves_disagree: the halves' estimates differ beyond the covariance (HalvesComparison); the
/// reported covariance (`widened`) already carries their spread.
template <int N>
Diagnostic HalvesDiagnostic(const HalvesComparison<N>& h, const ParamMatrix<N>& widened) {
  Diagnostic d;
  d.code = std::string(kDiagnosticHalvesDisagree);
  d.severity = DiagnosticSeverity::kWarning;
  d.channels = {"mass", "com", "inertia"};
  const auto com = [](const ParamVector<N>& th) {
    return th[kMass] > 0.0 ? Vec3(th.template segment<3>(kMcx) / th[kMass]) : Vec3::Constant(std::nan(""));
  };
  const Vec3 c1 = com(h.first), c2 = com(h.second);
  char buf[1024];
  std::snprintf(buf, sizeof buf,
                "the log's first %zu and last %zu samples give different payloads: mass %.4g vs %.4g kg, COM "
                "(%.1f, %.1f, %.1f) vs (%.1f, %.1f, %.1f) mm; their difference is chi2 = %.3g over the %d directions "
                "both halves determine (p < 1e-4 above %.3g), so the model with the noise the std assume does not "
                "explain the log alike along it (the payload moved or changed, a force or lever arm the model lacks "
                "such as an accelerometer away from the sensor origin, a drifting offset, or wrench and motion out of "
                "step, or motion derivatives the filter cannot follow); the covariance now adds the halves' spread "
                "(first - second)^2/4: mass +/- %.3g kg",
                h.first_samples, h.second_samples, h.first[kMass], h.second[kMass], 1e3 * c1.x(), 1e3 * c1.y(),
                1e3 * c1.z(), 1e3 * c2.x(), 1e3 * c2.y(), 1e3 * c2.z(), h.chi2, h.dof, h.threshold,
                std::sqrt(std::max(0.0, widened(kMass, kMass))));
  d.message = buf;
  d.remedy = "look for what changes along the log: --detect-changes for a payload change, --bias (or --bias-drift) "
             "for offsets, the motion's source and timing (--robot, the IMU's position); or estimate each part of "
             "the log on its own and compare";
  return d;
}

}  // namespace

/// The estimator chain behind the session (type-erased over N and the conditioner).
class EstimationSession::Core {
 public:
  virtual ~Core() = default;
  virtual void Feed(const LogSample& s) = 0;
  /// `time_rows_skipped`: rows the reader refused for their time (for the `time` diagnostic).
  virtual EstimationResult Finish(EstimationResult result, std::size_t time_rows_skipped) const = 0;
  virtual std::size_t samples_used() const noexcept = 0;
  virtual void Save(StateWriter& out) const = 0;
  virtual void Load(StateReader& in) = 0;
  virtual void CloseTrace() = 0;
  virtual const ConditionedSample* LastConditioned() const noexcept = 0;
  /// restart_on_change: the change time of the last restart; NaN if none.
  virtual double restart_t() const noexcept = 0;
  EstimationResult base;  // the fields known when the chain starts (method, rate, filter, robot)
};

namespace {

template <int N, typename Conditioner>
class CoreImpl final : public EstimationSession::Core {
 public:
  template <typename... ConditionerArgs>
  CoreImpl(const LogEstimationOptions& options, EstimationResult base_result, bool detect, bool trace,
           ConditionerArgs&&... conditioner_args)
      : options_(options),
        conditioner_(std::forward<ConditionerArgs>(conditioner_args)...),
        batch_(BatchOptions(options)),
        blocks_(static_cast<std::size_t>(std::max(16, kBlocksPerFilterLength * conditioner_.filter_length()))),
        trend_(static_cast<std::size_t>(std::max(16, kBlocksPerFilterLength * conditioner_.filter_length()))) {
    base = std::move(base_result);
    if (N == kNumBiasedParams && options.bias_drift) {
      drift_ = std::make_unique<LinearOffsetDrift>(
          BatchOptions(options), static_cast<std::size_t>(std::max(16, kBlocksPerFilterLength * conditioner_.filter_length())));
    }
    health_.period = base.sample_rate_hz > 0 ? 1.0 / base.sample_rate_hz : 0.0;
    base.filtered = conditioner_.filtering();
    base.filter_length = conditioner_.filter_length();
    base.filter_cutoff_hz = conditioner_.filtering() ? conditioner_.filter_cutoff_hz() : 0.0;
    if (detect) {
      ChangeDetectorOptions o = options.change_detector;
      o.channel_sigma = options.channel_sigma;
      o.sample_rate_hz = base.sample_rate_hz > 0 ? base.sample_rate_hz : 1000.0;
      o.limits = options.limits;
      if (o.estimate_cutoff_hz >= 0.5 * o.sample_rate_hz) {
        const auto FormatNumber = [](double v) {
          char buf[32];
          std::snprintf(buf, sizeof buf, "%g", v);
          return std::string(buf);
        };
        throw std::invalid_argument("change detection: the cutoff of the detector's estimate, " +
                                    FormatNumber(o.estimate_cutoff_hz) + " Hz (estimate_cutoff_hz, --detector-cutoff), " +
                                    "must be below half the log's sample rate of " + FormatNumber(o.sample_rate_hz) +
                                    " Hz; choose a lower one or none");
      }
      detector_ = std::make_unique<ChangeDetector<N>>(o);
    }
    if (options.method == EstimationMethod::kRls) {
      auto o = SampleModelOptions<RecursiveLeastSquaresOptions>(options);
      o.forgetting = options.forgetting;
      o.forgetting_mode = options.forgetting_mode;
      recursive_.emplace(std::in_place_type<RecursiveLeastSquares<N>>, o);
    } else if (options.method == EstimationMethod::kRtls) {
      auto o = SampleModelOptions<RecursiveTotalLeastSquaresOptions>(options);
      o.forgetting = options.forgetting;
      o.sigma_specific_force = options.sigma_specific_force;
      o.sigma_angular_velocity = options.sigma_angular_velocity;
      o.sigma_angular_acceleration = options.sigma_angular_acceleration;
      recursive_.emplace(std::in_place_type<RecursiveTotalLeastSquares<N>>, o);
    } else if (options.method == EstimationMethod::kKf) {
      auto o = SampleModelOptions<ParameterKalmanFilterOptions>(options);
      o.process_noise = options.process_noise;
      recursive_.emplace(std::in_place_type<ParameterKalmanFilter<N>>, o);
    }
    if (trace && !options.trace_path.empty()) trace_ = std::make_unique<TraceWriter>(options.trace_path, N);
  }

  const ConditionedSample* LastConditioned() const noexcept override { return last_ready_ ? &conditioned_ : nullptr; }

  void CloseTrace() override {
    if (trace_) {
      std::unique_ptr<TraceWriter> t = std::move(trace_);
      t->Close();
    }
  }

  ~CoreImpl() override {
    // A trace not closed by CloseTrace is put in place here, unless an exception is unwinding (a
    // failed run publishes no trace); its write errors are then lost: CloseTrace reports them.
    if (trace_ && std::uncaught_exceptions() == 0) {
      try {
        trace_->Close();
      } catch (...) {
      }
    }
  }

  void Feed(const LogSample& s) override {
    if (std::isnan(t_first_)) t_first_ = s.t;
    t_last_ = s.t;
    health_.Reading(s.t, s.wrench);
    if (conditioner_.filtering()) {
      // Behind the filter also the raw readings (the motion's part where the log has it).
      NoiseSignal u;
      u << s.wrench, s.specific_force_S, s.alpha_WS_S;
      health_.raw_noise.Push(u);
    }
    const ConditionerStatus cs = conditioner_.Push(s, conditioned_);
    last_ready_ = cs == ConditionerStatus::kReady;
    if (last_ready_) {
      // The regressor's motion carries the motion's noise (joint-space logs: that of q, dq, ddq
      // through the kinematics).
      NoiseSignal u;
      u << conditioned_.F, RegressorMotion<kNumInertialParams>(conditioned_.Y);
      health_.estimator_noise.Push(u);
    }
    if (cs == ConditionerStatus::kRejected) {
      ++conditioner_rejects_;
      return;
    }
    if (cs != ConditionerStatus::kReady) return;
    ToParameterRegressor<N>(conditioned_.Y, Y_);
    if (detector_) {
      const ChangeDetectorStep step = detector_->Update(conditioned_.t, Y_, conditioned_.F);  // its rejections: samples_rejected()
      if (step.change_detected && options_.restart_on_change) {
        RestartAt(step);
        if (trace_) WriteTrace();
        return;
      }
    }
    Estimate(conditioned_.t, Y_, conditioned_.F);
    if (trace_) WriteTrace();
  }

  /// One sample into the batch accumulator, the block covariance and the recursive estimator.
  void Estimate(double t, const RegressorMatrix<N>& Y, const Vec6& F) noexcept {
    const UpdateStatus batch_status = batch_.Update(Y, F);
    if (batch_status == UpdateStatus::kOk) {
      blocks_.Update(Y, F);
      trend_.Update(t, Y, F);
      spectrum_.Push(t, Y.template leftCols<kNumInertialParams>(), F);
      if constexpr (N == kNumBiasedParams) {
        if (drift_) (void)drift_->Update(t, Y, F);  // same checks as batch_: it takes what batch_ took
      }
      if constexpr (N == kNumInertialParams) {
        sum_Y_ += Y;
        sum_F_ += F;
      }
    }
    if (recursive() && batch_status == UpdateStatus::kOk) {
      const UpdateStatus st = std::visit([&](auto& e) noexcept { return UpdateRecursive(e, t, Y, F); }, *recursive_);
      if (st == UpdateStatus::kOk) {
        const Vec6 residual = F - Y * recursive_theta();
        residual_sq_ += residual.cwiseAbs2();
        if (options_.huber_threshold > 0.0) {
          for (int c = 0; c < 6; ++c) {
            const double z = std::abs(residual[c]) / options_.channel_sigma[c];
            huber_psi2_ += std::min(z, options_.huber_threshold) * std::min(z, options_.huber_threshold);
            huber_dpsi_ += z <= options_.huber_threshold ? 1.0 : 0.0;
          }
        }
        previous_t_ = t;
      }
    }
  }

  /// restart_on_change: the detector raised an alarm at this sample. Every estimator starts again
  /// and is fed the detector's buffered samples from the change point on (this one included), so
  /// that the estimate describes the payload after the change, as EstimateFromLog's second pass over
  /// the file gives. Allocation-free (Reset keeps every estimator's storage).
  void RestartAt(const ChangeDetectorStep& step) noexcept {
    batch_.Reset();
    blocks_.Reset();
    trend_.Reset();
    if (drift_) drift_->Reset();
    sum_Y_.setZero();
    sum_F_.setZero();
    spectrum_.Reset();
    if (recursive_) std::visit([](auto& e) noexcept { e.Reset(); }, *recursive_);
    residual_sq_.setZero();
    huber_psi2_ = huber_dpsi_ = 0.0;
    previous_t_ = std::numeric_limits<double>::quiet_NaN();
    restart_t_ = step.change_t;
    detector_->ForEachBufferedSince(step.change_index, [this](double t, const RegressorMatrix<N>& Y, const Vec6& F) {
      Estimate(t, Y, F);
    });
  }

  double restart_t() const noexcept override { return restart_t_; }

  /// The trace's residuals are a-priori: of each sample against the estimate before it (the
  /// recursive estimator's, or for batch the estimate of the previous trace row).
  void WriteTrace() {
    if (batch_.samples_used() == 0) return;
    if (trace_rows_ > 0 || recursive()) {
      const Vec6 r = conditioned_.F - Y_ * trace_theta_;
      trace_residual_sq_ += r.cwiseAbs2();
      ++trace_residual_count_;
    }
    if (recursive()) trace_theta_ = recursive_theta();
    if (conditioned_.t < next_trace_t_) return;
    const BatchSolution<N> solution = batch_.Solve();
    ParamMatrix<N> covariance;
    if (recursive()) {
      covariance = Recursive<RecursiveTotalLeastSquares<N>>() ? recursive_covariance()
                                                              : ParamMatrix<N>(NoiseScale() * recursive_covariance());
    } else {
      trace_theta_ = solution.theta;
      covariance = solution.covariance;
    }
    const Vec6 rms = trace_residual_count_ > 0 ? Vec6((trace_residual_sq_ / static_cast<double>(trace_residual_count_)).cwiseSqrt())
                                               : Vec6::Constant(std::numeric_limits<double>::quiet_NaN());
    trace_->Write<N>(conditioned_.t, trace_theta_, &covariance, rms, solution.excitation.condition_number);
    trace_residual_sq_.setZero();
    trace_residual_count_ = 0;
    ++trace_rows_;
    next_trace_t_ = conditioned_.t + options_.trace_interval_s;
  }

  /// The factor on the recursive estimator's P = Λ⁻¹ (computed with the prior sigmas) for the
  /// covariance: the reduced χ² of the whitened a-posteriori residuals; with --huber, Huber's
  /// asymptotic factor for an M-estimator, (Σψ(z)²/(6n − N)) / (Σψ'(z)/(6n))² (Huber 1981, §7),
  /// so that the rows it down-weighted (contacts) do not inflate the noise level.
  double NoiseScale() const noexcept {
    const double n = std::max<double>(1.0, static_cast<double>(samples_used()));
    const double dof = std::max(1.0, 6.0 * n - static_cast<double>(N));
    if (Recursive<RecursiveLeastSquares<N>>() && options_.huber_threshold > 0.0) {
      const double inliers = std::max(huber_dpsi_, 1.0) / (6.0 * n);
      return huber_psi2_ / dof / (inliers * inliers);
    }
    double chi2 = 0.0;
    for (int c = 0; c < 6; ++c) chi2 += residual_sq_[c] / (options_.channel_sigma[c] * options_.channel_sigma[c]);
    return chi2 / dof;
  }

  std::size_t samples_used() const noexcept override {
    return recursive_ ? std::visit([](const auto& e) noexcept { return e.samples_used(); }, *recursive_)
                      : batch_.samples_used();
  }

  EstimationResult Finish(EstimationResult result, std::size_t time_rows_skipped) const override;
  FitCheckInput FitCheck(const BatchSolution<N>& solution) const;
  void Save(StateWriter& out) const override;
  void Load(StateReader& in) override;

  /// Every member that changes after construction (conditioned_ and Y_ are per-sample scratch, and
  /// the trace file is not part of the state).
  template <class Archive>
  void Visit(Archive& ar) {
    ar.Tag("EstimationCore");
    ar.Value(conditioner_);
    bool detect = detector_ != nullptr;
    ar.Value(detect);
    ar.Expect(detect == (detector_ != nullptr), "change detection on in both runs");
    if (detector_) ar.Value(*detector_);
    ar.Value(batch_);
    ar.Value(blocks_);
    ar.Value(trend_);
    if (drift_) ar.Value(*drift_);  // only with bias_drift, which the fingerprint names
    if (recursive_) std::visit([&ar](auto& e) { ar.Value(e); }, *recursive_);  // the method is in the fingerprint
    ar.Value(previous_t_);
    ar.Value(next_trace_t_);
    ar.Value(residual_sq_);
    if (options_.huber_threshold > 0.0) {  // only then in the fingerprint, so older checkpoints load
      ar.Value(huber_psi2_);
      ar.Value(huber_dpsi_);
    }
    if (options_.restart_on_change) ar.Value(restart_t_);  // only then in the fingerprint
    ar.Value(conditioner_rejects_);
    ar.Value(t_first_);
    ar.Value(t_last_);
    ar.Value(health_);
    ar.Value(sum_Y_);
    ar.Value(sum_F_);
    ar.Value(spectrum_);
  }

 private:
  /// An estimator's options `O` with the session's channel sigmas and sample limits.
  template <class O>
  static O SampleModelOptions(const LogEstimationOptions& options) {
    O o;
    o.channel_sigma = options.channel_sigma;
    o.limits = options.limits;
    return o;
  }
  static BatchLeastSquaresOptions BatchOptions(const LogEstimationOptions& options) {
    return SampleModelOptions<BatchLeastSquaresOptions>(options);
  }
  bool recursive() const noexcept { return recursive_.has_value(); }
  /// The recursive estimator if it is an E, else null.
  template <class E>
  const E* Recursive() const noexcept {
    return recursive_ ? std::get_if<E>(&*recursive_) : nullptr;
  }
  /// The recursive estimator's θ and covariance (recursive() must hold).
  const ParamVector<N>& recursive_theta() const noexcept {
    return std::visit([](const auto& e) noexcept -> const ParamVector<N>& { return e.theta(); }, *recursive_);
  }
  ParamMatrix<N> recursive_covariance() const noexcept {
    return std::visit([](const auto& e) noexcept { return e.covariance(); }, *recursive_);
  }
  /// One sample into the recursive estimator. RLS and the Kalman filter solve θ when it is read;
  /// solved here, as Estimate's residual reads it, so that a sample leaving Λ indefinite is
  /// rejected on its own (information_solve.hpp).
  UpdateStatus UpdateRecursive(RecursiveLeastSquares<N>& rls, double, const RegressorMatrix<N>& Y,
                               const Vec6& F) noexcept {
    const UpdateStatus st =
        options_.huber_threshold > 0.0 ? rls.UpdateHuber(Y, F, options_.huber_threshold) : rls.Update(Y, F);
    return st == UpdateStatus::kOk ? rls.Solve() : st;
  }
  UpdateStatus UpdateRecursive(RecursiveTotalLeastSquares<N>& rtls, double, const RegressorMatrix<N>& Y,
                               const Vec6& F) noexcept {
    return rtls.Update(Y, F);
  }
  UpdateStatus UpdateRecursive(ParameterKalmanFilter<N>& kf, double t, const RegressorMatrix<N>& Y,
                               const Vec6& F) noexcept {
    const UpdateStatus st = kf.Update(Y, F, std::isnan(previous_t_) ? 0.0 : std::max(0.0, t - previous_t_));
    return st == UpdateStatus::kOk ? kf.Solve() : st;
  }

  LogEstimationOptions options_;
  Conditioner conditioner_;
  std::unique_ptr<ChangeDetector<N>> detector_;
  // The batch accumulator always runs: for method batch it is the estimator, for the recursive ones
  // it gives the excitation report of the whole log.
  BatchLeastSquares<N> batch_;
  // Blocks for the sandwich covariance: several times the filter's length, over which the residuals
  // are correlated (parameter_uncertainty.hpp).
  BlockCovariance<N> blocks_;
  // Time bins of the residual sums for the offset_drift test (offset_drift.hpp).
  ResidualTrend<N> trend_;
  // --bias-drift (N = 16, batch): the 22-parameter model with the offsets linear in time.
  std::unique_ptr<LinearOffsetDrift> drift_;
  // --method rls, rtls or kf: the recursive estimator, beside the batch accumulator; none for batch.
  std::optional<std::variant<RecursiveLeastSquares<N>, RecursiveTotalLeastSquares<N>, ParameterKalmanFilter<N>>>
      recursive_;
  std::unique_ptr<TraceWriter> trace_;
  LogHealthMonitor health_;
  // Without offsets (N = 10): Σ Y and Σ F of the samples the batch took, which with its accumulators
  // give the same fit with constant offsets (the offset_missing check) without a second pass.
  RegressorMatrix<N> sum_Y_ = RegressorMatrix<N>::Zero();
  Vec6 sum_F_ = Vec6::Zero();
  ResidualSpectrum spectrum_;  ///< the batch residual's lines (the swinging diagnostic)
  // Trace state (not checkpointed: a resumed run writes no trace).
  ParamVector<N> trace_theta_ = ParamVector<N>::Zero();
  Vec6 trace_residual_sq_ = Vec6::Zero();
  std::size_t trace_residual_count_ = 0;
  std::size_t trace_rows_ = 0;
  // Per-sample state.
  ConditionedSample conditioned_;
  bool last_ready_ = false;  // the last Feed produced conditioned_ (scratch: false after a restore)
  RegressorMatrix<N> Y_;
  double previous_t_ = std::numeric_limits<double>::quiet_NaN();
  double next_trace_t_ = -std::numeric_limits<double>::infinity();
  Vec6 residual_sq_ = Vec6::Zero();
  double restart_t_ = std::numeric_limits<double>::quiet_NaN();  // restart_on_change: the last restart's change time
  double huber_psi2_ = 0.0;  // --huber: Σ ψ(z)² and Σ ψ'(z) over the a-posteriori whitened residuals
  double huber_dpsi_ = 0.0;
  std::size_t conditioner_rejects_ = 0;
  double t_first_ = std::numeric_limits<double>::quiet_NaN();
  double t_last_ = std::numeric_limits<double>::quiet_NaN();
};

template <int N, typename Conditioner>
EstimationResult CoreImpl<N, Conditioner>::Finish(EstimationResult result, std::size_t time_rows_skipped) const {
  const LogEstimationOptions& options = options_;
  if (detector_) {
    ChangeDetectionReport& report = result.change_detection;
    report.enabled = true;
    report.changes.clear();
    for (const ChangeEvent<N>& e : detector_->events()) report.changes.push_back(ToDetectedChange<N>(e));
    report.changes_detected = detector_->changes_detected();
    report.threshold = detector_->threshold();
    report.false_alarm_interval_s = detector_->options().false_alarm_interval_s;
    report.max_statistic = detector_->max_statistic();
    report.samples_rejected = detector_->samples_rejected();
  }
  result.filter_restarts = conditioner_.restarts();
  result.samples_filter_edge = conditioner_.pending();
  const std::size_t recursive_rejects =
      recursive_ ? std::visit([](const auto& e) noexcept { return e.samples_rejected(); }, *recursive_) : 0;
  const std::size_t estimator_rejects = batch_.samples_rejected() + recursive_rejects;
  result.samples_rejected = result.rows_skipped + conditioner_rejects_ + estimator_rejects;

  const BatchSolution<N> solution = batch_.Solve();
  ParamVector<N> theta;
  ParamMatrix<N> covariance;    // of theta, for the standard deviations
  ParamMatrix<N> information;   // the metric of the consistency projection
  double information_unit = 1.0;  // information is in units of 1/information_unit²
  std::string covariance_source;  // what the result says of it
  CovarianceKind covariance_kind = CovarianceKind::kModel;
  Vec6 drift_rate = Vec6::Zero();  // --bias-drift: ḃ, heft's sign
  const bool enough_blocks = blocks_.blocks() >= BlockCovariance<N>::kMinBlocks;
  const auto block_sandwich = [&](const ParamVector<N>& th, const Vec6& sigma) {
    SandwichReport sandwich;
    covariance = blocks_.Covariance(th, sigma, batch_.options().rank_tolerance, &sandwich);
    covariance_kind = CovarianceKind::kBlockSandwich;
    covariance_source = "block sandwich (" + std::to_string(blocks_.blocks()) + " blocks of " +
                        std::to_string(blocks_.block_samples()) + " samples" + sandwich.Describe() + ")";
  };
  const auto inverse_of = [&](const ParamMatrix<N>& P) {
    return SolveNormalEquations<N>(P, ParamVector<N>::Zero(), batch_.options().rank_tolerance).inverse;
  };
  if (recursive()) {
    theta = recursive_theta();
    result.samples_used = samples_used();
    result.channel_sigma = options.channel_sigma;
    const double n = std::max<double>(1.0, static_cast<double>(result.samples_used));
    result.residual_rms = (residual_sq_ / n).cwiseSqrt();
    // The noise level relative to the prior sigmas (NoiseScale: reduced χ², or Huber's factor).
    const double scale = NoiseScale();
    const RecursiveLeastSquares<N>* rls = Recursive<RecursiveLeastSquares<N>>();
    const ParameterKalmanFilter<N>* kf = Recursive<ParameterKalmanFilter<N>>();
    if (rls && options.forgetting == 1.0 && enough_blocks && options.huber_threshold == 0.0) {
      // λ = 1: RLS is weighted least squares with the prior weights (and a negligible prior). Not
      // with --huber: the sandwich of the unweighted rows would count the down-weighted contacts
      // (measured: a mass std 36x its error).
      block_sandwich(theta, options.channel_sigma);
      information = rls->information();
    } else if (Recursive<RecursiveTotalLeastSquares<N>>()) {
      covariance = recursive_covariance();  // rescaled to its residuals (recursive_total_least_squares.hpp)
      covariance_kind = CovarianceKind::kRtlsSandwich;
      covariance_source = "rtls sandwich (residual covariance across the wrench rows)";
      information = inverse_of(covariance);
    } else {
      const ParamMatrix<N> P = recursive_covariance();
      covariance = scale * P;
      covariance_kind = CovarianceKind::kRecursiveScaled;
      covariance_source =
          std::string(rls ? "rls" : "kf") +
          (rls && options.huber_threshold > 0.0
               ? " (Huber-weighted) covariance x Huber's factor sum(psi^2)/(sum psi')^2 of the residuals"
               : " covariance x reduced chi-square of the residuals");
      information = rls ? rls->information() : kf->information();
    }
  } else if (drift_) {
    if constexpr (N == kNumBiasedParams) {
      const LinearOffsetDrift::Solution d = drift_->Solve();
      theta = d.theta;
      covariance = d.covariance;
      covariance_source = d.covariance_source;
      covariance_kind = d.sandwich ? CovarianceKind::kBlockSandwich : CovarianceKind::kModel;
      information = d.information;
      information_unit = d.information_unit;
      result.samples_used = d.samples;
      result.channel_sigma = d.channel_sigma;
      result.residual_rms = d.residual_rms;
      drift_rate = d.rate;
      result.bias_drift = OffsetDriftEstimate{options.wrench_sign * d.rate, d.rate_std, d.t_ref};
    }
  } else {
    theta = solution.theta;
    result.samples_used = batch_.samples_used();
    result.channel_sigma = solution.channel_sigma;
    result.residual_rms = solution.residual_rms;
    // Only the ratios of the weights matter to the projection and to the sandwich; relative sigmas
    // keep a noise-free channel (σ̂ at its 1e-300 floor) from overflowing the weights.
    const Vec6 relative_sigma = (solution.channel_sigma / solution.channel_sigma.maxCoeff()).cwiseMax(1e-150);
    information = blocks_.Information(relative_sigma);
    information_unit = solution.channel_sigma.maxCoeff();
    if (enough_blocks) {
      block_sandwich(theta, relative_sigma);
    } else {
      covariance = solution.covariance;
      covariance_kind = CovarianceKind::kModel;
      covariance_source = "model covariance (too few samples for blocks)";
    }
  }
  // RTLS, KF, RLS with forgetting and batch without enough blocks treat the samples as independent.
  // Behind the zero-phase filter they are not: white noise leaves it with Σh² of its variance but its
  // low-frequency density unchanged, so for motion slow compared with the filter the white-noise
  // covariance is Σh² times too small, and is divided by it (docs/accuracy.md, "Filtered
  // configurations", measures the intervals' coverage with and without). The block sandwich
  // measures the correlation instead.
  if (covariance_kind != CovarianceKind::kBlockSandwich && conditioner_.filter_length() > 1) {
    covariance /= MovingAverageCascadeNoiseGain(conditioner_.filter_length());
    covariance_source += ", / sum(h^2) of the low-pass for its correlated residuals";
  }
  // The halves of the log against each other, for the estimators of one constant payload over the
  // whole log (batch, RLS without forgetting): where they disagree beyond the covariance, the
  // covariance is too small for this log, and their spread is added to it (halves_disagree).
  HalvesComparison<N> halves;
  if (!drift_ && (!recursive() || (Recursive<RecursiveLeastSquares<N>>() && options.forgetting == 1.0 &&
                                   options.huber_threshold == 0.0))) {
    const Vec6 sigma = recursive() ? options.channel_sigma : result.channel_sigma;
    halves = blocks_.CompareHalves((sigma / sigma.maxCoeff()).cwiseMax(1e-150), covariance, batch_.options().rank_tolerance);
    if (halves.Disagree()) {
      // The spread of two batch means: (θ₁ − θ₂)(θ₁ − θ₂)ᵀ/4 is the variance of their mean that
      // their difference measures (one degree of freedom), in the directions both determine.
      covariance += 0.25 * halves.difference * halves.difference.transpose();
      covariance_source += " + the spread of the log's halves ((first - second)(first - second)^T / 4)";
    }
  }
  result.covariance = covariance;
  result.excitation = solution.excitation;
  if (drift_) result.excitation = AnalyzeExcitation<N>(information / (information_unit * information_unit));
  result.phi = InertialParameters(theta.template head<kNumInertialParams>());
  const ConsistentSolution<N> consistent = ProjectToConsistent<N>(theta, information);
  result.projection.projected = consistent.projected;
  result.projection.distance = consistent.distance / information_unit;
  result.projection.relative_distance = consistent.relative_distance;
  result.projection.iterations = consistent.iterations;
  result.projection.converged = consistent.converged;
  result.projection.regularized = consistent.regularized;
  result.consistent_phi = InertialParameters(consistent.theta.template head<kNumInertialParams>());
  if constexpr (N == kNumBiasedParams) {
    // The model is sign·reading = Y·φ + b, so the offset of the raw reading is sign·b.
    result.bias = Vec6(options.wrench_sign * consistent.theta.template tail<kNumBiasParams>());
  }
  result.uncertainty = PropagateUncertainty(consistent.theta, covariance, covariance_source);
  // The stop criterion: the reported estimate's std against the default tolerances, and the poorly
  // excited directions of the same information the projection used (any scale: only its directions
  // and their relative strength matter).
  result.identifiability = AssessIdentifiability(consistent.theta, covariance, information);
  // What the log does not bound is reported at the value heft can defend: the estimate without its
  // poorly excited components (minimum norm), made consistent — as long as that moves no quantity
  // the log does bound by more than its std (else the reported estimate stays).
  bool unbounded = false;
  for (const IdentifiedQuantity& q : result.identifiability.quantities) unbounded = unbounded || !q.excited;
  if (unbounded) {
    const ParamVector<N> trimmed =
        WithoutPoorlyExcited<N>(theta, information, result.identifiability.tolerances.weak_direction);
    ConsistentSolution<N> defended = ProjectToConsistent<N>(trimmed, information);
    if (!result.identifiability.Bounded("inertia")) defended.theta = WithInertiaMargin<N>(defended.theta);
    const IdentifiabilityReport check = AssessIdentifiability(defended.theta, covariance, information);
    bool keeps_bounded = check.available && check.quantities.size() == result.identifiability.quantities.size();
    for (std::size_t i = 0; keeps_bounded && i < check.quantities.size(); ++i) {
      const IdentifiedQuantity& before = result.identifiability.quantities[i];
      if (!before.excited) continue;
      keeps_bounded = std::abs(check.quantities[i].value - before.value) <= before.std;
    }
    if (keeps_bounded) {
      result.consistent_phi = InertialParameters(defended.theta.template head<kNumInertialParams>());
      if constexpr (N == kNumBiasedParams) {
        result.bias = Vec6(options.wrench_sign * defended.theta.template tail<kNumBiasParams>());
      }
      result.uncertainty = PropagateUncertainty(defended.theta, covariance, covariance_source);
      result.identifiability = check;
    }
  }
  if (options.bounds || options.prior) {
    ApplyBounds<N>(options.bounds, options.prior, theta, covariance, information, covariance_source,
                   options.wrench_sign, result);
  }
  FitCheckInput fit = FitCheck(solution);
  if (drift_) {  // --bias-drift: the fit the result reports is the drift model's, not the constant offsets'
    fit.phi = theta.template head<kNumInertialParams>();
    fit.sigma_mass = std::sqrt(std::max(0.0, covariance(kMass, kMass)));
    fit.residual_rms = result.residual_rms;
  }
  AddFitDiagnostics(fit, result);
  health_.Report(result, time_rows_skipped);
  const double t_ref = result.bias_drift ? result.bias_drift->t_ref : 0.0;
  for (Diagnostic& d : OffsetDriftDiagnostics(trend_.Analyze(theta, drift_rate, t_ref), result.residual_rms,
                                              drift_ != nullptr, options.wrench_sign)) {
    result.diagnostics.push_back(std::move(d));
  }
  if (halves.Disagree()) result.diagnostics.push_back(HalvesDiagnostic<N>(halves, covariance));
  return result;
}

template <int N, typename Conditioner>
FitCheckInput CoreImpl<N, Conditioner>::FitCheck(const BatchSolution<N>& solution) const {
  FitCheckInput in;
  in.parameters = N;
  in.wrench_sign = options_.wrench_sign;
  in.samples = batch_.samples_used();
  in.phi = solution.theta.template head<kNumInertialParams>();
  in.sigma_mass = std::sqrt(std::max(0.0, solution.covariance(kMass, kMass)));
  in.residual_rms = solution.residual_rms;
  const double n = static_cast<double>(batch_.samples_used());
  if constexpr (N == kNumInertialParams) {
    if (6 * batch_.samples_used() > 2 * static_cast<std::size_t>(kNumBiasedParams)) {
      // The batch fit with constant offsets, from the same accumulators: the row of channel c is
      // [y_c, e_c], so Σ [y_c; e_c][y_c; e_c]ᵀ adds Σ y_c (= row c of Σ Y) and n to Σ y_c·y_cᵀ.
      // Weighted as the batch weighs, then once more with the noise of its own residuals.
      Vec6 sigma = solution.channel_sigma.cwiseMax(1e-300);
      Vector16d theta = Vector16d::Zero();
      Vec6 rss = Vec6::Zero();
      ParamMatrix<kNumBiasedParams> inverse = ParamMatrix<kNumBiasedParams>::Zero();
      for (int round = 0; round < 2; ++round) {
        ParamMatrix<kNumBiasedParams> A = ParamMatrix<kNumBiasedParams>::Zero();
        Vector16d b = Vector16d::Zero();
        for (int c = 0; c < 6; ++c) {
          const double w = 1.0 / (sigma[c] * sigma[c]);
          A.template topLeftCorner<kNumInertialParams, kNumInertialParams>() += w * batch_.channel_information(c);
          A.template block<kNumInertialParams, 1>(0, kNumInertialParams + c) = w * sum_Y_.row(c).transpose();
          A.template block<1, kNumInertialParams>(kNumInertialParams + c, 0) = w * sum_Y_.row(c);
          A(kNumInertialParams + c, kNumInertialParams + c) = w * n;
          b.template head<kNumInertialParams>() += w * batch_.channel_rhs(c);
          b[kNumInertialParams + c] = w * sum_F_[c];
        }
        const NormalEquationSolution<kNumBiasedParams> sol =
            SolveNormalEquations<kNumBiasedParams>(A, b, batch_.options().rank_tolerance);
        theta = sol.theta;
        inverse = sol.inverse;
        for (int c = 0; c < 6; ++c) {
          const Vector10d phi = theta.template head<kNumInertialParams>();
          const double offset = theta[kNumInertialParams + c];
          const double r = batch_.channel_sum_squares()[c] - 2.0 * (phi.dot(batch_.channel_rhs(c)) + offset * sum_F_[c]) +
                           phi.dot(batch_.channel_information(c) * phi) + 2.0 * offset * sum_Y_.row(c).dot(phi) +
                           n * offset * offset;
          rss[c] = std::max(r, 0.0);
        }
        const double dof = std::max(1.0, n - static_cast<double>(kNumBiasedParams) / 6.0);
        for (int c = 0; c < 6; ++c) sigma[c] = std::max(std::sqrt(rss[c] / dof), 1e-300);
      }
      in.have_offset_fit = true;
      in.offset_fit_mass = theta[kMass];
      for (int c = 0; c < 6; ++c) {
        in.offset_fit_rms[c] = std::sqrt(rss[c] / n);
        in.offsets[c] = theta[kNumInertialParams + c];
        in.offset_std[c] = std::sqrt(std::max(0.0, inverse(kNumInertialParams + c, kNumInertialParams + c)));
      }
    }
  }
  constexpr std::size_t kNoiseTerms = 100;
  const int L = conditioner_.filter_length();
  if (L <= 1 && health_.estimator_noise.terms >= kNoiseTerms) {
    in.noise = PredictedResidualNoise(health_.estimator_noise.covariance(), in.phi);
    in.have_noise = true;
  } else if (L > 1 && health_.raw_noise.terms >= kNoiseTerms && health_.estimator_noise.terms >= kNoiseTerms) {
    // Behind the zero-phase filter white noise keeps Σh² of its variance, and its second
    // differences Σ(Δ²h)². Two measures of the white noise then, each too high where it fails: the
    // raw readings' (where they carry content above the cutoff, e.g. vibration, that the filter
    // removes) and the filtered samples' (where the filter is so narrow that their second
    // differences are signal). The lower one is taken.
    const double gain = MovingAverageCascadeNoiseGain(L);
    const Vec6 raw = PredictedResidualNoise(health_.raw_noise.covariance(), in.phi) * std::sqrt(gain);
    const Vec6 filtered = PredictedResidualNoise(health_.estimator_noise.covariance(), in.phi) *
                          std::sqrt(6.0 * gain / MovingAverageCascadeSecondDifferenceGain(L));
    in.noise = raw.cwiseMin(filtered);
    in.have_noise = true;
    // Angular acceleration derived from the gyro behind the filter: its noise is not measured.
    in.motion_noise_measured = !conditioner_.filtering() || (base.robot.empty() && !base.derived_angular_acceleration);
  }
  if (in.have_noise) in.unexplained_line = spectrum_.StrongestUnexplainedLine(in.phi, in.noise, kSwingingLineRatio);
  if (batch_.samples_used() > static_cast<std::size_t>(N)) {
    const auto [ratio, mass] = FlippedSpecificForceFit<N>(batch_, solution.theta, solution.channel_sigma);
    in.have_flipped_fit = true;
    in.flipped_rss_ratio = ratio;
    in.flipped_mass = mass;
  }
  return in;
}

template <int N, typename Conditioner>
void CoreImpl<N, Conditioner>::Save(StateWriter& out) const {
  const_cast<CoreImpl*>(this)->Visit(out);  // the writer only reads
}

template <int N, typename Conditioner>
void CoreImpl<N, Conditioner>::Load(StateReader& in) {
  Visit(in);
}

/// The static-pose chain (LogEstimationOptions::static_poses): each row at rest, its specific force
/// from the log (sensor frame) or from the robot's kinematics at q with q̇ = q̈ = 0 (joint space),
/// into StaticPoseEstimator; nothing filtered or differentiated.
template <int N>
class StaticCoreImpl final : public EstimationSession::Core {
 public:
  StaticCoreImpl(const LogEstimationOptions& options, const StreamLayout& layout, EstimationResult base_result,
                 const Robot* robot)
      : options_(options), layout_(layout), robot_(robot), estimator_(PoseOptions(options)) {
    base = std::move(base_result);
    base.filtered = false;
    base.filter_length = 1;
    base.filter_cutoff_hz = 0.0;
    base.derived_angular_acceleration = false;
    base.derived_joint_velocity = false;
    base.derived_joint_acceleration = false;
    if (robot_) {
      zero_ = JointVector::Zero(robot_->dof());
    }
  }

  void Feed(const LogSample& s) override {
    health_.Reading(s.t, s.wrench);
    last_ready_ = false;
    Vec3 specific_force;
    if (robot_) {
      if (s.q.size() != robot_->dof() || !s.q.allFinite()) {
        ++conditioner_rejects_;
        return;
      }
      const SensorKinematics kin = robot_->SensorMotionFromJointState(s.q, zero_, zero_, data_, /*compute_pose=*/false);
      specific_force = kin.motion().specific_force_S;
    } else {
      specific_force = s.specific_force_S;
    }
    if (!std::isfinite(s.t)) {
      ++conditioner_rejects_;
      return;
    }
    const Vec6 F = options_.wrench_sign * s.wrench;
    if (estimator_.Update(specific_force, F) != UpdateStatus::kOk) return;
    if (!RowIsStill(s, layout_)) ++moving_rows_;
    conditioned_.t = s.t;
    conditioned_.F = F;
    RigidRegressor(SensorMotion{specific_force, Vec3::Zero(), Vec3::Zero()}, conditioned_.Y);
    if constexpr (N == kNumBiasedParams) {
      Regressor16 Y;
      Y.template leftCols<kNumInertialParams>() = conditioned_.Y;
      Y.template rightCols<kNumBiasParams>().setIdentity();
      trend_.Update(s.t, Y, F);
    } else {
      trend_.Update(s.t, conditioned_.Y, F);
    }
    last_ready_ = true;
  }

  EstimationResult Finish(EstimationResult result, std::size_t time_rows_skipped) const override;
  std::size_t samples_used() const noexcept override { return estimator_.samples_used(); }
  void Save(StateWriter& out) const override { const_cast<StaticCoreImpl*>(this)->Visit(out); }
  void Load(StateReader& in) override { Visit(in); }
  void CloseTrace() override {}
  const ConditionedSample* LastConditioned() const noexcept override { return last_ready_ ? &conditioned_ : nullptr; }
  double restart_t() const noexcept override { return std::numeric_limits<double>::quiet_NaN(); }

  template <class Archive>
  void Visit(Archive& ar) {
    ar.Tag("StaticEstimationCore");
    ar.Value(estimator_);
    ar.Value(moving_rows_);
    ar.Value(conditioner_rejects_);
    ar.Value(health_);
    ar.Value(trend_);
  }

 private:
  static StaticPoseOptions PoseOptions(const LogEstimationOptions& options) {
    StaticPoseOptions o;
    o.limits = options.limits;
    return o;
  }

  LogEstimationOptions options_;
  StreamLayout layout_;
  const Robot* robot_;
  StaticPoseEstimator<N> estimator_;
  // Runs, extremes and time steps of the raw readings (stuck, saturation, time). Its period stays 0:
  // the steps between static poses are no leaps.
  LogHealthMonitor health_;
  // The offset_drift test's time bins, from one row per bin: a log of a few dozen single-row poses
  // has the bins it needs.
  ResidualTrend<N> trend_{1};
  RobotData data_;
  JointVector zero_;
  ConditionedSample conditioned_;
  bool last_ready_ = false;
  std::size_t moving_rows_ = 0;
  std::size_t conditioner_rejects_ = 0;
};

template <int N>
EstimationResult StaticCoreImpl<N>::Finish(EstimationResult result, std::size_t time_rows_skipped) const {
  const StaticPoseSolution<N> solution = estimator_.Solve();
  result.samples_used = estimator_.samples_used();
  result.samples_rejected = result.rows_skipped + conditioner_rejects_ + estimator_.samples_rejected();
  result.samples_filter_edge = 0;
  result.channel_sigma = solution.channel_sigma;
  result.residual_rms = solution.residual_rms;
  result.excitation = solution.excitation;
  StaticPoseReport& report = result.static_poses;
  report.enabled = true;
  report.poses = solution.poses;
  report.noise = solution.Describe();
  if (moving_rows_ > 0) {
    report.moving_rows = moving_rows_;
    char buf[400];
    std::snprintf(buf, sizeof buf,
                  "static poses: %zu of %zu rows move (logged |%s| above %.3g rad/s); they were used as if at rest, "
                  "which biases mass and centre of mass: keep only the rows where the robot stands still, or "
                  "estimate without --static",
                  moving_rows_, result.samples_used, robot_ ? "dq" : "w", StillLimits{}.angular_velocity);
    result.warnings.push_back(buf);
  }
  if (!solution.solved) {
    health_.Report(result, time_rows_skipped);
    return result;
  }
  const bool have_covariance = solution.covariance.allFinite();
  result.covariance = solution.covariance;
  result.phi = InertialParameters(solution.theta.template head<kNumInertialParams>());
  // The inertia has no information: the projection then takes the least inertia the mass and
  // first moment allow (a point mass at the centre of mass, strictly consistent), which is what the
  // result reports, marked as not determined.
  const ParamMatrix<N> information = solution.information / solution.information.diagonal().maxCoeff();
  const ConsistentSolution<N> consistent = ProjectToConsistent<N>(solution.theta, information);
  result.projection.projected = consistent.projected;
  result.projection.distance = consistent.distance * std::sqrt(solution.information.diagonal().maxCoeff());
  result.projection.relative_distance = consistent.relative_distance;
  result.projection.iterations = consistent.iterations;
  result.projection.converged = consistent.converged;
  result.projection.regularized = consistent.regularized;
  const ParamVector<N> reported = WithInertiaMargin<N>(consistent.theta);
  result.consistent_phi = InertialParameters(reported.template head<kNumInertialParams>());
  if constexpr (N == kNumBiasedParams) {
    result.bias = Vec6(options_.wrench_sign * reported.template tail<kNumBiasParams>());
  }
  const std::string source = "static pose means (" + report.noise.substr(report.noise.find("; ") + 2) + ")";
  if (have_covariance) {
    result.uncertainty = PropagateUncertainty(reported, solution.covariance, source);
    result.identifiability = AssessIdentifiability(reported, solution.covariance, solution.information);
  } else {
    result.identifiability.summary = "identifiability not available: " + report.noise;
  }
  if (options_.bounds || options_.prior) {
    ApplyBounds<N>(options_.bounds, options_.prior, solution.theta, solution.covariance, information, source,
                   options_.wrench_sign, result);
  }
  // The fit checks of the moving path, on the pose means: wrench_sign (a wrong sign gives −φ
  // exactly), offset_missing (without offsets: the same poses solved with them) and model_misfit
  // (against the rows' scatter within their poses, where there are enough rows). The noise is the
  // within-pose scatter; without it (one row per pose) offset_missing asks the offsets to cut the
  // residual instead, and model_misfit is not judged (the pose means' residuals are the only
  // measure of the noise there).
  FitCheckInput check;
  check.parameters = N;
  check.wrench_sign = options_.wrench_sign;
  check.samples = solution.samples;
  check.phi = solution.theta.template head<kNumInertialParams>();
  check.sigma_mass = have_covariance ? std::sqrt(std::max(solution.covariance(kMass, kMass), 0.0)) : 0.0;
  check.residual_rms = solution.residual_rms;
  if (solution.within_sigma.maxCoeff() > 0.0) {
    check.noise = solution.within_sigma;
    check.have_noise = true;
    check.motion_noise_measured = true;  // the scatter carries the logged specific force's noise
    check.noise_source = "from the rows' scatter within their poses";
  }
  if constexpr (N == kNumInertialParams) {
    const StaticPoseSolution<kNumBiasedParams> with = estimator_.SolveWithOffsets();
    if (with.solved) {
      check.have_offset_fit = true;
      check.offset_fit_mass = with.theta[kMass];
      check.offset_fit_rms = with.residual_rms;
      for (int c = 0; c < 6; ++c) {
        const int o = kNumInertialParams + c;
        check.offsets[c] = with.theta[o];
        // NaN (no degree of freedom left) counts as unknown: the offset is then not significant.
        check.offset_std[c] = std::isfinite(with.covariance(o, o)) ? std::sqrt(std::max(with.covariance(o, o), 0.0)) : 0.0;
      }
    }
  }
  EstimationResult findings;
  AddFitDiagnostics(check, findings);
  for (Diagnostic& d : findings.diagnostics) {
    if (d.code == kDiagnosticWrenchSign || d.code == kDiagnosticOffsetMissing || d.code == kDiagnosticModelMisfit) {
      result.diagnostics.push_back(std::move(d));
    }
  }
  // offset_drift: the residual of the rows against the pose fit, trending over the log (a sensor
  // warming up between the first poses and the last).
  for (Diagnostic& d : OffsetDriftDiagnostics(trend_.Analyze(solution.theta), solution.residual_rms,
                                              /*drift_modelled=*/false, options_.wrench_sign)) {
    result.diagnostics.push_back(std::move(d));
  }
  if (options_.bias_drift) {
    result.warnings.push_back(
        "--bias-drift is not applied to static poses: the offsets are estimated as constant (the offset_drift test "
        "still runs); hold the poses after the sensor has warmed up, or record a moving log for the drift model");
  }
  health_.Report(result, time_rows_skipped);
  return result;
}

/// Whether the stream needs the zero-phase filter (asked for, or derivatives missing).
bool NeedsFilter(const LogEstimationOptions& options, const StreamLayout& layout) noexcept {
  if (options.cutoff_hz) return true;
  if (layout.joint_count > 0) return !(layout.has_joint_velocities && layout.has_joint_accelerations);
  return !layout.has_angular_acceleration;
}

}  // namespace

EstimationSession::EstimationSession(const LogEstimationOptions& options, const StreamLayout& layout,
                                     std::string source, double t_from)
    : options_(options), layout_(layout), source_(std::move(source)), t_from_(t_from) {
  ValidateLogEstimationOptions(options_);
  if (options_.auto_cutoff) {
    throw std::invalid_argument(source_ + ": --cutoff auto needs the whole log's spectrum before the first sample "
                                "(heft estimate); a stream needs a cutoff in Hz");
  }
  if (layout_.joint_count > 0) {
    if (!options_.robot) {
      throw std::invalid_argument(source_ + ": a joint-space log (columns q1..q" + std::to_string(layout_.joint_count) +
                                  ") needs a robot model (--robot)");
    }
    if (options_.robot->dof() != layout_.joint_count) {
      throw std::invalid_argument(source_ + ": the log has " + std::to_string(layout_.joint_count) +
                                  " joints but the robot '" + options_.robot->name + "' has " +
                                  std::to_string(options_.robot->dof()));
    }
    robot_ = std::make_unique<Robot>(*options_.robot);
  }
  if (options_.static_poses && options_.detect_changes) {
    throw std::invalid_argument(source_ + ": --static and --detect-changes exclude each other (static poses are "
                                "estimated as one payload; estimate each set of poses on its own)");
  }
  if (options_.detect_changes && NeedsFilter(options_, layout_)) {
    const std::string columns = layout_.joint_count > 0 ? "dq1..dqN and ddq1..ddqN" : "dwx dwy dwz";
    throw std::invalid_argument(
        source_ + ": change detection needs the motion derivatives in the log (" + columns + ") and no filter, but " +
        (options_.cutoff_hz ? std::string("--cutoff asks for the zero-phase filter")
                            : "the log lacks them, so they would be derived through the zero-phase filter") +
        "; the filter correlates the residuals and the detector then false-alarms");
  }
  held_.reserve(kRateSamples);
}

EstimationSession::~EstimationSession() = default;

std::unique_ptr<EstimationSession::Core> EstimationSession::MakeCore(double measured_rate, bool trace) const {
  EstimationResult base;
  base.method = options_.method;
  base.forgetting = options_.method == EstimationMethod::kRls || options_.method == EstimationMethod::kRtls
                        ? options_.forgetting
                        : 1.0;
  if (options_.method == EstimationMethod::kRls && options_.forgetting < 1.0) {
    base.forgetting_mode = ToString(options_.forgetting_mode);
  }
  if (options_.method == EstimationMethod::kRls) base.huber_threshold = options_.huber_threshold;
  base.wrench_sign = options_.wrench_sign;
  base.sample_rate_hz = measured_rate;
  if (options_.static_poses) {
    if (layout_.joint_count > 0) base.robot = options_.robot->name;
    if (options_.bias) return std::make_unique<StaticCoreImpl<kNumBiasedParams>>(options_, layout_, std::move(base), robot_.get());
    return std::make_unique<StaticCoreImpl<kNumInertialParams>>(options_, layout_, std::move(base), robot_.get());
  }
  const double rate = measured_rate > 0 ? measured_rate : 1000.0;
  const bool detect = options_.detect_changes;
  if (layout_.joint_count > 0) {
    const JointConditionerOptions jo =
        JointConditionerOptionsFor(options_.wrench_sign, layout_.has_joint_velocities, layout_.has_joint_accelerations,
                                   options_.cutoff_hz, rate, source_);
    base.robot = options_.robot->name;
    base.derived_joint_velocity = !jo.have_dq;
    base.derived_joint_acceleration = !(jo.have_dq && jo.have_ddq);
    if (options_.bias) {
      return std::make_unique<CoreImpl<kNumBiasedParams, JointSampleConditioner>>(options_, std::move(base), detect, trace,
                                                                                  *robot_, jo);
    }
    return std::make_unique<CoreImpl<kNumInertialParams, JointSampleConditioner>>(options_, std::move(base), detect, trace,
                                                                                   *robot_, jo);
  }
  const SampleConditionerOptions co = SampleConditionerOptionsFor(
      options_.wrench_sign, layout_.has_angular_acceleration, options_.cutoff_hz, rate, source_);
  base.derived_angular_acceleration = co.derive_angular_acceleration;
  if (options_.bias) {
    return std::make_unique<CoreImpl<kNumBiasedParams, SampleConditioner>>(options_, std::move(base), detect, trace, co);
  }
  return std::make_unique<CoreImpl<kNumInertialParams, SampleConditioner>>(options_, std::move(base), detect, trace, co);
}

void EstimationSession::Start() {
  core_ = MakeCore(MedianSampleRate(held_), true);
  for (const LogSample& s : held_) {
    if (s.t >= t_from_) core_->Feed(s);
  }
  held_.clear();
}

void EstimationSession::Push(const LogSample& sample) {
  if (std::isnan(first_t_)) first_t_ = sample.t;
  last_t_ = sample.t;
  ++pushed_;
  if (core_) {
    if (sample.t >= t_from_) core_->Feed(sample);
    return;
  }
  held_.push_back(sample);
  if (held_.size() >= kRateSamples) Start();
}

const ConditionedSample* EstimationSession::LastConditioned() const noexcept {
  return core_ ? core_->LastConditioned() : nullptr;
}

void EstimationSession::CloseTrace() {
  if (core_) core_->CloseTrace();
}

std::size_t EstimationSession::samples_used() const noexcept { return core_ ? core_->samples_used() : 0; }

EstimationResult EstimationSession::Result(const StreamCounts& counts) const {
  std::unique_ptr<Core> temporary;
  const Core* core = core_.get();
  if (!core) {
    temporary = MakeCore(MedianSampleRate(held_), false);
    for (const LogSample& s : held_) {
      if (s.t >= t_from_) temporary->Feed(s);
    }
    core = temporary.get();
  }
  EstimationResult result = core->base;
  result.rows_read = counts.rows_read;
  result.rows_skipped = counts.rows_skipped;
  result.row_errors = counts.row_errors;
  result.duration_s = std::isnan(first_t_) ? 0.0 : last_t_ - first_t_;
  result = core->Finish(std::move(result), counts.rows_skipped_for_time);
  if (result.change_detection.enabled) {
    result.change_detection.estimate_from_t =
        !std::isnan(core->restart_t()) ? core->restart_t() : std::isnan(first_t_) ? 0.0 : first_t_;
  }
  if (result.change_detection.enabled && !result.change_detection.changes.empty()) {
    // Fed one sample at a time, the session cannot go back to the last change (EstimateFromLog
    // re-reads its file from there): say that this estimate mixes the payloads.
    const DetectedChange& last = result.change_detection.changes.back();
    const double from = std::max(t_from_, result.change_detection.estimate_from_t);
    if (last.t > from) {
      char buf[160];
      std::snprintf(buf, sizeof buf,
                    " (the last: %s at t = %.6g s) but this estimate uses every sample from t = %.6g s",
                    std::string(ToString(last.change)).c_str(), last.t, from);
      result.warnings.push_back(std::to_string(result.change_detection.changes_detected) + " payload change(s) detected" +
                                buf + " on: it mixes the payloads before and after the change (the changes list "
                                "each one's mass before and after it; heft estimate --detect-changes on the "
                                "recorded log estimates from the last change on)");
    }
  }
  if (result.samples_used == 0) {
    if (t_from_ > -std::numeric_limits<double>::infinity()) {
      throw std::runtime_error(source_ + ": no sample after the last detected change (t = " + std::to_string(t_from_) +
                               " s) could be used (" + std::to_string(result.samples_rejected) + " rejected)");
    }
    throw std::runtime_error(source_ + ": no sample could be used (" + std::to_string(result.samples_rejected) +
                             " rejected, " + std::to_string(result.samples_filter_edge) +
                             " lost to the filter's start-up: the log may be shorter than the filter)");
  }
  result.consistency = result.phi.CheckConsistency();
  const bool static_poses = result.static_poses.enabled;
  if (static_poses) {
    // Static poses determine mass, first moment and offsets only: what they leave open is reported
    // by the not_excited diagnostic (AddNotExcitedDiagnostics), not as a generic warning.
  } else if (!result.excitation.full_rank()) {
    result.warnings.push_back("not identifiable: " + result.excitation.Summary());
  } else if (!result.excitation.weak.empty()) {
    result.warnings.push_back("weak excitation: " + result.excitation.Summary());
  }
  if (!result.consistency.consistent() && !(static_poses && result.phi.mass() > 0.0)) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "; reported: its projection onto the consistent set (moved %.3g in the information "
                  "metric, %.3g relative%s)", result.projection.distance, result.projection.relative_distance,
                  result.projection.converged ? "" : ", not converged");
    result.warnings.push_back("estimate is not physically consistent: " + result.consistency.FailedSummary() + buf);
  }
  if (result.rows_skipped > 0 && !result.row_errors.empty()) {
    result.warnings.push_back(std::to_string(result.rows_skipped) + " malformed row(s) skipped; first: " +
                              result.row_errors.front());
  }
  if (result.filter_restarts > 0) {
    result.warnings.push_back("gaps in time restarted the filter " + std::to_string(result.filter_restarts) +
                              " time(s)");
  }
  AddNotExcitedDiagnostics(result);
  return result;
}

namespace {

/// FNV-1a, 64 bit (Fowler, Noll, Vo; the public-domain reference parameters), as 16 hex digits.
std::string Fnv1a64Hex(const std::string& text) {
  std::uint64_t h = 14695981039346656037ULL;
  for (const unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

}  // namespace

std::string RobotModelHash(const RobotModel& model) {
  // Every field of the model but its name and source, in hex-float (exact).
  std::string t = std::string("convention=") + ToString(model.convention);
  char buf[48];
  const auto number = [&](double v) {
    std::snprintf(buf, sizeof buf, " %a", v);
    t += buf;
  };
  const auto matrix = [&](const auto& m) {
    for (Eigen::Index r = 0; r < m.rows(); ++r) {
      for (Eigen::Index c = 0; c < m.cols(); ++c) number(m(r, c));
    }
  };
  for (const LinkParameters& l : model.links) {
    t += std::string(" | ") + ToString(l.type);
    number(l.a);
    number(l.alpha);
    number(l.d);
    number(l.theta_offset);
    matrix(l.origin.matrix());
    matrix(l.axis);
    number(l.mass);
    matrix(l.com);
    matrix(l.inertia_com);
    number(l.limits.q_min);
    number(l.limits.q_max);
    number(l.limits.dq_max);
    number(l.limits.ddq_max);
    number(l.limits.tau_max);
  }
  t += " | sensor";
  matrix(model.X_NS.matrix());
  t += " | gravity";
  matrix(model.gravity_B);
  return Fnv1a64Hex(t);
}

std::string EstimationSession::Fingerprint() const {
  // Everything that shapes the state or what is done with the next sample; numbers in hex-float so
  // the text is exact.
  // /2: the RTLS state holds its row products (the residual sandwich); a /1 checkpoint is refused.
  // /3: the state holds the log-health monitor (runs, extremes, time steps, noise) and the sums of
  // the offset check; a /2 checkpoint is refused.
  // /4: and the residual-trend bins of the offset_drift test; a /3 checkpoint is refused.
  // /5: the sensor-frame conditioner's filter holds 22 channels (12 regressor signals), not 70; a
  // /4 checkpoint is refused.
  std::string f = "heft-estimation-session/5";
  char buf[64];
  const auto number = [&](const char* key, double v) {
    std::snprintf(buf, sizeof buf, " %s=%a", key, v);
    f += buf;
  };
  const auto vec6 = [&](const char* key, const Vec6& v) {
    f += std::string(" ") + key + "=";
    for (int i = 0; i < 6; ++i) {
      std::snprintf(buf, sizeof buf, "%s%a", i ? "," : "", v[i]);
      f += buf;
    }
  };
  f += std::string(" method=") + ToString(options_.method);
  f += options_.bias ? " bias=1" : " bias=0";
  if (options_.bias_drift) f += " bias_drift=1";
  number("forgetting", options_.forgetting);
  // Only when set, so that checkpoints written before these options existed still load.
  if (options_.forgetting_mode != ForgettingMode::kExponential) {
    f += std::string(" forgetting_mode=") + ToString(options_.forgetting_mode);
  }
  if (options_.huber_threshold != 0.0) number("huber", options_.huber_threshold);
  if (options_.detect_changes && options_.restart_on_change) f += " restart=1";
  number("sigma_s", options_.sigma_specific_force);
  number("sigma_w", options_.sigma_angular_velocity);
  number("sigma_dw", options_.sigma_angular_acceleration);
  vec6("process_noise", (Vec6() << options_.process_noise.mass, options_.process_noise.first_moment,
                         options_.process_noise.inertia, options_.process_noise.force_bias,
                         options_.process_noise.torque_bias, 0.0).finished());
  number("wrench_sign", options_.wrench_sign);
  number("cutoff", options_.cutoff_hz.value_or(-1.0));
  vec6("channel_sigma", options_.channel_sigma);
  number("t_from", t_from_);
  f += options_.detect_changes ? " detect=1" : " detect=0";
  // static=2: the static state holds Σ [F; s] (the offset check) and the residual-trend bins; a
  // static=1 checkpoint is refused.
  if (options_.static_poses) f += " static=2";  // only when set, so that older checkpoints load
  if (options_.detect_changes) {
    number("false_alarm_interval", options_.change_detector.false_alarm_interval_s);
    // The detector's state holds its estimate's low-pass and the second differences of its noise
    // model since these options: detect=1 checkpoints written before them are refused.
    number("detector_cutoff", options_.change_detector.estimate_cutoff_hz);
    f += options_.change_detector.noise_model == ResidualNoiseModel::kFromResiduals ? " detector_noise=residuals"
                                                                                     : " detector_noise=differences";
  }
  f += " joints=" + std::to_string(layout_.joint_count);
  f += layout_.has_angular_acceleration ? " dw=1" : " dw=0";
  f += layout_.has_joint_velocities ? " dq=1" : " dq=0";
  f += layout_.has_joint_accelerations ? " ddq=1" : " ddq=0";
  if (options_.robot) {
    // The name for the reader; the geometry (and everything else the kinematics use) as a hash of
    // its exact hex-float text: the same name with a moved sensor is another robot.
    f += " robot=" + options_.robot->name + "/" + std::to_string(options_.robot->dof());
    f += " robot_model=" + RobotModelHash(*options_.robot);
  }
  return f;
}

void EstimationSession::SaveState(StateWriter& out) const {
  out.Tag("EstimationSession");
  bool started = core_ != nullptr;
  out.Value(started);
  out.Value(pushed_);
  out.Value(first_t_);
  out.Value(last_t_);
  out.Value(held_);
  if (core_) {
    out.Value(core_->base.sample_rate_hz);
    core_->Save(out);
  }
}

void EstimationSession::LoadState(StateReader& in) {
  in.Tag("EstimationSession");
  bool started = false;
  in.Value(started);
  in.Value(pushed_);
  in.Value(first_t_);
  in.Value(last_t_);
  in.BoundedLength(held_, kRateSamples);
  core_.reset();
  if (started) {
    double rate = 0.0;
    in.Value(rate);
    core_ = MakeCore(rate, false);  // a resumed run writes no trace
    core_->Load(in);
  }
}

}  // namespace heft
