// Internal to the spring identifier's time-domain method (src/compliant/spring_identification_time*.cpp):
// the simulated-item least-squares problem, its Levenberg-Marquardt solver and the equation-error scan
// that gives it starting points, and the fit's covariance; three translation units so that none takes over
// 30 s to compile.
// Not installed; no stable interface.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <limits>
#include <vector>

#include "heft/compliant/spring_identification.hpp"
#include "heft/sim/compliant_payload.hpp"
#include "spring_identification_detail.hpp"

namespace heft::spring_time_detail {

struct TimeProblem {
  const std::vector<SpringSample>* samples = nullptr;
  RigidPayload tool;
  Vec3 pivot = Vec3::Zero();
  bool diagonal = false;
  bool estimate_pivot = false;  ///< the pivot is three more unknowns (after θ and w)
  Vec6 weight = Vec6::Ones();
  int nk() const { return diagonal ? 3 : 1; }
  int size() const { return 10 + 2 * nk() + 6 + (estimate_pivot ? 3 : 0); }
  int theta_index() const { return 10 + 2 * nk(); }
  int pivot_index() const { return 10 + 2 * nk() + 6; }
};

/// The inertia about the pivot from p[4..9] (xx, xy, xz, yy, yz, zz).
Mat3 InertiaFrom(const Eigen::VectorXd& p);

/// The simulated item of parameter vector `p` (TimeProblem's layout).
CompliantPayload PayloadFrom(const TimeProblem& pr, const Eigen::VectorXd& p);

/// The item's state at the first sample from `p`.
CompliantItemState StateFrom(const TimeProblem& pr, const Eigen::VectorXd& p);

/// Weighted residuals over the first n samples; false when the parameters are not physical or the
/// simulation leaves the model's range (|θ| ≥ π, non-finite).
bool Residuals(const TimeProblem& pr, const Eigen::VectorXd& p, std::size_t n, Eigen::VectorXd& r,
               double* max_swing = nullptr);

struct LmOutcome {
  Eigen::VectorXd p;
  double cost = std::numeric_limits<double>::infinity();
  int iterations = 0;
  Eigen::MatrixXd J;  ///< at p (filled when requested)
};

/// Levenberg-Marquardt on the first n samples from `p` (forward-difference Jacobian, steps scaled by
/// `typical`), at most `max_iterations`; `want_jacobian` fills LmOutcome::J at the result.
LmOutcome LevenbergMarquardt(const TimeProblem& pr, Eigen::VectorXd p, std::size_t n, const Eigen::VectorXd& typical,
                             int max_iterations, bool want_jacobian);

/// White-noise level of a channel from its second differences (the signal is smooth at the rate).
double NoiseFromSecondDifferences(const std::vector<SpringSample>& s, int channel);

/// Swing modes of the payload at rest under the specific force s0: generalised eigenproblem
/// (K + m·[s0×][c×]) v = ω²·I_A·v (symmetric part); the lowest mode not about the hanging axis.
struct Mode {
  double w0 = spring_detail::kNaN, Q = spring_detail::kNaN;
};
Mode LowestSwingMode(const CompliantPayload& p, const Vec3& s0);

/// A starting point of the time method from the equation error (docs/compliant_payload.md, "Time-domain
/// method"): with isotropic K = k·1 and Λ = λ·1 the item's torque about the pivot is exactly
/// τ_A = −k·θ − λ·R_SI·w, so for a trial (k, λ) the swing follows from the logged torque alone
/// (θ = −τ_A/(k + λ·d/dt) to first order), and with it the item's rotation, angular velocity and
/// acceleration; the item's wrench at the pivot, in item axes, is then linear in its mass, first
/// moment and inertia (the rigid regressor of the item's own motion). The weighted residual of that
/// linear fit, scanned over k on a logarithmic grid (and a few damping time constants λ/k), has its
/// global minimum near the true spring; no simulation is needed, so the scan covers every stiffness
/// from a swing of 3 rad down to one of 3e-4 rad.
struct EquationErrorStart {
  double cost = std::numeric_limits<double>::infinity();
  double k = 0.0, tau = 0.0;  ///< stiffness, damping time constant λ/k
  Eigen::Matrix<double, 10, 1> phi = Eigen::Matrix<double, 10, 1>::Zero();  ///< m, m·c, I_A (item axes)
  Vec3 theta0 = Vec3::Zero(), w0 = Vec3::Zero();                         ///< the item's state at the first sample
};

class EquationErrorScan {
 public:
  /// The log low-passed (three centred moving averages at `cutoff_hz`: the swing is differentiated
  /// twice) and decimated to about 12 samples per cutoff period; SetPivot must be called before Evaluate.
  EquationErrorScan(const std::vector<SpringSample>& samples, const RigidPayload& tool, double cutoff_hz);

  /// The pivot channels (PivotChannels' layout, then ω) for a trial pivot.
  void SetPivot(const Vec3& pivot);

  double torque_max() const { return torque_max_; }

  /// The weighted residual of the linear fit for a trial stiffness and damping time constant.
  EquationErrorStart Evaluate(double k, double tau) const;

 private:
  SensorMotion MotionAt(Eigen::Index i) const {
    SensorMotion m;
    m.specific_force_S = raw_.block<1, 3>(i, 6).transpose();
    m.w_WS_S = raw_.block<1, 3>(i, 9).transpose();
    m.alpha_WS_S = raw_.block<1, 3>(i, 12).transpose();
    return m;
  }

  RigidPayload tool_;
  Eigen::Index n_ = 0;
  Eigen::VectorXd t_;
  Eigen::MatrixXd raw_, X_;
  double wf_ = 1.0, wt_ = 1.0, torque_max_ = 0.0;
};

/// The best few local minima of the scan over k (log grid from a swing of 3 rad to one 1e4 times
/// smaller) and λ/k, each refined by golden section in log k.
std::vector<EquationErrorStart> ScanEquationError(const EquationErrorScan& scan, int count,
                                                  const std::vector<double>& taus = {0.0, 1e-3, 3e-3, 1e-2, 3e-2},
                                                  int kGrid = 64);

/// The covariance of the time method's fit at `p` (J the whitened Jacobian there, r the whitened
/// residuals, s0 the mean specific force, `rate` the samples' rate): per parameter the larger of
/// χ²·(JᵀJ)⁻¹ and a block sandwich over the residuals' correlation in time, and the factor by which
/// that widens the deviations of the mass, stiffness and damping.
struct FitCovariance {
  Eigen::MatrixXd cov;
  double misfit_inflation = 1.0;
};
FitCovariance CovarianceOfFit(const TimeProblem& pr, const Eigen::VectorXd& p, const Eigen::MatrixXd& J,
                              const Eigen::VectorXd& r, const Vec3& s0, double rate);

}  // namespace heft::spring_time_detail
