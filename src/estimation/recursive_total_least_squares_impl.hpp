// Internal to RecursiveTotalLeastSquares: its template definitions, instantiated for 10 parameters in
// recursive_total_least_squares.cpp and for 16 in recursive_total_least_squares_biased.cpp (one translation unit
// each, so that neither takes long to compile). Not installed.
#pragma once

#include "heft/estimation/recursive_total_least_squares.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include "heft/estimation/information_solve.hpp"
#include "heft/inertia/inertial_parameters.hpp"
#include "row_products.hpp"
#include "heft/model/regressor.hpp"
#include "option_checks.hpp"

// The noise model, derived (recursive_total_least_squares.hpp states the result).
//
// Per sample the augmented matrix is M = [Y F], and A accumulates Mᵀ·W·M = Σ_r w_r·m_rᵀ·m_r over
// its six rows m_r. With M = M_true + ΔM and noise independent of the true motion,
//   E[Mᵀ·W·M] = M_trueᵀ·W·M_true + Σ_r w_r·E[Δm_rᵀ·Δm_r]        (the cross terms have mean zero)
// so the noise's share is C_k = Σ_r w_r·Cov(Δm_r) = E[ΔM_kᵀ·W·ΔM_k]. The wrench noise of row r has
// variance σ_r² = 1/w_r and is independent of the regressor's, so it adds w_r·σ_r² = 1 per row to
// the (N, N) entry and nothing off the diagonal: 6 per sample.
//
// The regressor's inputs x = (s, ω, α) carry independent white noise δx with variances σ_s², σ_ω²,
// σ_α² per component. Y(s, ω, α) is linear in s and in α and quadratic in ω, and the three parts
// add: Y = Y(s, 0, 0) + Y(0, ω, 0) + Y(0, 0, α) (regressor.cpp: no entry mixes two of them). So
//   ΔY = Σ_j δs_j·S_j + Σ_j δα_j·L_j + Σ_j δω_j·D_j(ω) + O(δω²),
//   S_j = Y(e_j, 0, 0),  L_j = Y(0, 0, e_j),  D_j(ω) = ∂Y(0, ω, 0)/∂ω_j.
// With Q(ω) = Y(0, ω, 0) a quadratic form, D_j(ω) = Σ_i ω_i·B_ij with the polarisation
// B_ij = Q(e_i + e_j) − Q(e_i) − Q(e_j) (= 2·Q(e_j) for i = j). Independent components give
//   E[ΔYᵀ·W·ΔY] = σ_s²·Σ_j S_jᵀ·W·S_j + σ_α²·Σ_j L_jᵀ·W·L_j + σ_ω²·Σ_{i,l} ω_i·ω_l·G_il,
//   G_il = Σ_j B_ijᵀ·W·B_lj.
// The first two terms are the same for every sample (C0 below, times the sample count); the last
// needs only the accumulated moments Ω = Σ ω·ωᵀ, and Σ_{i,l} Ω_il·G_il = Σ_i Ω_ii·G_ii +
// Σ_{i<l} Ω_il·(G_il + G_ilᵀ). All of these live on the ten inertial columns; the offsets' identity
// columns are exact. Neglected (first order): the O(δω²) term of ΔY, whose mean −2σ_ω² on the
// [ω×]² entries is of relative order σ_ω²/|ω|², and using the measured ω in Ω.

namespace heft {

namespace {

constexpr int kI = kNumInertialParams;
using Mat10 = ParamMatrix<kI>;

Regressor10 RegressorOf(const Vec3& s, const Vec3& w, const Vec3& a) noexcept {
  Regressor10 Y;
  RigidRegressor(SensorMotion{s, w, a}, Y);
  return Y;
}

/// ω·ωᵀ from the force-row first-moment block of a heft regressor: its symmetric part is
/// [ω×]² = ω·ωᵀ − |ω|²·1, whose trace is −2|ω|².
template <int N>
Mat3 OmegaOuterFromRegressor(const RegressorMatrix<N>& Y) noexcept {
  const Mat3 B = Y.template block<3, 3>(0, kMcx);
  const Mat3 sym = 0.5 * (B + B.transpose());
  return sym - (0.5 * sym.trace()) * Mat3::Identity();
}

/// Storage position s of the row products holds M's column kStorageOrder<N>[s]: heft's regressor
/// rows are nonzero on [mass, F, first moment] (force rows) and [F, first moment, inertia] (torque
/// rows), each then a contiguous range; with offsets, each force row's offset before its range and
/// each torque row's after it.
template <int N>
constexpr std::array<int, N + 1> StorageOrder() noexcept {
  if constexpr (N == kI) {
    return {kMass, kI, kMcx, kMcy, kMcz, kIxx, kIxy, kIxz, kIyy, kIyz, kIzz};
  } else {
    return {kI + 0, kI + 1, kI + 2, kMass, N, kMcx, kMcy, kMcz, kIxx, kIxy, kIxz, kIyy, kIyz, kIzz, kI + 3, kI + 4, kI + 5};
  }
}

/// Jacobi equilibration of a symmetric matrix: d = diag^(−1/2); false if a diagonal entry is not
/// positive and finite.
template <int M>
bool Equilibration(const ParamMatrix<M>& A, ParamVector<M>& d) noexcept {
  for (int i = 0; i < M; ++i) {
    const double a = A(i, i);
    if (!(a > 0.0) || !std::isfinite(a)) return false;
    d[i] = 1.0 / std::sqrt(a);
  }
  return true;
}

}  // namespace

template <int N>
RecursiveTotalLeastSquares<N>::RecursiveTotalLeastSquares(const RecursiveTotalLeastSquaresOptions& options,
                                                          const ParamVector<N>& initial_theta)
    : options_(options), theta0_(initial_theta) {
  const std::string who = "RecursiveTotalLeastSquares: ";
  detail::CheckForgetting(who.c_str(), options.forgetting);
  detail::CheckPriorAndChannelSigma(who.c_str(), options.initial_covariance, options.channel_sigma);
  const struct {
    const char* name;
    double value;
  } sigmas[] = {{"sigma_specific_force", options.sigma_specific_force},
                {"sigma_angular_velocity", options.sigma_angular_velocity},
                {"sigma_angular_acceleration", options.sigma_angular_acceleration}};
  for (const auto& s : sigmas) {
    if (!(s.value >= 0.0) || !std::isfinite(s.value)) {
      throw std::invalid_argument(who + s.name + " must be non-negative and finite, got " + std::to_string(s.value));
    }
  }
  if (options.iterations < 1 || options.iterations > 10) {
    throw std::invalid_argument(who + "iterations must be in 1 … 10, got " + std::to_string(options.iterations));
  }
  if (!initial_theta.allFinite()) throw std::invalid_argument(who + "initial theta is not finite");

  prior_info_ = 1.0 / options.initial_covariance;
  weight_ = options.channel_sigma.cwiseAbs2().cwiseInverse();
  // A₀ = p₀⁻¹·[1 θ₀]ᵀ[1 θ₀]: the prior residual θ − θ₀ = [1 θ₀]·[θ; −1].
  Eigen::Matrix<double, N, N + 1> prior_rows;
  prior_rows << ParamMatrix<N>::Identity(), theta0_;
  prior_ = prior_info_ * prior_rows.transpose() * prior_rows;
  prior_forget_ = (1.0 - options.forgetting) * prior_;

  const Vec6& w = weight_;
  const double ss = options.sigma_specific_force * options.sigma_specific_force;
  const double sa = options.sigma_angular_acceleration * options.sigma_angular_acceleration;
  const double sw = options.sigma_angular_velocity * options.sigma_angular_velocity;
  noise_const_.setZero();
  Regressor10 Q[3], B[3][3];
  for (int j = 0; j < 3; ++j) {
    const Vec3 e = Vec3::Unit(j);
    const Regressor10 S = RegressorOf(e, Vec3::Zero(), Vec3::Zero());
    const Regressor10 L = RegressorOf(Vec3::Zero(), Vec3::Zero(), e);
    noise_const_ += ss * S.transpose() * w.asDiagonal() * S + sa * L.transpose() * w.asDiagonal() * L;
    Q[j] = RegressorOf(Vec3::Zero(), e, Vec3::Zero());
  }
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      B[i][j] = RegressorOf(Vec3::Zero(), Vec3::Unit(i) + Vec3::Unit(j), Vec3::Zero()) - Q[i] - Q[j];
    }
  }
  int k = 0;
  for (int i = 0; i < 3; ++i) {
    for (int l = i; l < 3; ++l, ++k) {
      Mat10 G = Mat10::Zero();
      for (int j = 0; j < 3; ++j) G += B[i][j].transpose() * w.asDiagonal() * B[l][j];
      noise_omega_[k] = sw * (i == l ? G : Mat10(G + G.transpose()));
    }
  }
  Reset();
}

template <int N>
void RecursiveTotalLeastSquares<N>::Reset() noexcept {
  info_ = prior_;
  count_ = 0.0;
  omega_moments_.setZero();
  for (Aug& T : row_products_) T.setZero();
  for (int r = 0; r < 6; ++r) {
    row_first_[r] = N + 1;
    row_last_[r] = -1;
  }
  theta_ = theta0_;
  v_ << theta0_, -1.0;
  samples_used_ = 0;
  samples_rejected_ = 0;
}

template <int N>
void RecursiveTotalLeastSquares<N>::NoiseMatrixInto(double count, const Mat3& omega, Aug& C) const noexcept {
  C.setZero();
  auto block = C.template topLeftCorner<kI, kI>();
  block = count * noise_const_;
  block += omega(0, 0) * noise_omega_[0] + omega(0, 1) * noise_omega_[1] + omega(0, 2) * noise_omega_[2] +
           omega(1, 1) * noise_omega_[3] + omega(1, 2) * noise_omega_[4] + omega(2, 2) * noise_omega_[5];
  C(N, N) = 6.0 * count;
}

template <int N>
ParamMatrix<N + 1> RecursiveTotalLeastSquares<N>::RowProduct(int p) const noexcept {
  constexpr std::array<int, N + 1> order = StorageOrder<N>();
  static constexpr std::array<bool, 21> kSymmetric = {true,  false, false, false, false, false, true,
                                                      false, false, false, false, true,  false, false,
                                                      false, true,  false, false, true,  false, true};
  const Aug& S = row_products_[p];
  Aug T;
  for (int j = 0; j <= N; ++j) {
    for (int i = 0; i <= N; ++i) T(order[i], order[j]) = kSymmetric[p] && i < j ? S(j, i) : S(i, j);
  }
  return T;
}

template <int N>
void RecursiveTotalLeastSquares<N>::StoreRowProducts(const Aug (&row_products)[21]) noexcept {
  constexpr std::array<int, N + 1> order = StorageOrder<N>();
  for (int r = 0; r < 6; ++r) {
    row_first_[r] = N + 1;
    row_last_[r] = -1;
  }
  const auto extend = [this](int r, int s) {
    row_first_[r] = std::min(row_first_[r], s);
    row_last_[r] = std::max(row_last_[r], s);
  };
  int p = 0;
  for (int r = 0; r < 6; ++r) {
    for (int q = r; q < 6; ++q, ++p) {
      for (int j = 0; j <= N; ++j) {
        for (int i = 0; i <= N; ++i) {
          const double t = row_products[p](order[i], order[j]);
          row_products_[p](i, j) = t;
          if (t != 0.0) {
            extend(r, i);
            extend(q, j);
          }
        }
      }
    }
  }
}

template <int N>
ParamMatrix<N + 1> RecursiveTotalLeastSquares<N>::noise_matrix() const noexcept {
  Aug C;
  NoiseMatrixInto(count_, omega_moments_, C);
  return C;
}

template <int N>
double RecursiveTotalLeastSquares<N>::noise_ratio() const noexcept {
  if (count_ == 0.0) return 0.0;
  Aug C;
  NoiseMatrixInto(count_, omega_moments_, C);
  return v_.dot(info_ * v_) / v_.dot(C * v_);
}

template <int N>
ParamMatrix<N> RecursiveTotalLeastSquares<N>::covariance() const noexcept {
  // The covariance, first order, rescaled to the a-posteriori residuals. θ solves the estimating
  // equation g(θ) = Σ_k g_k = 0, g_k = [(M_kᵀ·W·M_k − μ·C_k)·v]_θ (the θ rows of the pencil's
  // eigen-equation), so Cov(θ) ≈ H⁻¹·Cov(g)·H⁻¹ with H = −∂g/∂θ = A_θθ − μ·C_θθ, which estimates
  // Σ Y_trueᵀ·W·Y_true. The score of sample k is g_k = Y_kᵀ·W·r_k − μ·C_k,θ·v with the residual
  // r_k = M_k·v = Y_k·θ − F_k. For TLS, r_k is not the wrench noise alone: r = δF − ΔY·θ, so its
  // 6×6 covariance across the rows is R_k = diag(σ_r²) + Σ_j σ_j²·(E_j·θ)(E_j·θ)ᵀ over the inputs'
  // noise components j (E_j = ∂Y/∂x_j): larger than σ_r² by the regressor noise, different for the
  // force and the torque rows, and correlated across rows (δα enters the torque rows as I·δα and the
  // force rows as δα×h). One scalar scale (the reduced χ²) cannot carry that: measured, it made the
  // mass interval cover 100 % and the inertia's 88 % (rtls_test.cpp). So the meat is
  //   Cov(g) ≈ Σ_k Y_kᵀ·W·R·W·Y_k = Σ_{r,r'} w_r·w_r'·R_rr'·Σ_k y_kr·y_kr'ᵀ,
  // with R (taken as one matrix for all samples: exact for the s, α and wrench noise, an average
  // for the ω part) estimated from the a-posteriori residuals,
  //   R̂_rr' = Σ_k r_kr·r_kr' / (n − N/6) = vᵀ·T_rr'·v / (n − N/6),   T_rr' = Σ_k m_kr·m_kr'ᵀ,
  // (6n − N degrees of freedom shared by the rows, as in the reduced χ² of batch and RLS). The
  // measured rows y_kr = y_true + Δy enter the meat: the Δy·rᵀ correlation that adds to it is the
  // O(σ⁴) term of Cov(g) that the first-order γ·H⁻¹ leaves out (Gleser 1981), to that order. If the
  // sigmas are wrong by a common factor κ², the estimate does not change, μ absorbs κ² in H and R̂
  // is measured: the covariance does not depend on the sigmas' scale. With all regressor sigmas
  // zero and white noise of the modelled level it is the least-squares covariance A_θθ⁻¹.
  Aug C;
  NoiseMatrixInto(count_, omega_moments_, C);
  const double vCv = v_.dot(C * v_);
  const double mu = count_ > 0.0 ? v_.dot(info_ * v_) / vCv : 0.0;
  const ParamMatrix<N> Att = info_.template topLeftCorner<N, N>();
  const ParamMatrix<N> H = Att - mu * C.template topLeftCorner<N, N>();
  const double dof = count_ - static_cast<double>(N) / 6.0;
  ParamMatrix<N> S;
  if (dof > 0.0) {
    S.setZero();
    int p = 0;
    for (int r = 0; r < 6; ++r) {
      for (int q = r; q < 6; ++q, ++p) {
        const Aug T = RowProduct(p);
        const double R = v_.dot(T * v_) / dof;
        const double c = weight_[r] * weight_[q] * R;
        if (q == r) {
          S.noalias() += c * T.template topLeftCorner<N, N>();
        } else {
          S.noalias() += c * T.template topLeftCorner<N, N>();
          S.noalias() += c * T.template topLeftCorner<N, N>().transpose();
        }
      }
    }
  }
  ParamVector<N> d;
  for (const ParamMatrix<N>* M : {&H, &Att}) {
    if (!Equilibration<N>(*M, d)) continue;
    const Eigen::LLT<ParamMatrix<N>> llt(d.asDiagonal() * (*M) * d.asDiagonal());
    if (llt.info() != Eigen::Success) continue;
    ParamMatrix<N> P;
    if (dof > 0.0) {
      const ParamMatrix<N> K = llt.solve(d.asDiagonal() * S * d.asDiagonal());  // Hs⁻¹·(D·S·D)
      P = d.asDiagonal() * llt.solve(K.transpose()) * d.asDiagonal();              // D·Hs⁻¹·D·S·D·Hs⁻¹·D
    } else {
      P = d.asDiagonal() * llt.solve(ParamMatrix<N>::Identity()) * d.asDiagonal();  // the model's (prior)
    }
    return 0.5 * (P + P.transpose());
  }
  return ParamMatrix<N>::Constant(std::nan(""));
}

template <int N>
UpdateStatus RecursiveTotalLeastSquares<N>::Update(const RegressorMatrix<N>& Y, const Vec6& F) noexcept {
  const UpdateStatus status = CheckSample<N>(Y, F, options_.limits);
  if (status != UpdateStatus::kOk) {
    ++samples_rejected_;
    return status;
  }
  const double lambda = options_.forgetting;
  // Everything into temporaries; the state changes only once the refinement has succeeded.
  Eigen::Matrix<double, 6, N + 1> M;
  M << Y, F;
  const Eigen::Matrix<double, N + 1, 6> MtW = M.transpose() * weight_.asDiagonal();
  Aug A = lambda * info_;
  if (lambda < 1.0) A += prior_forget_;
  detail::AddProductInOrder(MtW, M, A);  // A += MtW·M
  const double count = lambda * count_ + 1.0;
  const Mat3 omega = lambda * omega_moments_ + OmegaOuterFromRegressor<N>(Y);
  Aug C;
  NoiseMatrixInto(count, omega, C);

  // Inverse iteration on the pencil (A, C): x = A⁻¹·C·v, scaled so that x_N = −1.
  AugVec d;
  if (!Equilibration<N + 1>(A, d)) {
    ++samples_rejected_;
    return UpdateStatus::kNumericalFailure;
  }
  detail::LltFactor<N + 1> llt;  // Eigen::LLT's factor without its L1 norm (information_solve.hpp)
  llt.compute(d.asDiagonal() * A * d.asDiagonal());
  if (llt.info() != Eigen::Success) {
    ++samples_rejected_;
    return UpdateStatus::kNumericalFailure;
  }
  AugVec v = v_;
  for (int it = 0; it < options_.iterations; ++it) {
    const AugVec x = d.asDiagonal() * llt.solve(d.asDiagonal() * (C * v));
    const double scale = -x[N];
    if (!(std::abs(scale) > 0.0) || !std::isfinite(scale)) {
      ++samples_rejected_;
      return UpdateStatus::kNumericalFailure;
    }
    v = x / scale;
  }
  if (!v.allFinite()) {
    ++samples_rejected_;
    return UpdateStatus::kNumericalFailure;
  }
  info_ = A;
  // The row products, T ← λ·T + m_r·m_qᵀ entry by entry (the same two products and sum per entry
  // as scaling the whole matrix and adding the outer product), on the rows' supports only; the
  // entries outside are 0 and would stay 0. Rows in the storage order, supports extended by this
  // sample's nonzeros first.
  constexpr std::array<int, N + 1> order = StorageOrder<N>();
  Eigen::Matrix<double, N + 1, 6> rows;  // column r: row r of M in storage order
  for (int s = 0; s <= N; ++s) rows.row(s) = M.col(order[s]).transpose();
  for (int r = 0; r < 6; ++r) {
    for (int s = 0; s <= N; ++s) {
      if (rows(s, r) != 0.0) {
        row_first_[r] = std::min(row_first_[r], s);
        row_last_[r] = std::max(row_last_[r], s);
      }
    }
  }
  int p = 0;
  for (int r = 0; r < 6; ++r) {
    const double* a = rows.col(r).data();
    for (int q = r; q < 6; ++q, ++p) {
      const double* b = rows.col(q).data();
      double* T = row_products_[p].data();
      for (int j = row_first_[q]; j <= row_last_[q]; ++j) {
        double* col = T + j * (N + 1);
        const double bj = b[j];
        const int last = row_last_[r];
        int i = q == r ? std::max(j, row_first_[r]) : row_first_[r];  // T_rr: the lower triangle
        using Pair = Eigen::Map<Eigen::Vector2d>;  // two entries at a time (one SIMD packet)
        using ConstPair = Eigen::Map<const Eigen::Vector2d>;
        if (lambda < 1.0) {
          for (; i + 1 <= last; i += 2) Pair(col + i) = lambda * Pair(col + i) + bj * ConstPair(a + i);
          if (i <= last) col[i] = lambda * col[i] + a[i] * bj;
        } else {
          for (; i + 1 <= last; i += 2) Pair(col + i) += bj * ConstPair(a + i);
          if (i <= last) col[i] += a[i] * bj;
        }
      }
    }
  }
  count_ = count;
  omega_moments_ = omega;
  v_ = v;
  theta_ = v.template head<N>();
  ++samples_used_;
  return UpdateStatus::kOk;
}

}  // namespace heft
