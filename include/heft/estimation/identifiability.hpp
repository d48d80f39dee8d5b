#pragma once
/// @file
/// Which payload quantities the data have already determined, and a stop criterion in words:
/// "mass known to 0.012 %, COM to 0.04 mm, inertia to 0.8 %:
/// all determined", or "...; not yet excited: cz, Ixx, Ixy (poorly excited: mcz; Ixx - Iyy)".
///
/// Two sources, combined:
/// - the covariance of θ (the estimator's, as reported under `std`) by the delta method gives each
///   quantity's standard deviation: mass relative to the mass, each COM coordinate in metres (and in
///   % of the payload's size when it is known), each inertia element about the COM relative to the
///   Frobenius norm of the inertia about the COM, the offsets in N and N·m;
/// - the eigen-decomposition of the Jacobi-equilibrated information matrix (excitation.hpp) gives the
///   poorly excited directions: eigenvalue λ with √(λ/λ_max) below `weak_direction`. A covariance
///   that is a pseudo-inverse (batch least squares projects unexcited directions out) says nothing
///   about those directions: zero variance, which would read as "perfectly known". So each poorly
///   excited direction u (equilibrated units, D = diag(A)^(-1/2)) is given its own variance
///   κ·(D·u)(D·u)ᵀ/λ, with κ the ratio of the covariance to the information's inverse measured along
///   the well excited directions (so the information may come in any scale); a quantity whose std
///   from those directions alone exceeds its tolerance is "not excited". Its reported std then
///   includes them.
/// A quantity is "determined" when its std is within its tolerance and it is excited. The defaults
/// (0.1 % of the mass, 0.1 mm, 1 % of ‖I_Cm‖_F) are the example; all are settable.

#include <optional>
#include <string>
#include <vector>

#include "heft/core/types.hpp"
#include "heft/estimation/excitation.hpp"

namespace heft {

/// What "determined" means, per group of quantities. All positive.
struct IdentifiabilityTolerances {
  double mass_relative = 1e-3;     ///< std(m) / m
  double com = 1e-4;               ///< std of each COM coordinate, m
  double inertia_relative = 1e-2;  ///< std of each element of I_Cm / ‖I_Cm‖_F
  double bias_force = 1e-2;        ///< std of each force offset, N
  double bias_torque = 1e-3;       ///< std of each torque offset, N·m
  /// A direction of the equilibrated information with √(λ/λ_max) below this is poorly excited.
  double weak_direction = kDefaultWeakTolerance;
  /// Bounds in physical units: a quantity whose std exceeds its bound is not excited, whatever the
  /// equilibrated directions say (equilibration scales a column of noise-level motion up to the
  /// others', so a direction the log cannot bound may look as strong as any). The std here is the
  /// one from the covariance, i.e. from the log's own noise.
  double bound_mass_relative = 0.5;      ///< std(m) / m
  double bound_com = 0.05;               ///< std of a COM coordinate, m
  double bound_inertia_relative = 1.0;   ///< std of an element of I_Cm / ‖I_Cm‖_F
  double bound_bias_force = 5.0;         ///< N
  double bound_bias_torque = 0.5;        ///< N·m
  /// The payload's size (e.g. its bounding-box diagonal, m), when known: COM std also in % of it.
  std::optional<double> payload_size;
};

/// One quantity: "mass", "cx" "cy" "cz", the inertia about the COM "Ixx" … "Izz", or an offset
/// "bfx" … "btz".
struct IdentifiedQuantity {
  std::string name;
  std::string group;        ///< "mass", "com", "inertia", "bias"
  double value = 0.0;       ///< kg, m, kg·m², N, N·m
  double std = 0.0;         ///< 1σ, same unit (poorly excited directions included)
  double relative = 0.0;    ///< std in the tolerance's measure: std/m, std (m), std/‖I_Cm‖_F, std (N, N·m)
  double tolerance = 0.0;   ///< the tolerance it is held to, same measure as `relative`
  /// No poorly excited direction moves it by more than its tolerance, and its std is within its
  /// bound in physical units (IdentifiabilityTolerances::bound_*): the log bounds it.
  bool excited = true;
  bool determined = false;  ///< excited and relative ≤ tolerance
};

struct IdentifiabilityReport {
  bool available = false;                       ///< false without a covariance or with m ≤ 0
  std::vector<IdentifiedQuantity> quantities;   ///< 10, or 16 with the offsets
  std::vector<ExcitationDirection> poorly_excited;  ///< weakest first, named by their dominant parameters
  bool all_determined = false;
  double com_relative_to_size = 0.0;  ///< largest COM std / payload size (0 when the size is unknown)
  IdentifiabilityTolerances tolerances;
  /// One line for a person, e.g. "mass known to 0.012 %, COM to 0.041 mm, inertia to 0.73 %: all
  /// determined (tolerances 0.1 %, 0.1 mm, 1 %)".
  std::string summary;
  /// Whether the log bounds every quantity of `group` ("mass", "com", "inertia", "bias"): each is
  /// excited (the std may still exceed its tolerance). False when the report is not available or
  /// the group has no quantity. This is what the result JSON's `determined` reports.
  bool Bounded(const std::string& group) const noexcept {
    if (!available) return false;
    bool any = false;
    for (const IdentifiedQuantity& q : quantities) {
      if (q.group != group) continue;
      any = true;
      if (!q.excited) return false;
    }
    return any;
  }
  /// The quantities of `group` that are not excited, comma-separated ("" when all are, or the
  /// report is not available).
  std::string Unbounded(const std::string& group) const {
    std::string names;
    for (const IdentifiedQuantity& q : quantities) {
      if (q.group == group && !q.excited) names += (names.empty() ? "" : ", ") + q.name;
    }
    return names;
  }
};

/// Assesses θ (N = 10 or 16: φ, then the six offsets) with its covariance (N×N, the one behind the
/// reported std) and an information matrix of the same samples (N×N, any positive scale; it only
/// provides the directions and their relative strength). Allocates; not for the per-sample path.
/// Returns available = false (summary says why) for m ≤ 0, wrong sizes or a non-finite covariance.
/// @throws std::invalid_argument for a non-positive tolerance.
IdentifiabilityReport AssessIdentifiability(const Eigen::VectorXd& theta, const Eigen::MatrixXd& covariance,
                                            const Eigen::MatrixXd& information,
                                            const IdentifiabilityTolerances& tolerances = {});

}  // namespace heft
