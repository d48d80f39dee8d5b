#pragma once
/// @file
/// The payload as a part of a robot model (docs/export.md, "Into a model"): a URDF link on a fixed
/// joint, a MuJoCo body, and either one attached to a whole model file.
///
/// Frames. The payload (an ExportPayload, already in the frame it is to be written in: the sensor
/// frame S, or the target frame T after ExportPayload::Transformed) is written as a link / body
/// whose frame is that frame, on a fixed joint with an identity origin from the parent link / body:
/// so with `--frame-pose` (the pose of S in the parent's frame T) the inertial is in T, and without
/// it the parent's frame is S.
///
/// URDF (wiki.ros.org/urdf/XML): `<link name>` with `<inertial>` (origin = COM, rpy 0, inertia about
/// the COM in link axes) and `<joint name="NAME_joint" type="fixed">` with `<parent link>`,
/// `<child link>`, `<origin xyz="0 0 0" rpy="0 0 0"/>`.
/// MJCF (MuJoCo XML reference, body/inertial): `<body name>` holding `<inertial pos mass quat
/// diaginertia>`: the principal moments and the principal axes' orientation (w x y z) computed by
/// heft, so MuJoCo's compiler takes them as they are (with `fullinertia` it diagonalises the tensor
/// itself to ~1e-6 relative, measured in tests/io/export_test.cpp).

#include <string>

#include "heft/io/export.hpp"

namespace heft {

/// Where the payload goes in a model.
struct ModelPlacement {
  std::string name = "payload";  ///< the link's / body's name (the URDF joint is NAME_joint)
  /// URDF: the parent link of the fixed joint (REP 199's flange link `tool0` by default). MJCF
  /// attach: the parent body, or "world" for the worldbody.
  std::string parent = "tool0";
};

/// A URDF fragment: the payload's link and its fixed joint from `where.parent`.
/// @throws std::domain_error when the mass is not positive; std::invalid_argument for a name that
/// is not a valid XML attribute value.
std::string ExportUrdfLink(const ExportPayload& p, const ModelPlacement& where = {});

/// An MJCF fragment: `<body name>` with the payload's `<inertial>` (quat + diaginertia). Principal
/// moments within 1e-12 (relative) of breaking A + B >= C (a body on the physical set's boundary)
/// are written with C = A + B, which MuJoCo's compiler accepts.
/// @throws as ExportUrdfLink; std::domain_error for a moment that is not positive or moments that
/// break the triangle inequality by more.
std::string ExportMujocoBody(const ExportPayload& p, const ModelPlacement& where = {});

/// `urdf` (the text of a whole URDF, named `source` in messages) with the payload's link and fixed
/// joint added below `where.parent`, before `</robot>`. The input and the output are parsed by
/// urdfdom. @throws std::invalid_argument when urdfdom refuses the input, the parent link is not in
/// it, or the link or joint name is already taken (each message names `source`).
std::string AttachToUrdf(const std::string& urdf, const std::string& source, const ExportPayload& p,
                         const ModelPlacement& where);

/// `mjcf` (a whole MuJoCo model, named `source`) with the payload's body added as the first child
/// of the body named `where.parent` (or of `<worldbody>` for "world"). Bodies are found by their
/// `name` attribute outside comments; a model whose parent body is in an `<include>`d file is
/// refused (the parent is not found), as is a body name already taken. @throws std::invalid_argument.
std::string AttachToMujoco(const std::string& mjcf, const std::string& source, const ExportPayload& p,
                           const ModelPlacement& where);

}  // namespace heft
