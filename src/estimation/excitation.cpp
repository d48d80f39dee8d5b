#include "heft/estimation/excitation.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "heft/inertia/inertial_parameters.hpp"

namespace heft {

const std::vector<std::string>& ParameterNames(int n) {
  static const std::vector<std::string> biased = [] {
    std::vector<std::string> names = InertialParameterNames();
    for (const char* b : {"bfx", "bfy", "bfz", "btx", "bty", "btz"}) names.emplace_back(b);
    return names;
  }();
  static const std::vector<std::string> drifting = [] {
    std::vector<std::string> names = biased;
    for (const char* b : {"bfx", "bfy", "bfz", "btx", "bty", "btz"}) names.emplace_back(std::string(b) + "_rate");
    return names;
  }();
  return n == kNumDriftParams ? drifting : n == kNumBiasedParams ? biased : InertialParameterNames();
}

std::string ExcitationDirection::Describe() const {
  std::string out;
  char buf[64];
  for (std::size_t i = 0; i < components.size(); ++i) {
    const double w = components[i].second;
    if (i == 0) {
      std::snprintf(buf, sizeof buf, "%s%s (%.2f)", w < 0 ? "-" : "", components[i].first.c_str(), std::abs(w));
    } else {
      std::snprintf(buf, sizeof buf, " %s %s (%.2f)", w < 0 ? "-" : "+", components[i].first.c_str(), std::abs(w));
    }
    out += buf;
  }
  std::snprintf(buf, sizeof buf, ", strength %.2g", relative_strength);
  return out + buf;
}

std::string ExcitationReport::Summary() const {
  char buf[128];
  if (full_rank()) {
    std::snprintf(buf, sizeof buf, "all %d parameter directions excited (condition number %.3g)", size,
                  condition_number);
    std::string out = buf;
    if (!weak.empty()) out += "; " + std::to_string(weak.size()) + " weakly excited: " + weak.front().Describe();
    return out;
  }
  std::snprintf(buf, sizeof buf, "%d of %d parameter directions not excited: ", size - rank, size);
  std::string out = buf;
  for (std::size_t i = 0; i < unexcited.size(); ++i) out += (i ? "; " : "") + unexcited[i].Describe();
  return out;
}

namespace {

template <int N>
ParamVector<N> EquilibrationScale(const ParamMatrix<N>& A) noexcept {
  ParamVector<N> d;
  const double max_diag = std::max(A.diagonal().maxCoeff(), std::numeric_limits<double>::min());
  for (int i = 0; i < N; ++i) {
    // A parameter that no sample touches keeps unit scale; it shows as a zero eigenvalue.
    d[i] = A(i, i) > 1e-300 * max_diag ? 1.0 / std::sqrt(A(i, i)) : 1.0 / std::sqrt(max_diag);
  }
  return d;
}

}  // namespace

template <int N>
ExcitationReport AnalyzeExcitation(const ParamMatrix<N>& information, double rank_tolerance, double weak_tolerance) {
  ExcitationReport report;
  report.size = N;
  const ParamVector<N> d = EquilibrationScale<N>(information);
  const ParamMatrix<N> As = d.asDiagonal() * information * d.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<ParamMatrix<N>> eig(0.5 * (As + As.transpose()));
  const ParamVector<N> lambda = eig.eigenvalues();
  const double lmax = lambda[N - 1];
  const std::vector<std::string>& names = ParameterNames(N);
  report.rank = 0;
  for (int i = 0; i < N; ++i) {
    const double strength = lmax > 0 ? std::sqrt(std::max(lambda[i], 0.0) / lmax) : 0.0;
    if (strength >= rank_tolerance) ++report.rank;
    if (strength >= weak_tolerance) continue;
    ExcitationDirection dir;
    dir.relative_strength = strength;
    const ParamVector<N> v = eig.eigenvectors().col(i);
    std::vector<int> order(N);
    for (int k = 0; k < N; ++k) order[k] = k;
    std::sort(order.begin(), order.end(), [&](int a, int b) { return std::abs(v[a]) > std::abs(v[b]); });
    const double sign = v[order[0]] < 0 ? -1.0 : 1.0;
    for (int k : order) {
      if (std::abs(v[k]) < 0.2) break;
      dir.components.emplace_back(names[k], sign * v[k]);
    }
    (strength < rank_tolerance ? report.unexcited : report.weak).push_back(std::move(dir));
  }
  const double lmin = std::max(lambda[0], 0.0);
  report.condition_number = lmin > 0 ? std::sqrt(lmax / lmin) : std::numeric_limits<double>::infinity();
  return report;
}

template <int N>
NormalEquationSolution<N> SolveNormalEquations(const ParamMatrix<N>& A, const ParamVector<N>& b,
                                               double rank_tolerance) noexcept {
  NormalEquationSolution<N> out;
  const ParamVector<N> d = EquilibrationScale<N>(A);
  const ParamMatrix<N> As = d.asDiagonal() * A * d.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<ParamMatrix<N>> eig(0.5 * (As + As.transpose()));
  const ParamVector<N>& lambda = eig.eigenvalues();
  const double lmax = lambda[N - 1];
  if (!(lmax > 0)) return out;
  ParamVector<N> inv_lambda = ParamVector<N>::Zero();
  for (int i = 0; i < N; ++i) {
    if (lambda[i] > 0 && std::sqrt(lambda[i] / lmax) >= rank_tolerance) {
      inv_lambda[i] = 1.0 / lambda[i];
      ++out.rank;
    }
  }
  const ParamMatrix<N>& V = eig.eigenvectors();
  const ParamMatrix<N> As_pinv = V * inv_lambda.asDiagonal() * V.transpose();
  out.inverse = d.asDiagonal() * As_pinv * d.asDiagonal();
  out.theta = d.asDiagonal() * (As_pinv * (d.asDiagonal() * b));
  return out;
}

template ExcitationReport AnalyzeExcitation<kNumInertialParams>(const ParamMatrix<kNumInertialParams>&, double,
                                                                double);
template ExcitationReport AnalyzeExcitation<kNumBiasedParams>(const ParamMatrix<kNumBiasedParams>&, double, double);
template NormalEquationSolution<kNumInertialParams> SolveNormalEquations<kNumInertialParams>(
    const ParamMatrix<kNumInertialParams>&, const ParamVector<kNumInertialParams>&, double) noexcept;
template NormalEquationSolution<kNumBiasedParams> SolveNormalEquations<kNumBiasedParams>(
    const ParamMatrix<kNumBiasedParams>&, const ParamVector<kNumBiasedParams>&, double) noexcept;
template ExcitationReport AnalyzeExcitation<kNumDriftParams>(const ParamMatrix<kNumDriftParams>&, double, double);
template NormalEquationSolution<kNumDriftParams> SolveNormalEquations<kNumDriftParams>(
    const ParamMatrix<kNumDriftParams>&, const ParamVector<kNumDriftParams>&, double) noexcept;

}  // namespace heft
