#include "heft/estimation/bounded_estimation.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdio>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "heft/estimation/consistent_estimation.hpp"
#include "heft/estimation/excitation.hpp"
#include "heft/inertia/inertial_parameters.hpp"
#include "pseudo_inverse.hpp"

namespace heft {

namespace {

using Mat10 = ParamMatrix<kNumInertialParams>;
constexpr int kMaxQuadrics = 3;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

Mat4 ScaledPseudoInertia(const Vector10d& psi) noexcept {
  Mat4 J = Mat4::Zero();
  for (int i = 0; i < kNumInertialParams; ++i) J += psi[i] * PseudoInertiaBasis(i);
  return J;
}

Vector10d ScaledCoordinates(double length) noexcept {
  const double l2 = length * length;
  Vector10d d;
  d << 1.0, length, length, length, l2, l2, l2, l2, l2, l2;
  return d;
}

using detail::PseudoInverse;

/// The problem in scaled coordinates ψ = D⁻¹·φ:
/// F(ψ) = ½(ψ − ψ̂)ᵀA(ψ − ψ̂) + γ·(cᵀψ − log det J(ψ)) − w_J·log det J(ψ) − w_q·Σ_k log(q_kᵀψ),
/// cᵢ = tr(J₀⁻¹·Eᵢ) in the scaled basis (γ·(cᵀψ − log det J) is γ·D(J ‖ J₀) up to a constant).
struct Problem {
  Vector10d psi_hat = Vector10d::Zero();
  Mat10 A = Mat10::Zero();
  std::array<Vector10d, kMaxQuadrics> q{};
  int nq = 0;
  double gamma = 0.0;
  Vector10d c = Vector10d::Zero();
};

/// log det J(ψ) and Σ log s_k, false outside the set; K = J⁻¹ and s the slacks if asked.
bool Barrier(const Problem& p, const Vector10d& psi, double& logdet, double& logslack, Mat4* K,
             std::array<double, kMaxQuadrics>* s) {
  const Eigen::LLT<Mat4> llt(ScaledPseudoInertia(psi));
  if (llt.info() != Eigen::Success) return false;
  double b = 0.0;
  for (int i = 0; i < 4; ++i) {
    const double l = llt.matrixLLT()(i, i);
    if (!(l > 0.0) || !std::isfinite(l)) return false;
    b += 2.0 * std::log(l);
  }
  double ls = 0.0;
  for (int k = 0; k < p.nq; ++k) {
    const double sk = p.q[static_cast<std::size_t>(k)].dot(psi);
    if (!(sk > 0.0) || !std::isfinite(sk)) return false;
    ls += std::log(sk);
    if (s) (*s)[static_cast<std::size_t>(k)] = sk;
  }
  logdet = b;
  logslack = ls;
  if (K) *K = llt.solve(Mat4::Identity());
  return true;
}

double Quadratic(const Problem& p, const Vector10d& psi) {
  const Vector10d d = psi - p.psi_hat;
  return 0.5 * d.dot(p.A * d);
}

/// F(ψ) at the weights, from Barrier's terms.
double Objective(const Problem& p, const Vector10d& psi, double wJ, double wq, double logdet, double logslack) {
  return Quadratic(p, psi) + p.gamma * p.c.dot(psi) - (wJ + p.gamma) * logdet - wq * logslack;
}

struct Centred {
  int iterations = 0;
  double decrement_sq = 0.0;  ///< λ²/t at the last step
  bool ok = false;
  Mat10 H = Mat10::Zero();     ///< ∇²F at the last step
  Mat10 H_logdet = Mat10::Zero();  ///< ∇²(−log det J) there
};

/// Damped Newton on F at weights (w_J, w_q) from the feasible ψ (kept feasible).
Centred Centre(const Problem& p, double wJ, double wq, Vector10d& psi, int budget) {
  Centred out;
  const double kJ = wJ + p.gamma;
  // F/t is self-concordant for t the smallest weight of a logarithmic term.
  const double t_sc = p.nq > 0 ? std::min(kJ, wq) : kJ;
  std::array<Mat4, kNumInertialParams> P;
  for (int it = 0; it < 100 && out.iterations < budget; ++it) {
    Mat4 K;
    std::array<double, kMaxQuadrics> s{};
    double logdet = 0.0, logslack = 0.0;
    if (!Barrier(p, psi, logdet, logslack, &K, &s)) return out;
    Vector10d grad = p.A * (psi - p.psi_hat) + p.gamma * p.c;
    Mat10 G = Mat10::Zero();
    for (int i = 0; i < kNumInertialParams; ++i) {
      P[static_cast<std::size_t>(i)] = K * PseudoInertiaBasis(i);
      grad[i] -= kJ * P[static_cast<std::size_t>(i)].trace();
    }
    for (int i = 0; i < kNumInertialParams; ++i) {
      for (int j = i; j < kNumInertialParams; ++j) {
        const double h = (P[static_cast<std::size_t>(i)].cwiseProduct(P[static_cast<std::size_t>(j)].transpose())).sum();
        G(i, j) = h;
        G(j, i) = h;
      }
    }
    Mat10 H = p.A + kJ * G;
    for (int k = 0; k < p.nq; ++k) {
      const Vector10d& qk = p.q[static_cast<std::size_t>(k)];
      const double sk = s[static_cast<std::size_t>(k)];
      grad -= (wq / sk) * qk;
      H += (wq / (sk * sk)) * (qk * qk.transpose());
    }
    out.H = H;
    out.H_logdet = G;
    Vector10d dscale;
    for (int i = 0; i < kNumInertialParams; ++i) dscale[i] = 1.0 / std::sqrt(std::max(H(i, i), 1e-300));
    const Mat10 Hs = dscale.asDiagonal() * H * dscale.asDiagonal();
    const Eigen::LDLT<Mat10> ldlt(Hs);
    const Vector10d step = dscale.asDiagonal() * ldlt.solve(-(dscale.asDiagonal() * grad));
    if (!step.allFinite()) return out;
    const double lambda_sq = -grad.dot(step) / t_sc;  // scale-free by self-concordance
    ++out.iterations;
    out.decrement_sq = lambda_sq;
    if (lambda_sq < 1e-14) {
      out.ok = true;
      return out;
    }
    const double F0 = Objective(p, psi, wJ, wq, logdet, logslack);
    double t = 1.0;
    bool moved = false;
    for (int ls = 0; ls < 60; ++ls, t *= 0.5) {
      const Vector10d trial = psi + t * step;
      double td = 0.0, tl = 0.0;
      if (!Barrier(p, trial, td, tl, nullptr, nullptr)) continue;
      // Inside the quadratic-convergence region (λ < 1/4) the full step is safe; else Armijo.
      if (lambda_sq >= 0.0625 && Objective(p, trial, wJ, wq, td, tl) > F0 - 0.25 * t * t_sc * lambda_sq) continue;
      psi = trial;
      moved = true;
      break;
    }
    if (!moved) {
      // Rounding floor: no feasible decrease left; centred as far as double precision resolves.
      out.ok = lambda_sq < 1e-6;
      return out;
    }
  }
  return out;
}

/// log of the multivariate gamma function Γ₄(a).
double LogMultiGamma4(double a) {
  return 3.0 * std::log(std::numbers::pi) + std::lgamma(a) + std::lgamma(a - 0.5) + std::lgamma(a - 1.0) +
         std::lgamma(a - 1.5);
}

void Require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("InteriorEstimate: " + what);
}

/// A finite number from one comma-separated field, or an error naming it.
double ParseField(const std::string& spec, const std::string& text, const char* name) {
  const std::string where = "bounds '" + spec + "': field '" + name + "': ";
  if (text.empty()) throw std::invalid_argument(where + "empty (expected a number in metres)");
  const char* begin = text.c_str();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(begin, &end);
  if (end == begin || *end != '\0') throw std::invalid_argument(where + "not a number: '" + text + "'");
  if (errno == ERANGE || !std::isfinite(v)) throw std::invalid_argument(where + "not a finite number: '" + text + "'");
  return v;
}

}  // namespace

BoundingVolume BoundingVolume::Box(const Vec3& min, const Vec3& max) {
  static const char* kMaxNames[3] = {"xmax", "ymax", "zmax"};
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(min[i]) || !std::isfinite(max[i]) || !(max[i] > min[i])) {
      throw std::invalid_argument(std::string("box: field '") + kMaxNames[i] + "': must exceed its minimum (" +
                                  Num(max[i]) + " <= " + Num(min[i]) + ")");
    }
  }
  BoundingVolume b;
  b.kind = Kind::kBox;
  b.center = 0.5 * (min + max);
  b.half_extents = 0.5 * (max - min);
  return b;
}

BoundingVolume BoundingVolume::Ellipsoid(const Vec3& center, const Vec3& semi_axes) {
  static const char* kNames[3] = {"ax", "ay", "az"};
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(center[i])) throw std::invalid_argument("ellipsoid: centre must be finite");
    if (!(semi_axes[i] > 0.0) || !std::isfinite(semi_axes[i])) {
      throw std::invalid_argument(std::string("ellipsoid: field '") + kNames[i] + "': semi-axis must be positive, got " +
                                  Num(semi_axes[i]));
    }
  }
  BoundingVolume b;
  b.kind = Kind::kEllipsoid;
  b.center = center;
  b.half_extents = semi_axes;
  return b;
}

Mat4 BoundingVolume::Quadric(int k) const noexcept {
  // q(x) = 1 − Σ_i w_i·(x_i − c_i)² = [x; 1]ᵀ·Q·[x; 1] with w the axes' weights.
  Vec3 w = Vec3::Zero();
  if (kind == Kind::kEllipsoid) {
    w = half_extents.array().square().inverse().matrix();
  } else {
    w[k] = 1.0 / (half_extents[k] * half_extents[k]);
  }
  Mat4 Q = Mat4::Zero();
  for (int i = 0; i < 3; ++i) {
    Q(i, i) = -w[i];
    Q(i, 3) = Q(3, i) = w[i] * center[i];
  }
  Q(3, 3) = 1.0 - (w.array() * center.array().square()).sum();
  return Q;
}

bool BoundingVolume::Contains(const Vec3& p) const noexcept {
  const Vec3 u = (p - center).cwiseQuotient(half_extents);
  return kind == Kind::kBox ? u.cwiseAbs().maxCoeff() <= 1.0 : u.squaredNorm() <= 1.0;
}

std::string BoundingVolume::ToString() const {
  std::string s;
  if (kind == Kind::kBox) {
    const Vec3 lo = center - half_extents;
    const Vec3 hi = center + half_extents;
    s = "box:" + Num(lo.x()) + "," + Num(lo.y()) + "," + Num(lo.z()) + "," + Num(hi.x()) + "," + Num(hi.y()) + "," +
        Num(hi.z());
  } else {
    s = "ellipsoid:" + Num(center.x()) + "," + Num(center.y()) + "," + Num(center.z()) + "," + Num(half_extents.x()) +
        "," + Num(half_extents.y()) + "," + Num(half_extents.z());
  }
  return s;
}

BoundingVolume ParseBounds(const std::string& spec) {
  const std::size_t colon = spec.find(':');
  const std::string kind = spec.substr(0, colon);
  static const char* kBoxNames[6] = {"xmin", "ymin", "zmin", "xmax", "ymax", "zmax"};
  static const char* kEllipsoidNames[6] = {"cx", "cy", "cz", "ax", "ay", "az"};
  const char* const* names = nullptr;
  if (kind == "box") {
    names = kBoxNames;
  } else if (kind == "ellipsoid") {
    names = kEllipsoidNames;
  } else {
    throw std::invalid_argument("bounds '" + spec + "': field 'kind': expected 'box:xmin,ymin,zmin,xmax,ymax,zmax' or "
                                "'ellipsoid:cx,cy,cz,ax,ay,az', got '" + kind + "'");
  }
  if (colon == std::string::npos) {
    throw std::invalid_argument("bounds '" + spec + "': expected '" + kind + ":" + names[0] + ",...," + names[5] + "'");
  }
  std::vector<std::string> fields;
  std::size_t start = colon + 1;
  while (true) {
    const std::size_t comma = spec.find(',', start);
    fields.push_back(spec.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (fields.size() != 6) {
    throw std::invalid_argument("bounds '" + spec + "': expected 6 comma-separated fields (" + names[0] + "," +
                                names[1] + "," + names[2] + "," + names[3] + "," + names[4] + "," + names[5] + "), got " +
                                std::to_string(fields.size()));
  }
  double v[6];
  for (int i = 0; i < 6; ++i) v[i] = ParseField(spec, fields[static_cast<std::size_t>(i)], names[i]);
  const Vec3 a(v[0], v[1], v[2]);
  const Vec3 b(v[3], v[4], v[5]);
  for (int i = 0; i < 3; ++i) {
    if (names == kBoxNames && !(b[i] > a[i])) {
      throw std::invalid_argument("bounds '" + spec + "': field '" + names[i + 3] + "': must exceed " + names[i] + " (" +
                                  Num(b[i]) + " <= " + Num(a[i]) + ")");
    }
    if (names == kEllipsoidNames && !(b[i] > 0.0)) {
      throw std::invalid_argument("bounds '" + spec + "': field '" + names[i + 3] + "': semi-axis must be positive, got " +
                                  Num(b[i]));
    }
  }
  return names == kBoxNames ? BoundingVolume::Box(a, b) : BoundingVolume::Ellipsoid(a, b);
}

double PseudoInertiaDistance(const Mat4& P_hat, const Mat4& P) {
  const Eigen::LLT<Mat4> a(P_hat), b(P);
  if (a.info() != Eigen::Success || b.info() != Eigen::Success) return kNaN;
  // Eigenvalues of P̂⁻¹·P = those of L⁻¹·P·L⁻ᵀ with P̂ = L·Lᵀ.
  const Mat4 Linv = a.matrixL().solve(Mat4::Identity());
  const Mat4 M = Linv * P * Linv.transpose();
  const Eigen::SelfAdjointEigenSolver<Mat4> eig(0.5 * (M + M.transpose()), Eigen::EigenvaluesOnly);
  double sum = 0.0;
  for (int k = 0; k < 4; ++k) {
    const double l = eig.eigenvalues()[k];
    if (!(l > 0.0)) return kNaN;
    sum += std::log(l) * std::log(l);
  }
  return std::sqrt(0.5 * sum);
}

double LogDetDivergence(const Mat4& J, const Mat4& J0) {
  const Eigen::LLT<Mat4> a(J0), b(J);
  if (a.info() != Eigen::Success || b.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
  const Mat4 M = a.solve(J);
  double logdet_J = 0.0, logdet_J0 = 0.0;
  for (int i = 0; i < 4; ++i) {
    logdet_J += 2.0 * std::log(b.matrixLLT()(i, i));
    logdet_J0 += 2.0 * std::log(a.matrixLLT()(i, i));
  }
  return M.trace() - (logdet_J - logdet_J0) - 4.0;
}

double PriorWeightFromCovariance(const Mat4& nominal, const ParamMatrix<kNumInertialParams>& covariance) {
  const Eigen::LLT<Mat4> llt(nominal);
  if (!nominal.allFinite() || llt.info() != Eigen::Success) {
    throw std::invalid_argument("PriorWeightFromCovariance: the nominal pseudo-inertia is not positive definite");
  }
  if (!covariance.allFinite()) throw std::invalid_argument("PriorWeightFromCovariance: the covariance is not finite");
  const Mat4 K = llt.solve(Mat4::Identity());
  std::array<Mat4, kNumInertialParams> P;
  for (int i = 0; i < kNumInertialParams; ++i) P[static_cast<std::size_t>(i)] = K * PseudoInertiaBasis(i);
  double trace = 0.0;
  for (int i = 0; i < kNumInertialParams; ++i) {
    for (int j = 0; j < kNumInertialParams; ++j) {
      trace += (P[static_cast<std::size_t>(i)].cwiseProduct(P[static_cast<std::size_t>(j)].transpose())).sum() *
               covariance(j, i);
    }
  }
  if (!(trace > 0.0) || !std::isfinite(trace)) {
    throw std::invalid_argument("PriorWeightFromCovariance: the covariance has no spread in the nominal's metric");
  }
  return 10.0 / trace;
}

template <int N>
InteriorSolution<N> InteriorEstimate(const ParamVector<N>& theta_hat, const ParamMatrix<N>& information,
                                     const std::optional<BoundingVolume>& bounds,
                                     const InteriorEstimateOptions& options,
                                     const std::optional<PseudoInertiaPrior>& prior) {
  static_assert(N == kNumInertialParams || N == kNumBiasedParams);
  Require(theta_hat.allFinite(), "theta_hat must be finite");
  Require(information.allFinite(), "information must be finite");
  Require(options.barrier_weight > 0.0 && std::isfinite(options.barrier_weight), "barrier_weight must be positive");
  Require(options.length_scale > 0.0 && std::isfinite(options.length_scale), "length_scale must be positive");
  Require(options.max_iterations >= 1, "max_iterations must be positive");
  if (bounds) {
    Require(bounds->center.allFinite() && (bounds->half_extents.array() > 0.0).all() && bounds->half_extents.allFinite(),
            "bounds must have a finite centre and positive half extents");
  }
  if (prior) {
    Require(prior->nominal.allFinite() && Eigen::LLT<Mat4>(prior->nominal).info() == Eigen::Success &&
                (prior->nominal - prior->nominal.transpose()).cwiseAbs().maxCoeff() <= 1e-9 * prior->nominal.norm(),
            "the prior's nominal pseudo-inertia must be symmetric positive definite");
    Require(std::isnan(prior->weight) || (prior->weight > 0.0 && std::isfinite(prior->weight)),
            "the prior's weight must be positive (or NaN: chosen by the evidence)");
  }
  const double mu = options.barrier_weight;
  const Vector10d phi_hat = theta_hat.template head<kNumInertialParams>();
  const Mat4 J_hat_phi = InertialParameters(phi_hat).PseudoInertia();

  std::array<Mat4, kMaxQuadrics> Q{};
  const int nq = bounds ? bounds->QuadricCount() : 0;
  for (int k = 0; k < nq; ++k) Q[static_cast<std::size_t>(k)] = bounds->Quadric(k);
  auto bounds_margin = [&](const Mat4& J) {
    if (nq == 0) return kNaN;
    double worst = std::numeric_limits<double>::infinity();
    for (int k = 0; k < nq; ++k) worst = std::min(worst, (J * Q[static_cast<std::size_t>(k)]).trace() / J(3, 3));
    return worst;
  };
  auto margin_of = [&](const Mat4& J_scaled) {
    const Eigen::SelfAdjointEigenSolver<Mat4> e(J_scaled, Eigen::EigenvaluesOnly);
    const double lmax = e.eigenvalues()[3];
    return lmax > 0 ? e.eigenvalues()[0] / lmax : kNaN;
  };
  const Vector10d D = ScaledCoordinates(options.length_scale);

  InteriorSolution<N> out;
  out.theta = theta_hat;
  if (!prior) {
    bool inside = InertialParameters(phi_hat).CheckConsistency().consistent();
    for (int k = 0; inside && k < nq; ++k) inside = (J_hat_phi * Q[static_cast<std::size_t>(k)]).trace() > 0.0;
    if (inside) {
      out.unchanged = true;
      out.converged = true;
      out.margin = margin_of(ScaledPseudoInertia(phi_hat.cwiseQuotient(D)));
      out.bounds_margin = bounds_margin(J_hat_phi);
      out.riemannian_distance = 0.0;
      return out;
    }
  }

  // The nominal J₀, scaled by the mass when asked: the estimate's, or where that is not positive
  // the mass of the estimate without the prior.
  Mat4 J0 = Mat4::Zero();
  if (prior) {
    J0 = prior->nominal;
    if (prior->scale_by_mass) {
      double m = phi_hat[kMass];
      if (!(m > 0.0)) m = InteriorEstimate<N>(theta_hat, information, bounds, options).theta[kMass];
      Require(m > 0.0 && std::isfinite(m), "no positive mass to scale the prior's shape by (internal error)");
      J0 = (m / prior->nominal(3, 3)) * prior->nominal;
    }
    out.prior_nominal = J0;
  }

  // Eliminate the offsets: A_red = A_φφ − A_φb·A_bb⁺·A_bφ, b(φ) = b̂ − K·(φ − φ̂).
  const ParamMatrix<N> Asym = 0.5 * (information + information.transpose());
  Mat10 A_red = Asym.template topLeftCorner<kNumInertialParams, kNumInertialParams>();
  Eigen::Matrix<double, kNumBiasParams, kNumInertialParams> Kb = Eigen::Matrix<double, kNumBiasParams, kNumInertialParams>::Zero();
  if constexpr (N == kNumBiasedParams) {
    const Mat6 Abb = Asym.template bottomRightCorner<kNumBiasParams, kNumBiasParams>();
    const auto Abp = Asym.template bottomLeftCorner<kNumBiasParams, kNumInertialParams>();
    Kb = PseudoInverse<kNumBiasParams>(Abb, kDefaultRankTolerance) * Abp;
    A_red -= Abp.transpose() * Kb;
    A_red = 0.5 * (A_red + A_red.transpose()).eval();
  }

  Problem p;
  p.psi_hat = phi_hat.cwiseQuotient(D);
  p.A = D.asDiagonal() * A_red * D.asDiagonal();
  {
    // Unexcited directions would leave the barrier unbounded (J scaled up along them): a pull toward
    // ψ̂ of 1e-10 of the largest eigenvalue keeps the problem bounded and moves excited directions
    // by a relative ~1e-10.
    const Eigen::SelfAdjointEigenSolver<Mat10> e(p.A, Eigen::EigenvaluesOnly);
    const double lmax = e.eigenvalues()[kNumInertialParams - 1];
    p.A += 1e-10 * (lmax > 0 ? lmax : 1.0) * Mat10::Identity();
  }
  p.nq = nq;
  for (int k = 0; k < nq; ++k) {
    for (int i = 0; i < kNumInertialParams; ++i) {
      p.q[static_cast<std::size_t>(k)][i] = D[i] * (PseudoInertiaBasis(i) * Q[static_cast<std::size_t>(k)]).trace();
    }
  }
  double logdet_J0s = 0.0;  // log det of J₀ in the scaled coordinates
  if (prior) {
    const Vector10d psi0_prior = InertialParameters::FromPseudoInertia(J0).vector().cwiseQuotient(D);
    const Eigen::LLT<Mat4> llt(ScaledPseudoInertia(psi0_prior));
    const Mat4 K0 = llt.solve(Mat4::Identity());
    for (int i = 0; i < kNumInertialParams; ++i) p.c[i] = (K0 * PseudoInertiaBasis(i)).trace();
    for (int i = 0; i < 4; ++i) logdet_J0s += 2.0 * std::log(llt.matrixLLT()(i, i));
  }

  // A strictly feasible start: the prior's nominal when it is inside the bounds; else, with bounds,
  // the uniform solid of the volume with the estimate's mass (a positive floor if the estimate's is
  // not); without, J(ψ̂) with its eigenvalues floored.
  Vector10d psi0;
  double ld0 = 0.0, ls0 = 0.0;
  bool have_start = false;
  if (prior) {
    psi0 = InertialParameters::FromPseudoInertia(J0).vector().cwiseQuotient(D);
    have_start = Barrier(p, psi0, ld0, ls0, nullptr, nullptr);
  }
  if (!have_start && bounds) {
    const double m0 = phi_hat[kMass] > 0.0 ? phi_hat[kMass] : 1e-9;
    const Vec3 h = bounds->half_extents;
    const Vec3 second = bounds->kind == BoundingVolume::Kind::kBox ? Vec3(h.array().square() / 3.0)
                                                                   : Vec3(h.array().square() / 5.0);
    const Vec3 c = bounds->center;
    Mat4 Jb = Mat4::Zero();
    Jb.topLeftCorner<3, 3>() = m0 * (Mat3(second.asDiagonal()) + c * c.transpose());
    Jb.topRightCorner<3, 1>() = m0 * c;
    Jb.bottomLeftCorner<1, 3>() = m0 * c.transpose();
    Jb(3, 3) = m0;
    psi0 = InertialParameters::FromPseudoInertia(Jb).vector().cwiseQuotient(D);
  } else if (!have_start) {
    const Mat4 Jh = ScaledPseudoInertia(p.psi_hat);
    const Eigen::SelfAdjointEigenSolver<Mat4> je(Jh);
    const double js = je.eigenvalues().cwiseAbs().maxCoeff();
    const double floor = js > 0 ? 1e-3 * js : 1e-9;
    const Mat4 Js = je.eigenvectors() * je.eigenvalues().cwiseMax(floor).asDiagonal() * je.eigenvectors().transpose();
    psi0 = InertialParameters::FromPseudoInertia(0.5 * (Js + Js.transpose())).vector().cwiseQuotient(D);
  }
  Require(Barrier(p, psi0, ld0, ls0, nullptr, nullptr), "no strictly feasible start (internal error)");

  // Path following: centre at a weight where the start is near-central, then lower it to μ; with a
  // prior the pseudo-inertia's own barrier is then dropped (the divergence's −γ·log det J remains).
  const double nu = 4.0 + nq;
  auto solve = [&](Vector10d& psi, bool follow_path, int& iterations) {
    Centred c;
    if (follow_path) {
      double weight = std::max(mu, Quadratic(p, psi) / nu);
      while (iterations < options.max_iterations) {
        c = Centre(p, weight, weight, psi, options.max_iterations - iterations);
        iterations += c.iterations;
        if (weight <= mu) break;
        weight = std::max(mu, weight / 10.0);
      }
      if (!(weight <= mu)) c.ok = false;
    }
    if (prior && iterations < options.max_iterations) {
      const bool path_ok = !follow_path || c.ok;
      c = Centre(p, 0.0, mu, psi, options.max_iterations - iterations);
      iterations += c.iterations;
      c.ok = c.ok && path_ok;
    }
    return c;
  };
  Vector10d psi = psi0;
  Centred c;
  if (!prior || !std::isnan(prior->weight)) {
    p.gamma = prior ? prior->weight : 0.0;
    c = solve(psi, true, out.iterations);
  } else {
    // The evidence over γ: a grid in half decades, then golden-section search about its best point.
    // Each γ's mode warm-starts from the previous one's (every iterate is feasible for every γ).
    auto log_evidence = [&](double gamma, Vector10d& x, bool first, Centred& cc) {
      p.gamma = gamma;
      int it = 0;
      cc = solve(x, first, it);
      out.iterations += it;
      double ld = 0.0, ls = 0.0;
      if (!Barrier(p, x, ld, ls, nullptr, nullptr)) return -std::numeric_limits<double>::infinity();
      const double F = Objective(p, x, 0.0, mu, ld, ls);
      const double n = 2.0 * gamma + 5.0;
      const double log_norm = -2.0 * n * std::log(2.0) - 0.5 * n * (logdet_J0s - 4.0 * std::log(2.0 * gamma)) -
                              LogMultiGamma4(0.5 * n);
      const Eigen::LLT<Mat10> h(0.5 * (cc.H + cc.H.transpose()));
      if (h.info() != Eigen::Success) return -std::numeric_limits<double>::infinity();
      double logdet_H = 0.0;
      for (int i = 0; i < kNumInertialParams; ++i) logdet_H += 2.0 * std::log(h.matrixLLT()(i, i));
      return -F + log_norm - 0.5 * logdet_H;
    };
    constexpr int kGrid = 21;  // γ = 10^-2 … 10^8
    std::array<double, kGrid> lg{}, ev{};
    std::array<Vector10d, kGrid> xs{};
    Vector10d x = psi0;
    Centred cc;
    int best = 0;
    for (int g = 0; g < kGrid; ++g) {
      lg[static_cast<std::size_t>(g)] = -2.0 + 0.5 * g;
      ev[static_cast<std::size_t>(g)] = log_evidence(std::pow(10.0, lg[static_cast<std::size_t>(g)]), x, g == 0, cc);
      xs[static_cast<std::size_t>(g)] = x;
      if (ev[static_cast<std::size_t>(g)] > ev[static_cast<std::size_t>(best)]) best = g;
    }
    double lo = lg[static_cast<std::size_t>(std::max(0, best - 1))];
    double hi = lg[static_cast<std::size_t>(std::min(kGrid - 1, best + 1))];
    double best_lg = lg[static_cast<std::size_t>(best)], best_ev = ev[static_cast<std::size_t>(best)];
    Vector10d best_x = xs[static_cast<std::size_t>(best)];
    const double r = 0.5 * (std::sqrt(5.0) - 1.0);
    double a = hi - r * (hi - lo), b = lo + r * (hi - lo);
    x = best_x;
    double fa = log_evidence(std::pow(10.0, a), x, false, cc);
    Vector10d xa = x;
    double fb = log_evidence(std::pow(10.0, b), x, false, cc);
    Vector10d xb = x;
    for (int it = 0; it < 12 && hi - lo > 0.01; ++it) {
      if (fa > fb) {
        hi = b;
        b = a;
        fb = fa;
        xb = xa;
        a = hi - r * (hi - lo);
        x = xb;
        fa = log_evidence(std::pow(10.0, a), x, false, cc);
        xa = x;
      } else {
        lo = a;
        a = b;
        fa = fb;
        xa = xb;
        b = lo + r * (hi - lo);
        x = xa;
        fb = log_evidence(std::pow(10.0, b), x, false, cc);
        xb = x;
      }
    }
    if (fa > best_ev) {
      best_ev = fa;
      best_lg = a;
      best_x = xa;
    }
    if (fb > best_ev) {
      best_ev = fb;
      best_lg = b;
      best_x = xb;
    }
    // The mode at the chosen γ, centred afresh from its stored iterate.
    psi = best_x;
    double e = log_evidence(std::pow(10.0, best_lg), psi, false, c);
    out.log_evidence = e;
    out.prior_weight_by_evidence = true;
  }
  out.converged = c.ok;
  if (prior) {
    out.prior_weight = p.gamma;
    out.prior_information = p.gamma * (D.cwiseInverse().asDiagonal() * c.H_logdet * D.cwiseInverse().asDiagonal());
  }

  Vector10d phi = psi.cwiseProduct(D);
  const Mat4 J_opt = ScaledPseudoInertia(psi);
  for (double eps = 1e-14; !InertialParameters(phi).CheckConsistency().consistent() && eps <= 1.0; eps *= 10.0) {
    phi = InertialParameters::FromPseudoInertia(J_opt + eps * J_opt.norm() * Mat4::Identity()).vector().cwiseProduct(D);
  }
  out.theta.template head<kNumInertialParams>() = phi;
  if constexpr (N == kNumBiasedParams) {
    out.theta.template tail<kNumBiasParams>() = theta_hat.template tail<kNumBiasParams>() - Kb * (phi - phi_hat);
  }
  const ParamVector<N> move = out.theta - theta_hat;
  out.chi_square = std::max(0.0, move.dot(Asym * move));
  const Mat4 J_phi = InertialParameters(phi).PseudoInertia();
  out.margin = margin_of(ScaledPseudoInertia(phi.cwiseQuotient(D)));
  out.bounds_margin = bounds_margin(J_phi);
  out.riemannian_distance = PseudoInertiaDistance(J_hat_phi, J_phi);
  if (prior) {
    out.prior_divergence = LogDetDivergence(J_phi, J0);
    out.prior_distance = PseudoInertiaDistance(J0, J_phi);
  }
  return out;
}

template InteriorSolution<kNumInertialParams> InteriorEstimate<kNumInertialParams>(
    const Vector10d&, const ParamMatrix<kNumInertialParams>&, const std::optional<BoundingVolume>&,
    const InteriorEstimateOptions&, const std::optional<PseudoInertiaPrior>&);
template InteriorSolution<kNumBiasedParams> InteriorEstimate<kNumBiasedParams>(
    const Vector16d&, const ParamMatrix<kNumBiasedParams>&, const std::optional<BoundingVolume>&,
    const InteriorEstimateOptions&, const std::optional<PseudoInertiaPrior>&);

}  // namespace heft
