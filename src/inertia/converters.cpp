#include "heft/inertia/converters.hpp"

#include <charconv>
#include <cstdio>
#include <regex>
#include <stdexcept>

#include "heft/core/number_text.hpp"
#include "heft/spatial/so3.hpp"

namespace heft {

Vector10d ToPinocchio(const InertialParameters& p) noexcept {
  const Vector10d& phi = p.vector();
  Vector10d v;
  v << phi[kMass], phi[kMcx], phi[kMcy], phi[kMcz], phi[kIxx], phi[kIxy], phi[kIyy], phi[kIxz], phi[kIyz],
      phi[kIzz];
  return v;
}

InertialParameters FromPinocchio(const Vector10d& v) noexcept {
  // Pinocchio order: m, mcx, mcy, mcz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz.
  Vector10d phi;
  phi[kMass] = v[0];
  phi[kMcx] = v[1];
  phi[kMcy] = v[2];
  phi[kMcz] = v[3];
  phi[kIxx] = v[4];
  phi[kIxy] = v[5];
  phi[kIyy] = v[6];
  phi[kIxz] = v[7];
  phi[kIyz] = v[8];
  phi[kIzz] = v[9];
  return InertialParameters(phi);
}

UrdfInertial ToUrdf(const InertialParameters& p) { return ToUrdf(p.mass(), p.com(), p.inertia_com()); }

UrdfInertial ToUrdf(double mass, const Vec3& com, const Mat3& I) noexcept {
  UrdfInertial u;
  u.xyz = com;
  u.rpy.setZero();
  u.mass = mass;
  u.ixx = I(0, 0);
  u.ixy = I(0, 1);
  u.ixz = I(0, 2);
  u.iyy = I(1, 1);
  u.iyz = I(1, 2);
  u.izz = I(2, 2);
  return u;
}

InertialParameters FromUrdf(const UrdfInertial& u) {
  Mat3 I_frame;
  I_frame << u.ixx, u.ixy, u.ixz, u.ixy, u.iyy, u.iyz, u.ixz, u.iyz, u.izz;
  const Mat3 R = RotationFromRpy(u.rpy);  // orientation of the inertia frame in the link frame
  return InertialParameters::FromMassComInertia(u.mass, u.xyz, R * I_frame * R.transpose());
}

namespace {

/// The value of attribute `name` inside the first <`tag` …> of `xml`.
std::string Attribute(const std::string& xml, const std::string& tag, const std::string& name, bool required) {
  const std::regex tag_re("<\\s*" + tag + "\\b([^>]*)>");
  std::smatch tag_match;
  if (!std::regex_search(xml, tag_match, tag_re)) {
    if (!required) return {};
    throw std::invalid_argument("URDF inertial: missing <" + tag + "> element");
  }
  const std::string attrs = tag_match[1].str();
  const std::regex attr_re("\\b" + name + "\\s*=\\s*[\"']([^\"']*)[\"']");
  std::smatch m;
  if (!std::regex_search(attrs, m, attr_re)) {
    if (!required) return {};
    throw std::invalid_argument("URDF inertial: <" + tag + "> has no attribute '" + name + "'");
  }
  return m[1].str();
}

std::vector<double> Numbers(const std::string& text, const std::string& what, std::size_t expected) {
  std::vector<double> out;
  const char* p = text.data();
  const char* end = p + text.size();
  while (p < end) {
    while (p < end && (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r')) ++p;
    if (p == end) break;
    double v = 0;
    const auto [next, ec] = std::from_chars(p, end, v);
    if (ec != std::errc()) throw std::invalid_argument("URDF inertial: malformed number in " + what + ": '" + text + "'");
    out.push_back(v);
    p = next;
  }
  if (out.size() != expected) {
    throw std::invalid_argument("URDF inertial: " + what + " needs " + std::to_string(expected) + " numbers, got '" +
                                text + "'");
  }
  return out;
}

}  // namespace

std::string ToUrdfXml(const UrdfInertial& u) { return ToUrdfXml(u, ""); }

std::string ToUrdfXml(const UrdfInertial& u, const std::string& indent) {
  return indent + "<inertial>\n" + indent + "  <origin xyz=\"" + RoundTripText(u.xyz) + "\" rpy=\"" +
         RoundTripText(u.rpy) + "\"/>\n" + indent + "  <mass value=\"" + RoundTripText(u.mass) + "\"/>\n" + indent +
         "  <inertia ixx=\"" + RoundTripText(u.ixx) + "\" ixy=\"" + RoundTripText(u.ixy) + "\" ixz=\"" +
         RoundTripText(u.ixz) + "\" iyy=\"" + RoundTripText(u.iyy) + "\" iyz=\"" + RoundTripText(u.iyz) + "\" izz=\"" +
         RoundTripText(u.izz) + "\"/>\n" + indent + "</inertial>\n";
}

UrdfInertial ParseUrdfInertialXml(const std::string& xml) {
  UrdfInertial u;
  const std::string xyz = Attribute(xml, "origin", "xyz", false);
  const std::string rpy = Attribute(xml, "origin", "rpy", false);
  if (!xyz.empty()) {
    const auto v = Numbers(xyz, "origin xyz", 3);
    u.xyz = Vec3(v[0], v[1], v[2]);
  }
  if (!rpy.empty()) {
    const auto v = Numbers(rpy, "origin rpy", 3);
    u.rpy = Vec3(v[0], v[1], v[2]);
  }
  u.mass = Numbers(Attribute(xml, "mass", "value", true), "mass value", 1)[0];
  auto get = [&](const char* name) { return Numbers(Attribute(xml, "inertia", name, true), name, 1)[0]; };
  u.ixx = get("ixx");
  u.ixy = get("ixy");
  u.ixz = get("ixz");
  u.iyy = get("iyy");
  u.iyz = get("iyz");
  u.izz = get("izz");
  return u;
}

MujocoInertial ToMujoco(const InertialParameters& p) {
  const Mat3 I = p.inertia_com();
  MujocoInertial m;
  m.pos = p.com();
  m.mass = p.mass();
  m.fullinertia << I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2);
  return m;
}

InertialParameters FromMujoco(const MujocoInertial& m) {
  const auto& f = m.fullinertia;  // MuJoCo order: Ixx, Iyy, Izz, Ixy, Ixz, Iyz
  Mat3 I;
  I << f[0], f[3], f[4], f[3], f[1], f[5], f[4], f[5], f[2];
  return InertialParameters::FromMassComInertia(m.mass, m.pos, I);
}

std::string ToMujocoXml(const MujocoInertial& m) {
  std::string full;
  for (int i = 0; i < 6; ++i) full += (i ? " " : "") + RoundTripText(m.fullinertia[i]);
  return "<inertial pos=\"" + RoundTripText(m.pos) + "\" mass=\"" + RoundTripText(m.mass) + "\" fullinertia=\"" + full +
         "\"/>";
}

}  // namespace heft
