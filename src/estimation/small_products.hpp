// Internal to the change detector: its two per-sample products, written for their sizes (Eigen's
// blocked general product and triangular solve cost more than the arithmetic at 6×12 and N×6). The
// sums run in another order than Eigen's general products: equal to them to rounding (1e-12
// relative, tests/estimation/change_detection_test.cpp). Not installed.
#pragma once

#include "heft/core/types.hpp"

namespace heft::detail {

/// A·S·Aᵀ for A = [1, −G] (6×12) and S (12×12): A·S = S_top − G·S_bottom, then
/// (A·S)·Aᵀ = (A·S)_left − (A·S)_right·Gᵀ.
inline Mat6 IdentityMinusGSandwich(const Eigen::Matrix<double, 12, 12>& S, const Mat6& G) noexcept {
  const Eigen::Matrix<double, 6, 12> AS = S.topRows<6>() - G.lazyProduct(S.bottomRows<6>());
  return AS.leftCols<6>() - AS.rightCols<6>().lazyProduct(G.transpose());
}

/// XᵀX with X = L⁻¹·D·Yᵀ (L lower triangular, the strict upper part of `llt_matrix` ignored, D =
/// diag(d)): Xᵀ = Y·D solved column by column (a row of X, six channels at once) by forward
/// substitution.
template <int N>
Mat6 WhitenedGram(const RegressorMatrix<N>& Y, const ParamVector<N>& d, const ParamMatrix<N>& llt_matrix) noexcept {
  Eigen::Matrix<double, 6, N> Xt = Y * d.asDiagonal();
  for (int i = 0; i < N; ++i) {
    for (int k = 0; k < i; ++k) Xt.col(i) -= llt_matrix(i, k) * Xt.col(k);
    Xt.col(i) /= llt_matrix(i, i);
  }
  return Xt.lazyProduct(Xt.transpose());
}

}  // namespace heft::detail
