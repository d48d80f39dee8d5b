// heft_protocol: Nadeau, Giamou & Kelly's simulation protocol ("The Sum of Its Parts", ICRA 2023),
// as their code runs it, on the 20 workshop tools (data/workshop_tools.json, with each tool's
// bounding box), for heft without a prior, heft with the tool's bounding box as --bounds, and
// unconstrained least squares (their OLS).
//
// The protocol: each tool held with its grasp frame at the sensor origin (MountedPayload with
// X_SG = identity); 10 s at 100 Hz of stop-and-go motion, one translation then three rotations
// (the motion below: each a minimum-jerk move of 1.5 s followed by 1 s at rest); Gaussian noise on
// the sensor's linear acceleration (σ 0.025 / 0.05 / 0.1 m/s²) and angular acceleration
// (0.25 / 0.5 / 1 rad/s²) and on force (0.05 / 0.1 / 0.2 N) and torque (0.0025 / 0.005 / 0.01 N·m),
// none on the gyro. Their metrics: mass % = |Δm|/m; COM % = mean over axes of |Δc_i|/a_i with a the
// bounding box's extents (they truncate each axis to whole percent; heft reports it untruncated);
// inertia % = mean over the six unique elements of the inertia about the sensor origin of
// |ΔJ_ij| / ((m/12)(δ_ij Σa² − a_i a_j)); Riemannian distance √(½ Σ log² λ(P̂⁻¹P)).
//
// With the box as a shape (`--shape` of its corners: the box's bounds and its uniform solid as the
// log-det prior's nominal, weighted by the evidence), variants of that nominal, and RTLS told the
// protocol's noise (errors in variables), as docs/accuracy.md describes.
//
// Every estimate goes through EstimateFromLog exactly as `heft estimate` runs it (a CSV log written
// per run; the CLI's default: batch, --cutoff auto by default). Deterministic (seeded) apart from
// the wall times.
//
//   heft_protocol [--quick] [--data data/workshop_tools.json] [--csv FILE]   (HEFT_PROTOCOL_VERBOSE=1: print
//   the prior runs' warning diagnostics)
//
// prints a Markdown section for docs/accuracy.md.

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <optional>
#include <random>
#include <unistd.h>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>
#include <nlohmann/json.hpp>

#include "heft/estimation/bounded_estimation.hpp"
#include "heft/estimation/consistent_estimation.hpp"
#include "heft/estimation/excitation.hpp"
#include "heft/inertia/inertial_parameters.hpp"
#include "heft/io/csv_log.hpp"
#include "heft/model/rigid_payload.hpp"
#include "heft/pipeline/log_estimation.hpp"
#include "heft/sim/payload_source.hpp"

namespace {

using namespace heft;

constexpr double kRate = 100.0;
constexpr double kDuration = 10.0;
constexpr double kSegment = 2.5;  // one move and its rest
constexpr double kMove = 1.5;
const Vec3 kGravityW(0.0, 0.0, -9.81);

struct Level {
  const char* name;
  double accel, angular_accel, force, torque;
};
const Level kLevels[3] = {{"low", 0.025, 0.25, 0.05, 0.0025},
                          {"moderate", 0.05, 0.5, 0.1, 0.005},
                          {"high", 0.1, 1.0, 0.2, 0.01}};

/// Minimum-jerk profile s(τ), τ ∈ [0, 1], and its τ-derivatives.
void MinJerk(double tau, double& s, double& ds, double& dds) {
  tau = std::clamp(tau, 0.0, 1.0);
  const double t2 = tau * tau, t3 = t2 * tau;
  s = 10 * t3 - 15 * t3 * tau + 6 * t3 * t2;
  ds = 30 * t2 - 60 * t3 + 30 * t3 * tau;
  dds = 60 * tau - 180 * t2 + 120 * t3;
}

Mat3 AxisRotation(int axis, double angle) {
  return Eigen::AngleAxisd(angle, Vec3::Unit(axis)).toRotationMatrix();
}

struct MotionSample {
  Vec3 a_S, g_S, w_S, alpha_S;
};

/// Segment 0: 0.3 m along (1, 1, 1)/√3 in the world; segments 1–3: a quarter turn about the
/// sensor's x, then y, then z axis, the sensor origin at rest.
MotionSample Motion(double t) {
  const int seg = std::min(3, static_cast<int>(t / kSegment));
  const double tau = (t - seg * kSegment) / kMove;
  double s, ds, dds;
  MinJerk(tau, s, ds, dds);
  const double angle = std::numbers::pi / 2;
  Mat3 R = Mat3::Identity();  // orientation at the start of the segment
  for (int k = 1; k < seg; ++k) R = R * AxisRotation(k - 1, angle);
  MotionSample m;
  if (seg == 0) {
    const Vec3 d = Vec3(1, 1, 1).normalized() * 0.3;
    m.a_S = d * dds / (kMove * kMove);  // R = identity
    m.w_S.setZero();
    m.alpha_S.setZero();
    m.g_S = kGravityW;
  } else {
    const int axis = seg - 1;
    const Mat3 Rt = R * AxisRotation(axis, angle * s);
    m.a_S.setZero();
    m.w_S = Vec3::Unit(axis) * angle * ds / kMove;
    m.alpha_S = Vec3::Unit(axis) * angle * dds / (kMove * kMove);
    m.g_S = Rt.transpose() * kGravityW;
  }
  return m;
}

struct Tool {
  std::string name;
  RigidPayload payload;
  BoundingVolume box;  // sensor frame
  Vec3 extents;        // a
};

std::vector<Tool> LoadTools(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  const nlohmann::json j = nlohmann::json::parse(in);
  std::vector<Tool> tools;
  const auto& embedded = WorkshopTools();
  for (const auto& t : j.at("tools")) {
    Tool tool;
    tool.name = t.at("name").get<std::string>();
    const WorkshopTool& w = FindWorkshopTool(tool.name);
    tool.payload = MountedPayload(w, Pose::Identity());
    const Pose X_SM = w.X_MG.inverse();
    const auto& bb = t.at("bounding_box_mesh");
    Vec3 lo = Vec3::Constant(INFINITY), hi = Vec3::Constant(-INFINITY);
    for (int c = 0; c < 8; ++c) {
      Vec3 corner;
      for (int i = 0; i < 3; ++i) corner[i] = bb.at((c >> i) & 1 ? "max" : "min").at(i).get<double>();
      const Vec3 p = X_SM * corner;
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    tool.box = BoundingVolume::Box(lo, hi);
    tool.extents = hi - lo;
    tools.push_back(tool);
  }
  if (tools.size() != embedded.size()) throw std::runtime_error(path + ": expected " + std::to_string(embedded.size()) + " tools");
  return tools;
}

void WriteLog(const std::string& path, const RigidPayload& payload, const Level& level, std::uint64_t seed) {
  LogWriter writer(path);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  auto noise = [&](double sigma) { return Vec3(sigma * normal(rng), sigma * normal(rng), sigma * normal(rng)); };
  const int rows = static_cast<int>(kDuration * kRate);
  for (int k = 0; k < rows; ++k) {
    const double t = k / kRate;
    const MotionSample m = Motion(t);
    Vec6 F = PayloadWrench(payload, SensorMotion::FromAccelerationAndGravity(m.a_S, m.g_S, m.w_S, m.alpha_S));
    F.head<3>() += noise(level.force);
    F.tail<3>() += noise(level.torque);
    writer.Write(t, F, m.a_S + noise(level.accel), m.g_S, m.w_S, m.alpha_S + noise(level.angular_accel));
  }
  writer.Close();
}

struct Metrics {
  double mass = NAN, com = NAN, inertia = NAN, riemannian = NAN;
};

Metrics Measure(const InertialParameters& est, const RigidPayload& truth, const Vec3& a) {
  const InertialParameters tr = InertialParameters::FromMassComInertia(truth.mass, truth.p_SoCm_S, truth.I_Cm_S);
  Metrics m;
  m.mass = 100.0 * std::abs(est.mass() - tr.mass()) / tr.mass();
  const Vec3 dc = (est.com() - tr.com()).cwiseAbs().cwiseQuotient(a);
  m.com = 100.0 * dc.mean();
  const Mat3 Ie = est.inertia_origin(), It = tr.inertia_origin();
  double sum = 0.0;
  const double a2 = a.squaredNorm();
  for (int i = 0; i < 3; ++i) {
    for (int j = i; j < 3; ++j) {
      const double scale = tr.mass() / 12.0 * ((i == j ? a2 : 0.0) - a[i] * a[j]);
      sum += std::abs(Ie(i, j) - It(i, j)) / std::abs(scale);
    }
  }
  m.inertia = 100.0 * sum / 6.0;
  m.riemannian = PseudoInertiaDistance(est.PseudoInertia(), tr.PseudoInertia());
  return m;
}

double Median(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  std::string data = HEFT_SOURCE_DIR "/data/workshop_tools.json";
  std::string csv_path;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--quick") quick = true;
    else if (a == "--data" && i + 1 < argc) data = argv[++i];
    else if (a == "--csv" && i + 1 < argc) csv_path = argv[++i];
    else {
      std::fprintf(stderr, "usage: heft_protocol [--quick] [--data FILE] [--csv FILE]\n");
      return 2;
    }
  }
  std::vector<Tool> tools = LoadTools(data);
  if (quick) tools.resize(5);
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("heft_protocol_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::FILE* csv = csv_path.empty() ? nullptr : std::fopen(csv_path.c_str(), "w");
  if (csv) std::fprintf(csv, "tool,noise,config,mass_pct,com_pct,inertia_pct,riemannian,projected,margin,solve_ms\n");

  const char* kConfigs[] = {"ols",          "heft",          "heft+interior",  "heft+box",       "box-ellipsoid",
                            "box mu=0.25",  "box mu=4",      "heft+box-shape", "box-ell-shape",  "rtls-eiv",
                            "rtls-eiv+box-shape", "box-shape-by-evidence"};
  // metrics[config][level] over tools
  std::map<std::string, std::map<std::string, std::vector<Metrics>>> metrics;
  std::map<std::string, std::map<std::string, std::vector<double>>> projected, margins, solve_ms, total_ms;
  int truth_outside = 0;
  int box_warnings = 0;  // heft+box runs with any warning or error diagnostic
  // 95 % interval coverage of the reported std (mass, COM, six inertia elements about the COM),
  // [config][constrained?] = {covered, total}.
  std::map<std::string, std::array<std::array<int, 2>, 2>> coverage;
  auto count_coverage = [&](const std::string& config, const EstimationResult& r, const RigidPayload& truth) {
    if (!r.uncertainty.available) return;
    const InertialParameters& e = r.consistent_phi;
    const int k = r.projection.projected ? 1 : 0;
    auto add = [&](double est, double tru, double sd) {
      coverage[config][k][0] += std::abs(est - tru) <= 1.96 * sd ? 1 : 0;
      coverage[config][k][1] += 1;
    };
    add(e.mass(), truth.mass, r.uncertainty.mass);
    for (int i = 0; i < 3; ++i) add(e.com()[i], truth.p_SoCm_S[i], r.uncertainty.com[i]);
    const Mat3 I = e.inertia_com();
    for (int i = 0; i < 3; ++i) {
      for (int j = i; j < 3; ++j) add(I(i, j), truth.I_Cm_S(i, j), r.uncertainty.inertia_com(i, j));
    }
  };
  std::string box_codes;
  int shape_warnings = 0;  // heft+box-shape and rtls-eiv+box-shape runs' warning or error diagnostics
  std::string shape_codes;
  std::map<std::string, std::vector<double>> weights;  // the evidence's γ per noise level
  std::map<std::string, int> chose_ellipsoid;  // box-shape-by-evidence: runs whose evidence preferred the ellipsoid
  for (const Tool& tool : tools) {
    const InertialParameters truth =
        InertialParameters::FromMassComInertia(tool.payload.mass, tool.payload.p_SoCm_S, tool.payload.I_Cm_S);
    const Mat4 Jt = truth.PseudoInertia();
    for (int k = 0; k < tool.box.QuadricCount(); ++k) {
      if (!((Jt * tool.box.Quadric(k)).trace() > 0.0)) {
        ++truth_outside;
        std::fprintf(stderr, "note: %s: the true inertia is outside its box's slab %d\n", tool.name.c_str(), k);
        break;
      }
    }
    for (int li = 0; li < 3; ++li) {
      const Level& level = kLevels[li];
      const std::string path = (dir / "log.csv").string();
      WriteLog(path, tool.payload, level, 1000003ull * (li + 1) + std::hash<std::string>{}(tool.name) % 100003);
      LogEstimationOptions def;
      def.auto_cutoff_by_default = true;  // heft estimate's default
      LogEstimationOptions ols;
      ols.cutoff_hz.reset();              // --cutoff none: no filter (the library's default)
      LogEstimationOptions box = def;
      box.bounds = tool.box;
      auto t0 = std::chrono::steady_clock::now();
      const EstimationResult r_ols = EstimateFromLog(path, ols);
      auto t1 = std::chrono::steady_clock::now();
      const EstimationResult r_def = EstimateFromLog(path, def);
      auto t2 = std::chrono::steady_clock::now();
      const EstimationResult r_box = EstimateFromLog(path, box);
      auto t3 = std::chrono::steady_clock::now();
      // The box as a shape (`--shape` of its eight corners, a point cloud): the box's bounds and
      // its uniform solid, scaled by the estimated mass, as the log-det prior's nominal, the weight
      // chosen by the evidence. A variant: the uniform ellipsoid inscribed in the box as nominal.
      auto uniform = [&](double second_moment_factor) {
        const Vec3 c = tool.box.center, h = tool.box.half_extents;
        Mat4 J = Mat4::Zero();
        J.topLeftCorner<3, 3>() = Mat3(Vec3(second_moment_factor * h.array().square()).asDiagonal()) + c * c.transpose();
        J.topRightCorner<3, 1>() = c;
        J.bottomLeftCorner<1, 3>() = c.transpose();
        J(3, 3) = 1.0;
        PseudoInertiaPrior prior;
        prior.nominal = J;
        prior.scale_by_mass = true;
        prior.source = "shape (the bounding box)";
        return prior;
      };
      LogEstimationOptions shape = box;
      shape.prior = uniform(1.0 / 3.0);
      LogEstimationOptions shape_ell = box;
      shape_ell.prior = uniform(1.0 / 5.0);
      // Errors in variables: RTLS told the protocol's motion and wrench noise, unfiltered (its noise
      // model is the raw one), without and with the box shape.
      LogEstimationOptions eiv = ols;
      eiv.method = EstimationMethod::kRtls;
      eiv.sigma_specific_force = level.accel;
      eiv.sigma_angular_acceleration = level.angular_accel;
      eiv.channel_sigma << level.force, level.force, level.force, level.torque, level.torque, level.torque;
      LogEstimationOptions eiv_shape = eiv;
      eiv_shape.bounds = tool.box;
      eiv_shape.prior = uniform(1.0 / 3.0);
      const EstimationResult r_shape = EstimateFromLog(path, shape);
      auto t4 = std::chrono::steady_clock::now();
      const EstimationResult r_shape_ell = EstimateFromLog(path, shape_ell);
      const EstimationResult r_eiv = EstimateFromLog(path, eiv);
      const EstimationResult r_eiv_shape = EstimateFromLog(path, eiv_shape);
      for (const EstimationResult* r : {&r_shape, &r_eiv_shape}) {
        for (const Diagnostic& d : r->diagnostics) {
          if (d.severity == DiagnosticSeverity::kInfo) continue;
          ++shape_warnings;
          shape_codes += " " + tool.name + "/" + level.name + (r == &r_shape ? "" : "(rtls)") + ":" + d.code;
          if (std::getenv("HEFT_PROTOCOL_VERBOSE")) std::fprintf(stderr, "%s: %s\n", d.code.c_str(), d.message.c_str());
        }
      }
      count_coverage("heft+box-shape", r_shape, tool.payload);
      count_coverage("rtls-eiv", r_eiv, tool.payload);
      count_coverage("rtls-eiv+box-shape", r_eiv_shape, tool.payload);
      weights[level.name].push_back(r_shape.projection.prior_weight);
      // The prior's solve alone, timed (median of 5): the evidence search over γ included.
      std::vector<double> prior_solves;
      ParamMatrix<10> cov_shape = r_shape.covariance;
      const ParamMatrix<10> info_shape =
          SolveNormalEquations<10>(cov_shape, Vector10d::Zero(), kDefaultRankTolerance).inverse;
      for (int rep = 0; rep < 5; ++rep) {
        const auto s0 = std::chrono::steady_clock::now();
        const InteriorSolution<10> s = InteriorEstimate<10>(r_shape.phi.vector(), info_shape, tool.box, {}, shape.prior);
        prior_solves.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - s0).count());
        (void)s;
      }
      bool warned = false;
      for (const Diagnostic& d : r_box.diagnostics) {
        if (d.severity == DiagnosticSeverity::kInfo) continue;
        warned = true;
        box_codes += " " + tool.name + "/" + level.name + ":" + d.code;
      }
      box_warnings += warned ? 1 : 0;
      count_coverage("heft", r_def, tool.payload);
      count_coverage("heft+box", r_box, tool.payload);
      // The interior estimate without bounds, from the default run's own estimate and covariance.
      ParamMatrix<10> cov = r_def.covariance;
      const ParamMatrix<10> info = SolveNormalEquations<10>(cov, Vector10d::Zero(), kDefaultRankTolerance).inverse;
      const InteriorSolution<10> interior = InteriorEstimate<10>(r_def.phi.vector(), info, std::nullopt);
      // The bounded solve alone, timed (the median of 5).
      std::vector<double> solves;
      ParamMatrix<10> cov_box = r_box.covariance;
      const ParamMatrix<10> info_box = SolveNormalEquations<10>(cov_box, Vector10d::Zero(), kDefaultRankTolerance).inverse;
      for (int rep = 0; rep < 5; ++rep) {
        const auto s0 = std::chrono::steady_clock::now();
        const InteriorSolution<10> s = InteriorEstimate<10>(r_box.phi.vector(), info_box, tool.box);
        solves.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - s0).count());
        (void)s;
      }
      const double ms = Median(solves);
      // The nominal chosen by the evidence between the box's uniform solid and its inscribed
      // ellipsoid's (Bayesian model comparison on the log's own estimate; offline, not an option).
      const InteriorSolution<10> by_box = InteriorEstimate<10>(r_shape.phi.vector(), info_shape, tool.box, {}, shape.prior);
      const InteriorSolution<10> by_ell =
          InteriorEstimate<10>(r_shape.phi.vector(), info_shape, tool.box, {}, shape_ell.prior);
      const InteriorSolution<10>& by_evidence = by_ell.log_evidence > by_box.log_evidence ? by_ell : by_box;
      chose_ellipsoid[level.name] += by_ell.log_evidence > by_box.log_evidence ? 1 : 0;
      // Sensitivity, offline from the same estimate and covariance (not options of heft estimate):
      // the box's bounding ellipsoid (semi-axes √3·h) instead of its slabs, and barrier weights 1/4, 4.
      const InteriorSolution<10> ell = InteriorEstimate<10>(
          r_box.phi.vector(), info_box, BoundingVolume::Ellipsoid(tool.box.center, std::sqrt(3.0) * tool.box.half_extents));
      InteriorEstimateOptions quarter, four;
      quarter.barrier_weight = 0.25;
      four.barrier_weight = 4.0;
      const InteriorSolution<10> mu_q = InteriorEstimate<10>(r_box.phi.vector(), info_box, tool.box, quarter);
      const InteriorSolution<10> mu_4 = InteriorEstimate<10>(r_box.phi.vector(), info_box, tool.box, four);
      struct Row {
        const char* config;
        InertialParameters est;
        bool projected;
        double margin;
        double solve;
        double total;
      };
      auto margin_of = [](const InertialParameters& p) {
        Vector10d d;
        d << 1, 0.1, 0.1, 0.1, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01;
        Mat4 J = Mat4::Zero();
        for (int i = 0; i < 10; ++i) J += p.vector()[i] / d[i] * PseudoInertiaBasis(i);
        const Eigen::SelfAdjointEigenSolver<Mat4> e(J, Eigen::EigenvaluesOnly);
        return e.eigenvalues()[0] / e.eigenvalues()[3];
      };
      const Row rows[] = {
          {kConfigs[0], r_ols.phi, false, margin_of(r_ols.phi), NAN,
           std::chrono::duration<double, std::milli>(t1 - t0).count()},
          {kConfigs[1], r_def.consistent_phi, r_def.projection.projected, margin_of(r_def.consistent_phi), NAN,
           std::chrono::duration<double, std::milli>(t2 - t1).count()},
          {kConfigs[2], InertialParameters(Vector10d(interior.theta)), !interior.unchanged, interior.margin, NAN, NAN},
          {kConfigs[3], r_box.consistent_phi, r_box.projection.projected, r_box.projection.margin, ms,
           std::chrono::duration<double, std::milli>(t3 - t2).count()},
          {kConfigs[4], InertialParameters(Vector10d(ell.theta)), !ell.unchanged, ell.margin, NAN, NAN},
          {kConfigs[5], InertialParameters(Vector10d(mu_q.theta)), !mu_q.unchanged, mu_q.margin, NAN, NAN},
          {kConfigs[6], InertialParameters(Vector10d(mu_4.theta)), !mu_4.unchanged, mu_4.margin, NAN, NAN},
          {kConfigs[7], r_shape.consistent_phi, r_shape.projection.projected, r_shape.projection.margin,
           Median(prior_solves), std::chrono::duration<double, std::milli>(t4 - t3).count()},
          {kConfigs[8], r_shape_ell.consistent_phi, r_shape_ell.projection.projected, r_shape_ell.projection.margin, NAN,
           NAN},
          {kConfigs[9], r_eiv.consistent_phi, r_eiv.projection.projected, margin_of(r_eiv.consistent_phi), NAN, NAN},
          {kConfigs[11], InertialParameters(Vector10d(by_evidence.theta)), true, by_evidence.margin, NAN, NAN},
          {kConfigs[10], r_eiv_shape.consistent_phi, r_eiv_shape.projection.projected, r_eiv_shape.projection.margin,
           NAN, NAN},
      };
      for (const Row& row : rows) {
        const Metrics m = Measure(row.est, tool.payload, tool.extents);
        metrics[row.config][level.name].push_back(m);
        projected[row.config][level.name].push_back(row.projected ? 1.0 : 0.0);
        margins[row.config][level.name].push_back(row.margin);
        solve_ms[row.config][level.name].push_back(row.solve);
        total_ms[row.config][level.name].push_back(row.total);
        if (csv) {
          std::fprintf(csv, "%s,%s,%s,%.6g,%.6g,%.6g,%.6g,%d,%.3g,%.4g\n", tool.name.c_str(), level.name, row.config,
                       m.mass, m.com, m.inertia, m.riemannian, row.projected ? 1 : 0, row.margin, row.solve);
        }
      }
    }
  }
  std::filesystem::remove_all(dir);
  if (csv) std::fclose(csv);

  std::printf("Medians over %zu tools (mass %% / COM %% of size / inertia %% / Riemannian distance); "
              "%d of them have a true inertia outside their own box's slabs.\n\n",
              tools.size(), truth_outside);
  std::printf("| configuration | noise | mass %% | COM %% | inertia %% | Riemannian | constrained | margin (median) | "
              "bounded solve ms | estimate ms |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
  for (const char* config : kConfigs) {
    for (const Level& level : kLevels) {
      const auto& v = metrics[config][level.name];
      std::vector<double> ma, co, in, ri;
      for (const Metrics& m : v) {
        ma.push_back(m.mass);
        co.push_back(m.com);
        in.push_back(m.inertia);
        ri.push_back(m.riemannian);
      }
      double frac = 0.0;
      for (double p : projected[config][level.name]) frac += p;
      frac /= std::max<std::size_t>(1, v.size());
      std::printf("| %s | %s | %.3g | %.3g | %.3g | %.3g | %.0f %% | %.2g | %.3g | %.3g |\n", config, level.name, Median(ma),
                  Median(co), Median(in), Median(ri), 100.0 * frac, Median(margins[config][level.name]),
                  Median(solve_ms[config][level.name]), Median(total_ms[config][level.name]));
    }
  }
  for (const char* config : {"heft", "heft+box", "heft+box-shape", "rtls-eiv", "rtls-eiv+box-shape"}) {
    const auto& c = coverage[config];
    std::printf("\n%s: 95 %% intervals (mass, COM, six inertia elements about the COM) cover the truth in %.1f %% "
                "(%d of %d) where the reported estimate is the estimator's own, %.1f %% (%d of %d) where it is "
                "constrained.",
                config, 100.0 * c[0][0] / std::max(1, c[0][1]), c[0][0], c[0][1], 100.0 * c[1][0] / std::max(1, c[1][1]),
                c[1][0], c[1][1]);
  }
  std::printf("\n");
  std::printf("\nheft+box: %d of %zu runs raised a warning or error diagnostic%s%s.\n", box_warnings, 3 * tools.size(),
              box_codes.empty() ? "" : ":", box_codes.c_str());
  std::printf("heft+box-shape, rtls-eiv+box-shape: %d warning or error diagnostics over %zu runs%s%s.\n", shape_warnings,
              6 * tools.size(), shape_codes.empty() ? "" : ":", shape_codes.c_str());
  std::printf("\nheft+box-shape: the evidence's weight γ, median (range) over the tools:");
  for (const Level& level : kLevels) {
    std::vector<double>& w = weights[level.name];
    std::printf(" %s %.3g (%.3g–%.3g)%s", level.name, Median(w), *std::min_element(w.begin(), w.end()),
                *std::max_element(w.begin(), w.end()), &level == &kLevels[2] ? ".\n" : ";");
  }
  std::printf("box-shape-by-evidence: the evidence preferred the inscribed ellipsoid's solid in %d / %d / %d of %zu "
              "tools (low / moderate / high).\n",
              chose_ellipsoid["low"], chose_ellipsoid["moderate"], chose_ellipsoid["high"], tools.size());
  std::printf("\nAnchors (Nadeau et al. 2023, medians over the same 20 tools, low / moderate / high): inertia HPS "
              "8.8 / 9.8 / 11.6 %%, GEO 52 / 52 / 50 %%, OLS 73 / 153 / 294 %%; mass HPS 0.24 / 0.26 / 0.93 %%, OLS "
              "0.03 / 0.05 / 0.23 %%; Riemannian HPS 0.60, GEO 0.99.\n");
  return 0;
}
