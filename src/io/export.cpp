#include "heft/io/number_list.hpp"
#include "heft/io/export.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include "heft/core/number_text.hpp"
#include "heft/inertia/converters.hpp"
#include "heft/io/model_export.hpp"
#include "heft/io/payload_json.hpp"
#include "heft/spatial/so3.hpp"
#include "json_fields.hpp"

namespace heft {

namespace {

using Json = nlohmann::ordered_json;
using detail::FailField;
using detail::JsonNumber;
using detail::JsonVector3;

constexpr const char* kTargetNames[] = {"urdf", "mujoco", "pinocchio", "ur", "franka", "yaml"};

/// YAML 1.1 readers (PyYAML) take "1e-05" for a string; "1.0e-05" is a float in 1.1 and 1.2.
std::string YamlNum(double v) {
  std::string s = RoundTripText(v);
  const std::size_t e = s.find_first_of("eE");
  if (e != std::string::npos && s.find('.') == std::string::npos) s.insert(e, ".0");
  return s;
}

/// The shortest fixed-point text that reads back to the same double (no exponent: the URScript
/// manual's examples write plain decimals, and heft does not rely on URScript accepting exponents).
std::string FixedNum(double v) {
  char buf[400];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed);
  if (r.ec != std::errc()) return RoundTripText(v);
  return std::string(buf, r.ptr);
}

void RequirePositiveMass(const ExportPayload& p, const char* what) {
  if (!(p.mass > 0.0) || !std::isfinite(p.mass)) {
    throw std::domain_error(std::string(what) + ": the mass is not positive (" + RoundTripText(p.mass) + " kg)");
  }
}

bool IsIdentity(const Pose& X) { return X.matrix() == Mat4::Identity(); }

std::string PoseText(const Pose& X) {
  const Vec3 p = X.translation();
  const Vec3 rpy = RpyFromRotation(X.linear());
  return "xyz [" + RoundTripText(p.x()) + ", " + RoundTripText(p.y()) + ", " + RoundTripText(p.z()) + "], rpy [" +
         RoundTripText(rpy.x()) + ", " + RoundTripText(rpy.y()) + ", " + RoundTripText(rpy.z()) + "]";
}

std::string YamlVec(const Vec3& v) {
  std::string out(1, '[');
  for (int i = 0; i < 3; ++i) {
    if (i) out += ", ";
    out += YamlNum(v[i]);
  }
  out += ']';
  return out;
}

std::string YamlMat(const Mat3& m, const std::string& indent) {
  std::string out;
  for (int r = 0; r < 3; ++r) out += "\n" + indent + "- " + YamlVec(m.row(r).transpose());
  return out;
}

/// "a \"b\"" as a YAML double-quoted scalar.
std::string YamlString(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

}  // namespace

std::string ToString(ExportTarget target) { return kTargetNames[static_cast<int>(target)]; }

ExportTarget ParseExportTarget(const std::string& name) {
  for (int i = 0; i < 6; ++i) {
    if (name == kTargetNames[i]) return static_cast<ExportTarget>(i);
  }
  throw std::invalid_argument("export target '" + name + "' unknown (expected urdf, mujoco, pinocchio, ur, franka or yaml)");
}

InertialParameters ExportPayload::Parameters() const { return InertialParameters::FromMassComInertia(mass, com, inertia_com); }

ExportPayload ExportPayload::Transformed(const Pose& X) const {
  if (IsIdentity(X)) return *this;
  ExportPayload out;
  const Mat3 R = X.linear();
  out.mass = mass;
  out.com = X * com;
  out.inertia_com = R * inertia_com * R.transpose();
  out.inertia_com = 0.5 * (out.inertia_com + out.inertia_com.transpose()).eval();
  out.X_TS = X * X_TS;
  out.undetermined = undetermined;
  out.frame = "target frame T (pose of the sensor frame S in T: " + PoseText(out.X_TS) + ")";
  if (covariance) {
    // φ_T = A·φ_S: InertialParameters::Transformed is linear in φ (J_T = T·J_S·Tᵀ), so its columns
    // are the images of the unit vectors.
    ParamMatrix<kNumInertialParams> A;
    for (int i = 0; i < kNumInertialParams; ++i) {
      A.col(i) = InertialParameters(Vector10d::Unit(i)).Transformed(X).vector();
    }
    out.covariance = ParamMatrix<kNumInertialParams>(A * (*covariance) * A.transpose());
    const PayloadUncertainty u =
        PropagateUncertainty(out.Parameters().vector(), *out.covariance,
                             std ? std->source + " (propagated to the target frame)" : "propagated to the target frame");
    if (u.available) out.std = u;
  }
  return out;
}

ExportPayload LoadExportPayload(const std::string& path) {
  // The required fields and their consistency, with the file and the field in every message.
  const RigidPayload rigid = LoadPayloadJson(path);
  ExportPayload p;
  p.mass = rigid.mass;
  p.com = rigid.p_SoCm_S;
  p.inertia_com = rigid.I_Cm_S;
  std::ifstream in(path);
  const nlohmann::json j = nlohmann::json::parse(in);  // LoadPayloadJson has parsed it already
  if (j.contains("covariance") && !j["covariance"].is_null()) {
    const nlohmann::json& c = j["covariance"];
    if (!c.is_array() || c.size() < static_cast<std::size_t>(kNumInertialParams)) {
      FailField(path, "covariance", "expected a square array of at least 10 rows");
    }
    if (j.contains("covariance_order")) {
      const nlohmann::json& order = j["covariance_order"];
      const auto& names = InertialParameterNames();
      for (int i = 0; i < kNumInertialParams; ++i) {
        if (!order.is_array() || order.size() <= static_cast<std::size_t>(i) || !order[i].is_string() ||
            order[i].get<std::string>() != names[static_cast<std::size_t>(i)]) {
          FailField(path, "covariance_order", "the first ten entries must be m, mcx, mcy, mcz, Ixx, Ixy, Ixz, Iyy, Iyz, Izz");
        }
      }
    }
    const Eigen::Index n = static_cast<Eigen::Index>(c.size());
    Eigen::MatrixXd C(n, n);
    for (Eigen::Index r = 0; r < n; ++r) {
      const std::string row = "covariance[" + std::to_string(r) + "]";
      const nlohmann::json& cr = c[static_cast<std::size_t>(r)];
      if (!cr.is_array() || cr.size() != c.size()) FailField(path, row, "expected " + std::to_string(c.size()) + " numbers");
      for (Eigen::Index k = 0; k < n; ++k) {
        C(r, k) = JsonNumber(cr[static_cast<std::size_t>(k)], path, row + "[" + std::to_string(k) + "]");
      }
    }
    ValidateParameterCovariance(C, path, "covariance");  // the whole matrix, as heft compensate checks it
    p.covariance = ParamMatrix<kNumInertialParams>(C.topLeftCorner<kNumInertialParams, kNumInertialParams>());
  }
  if (j.contains("std") && !j["std"].is_null()) {
    const nlohmann::json& s = j["std"];
    if (!s.is_object()) FailField(path, "std", "expected an object with mass, com, inertia_com");
    PayloadUncertainty u;
    u.mass = JsonNumber(detail::JsonMember(s, "mass", path, "std.mass"), path, "std.mass");
    u.com = JsonVector3(detail::JsonMember(s, "com", path, "std.com"), path, "std.com");
    const nlohmann::json& I = detail::JsonMember(s, "inertia_com", path, "std.inertia_com");
    if (!I.is_array() || I.size() != 3) FailField(path, "std.inertia_com", "expected a 3x3 nested array");
    for (int r = 0; r < 3; ++r) u.inertia_com.row(r) = JsonVector3(I[r], path, "std.inertia_com[" + std::to_string(r) + "]").transpose();
    // A standard deviation is never negative.
    if (u.mass < 0.0) FailField(path, "std.mass", "negative");
    for (int i = 0; i < 3; ++i) {
      if (u.com[i] < 0.0) FailField(path, "std.com[" + std::to_string(i) + "]", "negative");
      for (int k = 0; k < 3; ++k) {
        if (u.inertia_com(i, k) < 0.0) {
          FailField(path, "std.inertia_com[" + std::to_string(i) + "][" + std::to_string(k) + "]", "negative");
        }
      }
    }
    if (s.contains("source") && s["source"].is_string()) u.source = s["source"].get<std::string>();
    u.available = true;
    p.std = u;
  } else if (p.covariance) {
    const PayloadUncertainty u = PropagateUncertainty(p.Parameters().vector(), *p.covariance, "from the covariance");
    if (u.available) p.std = u;
  }
  if (j.contains("determined") && j["determined"].is_object()) {
    for (const char* q : {"mass", "com", "inertia"}) {
      const nlohmann::json& d = j["determined"];
      if (d.contains(q) && d[q].is_boolean() && !d[q].get<bool>()) p.undetermined.emplace_back(q);
    }
  }
  return p;
}

Pose ParseFramePose(const std::string& text) {
  const std::vector<double> v = ParseNumberList(text, "--frame-pose", "x,y,z,roll,pitch,yaw in m and rad");
  if (v.size() != 6) {
    throw std::invalid_argument("--frame-pose: expected 6 numbers x,y,z,roll,pitch,yaw (m, rad), got " +
                                std::to_string(v.size()) + " in '" + text + "'");
  }
  Pose X = Pose::Identity();
  X.linear() = RotationFromRpy(Vec3(v[3], v[4], v[5]));
  X.translation() = Vec3(v[0], v[1], v[2]);
  return X;
}

Vector10d PinocchioDynamicParameters(const ExportPayload& p) { return ToPinocchio(p.Parameters()); }

UrTargetPayload ToUrTargetPayload(const ExportPayload& p) {
  RequirePositiveMass(p, "ur export");
  UrTargetPayload u;
  u.mass = p.mass;
  u.cog = p.com;
  const Mat3& I = p.inertia_com;
  // URScript manual, set_target_payload: [Ixx, Iyy, Izz, Ixy, Ixz, Iyz], origin at the CoG, tool
  // flange axes; elements of the inertia matrix (heft's sign: the tensor's off-diagonal element).
  u.inertia = {I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2)};
  for (double e : u.inertia) {
    // The manual: "The maximum value allowed for each of the components of the inertia matrix is
    // +/- 133 kg*m^2. An exception is thrown if limits are exceeded."
    if (!(std::abs(e) <= 133.0)) {
      throw std::domain_error("ur export: an inertia element (" + RoundTripText(e) +
                              " kg*m^2) exceeds UR's limit of 133 kg*m^2");
    }
  }
  return u;
}

FrankaLoad ToFrankaLoad(const ExportPayload& p) {
  RequirePositiveMass(p, "franka export");
  FrankaLoad f;
  f.load_mass = p.mass;
  f.F_x_Cload = {p.com.x(), p.com.y(), p.com.z()};
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 3; ++r) f.load_inertia[static_cast<std::size_t>(3 * c + r)] = p.inertia_com(r, c);  // column-major
  }
  return f;
}

std::string ExportUrdf(const ExportPayload& p) {
  RequirePositiveMass(p, "urdf export");
  // URDF <inertial> (wiki.ros.org/urdf/XML/link): origin = the COM in the link frame (rpy: the
  // inertia frame's orientation, heft writes 0), mass, and ixx ixy ixz iyy iyz izz, the upper
  // triangle of the inertia about the COM in the inertia frame.
  // The payload's own numbers, not through φ, so nothing is rounded on the way.
  return "<!-- heft export: " + p.frame + " -->\n" + ToUrdfXml(ToUrdf(p.mass, p.com, p.inertia_com));
}

std::string ExportMujoco(const ExportPayload& p) {
  RequirePositiveMass(p, "mujoco export");
  // MJCF <inertial> (MuJoCo XML reference, body/inertial): pos = the COM in the body frame,
  // fullinertia = M(1,1) M(2,2) M(3,3) M(1,2) M(1,3) M(2,3) about the COM, body axes.
  MujocoInertial m;
  m.pos = p.com;
  m.mass = p.mass;
  const Mat3& I = p.inertia_com;
  m.fullinertia << I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2);
  return "<!-- heft export: " + p.frame + " -->\n" + ToMujocoXml(m) + "\n";
}

std::string ExportPinocchio(const ExportPayload& p) {
  RequirePositiveMass(p, "pinocchio export");
  const Vector10d v = PinocchioDynamicParameters(p);
  Json j;
  j["dynamic_parameters"] = Json::array();
  for (int i = 0; i < kNumInertialParams; ++i) j["dynamic_parameters"].push_back(v[i]);
  j["order"] = {"m", "mc_x", "mc_y", "mc_z", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz"};
  j["inertia_about"] = "frame origin";
  j["usage"] = "pinocchio::Inertia::FromDynamicParameters(v)";
  j["frame"] = p.frame;
  return j.dump(2) + "\n";
}

std::string ExportUrScript(const ExportPayload& p) {
  const UrTargetPayload u = ToUrTargetPayload(p);
  std::string line = "set_target_payload(" + FixedNum(u.mass) + ", [" + FixedNum(u.cog.x()) + ", " + FixedNum(u.cog.y()) +
                     ", " + FixedNum(u.cog.z()) + "], [";
  for (std::size_t i = 0; i < u.inertia.size(); ++i) line += (i ? ", " : "") + FixedNum(u.inertia[i]);
  return "# heft export: " + p.frame + "; cog from the tool flange, inertia [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] about the CoG\n" +
         line + "])\n";
}

std::string ExportFranka(const ExportPayload& p) {
  const FrankaLoad f = ToFrankaLoad(p);
  Json j;
  j["setLoad"] = {{"load_mass", f.load_mass},
                  {"F_x_Cload", Json::array({f.F_x_Cload[0], f.F_x_Cload[1], f.F_x_Cload[2]})},
                  {"load_inertia", Json(f.load_inertia)}};
  j["desk"] = {{"mass", f.load_mass},
               {"centerOfMass", Json::array({f.F_x_Cload[0], f.F_x_Cload[1], f.F_x_Cload[2]})},
               {"inertia", Json(f.load_inertia)}};
  j["frame"] = p.frame;
  j["note"] = "F_x_Cload / centerOfMass: COM in the flange frame (m); load_inertia / inertia: about the COM, "
              "flange axes, 3x3 column-major (kg*m^2)";
  return j.dump(2) + "\n";
}

std::string ExportYaml(const ExportPayload& p) {
  RequirePositiveMass(p, "yaml export");
  const InertialParameters phi = p.Parameters();
  const Vec3 rpy = RpyFromRotation(p.X_TS.linear());
  std::string y = "# heft payload export (docs/export.md). SI units: kg, m, kg*m^2.\n";
  y += "frame: " + YamlString(p.frame) + "\n";
  y += "pose_of_sensor_frame:  # X_TS, the sensor frame S in this frame (m, rad; R = Rz(yaw)*Ry(pitch)*Rx(roll))\n";
  y += "  xyz: " + YamlVec(p.X_TS.translation()) + "\n";
  y += "  rpy: " + YamlVec(rpy) + "\n";
  y += "mass: " + YamlNum(p.mass) + "\n";
  y += "com: " + YamlVec(p.com) + "  # from the frame's origin\n";
  y += "inertia_com:  # about the COM, frame axes" + YamlMat(p.inertia_com, "  ") + "\n";
  y += "inertia_origin:  # about the frame's origin, frame axes" + YamlMat(phi.inertia_origin(), "  ") + "\n";
  if (p.std && p.std->available) {
    y += "std:  # one standard deviation, element-wise\n";
    y += "  mass: " + YamlNum(p.std->mass) + "\n";
    y += "  com: " + YamlVec(p.std->com) + "\n";
    y += "  inertia_com:" + YamlMat(p.std->inertia_com, "    ") + "\n";
    y += "  source: " + YamlString(p.std->source) + "\n";
  } else {
    y += "std: null  # not known in this frame (no std in the input, or no covariance to rotate it with)\n";
  }
  return y;
}

std::string ExportText(const ExportPayload& p, ExportTarget target) {
  switch (target) {
    case ExportTarget::kUrdf: return ExportUrdfLink(p);
    case ExportTarget::kMujoco: return ExportMujocoBody(p);
    case ExportTarget::kPinocchio: return ExportPinocchio(p);
    case ExportTarget::kUr: return ExportUrScript(p);
    case ExportTarget::kFranka: return ExportFranka(p);
    case ExportTarget::kYaml: return ExportYaml(p);
  }
  throw std::invalid_argument("ExportText: unknown target");
}

}  // namespace heft
