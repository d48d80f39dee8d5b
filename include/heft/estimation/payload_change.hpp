#pragma once
/// @file
/// What a detected payload change did (ChangeDetector's classification, EstimationResult's
/// changes), and its word in the result JSON.

#include <string_view>

#include "heft/core/enum_word.hpp"

namespace heft {

/// What a detected change did to the payload.
enum class PayloadChange {
  kPending,  ///< detected, the restarted estimate has not converged yet
  kGrasp,    ///< from empty to carrying something
  kRelease,  ///< from carrying something to empty
  kShift,    ///< the same mass, moved or turned (centre of mass or inertia changed)
  kSwap,     ///< another mass, neither empty
  kOther,    ///< empty before and after (a contact, a jump of the sensor offset, …)
};

/// "pending", "grasp", "release", "shift", "swap", "other": the JSON word for `change`.
constexpr std::string_view ToString(PayloadChange change) noexcept {
  return EnumWord(change, std::array{"pending", "grasp", "release", "shift", "swap", "other"});
}

}  // namespace heft
