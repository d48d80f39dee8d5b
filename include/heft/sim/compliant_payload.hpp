#pragma once
/// @file
/// The compliant two-body payload of the seed (appendix A.3, re-derived; see ERRATA.md): a tool
/// rigidly on the sensor and an item on a ball joint at a pivot point A, held by a rotational
/// spring-damper. Full nonlinear 3D rotation, the item's orientation as a unit quaternion.
///
/// Frames and state:
/// - S, the sensor frame (So its origin); the tool is rigid in S. The pivot A is fixed in S at
///   `pivot_S`.
/// - I, the item frame: origin at A, and at the rest pose its axes coincide with S's. The item's
///   orientation relative to the tool is R_SI (quaternion `q_SI`); its angular velocity relative to
///   the tool, expressed in I, is `w_SI_I` (this is MuJoCo's ball-joint qpos and qvel).
/// - θ = the rotation vector of R_SI (axis·angle, angle in [0, π]); it has the same coordinates in S
///   and in I, since R_SI·θ = θ. At |θ| = π it jumps to the opposite axis (the shortest rotation, as
///   MuJoCo's ball joint does), so the spring torque flips there: an item whipped beyond half a turn
///   meets a discontinuous (energy-consistent only below π) spring.
///
/// Spring-damper, **everything in the item frame I**: the torque the tool exerts on the item about
/// A, in I, is τ_I = −K·θ − Λ·w_SI_I, with K and Λ constant symmetric positive semidefinite
/// matrices in item axes (at rest these are sensor axes). Isotropic K = k·1, Λ = λ·1 is MuJoCo's ball
/// joint with `stiffness` k and `damping` λ. For isotropic K the torque −k·θ derives from the
/// potential ½·k·|θ|²; for anisotropic K the torque −K·θ is the model as specified (the seed's), which
/// is conservative only to first order in θ (the exact gradient of ½·θᵀKθ is −J_r(θ)⁻ᵀ·K·θ).
///
/// Dynamics (derived afresh, not the seed's small-angle A.12): with s the sensor's specific force,
/// ω, α its angular velocity and acceleration (all in S), p = pivot_S, c = R_SI·com_A, I_A the item's
/// inertia about A in S and Ω = ω + R_SI·w_SI_I the item's angular velocity in the world (in S):
///   s_A = s + α×p + ω×(ω×p)                          (specific force of the pivot)
///   I_A·Ω̇ + Ω×(I_A·Ω) + m·c×s_A = R_SI·τ_I              (Euler about the accelerating pivot)
///   ẇ_SI_I = R_SIᵀ·(Ω̇ − α − ω×(R_SI·w_SI_I))
///   F_j = m·(s_A + Ω̇×c + Ω×(Ω×c))                     (force of the tool on the item at A)
///   F_S = PayloadWrench(tool) + [F_j; p×F_j + R_SI·τ_I] (what the sensor exerts on tool + item)

#include <string>

#include "heft/core/types.hpp"
#include "heft/model/rigid_payload.hpp"
#include "heft/model/sensor_motion.hpp"

namespace heft {

/// A tool rigid on the sensor plus an item on a spring-damped ball joint (see the file comment).
struct CompliantPayload {
  RigidPayload tool;                  ///< rigid on the sensor (may have zero mass)
  Vec3 pivot_S = Vec3::Zero();        ///< pivot A from So, in S (m)
  double mass = 0.0;                  ///< item mass (kg), > 0
  Vec3 com_A = Vec3::Zero();          ///< item COM from the pivot, item frame (m)
  Mat3 inertia_com = Mat3::Zero();    ///< item inertia about its COM, item axes (kg·m²), positive definite
  Mat3 stiffness = Mat3::Zero();      ///< K (N·m/rad), symmetric PSD, item axes
  Mat3 damping = Mat3::Zero();        ///< Λ (N·m·s/rad), symmetric PSD, item axes

  /// @throws std::invalid_argument naming the field ("CompliantPayload: field 'stiffness': …") for a
  /// non-finite value, mass ≤ 0, an inertia that is not symmetric positive definite or breaks the
  /// triangle inequality, a stiffness or damping that is not symmetric positive semidefinite, or a
  /// tool that is not a valid rigid payload (mass < 0, inertia not symmetric PSD).
  void Validate() const;

  /// The item's inertia about the pivot, item axes: I_c + m·(|c|²·1 − c·cᵀ).
  Mat3 InertiaAboutPivot() const noexcept;

  /// Tool and item frozen rigid at the rest pose, as one rigid payload in S (a controller's model).
  RigidPayload RigidAtRest() const noexcept;
};

/// The item's state relative to the tool.
struct CompliantItemState {
  Eigen::Quaterniond q_SI = Eigen::Quaterniond::Identity();  ///< R_SI (MuJoCo ball qpos, w x y z)
  Vec3 w_SI_I = Vec3::Zero();                                ///< rad/s, item frame (MuJoCo ball qvel)
};

/// Rotation vector θ (axis·angle, angle in [0, π]) of a unit quaternion, the shortest rotation
/// (q and −q give the same θ). MuJoCo's mju_quat2Vel convention.
Vec3 RotationVector(const Eigen::Quaterniond& q) noexcept;

/// The quaternion of a rotation vector (inverse of RotationVector for |θ| < π).
Eigen::Quaterniond QuaternionFromRotationVector(const Vec3& theta) noexcept;

/// The spring-damper torque on the item about A, item frame: −K·θ − Λ·w_SI_I.
Vec3 SpringTorque(const CompliantPayload& payload, const CompliantItemState& state) noexcept;

/// Everything the item's dynamics give at one instant.
struct CompliantDynamics {
  Vec3 dw_SI_I = Vec3::Zero();       ///< d/dt of w_SI_I (MuJoCo ball qacc), rad/s²
  Vec3 alpha_WI_S = Vec3::Zero();    ///< the item's angular acceleration in the world, in S
  Vec3 spring_torque_I = Vec3::Zero();///< −K·θ − Λ·w on the item about A, item frame
  Vec6 F_S = Vec6::Zero();           ///< wrench the sensor exerts on tool + item, at So, in S
};

/// The item's acceleration and the sensor wrench for a state and the sensor's motion. The state's
/// quaternion need not be normalised (it is normalised here). Allocation-free.
CompliantDynamics EvaluateCompliant(const CompliantPayload& payload, const CompliantItemState& state,
                                    const SensorMotion& motion) noexcept;

/// F_S is affine in the sensor's acceleration x = [s; α] for a fixed state and ω:
///   F_S = Λ_art·x + F_S(s = 0, α = 0).
/// Λ_art (6×6, symmetric PSD) is the articulated-body inertia (Featherstone) of tool + ball-jointed
/// item seen from So, in S. It does not depend on ω or on the spring.
Mat6 CompliantArticulatedInertia(const CompliantPayload& payload, const CompliantItemState& state) noexcept;

/// d/dt of the quaternion q_SI for angular velocity w_SI_I (item frame): ½·q⊗(0, w), as 4 coefficients
/// in Eigen's (x, y, z, w) order.
Eigen::Vector4d QuaternionRate(const Eigen::Quaterniond& q_SI, const Vec3& w_SI_I) noexcept;

/// One RK4 step of length h of the item under prescribed sensor motion: `motion_start` at t,
/// `motion_mid` at t + h/2 and `motion_end` at t + h. The quaternion is renormalised at the end.
CompliantItemState StepCompliantItemRk4(const CompliantPayload& payload, const CompliantItemState& state,
                                        const SensorMotion& motion_start, const SensorMotion& motion_mid,
                                        const SensorMotion& motion_end, double h) noexcept;
/// The same step with the first stage's angular acceleration `dw_start` given
/// (EvaluateCompliant(payload, state, motion_start).dw_SI_I, which a caller that has just evaluated
/// the dynamics at the step's start already holds): four evaluations instead of five, the same result.
CompliantItemState StepCompliantItemRk4From(const CompliantPayload& payload, const CompliantItemState& state,
                                            const Vec3& dw_start, const SensorMotion& motion_mid,
                                            const SensorMotion& motion_end, double h) noexcept;

/// Reads an item file for `heft simulate --compliant ITEM.json` (the keys `heft spring` writes):
///   { "pivot": [x, y, z],                       m, from So in S
///     "stiffness": k or [[..],[..],[..]],       N·m/rad (scalar: isotropic)
///     "damping": λ or [[..],[..],[..]],         N·m·s/rad
///     "item": { "mass": m,                      kg
///               "com": [x, y, z],               m, from the pivot
///               "inertia_pivot": [ixx, ixy, ixz, iyy, iyz, izz] } }   kg·m², about the pivot
/// Other keys are ignored. The inertia about the COM follows by the parallel-axis theorem; the
/// result is validated. `tool` is the rigid part. @throws std::runtime_error "FILE: field
/// 'item.mass': …" for a missing, mistyped or invalid field, and for unreadable or invalid JSON.
CompliantPayload LoadCompliantPayloadJson(const std::string& path, const RigidPayload& tool);

}  // namespace heft
