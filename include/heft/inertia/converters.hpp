#pragma once
/// @file
/// Named converters between heft's parameter order (seed A.10) and other tools' conventions.
/// Each one is round-trip tested (tests/inertia/converters_test.cpp).

#include <string>

#include "heft/inertia/inertial_parameters.hpp"

namespace heft {

/// Pinocchio's dynamic-parameter order (pinocchio::Inertia::toDynamicParameters):
/// [m, mcx, mcy, mcz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz], inertia about the frame origin.
Vector10d ToPinocchio(const InertialParameters& p) noexcept;
InertialParameters FromPinocchio(const Vector10d& v) noexcept;

/// A URDF <inertial> element: origin at the COM with rpy, mass, and the inertia about the COM in
/// the rotated frame (ixx, ixy, ixz, iyy, iyz, izz).
struct UrdfInertial {
  Vec3 xyz = Vec3::Zero();  ///< COM in the link frame (m)
  Vec3 rpy = Vec3::Zero();  ///< orientation of the inertia frame in the link frame (rad)
  double mass = 0.0;        ///< kg
  double ixx = 0, ixy = 0, ixz = 0, iyy = 0, iyz = 0, izz = 0;  ///< kg·m², about the COM, inertia frame
};
/// The URDF inertial of `p` (rpy zero: the inertia frame is aligned with the reference frame).
/// @throws std::domain_error if the mass is not positive.
UrdfInertial ToUrdf(const InertialParameters& p);
/// The URDF inertial of a body of `mass` (kg) with its COM at `com` and the inertia `inertia_com`
/// about the COM (rpy zero), the numbers as given (none rounded on the way through φ).
UrdfInertial ToUrdf(double mass, const Vec3& com, const Mat3& inertia_com) noexcept;
/// Accepts any rpy.
InertialParameters FromUrdf(const UrdfInertial& u);
/// The element as XML text, `<inertial>…</inertial>`, numbers with 17 significant digits.
std::string ToUrdfXml(const UrdfInertial& u);
/// The same text with `indent` before each of its lines (the element inside a <link>).
std::string ToUrdfXml(const UrdfInertial& u, const std::string& indent);
/// Parses an `<inertial>` element as written by ToUrdfXml or found in a URDF file.
/// @throws std::invalid_argument naming the missing or malformed attribute.
UrdfInertial ParseUrdfInertialXml(const std::string& xml);

/// A MuJoCo <inertial> element with `fullinertia` (MuJoCo's order: Ixx, Iyy, Izz, Ixy, Ixz, Iyz,
/// about the COM, body axes).
struct MujocoInertial {
  Vec3 pos = Vec3::Zero();
  double mass = 0.0;
  Eigen::Matrix<double, 6, 1> fullinertia = Eigen::Matrix<double, 6, 1>::Zero();
};
/// @throws std::domain_error if the mass is not positive.
MujocoInertial ToMujoco(const InertialParameters& p);
InertialParameters FromMujoco(const MujocoInertial& m);
/// The element as MJCF text: `<inertial pos="…" mass="…" fullinertia="…"/>`.
std::string ToMujocoXml(const MujocoInertial& m);

}  // namespace heft
