#include "heft/sim/excitation_design.hpp"

#include <nlopt.h>

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <vector>

#include "heft/core/number_text.hpp"
#include "heft/estimation/sample_check.hpp"
#include "heft/model/regressor.hpp"

namespace heft {

namespace {

using Info = ParamMatrix<kNumInertialParams>;


Vec6 RowWeights(const Vec6& channel_sigma) {
  const Vec6 sigma = (channel_sigma.array() > 0.0).all() ? channel_sigma : DefaultChannelSigma();
  return sigma.cwiseInverse();  // W^½
}

/// A += Σ (W^½ Y)ᵀ (W^½ Y) over `samples` times evenly spread over [0, span). Allocation-free.
void AccumulateInformation(const Robot& robot, const Trajectory& trajectory, double span, int samples,
                           const Vec6& sqrt_w, RobotData& data, Info& A) {
  JointVector q, dq, ddq;
  Regressor10 Y;
  for (int i = 0; i < samples; ++i) {
    const double t = span * static_cast<double>(i) / static_cast<double>(samples);
    trajectory.Evaluate(t, q, dq, ddq);
    RigidRegressor(robot.SensorMotionFromJointState(q, dq, ddq, data, false).motion(), Y);
    Y = sqrt_w.asDiagonal() * Y;
    A.noalias() += Y.transpose() * Y;
  }
}

/// Figures of merit of an information matrix from `samples` samples. With `floor` > 0 every
/// eigenvalue is raised to at least floor·λ_max, so that a singular matrix still gives a finite
/// (large) value to the optimiser; with floor = 0 a singular matrix gives inf and −inf.
struct Figures {
  double log_cond;  // ln √(λmax/λmin) of the equilibrated matrix
  double log_det;   // ln det(A / samples)
};
Figures FiguresOf(const Info& A, int samples, double floor) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  if (!A.allFinite()) return {kInf, -kInf};
  // Jacobi equilibration; an all-zero column keeps a unit scale (its eigenvalue is then 0).
  Eigen::Matrix<double, kNumInertialParams, 1> scale;
  for (int i = 0; i < kNumInertialParams; ++i) scale[i] = A(i, i) > 0.0 ? 1.0 / std::sqrt(A(i, i)) : 1.0;
  const Info As = scale.asDiagonal() * A * scale.asDiagonal();
  const auto log_ratio = [&](const Eigen::Matrix<double, kNumInertialParams, 1>& eig, double& log_sum) {
    const double lmax = eig.maxCoeff();
    double lmin = kInf;
    log_sum = 0.0;
    for (int i = 0; i < kNumInertialParams; ++i) {
      const double l = floor > 0.0 ? std::max(eig[i], floor * lmax) : eig[i];
      lmin = std::min(lmin, l);
      log_sum += l > 0.0 ? std::log(l) : -kInf;
    }
    return lmin > 0.0 && lmax > 0.0 ? std::log(lmax / lmin) : kInf;
  };
  double unused = 0.0, log_det = 0.0;
  const Eigen::JacobiSVD<Info> es(As);  // singular values = eigenvalues (PSD)
  const double log_cond = 0.5 * log_ratio(es.singularValues(), unused);
  const Eigen::JacobiSVD<Info> ea(A / static_cast<double>(samples));
  log_ratio(ea.singularValues(), log_det);
  return {log_cond, log_det};
}

ExcitationMetrics ToMetrics(const Figures& f) { return {std::exp(f.log_cond), f.log_det}; }

constexpr double kConstraintSlack = 0.01;

/// The optimisation problem NLopt sees.
struct Problem {
  const Robot* robot;
  RobotModel limits;
  const ExcitationOptions* options;
  FourierSpec spec;  // one period
  FourierTrajectory trajectory;
  JointVector q_center;
  Vec6 sqrt_w;
  RobotData data;
  std::vector<double> full;  // the trajectory's flat parameters
  int n_vars = 0;
  double target = 0.95;
  // Cache of the last point evaluated (COBYLA asks for objective and constraints at the same x).
  std::vector<double> last_x;
  double last_f = 0.0;
  std::vector<double> last_c;
  // Best point meeting every constraint.
  std::vector<double> best_x;
  double best_f = std::numeric_limits<double>::infinity();
  int evaluations = 0;

  // Scaled method: the trajectory sampled on the grid at unit scale, and each joint's factor.
  Eigen::MatrixXd grid_q, grid_dq, grid_ddq;  // samples × dof
  JointVector last_scale, best_scale;

  void SetTrajectory(const double* x) {
    const int offset = options->optimize_offsets ? 0 : spec.dof;
    for (int i = 0; i < n_vars; ++i) full[static_cast<std::size_t>(offset + i)] = x[i];
    trajectory.SetParameters(full.data(), static_cast<int>(full.size()));
  }

  /// Scaled method: every joint's motion is scaled so that its worst usage on the grid is the target
  /// (velocity and acceleration linearly; position |c + s·p_i| ≤ target·half in closed form), so every
  /// point the optimiser proposes is within the limits on the grid.
  void EvaluateScaled(const double* x) {
    const int n = spec.dof, m = options->samples_per_period;
    SetTrajectory(x);
    JointVector q, dq, ddq;
    for (int i = 0; i < m; ++i) {
      trajectory.Evaluate(spec.period * i / m, q, dq, ddq);
      grid_q.row(i) = q.transpose();
      grid_dq.row(i) = dq.transpose();
      grid_ddq.row(i) = ddq.transpose();
    }
    const JointVector& q0 = trajectory.q0();
    for (int j = 0; j < n; ++j) {
      const JointLimits& l = limits.links[static_cast<std::size_t>(j)].limits;
      double s = std::numeric_limits<double>::infinity();
      const double vmax = grid_dq.col(j).cwiseAbs().maxCoeff(), amax = grid_ddq.col(j).cwiseAbs().maxCoeff();
      if (std::isfinite(l.dq_max) && vmax > 0.0) s = std::min(s, target * l.dq_max / vmax);
      if (std::isfinite(l.ddq_max) && amax > 0.0) s = std::min(s, target * l.ddq_max / amax);
      if (std::isfinite(l.q_min) && std::isfinite(l.q_max)) {
        const double half = 0.5 * (l.q_max - l.q_min), c = q0[j] - 0.5 * (l.q_min + l.q_max);
        for (int i = 0; i < m; ++i) {
          const double pj = grid_q(i, j) - q0[j];
          if (pj > 0.0) s = std::min(s, (target * half - c) / pj);
          if (pj < 0.0) s = std::min(s, (target * half + c) / -pj);
        }
      }
      last_scale[j] = std::isfinite(s) ? std::max(s, 0.0) : 1.0;
    }
    Info A = Info::Zero();
    Regressor10 Y;
    for (int i = 0; i < m; ++i) {
      for (int j = 0; j < n; ++j) {
        q[j] = q0[j] + last_scale[j] * (grid_q(i, j) - q0[j]);
        dq[j] = last_scale[j] * grid_dq(i, j);
        ddq[j] = last_scale[j] * grid_ddq(i, j);
      }
      RigidRegressor(robot->SensorMotionFromJointState(q, dq, ddq, data, false).motion(), Y);
      Y = sqrt_w.asDiagonal() * Y;
      A.noalias() += Y.transpose() * Y;
    }
    const Figures fig = FiguresOf(A, m, 1e-30);
    last_f = options->objective == ExcitationObjective::kConditionNumber ? fig.log_cond : -fig.log_det;
    ++evaluations;
    if (options->progress) options->progress(evaluations, options->max_evaluations);
    if (last_f < best_f) {
      best_f = last_f;
      best_x.assign(x, x + n_vars);
      best_scale = last_scale;
    }
  }

  void Evaluate(const double* x) {
    if (!last_x.empty() && std::equal(last_x.begin(), last_x.end(), x)) return;
    const int n = spec.dof;
    SetTrajectory(x);
    Info A = Info::Zero();
    AccumulateInformation(*robot, trajectory, spec.period, options->samples_per_period, sqrt_w, data, A);
    const Figures fig = FiguresOf(A, options->samples_per_period, 1e-30);
    last_f = options->objective == ExcitationObjective::kConditionNumber ? fig.log_cond : -fig.log_det;
    const LimitUsage u = EvaluateLimits(trajectory, limits, spec.period / options->samples_per_period);
    // COBYLA meets its constraints only in the limit, with small violations on the way: it is
    // given a level 1 % inside the target, and any point within the target counts as feasible.
    bool feasible = true;
    const double level = (1.0 - kConstraintSlack) * target;
    for (int j = 0; j < n; ++j) {
      const double u3[3] = {u.position[j], u.velocity[j], u.acceleration[j]};
      for (int k = 0; k < 3; ++k) {
        last_c[static_cast<std::size_t>(3 * j + k)] = u3[k] - level;
        feasible = feasible && u3[k] <= target;
      }
    }
    last_x.assign(x, x + n_vars);
    ++evaluations;
    if (options->progress) options->progress(evaluations, options->max_evaluations);
    if (feasible && last_f < best_f) {
      best_f = last_f;
      best_x = last_x;
    }
  }
};

double JointObjective(unsigned n, const double* x, double* grad, void* data) {
  (void)n;
  (void)grad;  // derivative-free
  auto* p = static_cast<Problem*>(data);
  p->Evaluate(x);
  return p->last_f;
}

double ScaledObjective(unsigned n, const double* x, double* grad, void* data) {
  (void)n;
  (void)grad;  // derivative-free
  auto* p = static_cast<Problem*>(data);
  p->EvaluateScaled(x);
  return p->last_f;
}

void Constraints(unsigned m, double* result, unsigned n, const double* x, double* grad, void* data) {
  (void)n;
  (void)grad;
  auto* p = static_cast<Problem*>(data);
  p->Evaluate(x);
  std::copy(p->last_c.begin(), p->last_c.begin() + m, result);
}

}  // namespace

const char* ToString(ExcitationMethod method) noexcept {
  return method == ExcitationMethod::kScaled ? "scaled" : "constrained";
}

ExcitationMethod ParseExcitationMethod(const std::string& name) {
  if (name == "scaled") return ExcitationMethod::kScaled;
  if (name == "constrained") return ExcitationMethod::kConstrained;
  throw std::invalid_argument("excitation method must be 'scaled' or 'constrained', got '" + name + "'");
}

const char* ToString(ExcitationObjective objective) noexcept {
  return objective == ExcitationObjective::kConditionNumber ? "cond" : "logdet";
}

ExcitationObjective ParseExcitationObjective(const std::string& name) {
  if (name == "cond") return ExcitationObjective::kConditionNumber;
  if (name == "logdet") return ExcitationObjective::kLogDeterminant;
  throw std::invalid_argument("excitation objective must be 'cond' or 'logdet', got '" + name + "'");
}

void ExcitationOptions::Validate() const {
  FourierSpec{1, harmonics, period, periods}.Validate();
  if (samples_per_period < 20) {
    throw std::invalid_argument("ExcitationOptions: field 'samples_per_period': must be >= 20, got " +
                                std::to_string(samples_per_period));
  }
  if (!(limit_margin >= 0.0 && limit_margin < 0.5)) {
    throw std::invalid_argument("ExcitationOptions: field 'limit_margin': must be in [0, 0.5), got " +
                                ShortText(limit_margin));
  }
  if (starts < 1) throw std::invalid_argument("ExcitationOptions: field 'starts': must be >= 1, got " + std::to_string(starts));
  if (max_evaluations < 0) {
    throw std::invalid_argument("ExcitationOptions: field 'max_evaluations': must be >= 0, got " +
                                std::to_string(max_evaluations));
  }
  if (!(default_ddq_max > 0.0)) {
    throw std::invalid_argument("ExcitationOptions: field 'default_ddq_max': must be > 0, got " +
                                ShortText(default_ddq_max));
  }
}

ExcitationMetrics EvaluateExcitation(const Robot& robot, const Trajectory& trajectory, int samples,
                                     const Vec6& channel_sigma) {
  if (samples < 1) throw std::invalid_argument("EvaluateExcitation: samples must be >= 1");
  if (trajectory.dof() != robot.dof()) {
    throw std::invalid_argument("EvaluateExcitation: trajectory has " + std::to_string(trajectory.dof()) +
                                " joints, robot has " + std::to_string(robot.dof()));
  }
  RobotData data;
  Info A = Info::Zero();
  AccumulateInformation(robot, trajectory, trajectory.duration(), samples, RowWeights(channel_sigma), data, A);
  return ToMetrics(FiguresOf(A, samples, 0.0));
}

ExcitationDesign DesignExcitation(const Robot& robot, const ExcitationOptions& options) {
  options.Validate();
  const int n = robot.dof();
  RobotModel limits = robot.model();
  for (int j = 0; j < n; ++j) {
    JointLimits& l = limits.links[static_cast<std::size_t>(j)].limits;
    if (!std::isfinite(l.ddq_max)) l.ddq_max = options.default_ddq_max;
    const bool position = std::isfinite(l.q_min) && std::isfinite(l.q_max);
    if (!position && !std::isfinite(l.dq_max) && !std::isfinite(l.ddq_max)) {
      throw std::invalid_argument("DesignExcitation: joint " + std::to_string(j + 1) + " of '" + limits.name +
                                  "' has no finite position range, velocity or acceleration limit: nothing bounds "
                                  "its motion (give an acceleration limit for such joints)");
    }
  }
  JointVector center = options.q_center.size() == 0 ? MidRangePose(limits) : options.q_center;
  if (center.size() != n) {
    throw std::invalid_argument("DesignExcitation: q_center has " + std::to_string(center.size()) +
                                " entries, the robot has " + std::to_string(n) + " joints");
  }
  const double target = 1.0 - options.limit_margin;
  const double fine_dt = options.period / (20.0 * options.samples_per_period);

  // The baseline: seeded random coefficients, each joint scaled to the target share of its tightest limit.
  const FourierSpec one{n, options.harmonics, options.period, 1};
  FourierTrajectory baseline = FourierTrajectory::Random(one, center, options.seed);
  ScaleJointsToLimits(baseline, limits, target, fine_dt);

  Problem p{&robot, limits, &options, one, baseline, center, RowWeights(options.channel_sigma), RobotData{}, {}, 0,
            target, {}, 0.0, {}, {}, std::numeric_limits<double>::infinity(), 0, {}, {}, {}, {}, {}};
  const Eigen::VectorXd start = baseline.parameters();
  p.full.assign(start.data(), start.data() + start.size());
  const int offset = options.optimize_offsets ? 0 : n;
  p.n_vars = static_cast<int>(start.size()) - offset;
  p.last_c.assign(static_cast<std::size_t>(3 * n), 0.0);
  p.grid_q.resize(options.samples_per_period, n);
  p.grid_dq.resize(options.samples_per_period, n);
  p.grid_ddq.resize(options.samples_per_period, n);
  p.last_scale = JointVector::Ones(n);
  p.best_scale = JointVector::Ones(n);
  std::vector<double> x(p.full.begin() + offset, p.full.end());
  const bool scaled = options.method == ExcitationMethod::kScaled;
  const nlopt_algorithm algorithm = scaled ? NLOPT_LN_BOBYQA : NLOPT_LN_COBYLA;

  int major = 0, minor = 0, bugfix = 0;
  nlopt_version(&major, &minor, &bugfix);
  std::string stop_reason = "none (max_evaluations = 0)";
  // Several starts (the baseline first, then further seeded random trajectories scaled alike), the
  // evaluation budget shared among them; the best point over all of them wins.
  for (int k = 0; k < options.starts && options.max_evaluations > 0; ++k) {
    const int budget = options.max_evaluations / options.starts + (k == 0 ? options.max_evaluations % options.starts : 0);
    if (budget <= 0) continue;
    if (k > 0) {
      FourierTrajectory other = FourierTrajectory::Random(one, center, options.seed + 0x9E3779B97F4A7C15ULL * k);
      ScaleJointsToLimits(other, limits, target, fine_dt);
      const Eigen::VectorXd v = other.parameters();
      x.assign(v.data() + offset, v.data() + v.size());
      p.last_x.clear();
    }
    nlopt_srand(options.seed);  // both methods are deterministic; this pins anything NLopt might randomise
    nlopt_opt opt = nlopt_create(algorithm, static_cast<unsigned>(p.n_vars));
    if (opt == nullptr) throw std::runtime_error("DesignExcitation: nlopt_create failed");
    // Initial steps: a fifth of the start's typical coefficient, a tenth of each range for the centres.
    double rms = 0.0;
    for (std::size_t i = static_cast<std::size_t>(offset == 0 ? n : 0); i < x.size(); ++i) rms += x[i] * x[i];
    rms = std::sqrt(rms / static_cast<double>(p.full.size() - static_cast<std::size_t>(n)));
    std::vector<double> step(x.size(), 0.2 * std::max(rms, 1e-3));
    // BOBYQA needs finite bounds: the coefficients stay within 100× the start's typical size (the
    // scaled method's objective does not depend on their overall size anyway).
    std::vector<double> lower(x.size(), -100.0 * std::max(rms, 1e-3)), upper(x.size(), 100.0 * std::max(rms, 1e-3));
    if (options.optimize_offsets) {
      for (int j = 0; j < n; ++j) {
        const JointLimits& l = limits.links[static_cast<std::size_t>(j)].limits;
        const auto jj = static_cast<std::size_t>(j);
        if (std::isfinite(l.q_min) && std::isfinite(l.q_max)) {
          // The centre alone may use at most half of the target (the motion needs room).
          const double mid = 0.5 * (l.q_min + l.q_max), half = 0.5 * (l.q_max - l.q_min);
          lower[jj] = std::min(mid - 0.5 * target * half, x[jj]);
          upper[jj] = std::max(mid + 0.5 * target * half, x[jj]);
          step[jj] = 0.1 * half;
        } else {
          lower[jj] = x[jj] - 2.0 * std::numbers::pi;
          upper[jj] = x[jj] + 2.0 * std::numbers::pi;
          step[jj] = 0.3;
        }
      }
    }
    std::vector<double> tol(static_cast<std::size_t>(3 * n), 0.0);
    nlopt_result r = nlopt_set_min_objective(opt, scaled ? ScaledObjective : JointObjective, &p);
    if (r > 0 && !scaled) {
      r = nlopt_add_inequality_mconstraint(opt, static_cast<unsigned>(3 * n), Constraints, &p, tol.data());
    }
    if (r > 0) r = nlopt_set_lower_bounds(opt, lower.data());
    if (r > 0) r = nlopt_set_upper_bounds(opt, upper.data());
    if (r > 0) r = nlopt_set_initial_step(opt, step.data());
    if (r > 0) r = nlopt_set_maxeval(opt, budget);
    if (r > 0) r = nlopt_set_xtol_rel(opt, 1e-10);
    double f = 0.0;
    if (r > 0) r = nlopt_optimize(opt, x.data(), &f);
    nlopt_destroy(opt);
    stop_reason = (k == 0 ? std::string() : stop_reason + ", ") + nlopt_result_to_string(r);
    if (r == NLOPT_INVALID_ARGS || r == NLOPT_OUT_OF_MEMORY) {
      throw std::runtime_error("DesignExcitation: NLopt failed: " + stop_reason);
    }
  }

  // The best point: for the constrained method the best that met every sampled limit (the baseline
  // itself if none did better), for the scaled method the best evaluated, with its joint factors.
  FourierTrajectory best = baseline;
  if (!p.best_x.empty()) {
    p.SetTrajectory(p.best_x.data());
    best = p.trajectory;
    if (scaled) {
      for (int j = 0; j < n; ++j) best.ScaleJointAmplitude(j, p.best_scale[j]);
    }
  }
  const FourierSpec full_spec{n, options.harmonics, options.period, options.periods};
  FourierTrajectory result(full_spec, best.parameters());
  // Between the sampled constraint points a limit can peak a little higher: check 20× finer.
  if (EvaluateLimits(result, limits, fine_dt).worst > target) ScaleToLimits(result, limits, target, fine_dt);
  const FourierTrajectory baseline_full(full_spec, baseline.parameters());

  const int samples = options.samples_per_period * options.periods;
  ExcitationDesign design{result,
                          EvaluateExcitation(robot, result, samples, options.channel_sigma),
                          EvaluateLimits(result, limits, fine_dt),
                          baseline_full,
                          EvaluateExcitation(robot, baseline_full, samples, options.channel_sigma),
                          EvaluateLimits(baseline_full, limits, fine_dt),
                          limits,
                          p.evaluations,
                          "NLopt " + std::to_string(major) + "." + std::to_string(minor) + "." +
                              std::to_string(bugfix) + (scaled ? " LN_BOBYQA, limits by scaling" : " LN_COBYLA, limits as constraints"),
                          stop_reason};
  return design;
}

std::string ExcitationDesignToJson(const ExcitationDesign& design, const ExcitationOptions& options) {
  using Json = nlohmann::ordered_json;
  const auto vec = [](const JointVector& v) {
    Json a = Json::array();
    for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v[i]);
    return a;
  };
  const auto mat = [](const Eigen::MatrixXd& m) {
    Json rows = Json::array();
    for (Eigen::Index r = 0; r < m.rows(); ++r) {
      Json row = Json::array();
      for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
      rows.push_back(row);
    }
    return rows;
  };
  const auto finite_or_null = [](double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); };
  const auto usage = [&](const LimitUsage& u) {
    return Json{{"position", vec(u.position)},
                {"velocity", vec(u.velocity)},
                {"acceleration", vec(u.acceleration)},
                {"worst", u.worst},
                {"holds", u.Holds()}};
  };
  const auto metrics = [&](const ExcitationMetrics& m) {
    return Json{{"condition_number", finite_or_null(m.condition_number)},
                {"log_determinant", finite_or_null(m.log_determinant)}};
  };
  const auto fourier = [&](const FourierTrajectory& t) {
    return Json{{"harmonics", t.spec().harmonics},
                {"period", t.spec().period},
                {"periods", t.spec().periods},
                {"duration", t.duration()},
                {"q0", vec(t.q0())},
                {"a", mat(t.a())},
                {"b", mat(t.b())}};
  };
  Json limits = Json::array();
  for (const LinkParameters& l : design.limits_model.links) {
    limits.push_back(Json{{"q_min", finite_or_null(l.limits.q_min)},
                          {"q_max", finite_or_null(l.limits.q_max)},
                          {"dq_max", finite_or_null(l.limits.dq_max)},
                          {"ddq_max", finite_or_null(l.limits.ddq_max)}});
  }
  Json j;
  j["robot"] = design.limits_model.name;
  j["objective"] = ToString(options.objective);
  j["metric"] =
      "condition number: sqrt(lambda_max/lambda_min) of the Jacobi-equilibrated information sum(Y^T W Y), "
      "W = diag(1/sigma^2); log determinant: ln det(sum(Y^T W Y) / samples)";
  j["channel_sigma"] = vec(RowWeights(options.channel_sigma).cwiseInverse());
  j["samples_per_period"] = options.samples_per_period;
  j["limit_margin"] = options.limit_margin;
  j["seed"] = options.seed;
  j["optimize_offsets"] = options.optimize_offsets;
  j["limits"] = limits;
  j["optimized"] = Json{{"metrics", metrics(design.metrics)},
                        {"limit_usage", usage(design.limits)},
                        {"trajectory", fourier(design.trajectory)}};
  j["baseline"] = Json{{"metrics", metrics(design.baseline_metrics)},
                       {"limit_usage", usage(design.baseline_limits)},
                       {"trajectory", fourier(design.baseline)}};
  j["condition_number_ratio"] = finite_or_null(design.metrics.condition_number / design.baseline_metrics.condition_number);
  j["optimizer"] = design.optimizer;
  j["evaluations"] = design.evaluations;
  j["stop_reason"] = design.stop_reason;
  return j.dump(2) + "\n";
}

}  // namespace heft
