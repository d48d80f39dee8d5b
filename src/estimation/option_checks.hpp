// Internal to the recursive estimators: the checks their constructors share on the options every one
// of them has. Each throws std::invalid_argument with the estimator's name first, and allocates
// nothing unless it throws (a detector's restart constructs an estimator on the per-sample path).
// Not installed.
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

#include "heft/core/types.hpp"

namespace heft::detail {

/// λ ∈ (0, 1]: "<who>forgetting factor must be in (0, 1], got λ".
inline void CheckForgetting(const char* who, double forgetting) {
  if (!(forgetting > 0.0 && forgetting <= 1.0)) {
    throw std::invalid_argument(std::string(who) + "forgetting factor must be in (0, 1], got " +
                                std::to_string(forgetting));
  }
}

/// P₀ = initial_covariance·1 with initial_covariance > 0 and finite, and every channel σ > 0 and
/// finite: "<who>initial_covariance must be positive, got …", "<who>channel_sigma[c] must be …".
inline void CheckPriorAndChannelSigma(const char* who, double initial_covariance, const Vec6& channel_sigma) {
  if (!(initial_covariance > 0.0) || !std::isfinite(initial_covariance)) {
    throw std::invalid_argument(std::string(who) + "initial_covariance must be positive, got " +
                                std::to_string(initial_covariance));
  }
  for (int c = 0; c < 6; ++c) {
    if (!(channel_sigma[c] > 0.0) || !std::isfinite(channel_sigma[c])) {
      throw std::invalid_argument(std::string(who) + "channel_sigma[" + std::to_string(c) + "] must be positive, got " +
                                  std::to_string(channel_sigma[c]));
    }
  }
}

}  // namespace heft::detail
