#pragma once
/// @file
/// `heft export`: a payload (heft's result JSON or a payload JSON) written in the order and frame
/// that another tool or robot controller documents (docs/export.md):
///
/// | target    | form                                                                   | inertia about |
/// | --------- | ---------------------------------------------------------------------- | ------------- |
/// | urdf      | `<link>` with `<inertial><origin xyz/><mass/><inertia ixx … izz/>`, fixed `<joint>` | COM |
/// | mujoco    | `<body>` with `<inertial pos mass quat diaginertia/>` (principal axes)  | COM           |
/// | pinocchio | `[m, mcx, mcy, mcz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]` (toDynamicParameters) | frame origin  |
/// | ur        | `set_target_payload(m, [cx, cy, cz], [Ixx, Iyy, Izz, Ixy, Ixz, Iyz])`   | COM           |
/// | franka    | libfranka `Robot::setLoad` arguments and the Desk end-effector fields   | COM           |
/// | yaml      | mass, com, inertia_com, inertia_origin, the frame, std when known        | both          |
///
/// Frames. heft estimates the payload in the sensor frame S (COM from So, inertia about the COM in
/// S axes). A target usually wants it in its own frame T (the flange, tool or link frame). X_TS, the
/// pose of S in T (identity by default), moves it there: c_T = X_TS·c_S, I_T = R_TS·I_S·R_TSᵀ
/// (ExportPayload::Transformed). Every product of inertia heft writes is the tensor's off-diagonal
/// element (Ixy = −∫x·y dm), as in heft's own convention.

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "heft/core/types.hpp"
#include "heft/estimation/parameter_uncertainty.hpp"
#include "heft/inertia/inertial_parameters.hpp"

namespace heft {

/// The export targets, in the order `heft export --to` lists them.
enum class ExportTarget { kUrdf, kMujoco, kPinocchio, kUr, kFranka, kYaml };

/// "urdf", "mujoco", "pinocchio", "ur", "franka", "yaml".
std::string ToString(ExportTarget target);
/// The target named `name` (exact, lower case). @throws std::invalid_argument listing the names.
ExportTarget ParseExportTarget(const std::string& name);

/// A payload ready to export: mass, COM and inertia about the COM in one frame, with what is known
/// of its uncertainty.
struct ExportPayload {
  double mass = 0.0;                 ///< kg
  Vec3 com = Vec3::Zero();           ///< COM from the frame's origin, in the frame (m)
  Mat3 inertia_com = Mat3::Zero();   ///< about the COM, frame axes (kg·m²)
  /// Covariance of φ (10×10, seed order, about the frame's origin), when the input had one.
  std::optional<ParamMatrix<kNumInertialParams>> covariance;
  /// Standard deviations of mass, COM and inertia about the COM in this frame, when known: from the
  /// covariance, or as read from the input while the frame is still the input's.
  std::optional<PayloadUncertainty> std;
  /// The frame's name in the output, e.g. "sensor frame S" or "target frame T (X_TS = ...)".
  std::string frame = "sensor frame S";
  Pose X_TS = Pose::Identity();      ///< the pose of S in this frame (identity: this frame is S)
  /// The quantities the input marks as not determined by its log (a result JSON's `determined`
  /// with false: "mass", "com", "inertia"), in that order; exporting them deserves a warning.
  std::vector<std::string> undetermined;

  /// The parameters φ of this payload about the frame's origin.
  InertialParameters Parameters() const;
  /// The same payload expressed in frame T, given X_TS, the pose of this payload's frame in T:
  /// COM X_TS·c, inertia about the COM R·I·Rᵀ; the covariance becomes A·Σ·Aᵀ with A the (linear) map
  /// φ_S → φ_T, and std is recomputed from it (without a covariance, std is dropped unless X_TS is
  /// the identity, since element-wise standard deviations cannot be rotated).
  ExportPayload Transformed(const Pose& X_TS) const;
};

/// Reads a result JSON (`heft estimate -o`) or a payload JSON: `mass`, `com`, `inertia_com` are
/// required (checked by LoadPayloadJson: "FILE: field 'com': …"); `std` (mass, com, inertia_com) and
/// `covariance` with `covariance_order` are used when present and not null; `determined` (an object
/// of booleans) fills ExportPayload::undetermined.
/// @throws std::runtime_error naming the file and the field.
ExportPayload LoadExportPayload(const std::string& path);

/// Parses "x,y,z,roll,pitch,yaw" (m, rad; rotation Rz(yaw)·Ry(pitch)·Rx(roll), as URDF's rpy) into
/// a pose. @throws std::invalid_argument naming the bad item.
Pose ParseFramePose(const std::string& text);

/// Pinocchio's dynamic parameters (pinocchio::Inertia::toDynamicParameters, pinocchio
/// include/pinocchio/spatial/inertia.hpp): [m, m·cx, m·cy, m·cz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz] with
/// the inertia about the frame's origin (Symmetric3's storage order xx, xy, yy, xz, yz, zz).
Vector10d PinocchioDynamicParameters(const ExportPayload& p);

/// URScript's set_target_payload(m, cog, inertia) (Universal Robots, URScript manual,
/// set_target_payload, universal-robots.com manuals SW 10.6): cog [CoGx, CoGy, CoGz] from the tool flange (m); inertia [Ixx, Iyy, Izz, Ixy, Ixz,
/// Iyz] (kg·m²) with origin at the CoG and axes aligned with the tool flange axes.
struct UrTargetPayload {
  double mass = 0.0;
  Vec3 cog = Vec3::Zero();
  std::array<double, 6> inertia{};  ///< Ixx, Iyy, Izz, Ixy, Ixz, Iyz
};
/// @throws std::domain_error when the mass is not positive or an inertia element exceeds UR's
/// documented limit of ±133 kg·m².
UrTargetPayload ToUrTargetPayload(const ExportPayload& p);

/// libfranka's franka::Robot::setLoad(load_mass, F_x_Cload, load_inertia) (libfranka
/// include/franka/robot.h): F_x_Cload the COM in the flange frame F (m); load_inertia the 3×3
/// inertia about the COM, column-major (kg·m²). The Franka Desk end-effector configuration
/// (endeffector-config.json) takes the same numbers as `mass`, `centerOfMass`, `inertia`.
struct FrankaLoad {
  double load_mass = 0.0;
  std::array<double, 3> F_x_Cload{};
  std::array<double, 9> load_inertia{};  ///< column-major
};
/// @throws std::domain_error when the mass is not positive.
FrankaLoad ToFrankaLoad(const ExportPayload& p);

/// The export text of `p` for `target` (numbers %.17g):
/// urdf a link with its fixed joint from `tool0`, mujoco a body (heft/io/model_export.hpp, with the
/// default ModelPlacement), pinocchio a JSON object {"dynamic_parameters", "order", "frame"},
/// ur a URScript line, franka a JSON object {"setLoad": {...}, "desk": {...}, "frame"}, yaml YAML.
/// @throws std::domain_error when the mass is not positive, or (ur) beyond UR's limits.
std::string ExportText(const ExportPayload& p, ExportTarget target);

/// The `<inertial>` element alone (URDF: origin xyz = COM, mass, inertia about the COM).
std::string ExportUrdf(const ExportPayload& p);
/// The `<inertial pos mass fullinertia>` element alone (MJCF).
std::string ExportMujoco(const ExportPayload& p);
std::string ExportPinocchio(const ExportPayload& p);  ///< ExportText(p, kPinocchio)
std::string ExportUrScript(const ExportPayload& p);   ///< ExportText(p, kUr)
std::string ExportFranka(const ExportPayload& p);     ///< ExportText(p, kFranka)
std::string ExportYaml(const ExportPayload& p);       ///< ExportText(p, kYaml)

}  // namespace heft
