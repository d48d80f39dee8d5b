// Internal to the estimators: the per-channel sums Σ y_c·y_cᵀ and Σ y_c·F_c over the rows y_c of a
// regressor, and the small fixed-size product the recursive updates add. Not installed.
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

/// dst += a·b, each entry as Eigen's GEMM kernel computes it: the sum over k in order from zero,
/// (((0 + a_i0·b_0j) + a_i1·b_1j) + …), then added to dst_ij — the same bits as
/// `dst.noalias() += a * b` (test RowProducts.AddProductInOrderEqualsEigensProductBitForBit, for the
/// sizes the estimators use), without the packing GEMM does first, which for a 6-deep product of a
/// few rows costs more than the products. (Eigen's lazyProduct is not a substitute: where a packet
/// straddles two columns of an odd-sized result it sums those entries in another order.) The
/// terms with b_kj = 0 (the regressor's zeros) are skipped: a and b must be finite. Allocation-free.
template <int R, int K, int C>
void AddProductInOrder(const Eigen::Matrix<double, R, K>& a, const Eigen::Matrix<double, K, C>& b,
                       Eigen::Matrix<double, R, C>& dst) noexcept {
  for (int j = 0; j < C; ++j) {
    Eigen::Matrix<double, R, 1> s = Eigen::Matrix<double, R, 1>::Zero();
    for (int k = 0; k < K; ++k) {
      // A zero b_kj adds ±0 to every entry, which leaves a sum that starts at +0 as it was.
      if (b(k, j) != 0.0) s += a.col(k) * b(k, j);
    }
    dst.col(j) += s;
  }
}

}  // namespace heft::detail
