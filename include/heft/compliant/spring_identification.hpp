#pragma once
/// @file
/// Identification of an item that swings on a spring-damped ball joint (seed A.3, corrected; the
/// equations and their derivation: docs/compliant_payload.md) from a sensor-frame log, given the
/// tool's own parameters and the pivot's position. In every method the item's mass, the position
/// of its COM relative to the pivot and its inertia are unknowns.
///
/// - Sine (`IdentifySpringSine`): the sensor translates sinusoidally, the item swings in one plane.
///   From the complex amplitudes at the excitation frequency ω of the pivot's specific force X (along
///   the excitation direction u), the sensor's angular acceleration A (about the swing axis
///   n = e_h × u, e_h the hanging direction), the item's force at the pivot F (along u) and its torque
///   about the pivot T (about n), and the mass m from the mean force, the linearised planar model
///     F = m·X + m·c·(A − ω²·Θ),  T = −(k + iωλ)·Θ,  (k + iωλ + m·g·c − I·ω²)·Θ = −I·A − m·c·X
///   gives, with D = (F − m·X)/m:  c = Im(T/D) / (m·Im((X + g·A/ω²)/D)),
///   I = Re{[c·(g·m·D/ω² + T) − c²·m·(X + g·A/ω²)]/D},  Θ = (A − D/c)/ω²,  k + iωλ = −T/Θ,
///   then ω0 = √((k + m·g·c)/I) and Q = ω0·I/λ. Standard deviations follow from the residual noise
///   of the harmonic fits, propagated through these formulas. Only the inertia about the swing axis
///   is determined; the rest of the inertia tensor is not (the result says so).
/// - Time domain (`IdentifySpringTime`): output-error least squares of the full nonlinear model
///   (StepCompliantItemRk4 driven by the logged sensor motion) against all six wrench channels,
///   Levenberg-Marquardt with forward-difference Jacobians, on growing windows of the log. Unknowns:
///   item mass, COM from the pivot (item frame = sensor axes at rest), inertia about the pivot, K and
///   Λ (isotropic or diagonal) and the item's initial swing and rate. Channel weights from the
///   residuals; standard deviations from (JᵀWJ)⁻¹ at the optimum.
/// - Sweep (`IdentifySpringSweep`): a stepped sine (the sensor translates sinusoidally at a few
///   frequencies in turn, each held for a while). The steps are found from the excitation's zero
///   crossings; on the settled part of every step the complex amplitudes of all twelve pivot channels
///   (specific force X, angular acceleration A, item force F, item torque T, 3-vectors) are fitted,
///   and the linearised 3-D model at frequency ω,
///     Z(ω) = −ω²·I₀ + K + iω·Λ + m·[s̄×][c₀×],  Θ = −Z⁻¹·(I₀·A + m·c₀×X),
///     F = m·(X + (A − ω²·Θ)×c₀),  T = −(K + iω·Λ)·Θ,
///   is fitted to every force and torque channel of every step at once (Levenberg-Marquardt, each
///   residual divided by its amplitude's standard deviation). Unknowns: c₀ (3), I₀ (6), K and Λ
///   (isotropic or diagonal); m from the mean force, s̄ the mean pivot specific force. ω0 and Q are
///   those of the swing about the swing axis n = e_h × u: ω0² = n·(K + m·[s̄×][c₀×])·n / n·I₀·n,
///   Q = ω0·n·I₀·n / n·Λ·n. Parameters the steps do not determine are reported, not invented.
///
/// Data that cannot determine a quantity give a SpringIdentificationError naming it, never a
/// number: no excitation, no swing above the noise, excitation too far from the resonance (a
/// relative standard deviation above `max_relative_std`), a log not in steady state, a fit that
/// does not converge to a physical item.

#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "heft/core/enum_word.hpp"
#include "heft/core/types.hpp"
#include "heft/io/column_map.hpp"
#include "heft/model/rigid_payload.hpp"
#include "heft/model/sensor_motion.hpp"
#include "heft/sim/compliant_payload.hpp"

namespace heft {

/// One sample of a compliant log: the sensor wrench (heft's sign) and the sensor's motion.
struct SpringSample {
  double t = 0.0;
  Vec6 wrench = Vec6::Zero();
  SensorMotion motion;
};

/// The data cannot determine what was asked (the message says what and why).
class SpringIdentificationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SpringOptions {
  RigidPayload tool;              ///< the tool's own parameters (rigid on the sensor)
  Vec3 pivot_S = Vec3::Zero();    ///< pivot A from So, in S (m)
  /// Sine: seconds at the start of the log left out so the transient can decay; < 0: a third of the log.
  /// Sweep: the same at the start of every step; < 0: half of each step.
  double settle_s = -1.0;
  double max_frequency_hz = 50.0; ///< highest frequency searched for the excitation / resonance
  double max_relative_std = 0.2;  ///< a result whose relative standard deviation exceeds this is refused
  bool diagonal = false;          ///< time domain: K and Λ diagonal (else isotropic)
  int max_iterations = 60;        ///< time domain: Levenberg-Marquardt iterations on the whole log
  /// Time domain: the pivot is unknown too (pivot_S is then one first guess, the tool's COM another);
  /// identified with the rest when the motion determines it, else a SpringIdentificationError.
  bool estimate_pivot = false;
};

/// The identification methods (file comment).
enum class SpringMethod { kSine, kSweep, kTime };

/// "sine", "sweep" or "time": the method's name on the command line and in the result JSON.
constexpr const char* ToString(SpringMethod method) noexcept {
  return EnumWord(method, std::array{"sine", "sweep", "time"});
}

/// SpringMethod from its name. @throws std::invalid_argument for another name.
SpringMethod ParseSpringMethod(const std::string& name);

/// The identified item and spring.
struct SpringEstimate {
  SpringMethod method = SpringMethod::kSine;
  bool isotropic = true;              ///< K = k·1, Λ = λ·1
  Mat3 stiffness = Mat3::Zero();      ///< N·m/rad
  Mat3 damping = Mat3::Zero();        ///< N·m·s/rad
  double natural_frequency_hz = 0.0;  ///< ω0/2π of the (lowest) swing mode
  double quality_factor = 0.0;
  double mass = 0.0;                  ///< item, kg
  Vec3 com = Vec3::Zero();            ///< item COM from the pivot, sensor axes at rest (m)
  Mat3 inertia_pivot = Mat3::Zero();  ///< about the pivot (kg·m²); only when inertia_complete
  bool inertia_complete = false;      ///< the whole tensor was determined (time domain)
  Vec3 swing_axis = Vec3::Zero();     ///< sine: the swing axis n (unit, S)
  double inertia_swing_axis = 0.0;    ///< n·I·n (kg·m²), about the pivot
  // Standard deviations (same units; NaN where not available).
  Vec3 std_stiffness = Vec3::Zero();  ///< diagonal (isotropic: all three the scalar's)
  Vec3 std_damping = Vec3::Zero();
  double std_natural_frequency_hz = 0.0;
  double std_quality_factor = 0.0;
  double std_mass = 0.0;
  Vec3 std_com = Vec3::Zero();
  Vec6 std_inertia_pivot = Vec6::Zero();  ///< ixx, ixy, ixz, iyy, iyz, izz
  double std_inertia_swing_axis = 0.0;
  // Diagnostics.
  double excitation_frequency_hz = 0.0;  ///< sine: the fitted excitation frequency
  double swing_amplitude = 0.0;          ///< sine: |Θ| (rad); time: max |θ| over the fit (rad)
  std::size_t samples_used = 0;
  Vec6 residual_rms = Vec6::Zero();      ///< per wrench channel (N, N·m)
  /// Time domain: the wrench noise per channel the log itself shows (from its second differences).
  Vec6 noise_rms = Vec6::Constant(std::numeric_limits<double>::quiet_NaN());
  /// Time domain: how much the block sandwich widened the standard deviations of mass, stiffness
  /// and damping beyond χ²·(JᵀJ)⁻¹ (the largest of the three; 1 when the residuals are white).
  double std_inflation = 1.0;
  int iterations = 0;                    ///< time domain: Levenberg-Marquardt iterations in all
  CompliantItemState initial_state;      ///< time domain: the item's fitted state at the first sample
  Vec3 pivot = Vec3::Zero();             ///< the pivot used (given, or estimated), from So in S (m)
  bool pivot_estimated = false;          ///< the pivot was identified (SpringOptions::estimate_pivot)
  Vec3 std_pivot = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());  ///< when estimated (m)
  std::string note;                      ///< what was not determined, if anything (empty otherwise)
  /// Sweep: the fitted excitation frequency of every step used (Hz), and how many steps were found
  /// but left out (too short after settling, or not in steady state).
  std::vector<double> sweep_frequencies_hz;
  int sweep_steps_rejected = 0;

  /// The item as a CompliantPayload with `tool` and `pivot_S` (needs inertia_complete).
  /// @throws SpringIdentificationError without a complete inertia; std::invalid_argument if invalid.
  CompliantPayload ToPayload(const RigidPayload& tool, const Vec3& pivot_S) const;
};

/// The single-frequency method (file comment). Needs ≥ 20 excitation periods after settling.
/// @throws SpringIdentificationError as described in the file comment; std::invalid_argument for
/// fewer than 100 samples or non-increasing times.
SpringEstimate IdentifySpringSine(const std::vector<SpringSample>& samples, const SpringOptions& options);

/// The time-domain method (file comment). @throws as IdentifySpringSine.
SpringEstimate IdentifySpringTime(const std::vector<SpringSample>& samples, const SpringOptions& options);

/// The stepped-sine frequency-response method (file comment). Each step needs ≥ 10 periods of a
/// constant frequency (steps at least 2 % apart); `settle_s` (< 0: half of each step) is left out at
/// the start of every step; at least 3 steps in steady state are needed. @throws as IdentifySpringSine.
SpringEstimate IdentifySpringSweep(const std::vector<SpringSample>& samples, const SpringOptions& options);

/// IdentifySpringSine, IdentifySpringSweep or IdentifySpringTime, as `method` says.
SpringEstimate IdentifySpring(SpringMethod method, const std::vector<SpringSample>& samples,
                              const SpringOptions& options);

/// Reads a sensor-frame log (heft/io/csv_log.hpp) into samples; `wrench_sign` −1 flips the wrench.
/// Without `dw*` columns the angular acceleration is the central difference of the gyro.
/// @throws LogFormatError as LogReader (a joint-space log is refused with a message saying so).
std::vector<SpringSample> ReadSpringLog(const std::string& path, double wrench_sign = 1.0, bool strict = false,
                                        const ColumnMap& columns = {});

/// The result JSON: `method`, `pivot`, `stiffness` and `damping` (scalar or 3×3), `natural_frequency_hz`,
/// `quality_factor`, `item` {`mass`, `com`, `inertia_pivot` ([ixx, ixy, ixz, iyy, iyz, izz], or null
/// when not determined), `inertia_swing_axis`, `swing_axis`}, `std` {the same keys}, diagnostics.
/// With a complete inertia LoadCompliantPayloadJson reads it back.
std::string SpringEstimateJson(const SpringEstimate& estimate, const Vec3& pivot_S);

}  // namespace heft
