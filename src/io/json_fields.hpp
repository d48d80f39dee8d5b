#pragma once
// Reading named fields of heft's JSON input files (payloads, compliant items) with errors that name
// the file and the field: "FILE: field 'item.mass': expected a number". Internal to the library.
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "heft/core/types.hpp"

namespace heft::detail {

[[noreturn]] inline void FailField(const std::string& path, const std::string& field, const std::string& what) {
  throw std::runtime_error(path + ": field '" + field + "': " + what);
}

/// The JSON document in the file at `path`, `what` naming the file's kind ("payload file").
/// @throws std::runtime_error "<path>: cannot open <what>" or "<path>: not valid JSON (<reason>)".
inline nlohmann::json ParseJsonFile(const std::string& path, const std::string& what) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open " + what);
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {  // parse_error, or out_of_range 406: a number beyond double
    throw std::runtime_error(path + ": not valid JSON (" + std::string(e.what()) + ")");
  }
}

inline const nlohmann::json& JsonMember(const nlohmann::json& j, const std::string& key, const std::string& path,
                                        const std::string& field) {
  if (!j.contains(key)) FailField(path, field, "missing");
  return j.at(key);
}

inline double JsonNumber(const nlohmann::json& j, const std::string& path, const std::string& field) {
  if (!j.is_number()) FailField(path, field, "expected a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) FailField(path, field, "not finite");
  return v;
}

inline Vec3 JsonVector3(const nlohmann::json& j, const std::string& path, const std::string& field) {
  if (!j.is_array() || j.size() != 3) FailField(path, field, "expected an array of 3 numbers");
  return Vec3(JsonNumber(j[0], path, field + "[0]"), JsonNumber(j[1], path, field + "[1]"),
              JsonNumber(j[2], path, field + "[2]"));
}

}  // namespace heft::detail
