#pragma once
/// \file
/// Comma-separated numbers on a command line or in a file ("0.1,0,0.15"): one parser for every
/// option that takes them (--pivot, --grasp, --frame-pose, …), so each rejects bad input the same way.
#include <cmath>
#include <cstddef>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace heft {

/// The numbers of `text`, comma-separated, each wholly a finite number ("1e-3" yes; "1m", "", "nan"
/// no). Throws std::invalid_argument "`what`: 'item' is not a number (expected `expected`)" naming
/// the first bad item; `expected` may be empty.
inline std::vector<double> ParseNumberList(const std::string& text, const std::string& what,
                                           const std::string& expected = "") {
  std::vector<double> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    std::size_t used = 0;
    double x = 0.0;
    try {
      x = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size() || !std::isfinite(x)) {
      throw std::invalid_argument(what + ": '" + item + "' is not a number" +
                                  (expected.empty() ? std::string() : " (expected " + expected + ")"));
    }
    out.push_back(x);
  }
  return out;
}

}  // namespace heft
