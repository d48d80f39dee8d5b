// Internal to the batch estimators: the per-channel sums Σ y_c·y_cᵀ and Σ y_c·F_c over the rows y_c
// of a regressor. Not installed.
#pragma once

#include "heft/core/types.hpp"

namespace heft::detail {

/// info[c] += y_c·y_cᵀ and rhs[c] += y_c·F_c for each row y_c of Y, on the block of y_c's support
/// (its first to its last non-zero entry): outside it every product is ±0, which leaves a sum as it
/// was, so the sums are those of the whole products to the last bit. The rigid regressor's force
/// rows are supported on the first 4 parameters (a 4×4 block of 10×10), its torque rows on the last
/// N−1. Allocation-free; Y must be finite (the callers' CheckSample).
template <int N>
void AddRowProducts(const RegressorMatrix<N>& Y, const Vec6& F, ParamMatrix<N> (&info)[6],
                    ParamVector<N> (&rhs)[6]) noexcept {
  for (int c = 0; c < 6; ++c) {
    const ParamVector<N> y = Y.row(c).transpose();  // contiguous copy of the strided row
    int lo = 0, hi = N - 1;
    while (lo <= hi && y[lo] == 0.0) ++lo;
    while (hi > lo && y[hi] == 0.0) --hi;
    if (lo > hi) continue;  // a zero row adds nothing
    if (lo == 0 && hi == 3) {
      info[c].template topLeftCorner<4, 4>().noalias() += y.template head<4>() * y.template head<4>().transpose();
      rhs[c].template head<4>().noalias() += y.template head<4>() * F[c];
    } else if (lo == 1 && hi == N - 1) {
      info[c].template bottomRightCorner<N - 1, N - 1>().noalias() +=
          y.template tail<N - 1>() * y.template tail<N - 1>().transpose();
      rhs[c].template tail<N - 1>().noalias() += y.template tail<N - 1>() * F[c];
    } else if (lo == 0 && hi == N - 1) {
      info[c].noalias() += y * y.transpose();
      rhs[c].noalias() += y * F[c];
    } else {  // entry by entry: each the one product the outer product adds there
      for (int j = lo; j <= hi; ++j) {
        for (int i = lo; i <= hi; ++i) info[c](i, j) += y[i] * y[j];
        rhs[c][j] += y[j] * F[c];
      }
    }
  }
}

}  // namespace heft::detail
