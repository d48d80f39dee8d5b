#pragma once
/// @file
/// The words heft's enums print as (the result JSON, the summary, the command line): one table per
/// enum, in its enumerators' order.

#include <array>
#include <cstddef>

namespace heft {

/// words[e] for an enumerator e of an enum whose values are 0, 1, …, K − 1 in the table's order;
/// "unknown" for a value outside it.
template <class E, std::size_t K>
constexpr const char* EnumWord(E e, const std::array<const char*, K>& words) noexcept {
  const auto i = static_cast<std::size_t>(e);
  return i < K ? words[i] : "unknown";
}

}  // namespace heft
