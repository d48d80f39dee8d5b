// heft_accuracy: the accuracy benchmark. Every workshop tool (data/workshop_tools.json,
// held 15 cm out along the sensor z) on a UR5e, simulated by heft's simulator at 1 kHz under the
// three noise levels of Nadeau et al. 2023, along an optimised Fourier excitation (designed once,
// used for every tool) and along cobot stop-and-go motion (random waypoints, one set per tool),
// logged in the sensor frame (motion with the presets' accelerometer and angular-acceleration
// noise, as Nadeau et al.) and in joint space (exact q, dq, ddq; wrench noise only). Every
// estimation method of `heft estimate` on every log, and on sensor-frame logs the same methods
// behind the zero-phase low-pass (`--cutoff`, named e.g. batch+lp5; `--cutoff auto`: batch+lpauto).
// Prints markdown tables
// (docs/accuracy.md explains every column) and writes one CSV row per run.
//
//   heft_accuracy [--quick] [--out tables.md] [--csv runs.csv] [--work DIR] [--duration S]
//                 [--frames sensor,joint] [--methods batch,rtls+lp5,…] [--motions fourier,…]
//                 [--noises low,moderate,high]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include <Eigen/Eigenvalues>

#include "heft/estimation/parameter_uncertainty.hpp"
#include "heft/inertia/inertial_parameters.hpp"
#include "heft/pipeline/log_estimation.hpp"
#include "heft/robot/robot.hpp"
#include "heft/robot/robot_loader.hpp"
#include "heft/sim/excitation_design.hpp"
#include "heft/sim/payload_source.hpp"
#include "heft/sim/simulation.hpp"
#include "heft/sim/trajectory.hpp"
#include "heft/signal/zero_phase_filter.hpp"
#include "../cli/progress.hpp"

namespace {

using namespace heft;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPrefixSeconds = 2.0;        // the estimate after the first 2 s
constexpr double kConvergeMass = 0.01;        // time to converge: mass within 1 %,
constexpr double kConvergeComM = 1e-3;        // COM within 1 mm,
constexpr double kConvergeInertia = 0.05;     // inertia about the COM within 5 % (Frobenius)
constexpr double kGraspZ = 0.15;              // grasp frame 15 cm along the sensor z
// KF random walk (per √s): a payload allowed to drift slowly. With zero process noise the KF is RLS.
constexpr double kKfMass = 1e-5, kKfMoment = 1e-6, kKfInertia = 1e-7;

/// One estimation configuration of the benchmark: a method of `heft estimate`, optionally behind the
/// zero-phase low-pass at `cutoff_hz` (`--cutoff`; on wrench and regressor alike), and for RTLS the
/// noise model it is given.
struct Config {
  std::string name;
  EstimationMethod method = EstimationMethod::kBatch;
  double cutoff_hz = 0.0;     // 0: no filter (the log carries dw*)
  bool sensor_only = false;   // run on sensor-frame logs only
  // RTLS: the wrench's noise model (channel_sigma) from the preset instead of the default weights.
  // Always so for the filtered RTLS configurations: TLS needs the true ratio of regressor to wrench
  // noise, and the filter scales both.
  bool preset_wrench_sigma = false;
  // `--cutoff auto` (AutoCutoffFromLog): the cutoff from each log's wrench spectrum, the 2 s prefix's
  // from the prefix's own (cutoff_hz is then unused).
  bool auto_cutoff = false;
};

/// The cutoffs measured (Hz) and the one the stated rule picks (docs/accuracy.md, "Filtered
/// configurations"): the motions' angular accelerations lie below 2/T_min ≈ 4 Hz for the shortest
/// move T_min = 0.5 s that StopAndGoOptions allows, the Fourier excitations' highest harmonics are
/// 0.5 Hz (fourier) and 3 Hz (fourier-2s); 5 Hz is the first measured cutoff above all of them.
constexpr double kCutoffs[] = {2.0, 5.0, 10.0};
constexpr double kRuleCutoff = 5.0;

std::vector<Config> AllConfigs() {
  std::vector<Config> c{{"batch", EstimationMethod::kBatch},
                        {"rls", EstimationMethod::kRls},
                        {"rtls", EstimationMethod::kRtls},
                        {"kf", EstimationMethod::kKf},
                        {"rtls+psig", EstimationMethod::kRtls, 0.0, true, true}};
  for (const double f : kCutoffs) {
    const std::string lp = "+lp" + std::to_string(static_cast<int>(f));
    for (const EstimationMethod m : {EstimationMethod::kBatch, EstimationMethod::kRls, EstimationMethod::kRtls,
                                     EstimationMethod::kKf}) {
      c.push_back({ToString(m) + lp, m, f, true, m == EstimationMethod::kRtls});
    }
  }
  for (const EstimationMethod m : {EstimationMethod::kBatch, EstimationMethod::kRls, EstimationMethod::kRtls,
                                   EstimationMethod::kKf}) {
    // Sensor frame only: heft estimate's default there (in joint space the filter is not exact and the
    // default is none).
    c.push_back({std::string(ToString(m)) + "+lpauto", m, 0.0, true, m == EstimationMethod::kRtls, true});
  }
  return c;
}

/// σ_filtered / σ_white for white noise through the filter heft applies at `cutoff_hz`
/// (MovingAverageCascade of the length MovingAverageLengthForCutoff picks): √(Σ h[n]²), h the
/// impulse response (three boxes of length L convolved, each 1/L). Equals √(ENBW / (rate/2)) with
/// ENBW the one-sided equivalent noise bandwidth.
double FilteredNoiseFactor(double cutoff_hz, double rate_hz) {
  const int L = MovingAverageLengthForCutoff(cutoff_hz, rate_hz);
  std::vector<double> h{1.0};
  for (int stage = 0; stage < 3; ++stage) {
    std::vector<double> next(h.size() + static_cast<std::size_t>(L) - 1, 0.0);
    for (std::size_t i = 0; i < h.size(); ++i) {
      for (int k = 0; k < L; ++k) next[i + static_cast<std::size_t>(k)] += h[i] / L;
    }
    h = std::move(next);
  }
  double sum = 0.0;
  for (const double x : h) sum += x * x;
  return std::sqrt(sum);
}

struct Args {
  bool quick = false;
  std::string out;
  std::string csv;
  /// --work DIR: where the simulated logs are written (kept). Default: a new directory per run
  /// (mkdtemp under the temporary directory), removed at the end, so that two runs at once never
  /// read each other's logs.
  std::string work;
  double duration = 20.0;
  std::vector<LogFrame> frames{LogFrame::kSensor, LogFrame::kJoint};
  std::vector<std::string> methods;  // config names; empty: all
  std::vector<std::string> motions{"fourier", "fourier-2s", "stop-and-go", "stop-and-go-short"};
  std::vector<std::string> noises;   // empty: all three (quick: low)
};

std::vector<std::string> SplitList(const std::string& option, const std::string& value) {
  std::vector<std::string> v;
  std::stringstream list(value);
  std::string f;
  while (std::getline(list, f, ',')) v.push_back(f);
  if (v.empty()) throw std::invalid_argument(option + ": empty list");
  return v;
}

Args ParseArgs(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string s = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument("option " + s + " needs a value");
      return argv[++i];
    };
    if (s == "--quick") {
      a.quick = true;
    } else if (s == "--out") {
      a.out = value();
    } else if (s == "--csv") {
      a.csv = value();
    } else if (s == "--work") {
      a.work = value();
    } else if (s == "--duration") {
      a.duration = std::stod(value());
      if (!(a.duration > kPrefixSeconds)) throw std::invalid_argument("--duration must exceed 2 s");
    } else if (s == "--frames") {
      a.frames.clear();
      std::stringstream list(value());
      std::string f;
      while (std::getline(list, f, ',')) {
        if (f == "sensor") {
          a.frames.push_back(LogFrame::kSensor);
        } else if (f == "joint") {
          a.frames.push_back(LogFrame::kJoint);
        } else {
          throw std::invalid_argument("--frames: unknown frame '" + f + "' (sensor, joint)");
        }
      }
      if (a.frames.empty()) throw std::invalid_argument("--frames: empty list");
    } else if (s == "--methods") {
      a.methods = SplitList(s, value());
      for (const std::string& m : a.methods) {
        const auto all = AllConfigs();
        if (std::none_of(all.begin(), all.end(), [&](const Config& c) { return c.name == m; })) {
          throw std::invalid_argument("--methods: unknown configuration '" + m + "'");
        }
      }
    } else if (s == "--motions") {
      a.motions = SplitList(s, value());
      for (const std::string& m : a.motions) {
        if (m != "fourier" && m != "fourier-2s" && m != "stop-and-go" && m != "stop-and-go-short") {
          throw std::invalid_argument("--motions: unknown motion '" + m +
                                      "' (fourier, fourier-2s, stop-and-go, stop-and-go-short)");
        }
      }
    } else if (s == "--noises") {
      for (const std::string& n : SplitList(s, value())) {
        if (n != "low" && n != "moderate" && n != "high") {
          throw std::invalid_argument("--noises: unknown level '" + n + "' (low, moderate, high)");
        }
        a.noises.push_back("nadeau-" + n);
      }
    } else if (s == "--help" || s == "-h") {
      std::printf("heft_accuracy [--quick] [--out tables.md] [--csv runs.csv] [--work DIR] [--duration S] "
                  "[--frames sensor,joint] [--methods batch,rtls+lp5,...] "
                  "[--motions fourier,fourier-2s,stop-and-go,stop-and-go-short] "
                  "[--noises low,moderate,high]\n");
      std::exit(0);
    } else {
      throw std::invalid_argument("unknown option '" + s + "'");
    }
  }
  return a;
}

/// The size of a tool for "COM error in % of the size": the longest side of the uniform box with
/// the same mass and principal moments, a_i = √(6·(tr I − 2·I_i)/m) (a box of sides a, b, c has
/// I_x = m(b² + c²)/12, so tr I − 2·I_x = m·a²/6).
double BoxSize(const RigidPayload& p) {
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(p.I_Cm_S);
  const Vec3 I = eig.eigenvalues();
  const double tr = I.sum();
  double longest = 0.0;
  for (int i = 0; i < 3; ++i) longest = std::max(longest, std::sqrt(std::max(0.0, 6.0 * (tr - 2.0 * I[i]) / p.mass)));
  return longest;
}

/// Affine-invariant Riemannian distance between pseudo-inertias (Lee & Park 2018):
/// d(J1, J2) = √(½ Σ log² λ_i), λ_i the eigenvalues of J1⁻¹·J2. ∞ if either is not positive definite.
double RiemannianDistance(const Mat4& J1, const Mat4& J2) {
  // λ(J1⁻¹·J2) = λ(L⁻¹·J2·L⁻ᵀ) with J1 = L·Lᵀ (Cholesky).
  const Eigen::LLT<Mat4> llt(J1);
  if (llt.info() != Eigen::Success) return kInf;
  const Mat4 L_inv = llt.matrixL().solve(Mat4::Identity());
  const Mat4 M = L_inv * J2 * L_inv.transpose();
  const Eigen::SelfAdjointEigenSolver<Mat4> g(Mat4(0.5 * (M + M.transpose())), Eigen::EigenvaluesOnly);
  double sum = 0.0;
  for (int i = 0; i < 4; ++i) {
    const double l = g.eigenvalues()[i];
    if (!(l > 0.0)) return kInf;
    sum += std::log(l) * std::log(l);
  }
  return std::sqrt(0.5 * sum);
}

struct Errors {
  double mass = kInf;       // relative
  double com_m = kInf;      // m
  double inertia = kInf;    // relative Frobenius, about the COM
  double trace_bias = 0.0;  // signed relative error of tr I_Cm
  double riemann = kInf;
};

Errors Compare(const InertialParameters& estimate, const RigidPayload& truth) {
  Errors e;
  if (!(estimate.mass() > 0.0)) return e;
  e.mass = std::abs(estimate.mass() - truth.mass) / truth.mass;
  e.com_m = (estimate.com() - truth.p_SoCm_S).norm();
  const Mat3 I = estimate.inertia_com();
  e.inertia = (I - truth.I_Cm_S).norm() / truth.I_Cm_S.norm();
  e.trace_bias = (I.trace() - truth.I_Cm_S.trace()) / truth.I_Cm_S.trace();
  const InertialParameters t = InertialParameters::FromMassComInertia(truth.mass, truth.p_SoCm_S, truth.I_Cm_S);
  e.riemann = RiemannianDistance(t.PseudoInertia(), estimate.PseudoInertia());
  return e;
}

/// The first trace time after which mass, COM and inertia stay within the thresholds (the trace holds
/// the estimator's unprojected estimate every 10 ms); ∞ if the last row is not within them.
double ConvergenceTime(const std::string& trace_path, const RigidPayload& truth) {
  std::ifstream in(trace_path);
  std::string line;
  if (!std::getline(in, line)) return kInf;
  double t_converged = kInf;
  while (std::getline(in, line)) {
    std::stringstream row(line);
    std::string field;
    std::getline(row, field, ',');
    const double t = std::strtod(field.c_str(), nullptr);
    Vector10d phi;
    for (int i = 0; i < 10; ++i) {
      std::getline(row, field, ',');
      phi[i] = std::strtod(field.c_str(), nullptr);
    }
    const Errors e = Compare(InertialParameters(phi), truth);
    const bool within = e.mass < kConvergeMass && e.com_m < kConvergeComM && e.inertia < kConvergeInertia;
    if (!within) {
      t_converged = kInf;
    } else if (t_converged == kInf) {
      t_converged = t;
    }
  }
  return t_converged;
}

/// Writes the rows of `log` with t ≤ seconds (and the header) to `prefix`.
void WritePrefix(const std::string& log, const std::string& prefix, double seconds) {
  std::ifstream in(log);
  std::ofstream out(prefix);
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(log + ": empty log");
  out << line << '\n';
  while (std::getline(in, line)) {
    if (std::strtod(line.c_str(), nullptr) > seconds) break;
    out << line << '\n';
  }
  if (!out) throw std::runtime_error(prefix + ": cannot write");
}

/// Writes `prefix` (a log written by WritePrefix) to `mirrored` with `pad` rows mirrored about each
/// end: before the first row the rows 2 … pad+1 in reverse, after the last row the rows before it in
/// reverse, with times mirrored about the end's time so they keep increasing. Every row is a real
/// (regressor, wrench) pair, so the relation F = Y·φ holds for the padded rows too, and a filter
/// whose delay is `pad` then gives an output centred on every row of the prefix, the ones at the
/// edges included (the streaming filter alone drops `pad` rows at each end). This is the edge
/// handling measured beside the filter's own for the estimate at 2 s (docs/accuracy.md).
void WriteMirroredPrefix(const std::string& prefix, const std::string& mirrored, int pad) {
  std::ifstream in(prefix);
  std::string header, line;
  if (!std::getline(in, header)) throw std::runtime_error(prefix + ": empty log");
  std::vector<std::string> rest;  // each row without its time field
  std::vector<double> t;
  while (std::getline(in, line)) {
    const std::size_t comma = line.find(',');
    if (comma == std::string::npos) throw std::runtime_error(prefix + ": a row without fields");
    t.push_back(std::strtod(line.c_str(), nullptr));
    rest.push_back(line.substr(comma));
  }
  const int n = static_cast<int>(t.size());
  if (n < pad + 2) throw std::runtime_error(prefix + ": too short to mirror " + std::to_string(pad) + " rows");
  std::ofstream out(mirrored);
  out << header << '\n';
  char b[40];
  const auto row = [&](double time, int k) {
    std::snprintf(b, sizeof b, "%.9f", time);
    out << b << rest[static_cast<std::size_t>(k)] << '\n';
  };
  for (int k = pad; k >= 1; --k) row(2.0 * t[0] - t[static_cast<std::size_t>(k)], k);
  for (int k = 0; k < n; ++k) row(t[static_cast<std::size_t>(k)], k);
  for (int k = n - 2; k >= n - 1 - pad; --k) row(2.0 * t[static_cast<std::size_t>(n - 1)] - t[static_cast<std::size_t>(k)], k);
  if (!out) throw std::runtime_error(mirrored + ": cannot write");
}

struct Run {
  std::string frame, motion, noise, method, tool;
  Errors full, prefix;
  Errors mirrored;         // the 2 s prefix with mirrored edges (filtered configurations only)
  bool has_mirrored = false;
  double size = 0.0;
  bool raw_consistent = false, reported_consistent = false, prefix_reported_consistent = false;
  int covered = 0, intervals = 0;  // 95 % intervals holding the truth, of those reported
  double t_converge = kInf;
  double seconds = 0.0;  // estimation wall time
  double cutoff_hz = 0.0;  // the filter's −3 dB point as heft reports it (0: no filter)
  std::size_t filter_edge = 0, prefix_filter_edge = 0, prefix_samples = 0;
};

const char* FrameName(LogFrame f) { return f == LogFrame::kSensor ? "sensor" : "joint"; }

/// `std_scale` multiplies the reported std (1: as reported).
int CountCovered(const EstimationResult& r, const RigidPayload& truth, int& intervals, double std_scale = 1.0) {
  intervals = 0;
  if (!r.uncertainty.available || !(r.consistent_phi.mass() > 0.0)) return 0;
  const Vector10d q = PayloadQuantities(r.consistent_phi.vector());
  Vector10d q_true;
  q_true << truth.mass, truth.p_SoCm_S, ElementsFromInertia(truth.I_Cm_S);
  Vector10d sd;
  sd << r.uncertainty.mass, r.uncertainty.com, ElementsFromInertia(r.uncertainty.inertia_com);
  int covered = 0;
  for (int i = 0; i < 10; ++i) {
    ++intervals;
    covered += std::abs(q[i] - q_true[i]) <= kZ95 * std_scale * sd[i];
  }
  return covered;
}

double Median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
double Sum(const std::vector<double>& v) {
  double s = 0.0;
  for (const double x : v) s += x;
  return s;
}
double Worst(const std::vector<double>& v) { return v.empty() ? std::nan("") : *std::max_element(v.begin(), v.end()); }
double Least(const std::vector<double>& v) { return v.empty() ? std::nan("") : *std::min_element(v.begin(), v.end()); }

std::string Num(double v, int digits = 3) {
  if (std::isinf(v)) return "∞";
  if (std::isnan(v)) return "–";
  char b[64];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

struct Group {
  std::string frame, motion, noise, method;
  std::vector<const Run*> runs;
};

template <typename F>
std::vector<double> Collect(const Group& g, F f) {
  std::vector<double> v;
  for (const Run* r : g.runs) v.push_back(f(*r));
  return v;
}

std::string MedWorst(const std::vector<double>& v, double scale, int digits = 3) {
  return Num(scale * Median(v), digits) + " / " + Num(scale * Worst(v), digits);
}

}  // namespace

int main(int argc, char** argv) try {
  const Args args = ParseArgs(argc, argv);
  std::string work = args.work;
  if (work.empty()) {
    work = (std::filesystem::temp_directory_path() / "heft_accuracy.XXXXXX").string();
    if (::mkdtemp(work.data()) == nullptr) throw std::runtime_error("cannot create a directory " + work);
  } else {
    std::filesystem::create_directories(work);
  }
  // Removes the run's own directory at the end (also after an exception); a given --work is kept.
  struct OwnWork {
    std::string dir;
    ~OwnWork() {
      std::error_code ignored;
      if (!dir.empty()) std::filesystem::remove_all(dir, ignored);
    }
  } own_work{args.work.empty() ? work : std::string()};
  const auto path = [&](const std::string& n) { return (std::filesystem::path(work) / n).string(); };
  const auto t_start = std::chrono::steady_clock::now();

  const RobotModel model = RobotPreset("ur5e");
  const Robot robot(model);
  Pose X_SG = Pose::Identity();
  X_SG.translation() = Vec3(0.0, 0.0, kGraspZ);

  // The optimised excitation, designed once (periods of 10 s filling the duration, as heft demo).
  ExcitationOptions xo;
  xo.periods = std::max(1, static_cast<int>(std::ceil(args.duration / 10.0 - 1e-9)));
  xo.period = args.duration / xo.periods;
  xo.max_evaluations = 3000;
  xo.starts = 2;
  xo.samples_per_period = 100;
  const ExcitationDesign design = DesignExcitation(robot, xo);
  if (!design.limits.Holds()) throw std::runtime_error("the excitation design exceeds a joint limit");
  std::fprintf(stderr, "excitation: condition number %.3f (baseline %.3f), %d evaluations\n",
               design.metrics.condition_number, design.baseline_metrics.condition_number, design.evaluations);
  // fourier-2s: an excitation designed for the first 2 s (Kubus et al. 2008 optimised
  // theirs for convergence within ~1.5 s): a 2 s period (6 harmonics, up to 3 Hz, below the 5 Hz
  // cutoff rule), repeated to fill the duration, the log-determinant criterion, about the upright
  // pose, with acceleration limits (UR publishes none) assumed as in tests/sim/workshop_tools_test.cpp:
  // 40 rad/s² on the wrists (ur_rtde's UR_JOINT_ACCELERATION_MAX), 30 on the base, 8 on the shoulder;
  // here also 25 on the elbow: at 40 the elbow's 150 N·m clipped the torque for the three heaviest
  // tools along this faster motion (the simulator's torque-limit hits; none at 25).
  ExcitationOptions xs;
  xs.harmonics = 6;
  xs.period = kPrefixSeconds;
  xs.periods = std::max(1, static_cast<int>(std::ceil(args.duration / xs.period - 1e-9)));
  xs.objective = ExcitationObjective::kLogDeterminant;
  xs.q_center = JointVector::Zero(6);
  xs.q_center << 0.0, -std::numbers::pi / 2, 0.0, -std::numbers::pi / 2, 0.0, 0.0;
  xs.max_evaluations = 3000;
  xs.starts = 2;
  xs.samples_per_period = 100;
  RobotModel accel_limited = model;
  const double ddq_max[6] = {30.0, 8.0, 25.0, 40.0, 40.0, 40.0};
  for (int j = 0; j < 6; ++j) accel_limited.links[static_cast<std::size_t>(j)].limits.ddq_max = ddq_max[j];
  const ExcitationDesign design_2s = DesignExcitation(Robot(accel_limited), xs);
  if (!design_2s.limits.Holds()) throw std::runtime_error("the 2 s excitation design exceeds a joint limit");
  std::fprintf(stderr, "excitation 2 s: condition number %.3f, log det %.2f, %d evaluations\n",
               design_2s.metrics.condition_number, design_2s.metrics.log_determinant, design_2s.evaluations);

  std::vector<WorkshopTool> tools = WorkshopTools();
  if (args.quick) tools = {tools[0], tools[tools.size() / 2], tools.back()};
  const std::vector<std::string> noises =
      !args.noises.empty() ? args.noises
      : args.quick         ? std::vector<std::string>{"nadeau-low"}
                           : std::vector<std::string>{"nadeau-low", "nadeau-moderate", "nadeau-high"};
  std::vector<Config> configs;
  for (const Config& c : AllConfigs()) {
    if (args.methods.empty() || std::find(args.methods.begin(), args.methods.end(), c.name) != args.methods.end()) {
      configs.push_back(c);
    }
  }
  // stop-and-go: waypoints over 80 % of each joint's range (StopAndGoTrajectory::Random's default;
  // the UR5e's ±2π gives long moves, about 3 in 20 s); stop-and-go-short: over 20 % (±72°), shorter
  // moves, more of them.
  const std::vector<std::string>& motions = args.motions;

  std::vector<Run> runs;
  std::size_t torque_limit_hits = 0, saturated = 0, estimate_failures = 0;
  std::vector<std::string> failures;
  std::vector<double> stop_and_go_moves, short_moves;  // moves started within the duration, per run
  // Runs done, on stderr when it is a terminal (cli/progress.hpp).
  heft::cli::Progress progress("heft_accuracy", heft::cli::ProgressUnit::kCount, heft::cli::ProgressMode::kAuto,
                               stderr, "runs");
  std::size_t configs_per_log = 0;
  for (const LogFrame frame : args.frames) {
    for (const Config& c : configs) configs_per_log += !(c.sensor_only && frame != LogFrame::kSensor);
  }
  const double total_runs = static_cast<double>(motions.size() * noises.size() * tools.size() * configs_per_log);
  for (const LogFrame frame : args.frames) {
    for (const std::string& motion : motions) {
      for (std::size_t ni = 0; ni < noises.size(); ++ni) {
        const FtSensorSpec sensor = FtSensorPreset(noises[ni]);
        for (std::size_t ti = 0; ti < tools.size(); ++ti) {
          const RigidPayload truth = MountedPayload(tools[ti], X_SG);
          const std::uint64_t seed = 1000 * (ni + 1) + ti + 1;
          SimulationOptions so;
          so.duration_s = args.duration;
          so.rate_hz = 1000.0;
          so.sensor = sensor;
          so.seed = seed;
          so.frame = frame;
          const std::string log = path("log.csv"), prefix = path("prefix.csv"), trace = path("trace.csv");
          SimulationReport report;
          if (motion == "fourier" || motion == "fourier-2s") {
            report = SimulateToLog(model, truth, (motion == "fourier" ? design : design_2s).trajectory, so, log);
          } else {
            // Enough waypoints for the duration; each tool its own random set (the same set for
            // every noise level and frame).
            const double range = motion == "stop-and-go" ? 0.8 : 0.2;
            const StopAndGoTrajectory sg = StopAndGoTrajectory::Random(model, 16, 500 + ti, {}, range);
            int moves = 0;
            for (int i = 0; i + 1 < static_cast<int>(sg.waypoints().size()); ++i) moves += sg.move_start(i) < args.duration;
            (motion == "stop-and-go" ? stop_and_go_moves : short_moves).push_back(moves);
            report = SimulateToLog(model, truth, sg, so, log);
          }
          torque_limit_hits += report.torque_limit_hits;
          if (report.torque_limit_hits > 0) {
            std::fprintf(stderr, "heft_accuracy: %s, %s, %s: %zu torque-limit hits\n", motion.c_str(),
                         tools[ti].name.c_str(), FrameName(frame), static_cast<std::size_t>(report.torque_limit_hits));
          }
          saturated += report.saturated_readings;
          WritePrefix(log, prefix, kPrefixSeconds);
          std::size_t batch_run = runs.size();  // the first run of this log, for the progress line
          for (const Config& config : configs) {
            if (config.sensor_only && frame != LogFrame::kSensor) continue;
            const EstimationMethod method = config.method;
            Run r;
            r.frame = FrameName(frame);
            r.motion = motion;
            r.noise = noises[ni];
            r.method = config.name;
            r.tool = tools[ti].name;
            r.size = BoxSize(truth);
            LogEstimationOptions eo;
            eo.method = method;
            if (frame == LogFrame::kJoint) eo.robot = model;
            // The filter at `cutoff` (0: none) and the noise model that goes with it: white noise
            // through the filter is σ·√(Σh²) (FilteredNoiseFactor); 1 without a filter.
            const auto set_filter = [&](double cutoff) {
              const double factor = cutoff > 0.0 ? FilteredNoiseFactor(cutoff, so.rate_hz) : 1.0;
              if (cutoff > 0.0) eo.cutoff_hz = cutoff;
              if (method == EstimationMethod::kRtls && frame == LogFrame::kSensor) {
                // The regressor's noise as the log has it (the preset's motion noise), filtered if
                // the configuration filters.
                eo.sigma_specific_force = factor * sensor.sigma_accel;
                eo.sigma_angular_velocity = factor * sensor.sigma_gyro;
                eo.sigma_angular_acceleration = factor * sensor.sigma_angular_accel;
              }
              if (config.preset_wrench_sigma) eo.channel_sigma = factor * sensor.noise_sigma;
            };
            // --cutoff auto as heft estimate does it; the chosen cutoff is then given explicitly, so
            // that RTLS gets the noise of that filter.
            const auto cutoff_for = [&](const std::string& file) {
              return config.auto_cutoff ? AutoCutoffFromLog(file, eo).cutoff_hz : config.cutoff_hz;
            };
            if (method == EstimationMethod::kKf) {
              eo.process_noise.mass = kKfMass;
              eo.process_noise.first_moment = kKfMoment;
              eo.process_noise.inertia = kKfInertia;
            }
            eo.trace_path = trace;
            eo.trace_interval_s = 0.01;
            const auto t0 = std::chrono::steady_clock::now();
            try {
              set_filter(cutoff_for(log));
              const EstimationResult full = EstimateFromLog(log, eo);
              r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
              r.full = Compare(full.consistent_phi, truth);
              r.raw_consistent = full.consistency.consistent();
              r.reported_consistent = full.consistent_phi.CheckConsistency().consistent();
              r.covered = CountCovered(full, truth, r.intervals);
              r.t_converge = ConvergenceTime(trace, truth);
              r.cutoff_hz = full.filter_cutoff_hz;
              r.filter_edge = full.samples_filter_edge;
              eo.trace_path.clear();
              const double prefix_cutoff = cutoff_for(prefix);
              set_filter(prefix_cutoff);
              const EstimationResult early = EstimateFromLog(prefix, eo);
              r.prefix = Compare(early.consistent_phi, truth);
              r.prefix_reported_consistent = early.consistent_phi.CheckConsistency().consistent();
              r.prefix_filter_edge = early.samples_filter_edge;
              r.prefix_samples = early.samples_used;
              if (prefix_cutoff > 0.0) {
                const int L = MovingAverageLengthForCutoff(prefix_cutoff, so.rate_hz);
                const std::string mirrored = path("prefix_mirrored.csv");
                WriteMirroredPrefix(prefix, mirrored, 3 * (L - 1) / 2);
                const EstimationResult m = EstimateFromLog(mirrored, eo);
                r.mirrored = Compare(m.consistent_phi, truth);
                r.has_mirrored = true;
              }
            } catch (const std::exception& e) {
              ++estimate_failures;
              failures.push_back(r.frame + "/" + motion + "/" + r.noise + "/" + r.method + "/" + r.tool + ": " +
                                 e.what());
            }
            runs.push_back(r);
            progress.Update(static_cast<double>(runs.size()), total_runs);
          }
          progress.Clear();
          if (batch_run < runs.size()) {
            std::fprintf(stderr, "[%s %s %s] %-18s mass %.3f %% COM %.3f mm inertia %.2f %% (%s)\n",
                         FrameName(frame), motion.c_str(), noises[ni].c_str(), tools[ti].name.c_str(),
                         100 * runs[batch_run].full.mass, 1e3 * runs[batch_run].full.com_m,
                         100 * runs[batch_run].full.inertia, runs[batch_run].method.c_str());
          }
        }
      }
    }
  }
  progress.Finish();
  const double total_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();

  // Groups (frame, motion, noise, method) in run order.
  std::vector<Group> groups;
  for (const Run& r : runs) {
    if (groups.empty() || groups.back().frame != r.frame || groups.back().motion != r.motion ||
        groups.back().noise != r.noise || groups.back().method != r.method) {
      bool found = false;
      for (Group& g : groups) {
        if (g.frame == r.frame && g.motion == r.motion && g.noise == r.noise && g.method == r.method) {
          g.runs.push_back(&r);
          found = true;
          break;
        }
      }
      if (found) continue;
      groups.push_back({r.frame, r.motion, r.noise, r.method, {&r}});
    } else {
      groups.back().runs.push_back(&r);
    }
  }

  std::ostringstream md;
  md << "Generated by `bash scripts/accuracy.sh" << (args.quick ? " --quick" : "") << "` (heft_accuracy): "
     << tools.size() << " tools, " << args.duration << " s at 1 kHz per run, UR5e, grasp 15 cm along the sensor z; "
     << runs.size() << " estimation runs in " << Num(total_s, 4) << " s. Excitation: condition number "
     << Num(design.metrics.condition_number, 3) << " (random Fourier start " << Num(design.baseline_metrics.condition_number, 3)
     << "); fourier-2s: condition number " << Num(design_2s.metrics.condition_number, 3) << ", log det "
     << Num(design_2s.metrics.log_determinant, 4) << ". Stop-and-go: " << Num(Median(stop_and_go_moves), 3) << " moves started within the run (median; "
     << Num(Least(stop_and_go_moves), 3) << " to " << Num(Worst(stop_and_go_moves), 3)
     << "); stop-and-go-short: " << Num(Median(short_moves), 3) << " (" << Num(Least(short_moves), 3) << " to "
     << Num(Worst(short_moves), 3) << "). Torque-limit hits " << torque_limit_hits << ", saturated readings " << saturated << ", failed estimations "
     << estimate_failures << ".\n\n";
  for (const std::string& f : failures) md << "- failed: " << f << "\n";
  // The must-holds of issue 5 that these runs answer.
  const auto find = [&](const std::string& frame, const std::string& motion, const std::string& noise,
                        const std::string& method) -> const Group* {
    for (const Group& g : groups) {
      if (g.frame == frame && g.motion == motion && g.noise == noise && g.method == method) return &g;
    }
    return nullptr;
  };
  {
    std::size_t reported = 0, reported2 = 0, raw = 0;
    for (const Run& r : runs) reported += r.reported_consistent, reported2 += r.prefix_reported_consistent,
                                 raw += r.raw_consistent;
    md << "### Must-holds of issue 5 measured here\n\n";
    md << "1. Physically consistent reported estimates: " << reported << " of " << runs.size() << " after "
       << args.duration << " s and " << reported2 << " of " << runs.size() << " after 2 s (the estimators' own, "
       << "unprojected estimates: " << raw << " of " << runs.size() << ").\n";
    md << "2. Stop-and-go, high noise, median over the tools (Nadeau et al.: COM 1.07 % of size, inertia 15 %, "
          "mass 0.64 %):\n";
    // The configurations the stated rule picks (kRuleCutoff; RTLS with known noise levels, batch without).
    const std::string lp_rule = "+lp" + std::to_string(static_cast<int>(kRuleCutoff));
    const std::vector<std::string> rule_configs{"rtls" + lp_rule, "batch" + lp_rule};
    // The same rule with the cutoff each log's spectrum gives (--cutoff auto).
    const std::vector<std::string> auto_configs{"rtls+lpauto", "batch+lpauto"};
    for (const auto& [label, names] :
         {std::pair{std::string("by the stated cutoff rule (") + Num(kRuleCutoff) + " Hz; ", rule_configs},
          std::pair{std::string("by the automatic cutoff (--cutoff auto; "), auto_configs}}) {
      std::string line;
      for (const char* motion : {"stop-and-go", "stop-and-go-short"}) {
        for (const std::string& name : names) {
          const Group* g = find("sensor", motion, "nadeau-high", name);
          if (!g) continue;
          const double com = 100 * Median(Collect(*g, [](const Run& r) { return r.full.com_m / r.size; }));
          const double in = 100 * Median(Collect(*g, [](const Run& r) { return r.full.inertia; }));
          const double ma = 100 * Median(Collect(*g, [](const Run& r) { return r.full.mass; }));
          line += std::string(line.empty() ? "" : "; ") + motion + " " + name + " " +
                  (com < 1.07 && in < 15.0 && ma < 0.64 ? "beats all three" : "does NOT (inertia " + Num(in) + " %)");
        }
      }
      if (!line.empty()) {
        md << "   - " << label << names[0] << " with known noise levels, " << names[1]
           << " without), sensor frame: " << line << "\n";
      }
    }
    for (const LogFrame frame : args.frames) {
      for (const char* motion : {"stop-and-go", "stop-and-go-short"}) {
        for (const Config& c : configs) {
          const char* m = c.name.c_str();
          const Group* g = find(FrameName(frame), motion, "nadeau-high", m);
          if (!g) continue;
          const double com = 100 * Median(Collect(*g, [](const Run& r) { return r.full.com_m / r.size; }));
          const double in = 100 * Median(Collect(*g, [](const Run& r) { return r.full.inertia; }));
          const double ma = 100 * Median(Collect(*g, [](const Run& r) { return r.full.mass; }));
          md << "   - " << FrameName(frame) << " frame, " << motion << ", " << m << ": COM " << Num(com) << " %, inertia "
             << Num(in) << " %, mass " << Num(ma) << " % — "
             << (com < 1.07 && in < 15.0 && ma < 0.64 ? "beats all three" : "does NOT beat all three") << "\n";
        }
      }
    }
    md << "3. Optimised excitation, low noise, after the first 2 s, median over the tools (target mass < 0.5 %, "
          "COM < 1 mm, inertia < 5 %):\n";
    for (const char* motion : {"fourier", "fourier-2s"}) {
      std::string line;
      for (const std::string& name : {rule_configs[0], rule_configs[1], auto_configs[0], auto_configs[1]}) {
        const Group* g = find("sensor", motion, "nadeau-low", name);
        if (!g) continue;
        const double ma = 100 * Median(Collect(*g, [](const Run& r) { return r.prefix.mass; }));
        const double com = 1e3 * Median(Collect(*g, [](const Run& r) { return r.prefix.com_m; }));
        const double in = 100 * Median(Collect(*g, [](const Run& r) { return r.prefix.inertia; }));
        line += std::string(line.empty() ? "" : "; ") + name + " " +
                (ma < 0.5 && com < 1.0 && in < 5.0 ? "meets all three" : "does NOT (inertia " + Num(in) + " %)");
      }
      if (!line.empty()) {
        md << "   - " << motion << ", by the stated cutoff rule and by --cutoff auto, sensor frame: " << line << "\n";
      }
    }
    for (const LogFrame frame : args.frames) {
      for (const char* motion : {"fourier", "fourier-2s"}) {
      for (const Config& c : configs) {
        const char* m = c.name.c_str();
        const Group* g = find(FrameName(frame), motion, "nadeau-low", m);
        if (!g) continue;
        const double ma = 100 * Median(Collect(*g, [](const Run& r) { return r.prefix.mass; }));
        const double com = 1e3 * Median(Collect(*g, [](const Run& r) { return r.prefix.com_m; }));
        const double in = 100 * Median(Collect(*g, [](const Run& r) { return r.prefix.inertia; }));
        std::vector<double> used, edge;
        for (const Run* r : g->runs) used.push_back(static_cast<double>(r->prefix_samples)),
                                     edge.push_back(static_cast<double>(r->prefix_filter_edge));
        md << "   - " << motion << ", " << FrameName(frame) << " frame, " << m << ": mass " << Num(ma) << " %, COM "
           << Num(com) << " mm, inertia " << Num(in) << " % — "
           << (ma < 0.5 && com < 1.0 && in < 5.0 ? "meets all three" : "does NOT meet all three");
        if (c.cutoff_hz > 0.0 || c.auto_cutoff) {
          md << " (" << Num(Median(used), 4) << " samples used, " << Num(Median(edge), 4)
             << " lost to the filter's edges; with the edges mirrored: mass "
             << Num(100 * Median(Collect(*g, [](const Run& r) { return r.mirrored.mass; }))) << " %, COM "
             << Num(1e3 * Median(Collect(*g, [](const Run& r) { return r.mirrored.com_m; }))) << " mm, inertia "
             << Num(100 * Median(Collect(*g, [](const Run& r) { return r.mirrored.inertia; }))) << " %)";
        }
        md << "\n";
      }
      }
    }
    md << "   - RTLS against RLS with a noisy regressor (sensor frame), median signed error of tr I_Cm "
          "after the full run:";
    for (const std::string& motion : motions) {
      for (const std::string& noise : noises) {
        const Group* a = find("sensor", motion, noise, "rls");
        const Group* b = find("sensor", motion, noise, "rtls");
        if (!a || !b) continue;
        md << " " << motion << "/" << noise.substr(7) << " RLS "
           << Num(100 * Median(Collect(*a, [](const Run& r) { return r.full.trace_bias; }))) << " %, RTLS "
           << Num(100 * Median(Collect(*b, [](const Run& r) { return r.full.trace_bias; }))) << " %;";
      }
    }
    md << "\n";
    // The share of the 95 % intervals holding the truth, per motion × noise group (all
    // tools × 10 quantities of each), for every configuration; heft estimate's default first.
    md << "4. 95 % intervals holding the truth (after the full run; per motion × noise group, tools × 10 "
          "quantities each; target 90–98 %):\n";
    for (const LogFrame frame : args.frames) {
      for (const Config& c : configs) {
        int in_range = 0, near_range = 0, count = 0, covered_all = 0, intervals_all = 0;
        double lo = 1.0, hi = 0.0;
        for (const Group& g : groups) {
          if (g.frame != FrameName(frame) || g.method != c.name) continue;
          int covered = 0, intervals = 0;
          for (const Run* r : g.runs) covered += r->covered, intervals += r->intervals;
          if (intervals == 0) continue;
          const double share = static_cast<double>(covered) / intervals;
          lo = std::min(lo, share), hi = std::max(hi, share);
          in_range += share >= 0.90 && share <= 0.98;
          // Outside, but by less than the group's sampling error: the 95 % Wilson interval of its share
          // overlaps 90–98 %. (The 10 quantities of a tool are correlated, so the interval from
          // `intervals` independent draws is if anything too narrow: the test is strict.)
          const double n = intervals, z = 1.96;
          const double centre = (share + z * z / (2 * n)) / (1 + z * z / n);
          const double half = z * std::sqrt(share * (1 - share) / n + z * z / (4 * n * n)) / (1 + z * z / n);
          near_range += !(share >= 0.90 && share <= 0.98) && centre - half <= 0.98 && centre + half >= 0.90;
          ++count;
          covered_all += covered, intervals_all += intervals;
        }
        if (count == 0) continue;
        md << "   - " << FrameName(frame) << " frame, " << c.name
           << (c.method == EstimationMethod::kBatch &&
                       (frame == LogFrame::kSensor ? c.auto_cutoff
                                                   : !c.auto_cutoff && c.cutoff_hz == 0.0 && !c.preset_wrench_sigma)
                   ? " (heft estimate's default)"
                   : "")
           << ": "
           << Num(100.0 * lo, 3) << "–" << Num(100.0 * hi, 3) << " % (pooled " << Num(100.0 * covered_all / intervals_all, 3)
           << " %), within 90–98 % in " << in_range << " of " << count << " groups";
        if (near_range > 0) {
          md << ", outside by less than its sampling error (95 % Wilson interval overlapping 90–98 %) in " << near_range;
        }
        md << "\n";
      }
    }
    md << "\n";
  }
  for (const LogFrame frame : args.frames) {
    const std::string fname = FrameName(frame);
    md << "### " << (frame == LogFrame::kSensor ? "Sensor-frame logs (motion noise as Nadeau et al.)"
                                                  : "Joint-space logs (exact q, dq, ddq; wrench noise only)")
       << ": accuracy after " << args.duration << " s, median / worst over the tools\n\n";
    md << "| motion | noise | method | mass % | COM mm | COM % size | inertia % | Riemannian | tr I bias % | "
          "raw consistent | reported consistent | 95 % coverage | cutoff Hz (median; range) |\n";
    md << "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
    for (const Group& g : groups) {
      if (g.frame != fname) continue;
      const auto raw = Collect(g, [](const Run& r) { return r.raw_consistent ? 1.0 : 0.0; });
      const auto rep = Collect(g, [](const Run& r) { return r.reported_consistent ? 1.0 : 0.0; });
      int covered = 0, intervals = 0;
      for (const Run* r : g.runs) covered += r->covered, intervals += r->intervals;
      const auto cutoffs = Collect(g, [](const Run& r) { return r.cutoff_hz; });
      const double n = static_cast<double>(g.runs.size());
      md << "| " << g.motion << " | " << g.noise.substr(7) << " | " << g.method << " | "
         << MedWorst(Collect(g, [](const Run& r) { return r.full.mass; }), 100) << " | "
         << MedWorst(Collect(g, [](const Run& r) { return r.full.com_m; }), 1e3) << " | "
         << MedWorst(Collect(g, [](const Run& r) { return r.full.com_m / r.size; }), 100) << " | "
         << MedWorst(Collect(g, [](const Run& r) { return r.full.inertia; }), 100) << " | "
         << MedWorst(Collect(g, [](const Run& r) { return r.full.riemann; }), 1) << " | "
         << Num(100 * Median(Collect(g, [](const Run& r) { return r.full.trace_bias; })), 3) << " | "
         << Num(100 * Sum(raw) / n, 3) << " % | " << Num(100 * Sum(rep) / n, 3) << " % | "
         << (intervals ? Num(100.0 * covered / intervals, 3) + " %" : std::string("–")) << " | "
         << (Worst(cutoffs) > 0.0 ? Num(Median(cutoffs), 3) + " (" + Num(Least(cutoffs), 3) + "–" + Num(Worst(cutoffs), 3) + ")"
                                  : std::string("–"))
         << " |\n";
    }
    md << "\n";
    md << "### " << (frame == LogFrame::kSensor ? "Sensor-frame logs" : "Joint-space logs")
       << ": convergence, and the estimate after the first " << kPrefixSeconds << " s (median / worst)\n\n";
    md << "| motion | noise | method | time to converge s (median; converged) | mass % at 2 s | COM mm at 2 s | "
          "inertia % at 2 s | inertia % at 2 s, edges mirrored | consistent at 2 s | estimation s per run |\n";
    md << "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
    for (const Group& g : groups) {
      if (g.frame != fname) continue;
      const auto tc = Collect(g, [](const Run& r) { return r.t_converge; });
      const auto conv = std::count_if(tc.begin(), tc.end(), [](double t) { return std::isfinite(t); });
      const auto rep2 = Collect(g, [](const Run& r) { return r.prefix_reported_consistent ? 1.0 : 0.0; });
      double sum2 = 0;
      for (double v : rep2) sum2 += v;
      md << "| " << g.motion << " | " << g.noise.substr(7) << " | " << g.method << " | " << Num(Median(tc), 3) << "; "
         << conv << " of " << g.runs.size() << " | "
         << MedWorst(Collect(g, [](const Run& r) { return r.prefix.mass; }), 100) << " | "
         << MedWorst(Collect(g, [](const Run& r) { return r.prefix.com_m; }), 1e3) << " | "
         << MedWorst(Collect(g, [](const Run& r) { return r.prefix.inertia; }), 100) << " | "
         << (g.runs.front()->has_mirrored ? MedWorst(Collect(g, [](const Run& r) { return r.mirrored.inertia; }), 100)
                                          : std::string("–"))
         << " | " << Num(100 * sum2 / static_cast<double>(g.runs.size()), 3) << " % | "
         << Num(Median(Collect(g, [](const Run& r) { return r.seconds; })), 3) << " |\n";
    }
    md << "\n";
  }
  std::fputs(md.str().c_str(), stdout);
  if (!args.out.empty()) {
    std::ofstream out(args.out);
    out << md.str();
    if (!out) throw std::runtime_error(args.out + ": cannot write");
  }
  if (!args.csv.empty()) {
    std::ofstream out(args.csv);
    out << "frame,motion,noise,method,tool,size_m,mass_rel,com_m,inertia_rel,riemann,trace_bias,raw_consistent,"
           "reported_consistent,covered,intervals,t_converge_s,mass_rel_2s,com_m_2s,inertia_rel_2s,seconds,cutoff_hz,"
           "filter_edge_samples,samples_2s,filter_edge_samples_2s,mass_rel_2s_mirrored,com_m_2s_mirrored,"
           "inertia_rel_2s_mirrored\n";
    out.precision(9);
    for (const Run& r : runs) {
      out << r.frame << ',' << r.motion << ',' << r.noise << ',' << r.method << ',' << r.tool << ',' << r.size << ','
          << r.full.mass << ',' << r.full.com_m << ',' << r.full.inertia << ',' << r.full.riemann << ','
          << r.full.trace_bias << ',' << r.raw_consistent << ',' << r.reported_consistent << ',' << r.covered << ','
          << r.intervals << ',' << r.t_converge << ',' << r.prefix.mass << ',' << r.prefix.com_m << ','
          << r.prefix.inertia << ',' << r.seconds << ',' << r.cutoff_hz << ',' << r.filter_edge << ','
          << r.prefix_samples << ',' << r.prefix_filter_edge << ',' << r.mirrored.mass << ',' << r.mirrored.com_m
          << ',' << r.mirrored.inertia << '\n';
    }
    if (!out) throw std::runtime_error(args.csv + ": cannot write");
  }
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "heft_accuracy: %s\n", e.what());
  return 1;
}
