#pragma once
/// @file
/// Numbers as text: bit for bit, as heft's URDF, MJCF, YAML and payload-JSON writers spell a double,
/// and short, as its error messages quote one.

#include <cstdio>
#include <string>

#include "heft/core/types.hpp"

namespace heft {

/// `v` with 17 significant digits (%.17g): enough for every double to read back to the same bits.
inline std::string RoundTripText(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

/// `v` with 6 significant digits (%.6g, the same as an ostream's default): a number quoted in a message.
inline std::string ShortText(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

/// The entries of `v` as RoundTripText, separated by single spaces ("x y z": an XML attribute's form).
inline std::string RoundTripText(const Vec3& v) {
  return RoundTripText(v.x()) + " " + RoundTripText(v.y()) + " " + RoundTripText(v.z());
}

}  // namespace heft
