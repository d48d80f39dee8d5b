#include "heft/estimation/bounded_estimation.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <chrono>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "heft/estimation/batch_least_squares.hpp"
#include "heft/estimation/consistent_estimation.hpp"
#include "heft/inertia/inertial_parameters.hpp"
#include "heft/model/regressor.hpp"
#include "support/test_payloads.hpp"

namespace heft {
namespace {

using Mat10 = ParamMatrix<10>;

/// The information matrix (1/σ² units) of a noise-free trajectory of `payload` with σ = 0.05 N,
/// 0.0025 N·m per channel times `noise_scale`.
template <int N>
ParamMatrix<N> Information(const RigidPayload& payload, std::size_t samples, std::uint64_t seed, double noise_scale) {
  BatchLeastSquaresOptions o;
  o.reweight = false;
  o.channel_sigma << 0.05, 0.05, 0.05, 0.0025, 0.0025, 0.0025;
  o.channel_sigma *= noise_scale;
  BatchLeastSquares<N> batch(o);
  RegressorMatrix<N> Y;
  for (const auto& s : test::TrajectorySamples(payload, samples, 200.0, seed, 0.0, 0.0, seed + 1000, Vec6::Zero())) {
    Regressor<N>(s.motion, Y);
    EXPECT_EQ(batch.Update(Y, s.wrench), UpdateStatus::kOk);
  }
  return batch.information();
}

/// A box-shaped payload: a uniform box of half extents h centred at c (sensor frame), mass m.
RigidPayload BoxPayload(double m, const Vec3& c, const Vec3& h) {
  RigidPayload p;
  p.mass = m;
  p.p_SoCm_S = c;
  const Vec3 s = h.array().square();  // I_xx = m/3·(h_y² + h_z²) for half extents
  p.I_Cm_S = (m / 3.0 * Vec3(s.y() + s.z(), s.x() + s.z(), s.x() + s.y())).asDiagonal();
  return p;
}

InertialParameters FromPayload(const RigidPayload& p) {
  return InertialParameters::FromMassComInertia(p.mass, p.p_SoCm_S, p.I_Cm_S);
}

Vector10d PhiOf(const RigidPayload& p) { return FromPayload(p).vector(); }

/// The objective in φ, written from the definition (independent of the solver's scaled coordinates):
/// ½(φ − φ̂)ᵀA(φ − φ̂) − μ(log det J(φ) + Σ log tr(J(φ)Q_k)); +∞ outside.
double Objective(const Vector10d& phi, const Vector10d& phi_hat, const Mat10& A, const BoundingVolume* b, double mu) {
  const Mat4 J = InertialParameters(phi).PseudoInertia();
  const Eigen::LLT<Mat4> llt(J);
  if (llt.info() != Eigen::Success) return INFINITY;
  double logdet = 0.0;
  for (int i = 0; i < 4; ++i) logdet += 2.0 * std::log(llt.matrixLLT()(i, i));
  double f = 0.5 * (phi - phi_hat).dot(A * (phi - phi_hat)) - mu * logdet;
  for (int k = 0; b && k < b->QuadricCount(); ++k) {
    const double s = (J * b->Quadric(k)).trace();
    if (!(s > 0)) return INFINITY;
    f -= mu * std::log(s);
  }
  return f;
}

/// Its gradient, from the definition: ∂/∂φ_i = (A(φ − φ̂))_i − μ(tr(J⁻¹E_i) + Σ tr(E_i Q_k)/tr(J Q_k)).
Vector10d Gradient(const Vector10d& phi, const Vector10d& phi_hat, const Mat10& A, const BoundingVolume* b, double mu) {
  const Mat4 J = InertialParameters(phi).PseudoInertia();
  const Mat4 K = J.inverse();
  Vector10d g = A * (phi - phi_hat);
  for (int i = 0; i < 10; ++i) {
    g[i] -= mu * (K * PseudoInertiaBasis(i)).trace();
    for (int k = 0; b && k < b->QuadricCount(); ++k) {
      g[i] -= mu * (PseudoInertiaBasis(i) * b->Quadric(k)).trace() / (J * b->Quadric(k)).trace();
    }
  }
  return g;
}

TEST(BoundedEstimation, ParseBoundsReadsBoxAndEllipsoid) {
  const BoundingVolume b = ParseBounds("box:-0.1,-0.02,0,0.3,0.02,0.05");
  EXPECT_EQ(b.kind, BoundingVolume::Kind::kBox);
  EXPECT_TRUE(b.center.isApprox(Vec3(0.1, 0.0, 0.025)));
  EXPECT_TRUE(b.half_extents.isApprox(Vec3(0.2, 0.02, 0.025)));
  const BoundingVolume e = ParseBounds("ellipsoid:0.1,0,0.02,0.2,0.05,0.03");
  EXPECT_EQ(e.kind, BoundingVolume::Kind::kEllipsoid);
  EXPECT_TRUE(e.center.isApprox(Vec3(0.1, 0.0, 0.02)));
  EXPECT_TRUE(e.half_extents.isApprox(Vec3(0.2, 0.05, 0.03)));
  EXPECT_TRUE(ParseBounds(b.ToString()).center.isApprox(b.center));
  EXPECT_TRUE(ParseBounds(e.ToString()).half_extents.isApprox(e.half_extents));
}

/// Every malformed field is named in the error.
TEST(BoundedEstimation, ParseBoundsNamesEveryMalformedField) {
  auto message = [](const std::string& spec) {
    try {
      ParseBounds(spec);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("sphere:0,0,0,1,1,1").find("field 'kind'"), std::string::npos);
  EXPECT_NE(message("box").find("expected 'box:xmin"), std::string::npos);
  EXPECT_NE(message("box:0,0,0,1,1").find("expected 6 comma-separated fields"), std::string::npos);
  EXPECT_NE(message("box:0,0,0,1,1,1,1").find("got 7"), std::string::npos);
  const char* box[6] = {"xmin", "ymin", "zmin", "xmax", "ymax", "zmax"};
  const char* ell[6] = {"cx", "cy", "cz", "ax", "ay", "az"};
  for (int i = 0; i < 6; ++i) {
    for (const char* bad : {"abc", "", "1e999", "nan", "0.1m"}) {
      std::vector<std::string> f = {"-1", "-1", "-1", "1", "1", "1"};
      f[static_cast<std::size_t>(i)] = bad;
      std::string spec = "box:" + f[0] + "," + f[1] + "," + f[2] + "," + f[3] + "," + f[4] + "," + f[5];
      EXPECT_NE(message(spec).find(std::string("field '") + box[i] + "'"), std::string::npos) << spec << ": " << message(spec);
      spec = "ellipsoid:" + f[0] + "," + f[1] + "," + f[2] + "," + f[3] + "," + f[4] + "," + f[5];
      EXPECT_NE(message(spec).find(std::string("field '") + ell[i] + "'"), std::string::npos) << spec << ": " << message(spec);
    }
  }
  for (int i = 0; i < 3; ++i) {
    std::vector<std::string> f = {"-1", "-1", "-1", "1", "1", "1"};
    f[static_cast<std::size_t>(i + 3)] = "-1";  // max == min
    const std::string spec = "box:" + f[0] + "," + f[1] + "," + f[2] + "," + f[3] + "," + f[4] + "," + f[5];
    EXPECT_NE(message(spec).find(std::string("field '") + box[i + 3] + "': must exceed"), std::string::npos) << message(spec);
    f = {"0", "0", "0", "1", "1", "1"};
    f[static_cast<std::size_t>(i + 3)] = "0";
    const std::string es = "ellipsoid:" + f[0] + "," + f[1] + "," + f[2] + "," + f[3] + "," + f[4] + "," + f[5];
    EXPECT_NE(message(es).find(std::string("field '") + ell[i + 3] + "': semi-axis must be positive"), std::string::npos)
        << message(es);
  }
}

/// tr(J·Q) against its definition Σ m_i·q(x_i) over a point cloud, and the sign inside / outside.
TEST(BoundedEstimation, QuadricMatchesItsDefinitionOnPointClouds) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (const BoundingVolume& b : {BoundingVolume::Box(Vec3(-0.1, 0.0, -0.03), Vec3(0.25, 0.04, 0.02)),
                                  BoundingVolume::Ellipsoid(Vec3(0.05, -0.02, 0.01), Vec3(0.2, 0.03, 0.05))}) {
    for (double spread : {0.9, 2.0}) {  // inside the volume, and mostly outside
      Mat4 J = Mat4::Zero();
      std::vector<double> sums(static_cast<std::size_t>(b.QuadricCount()), 0.0);
      for (int n = 0; n < 200; ++n) {
        Vec3 x;
        do {
          x = b.center + spread * Vec3(u(rng), u(rng), u(rng)).cwiseProduct(b.half_extents);
        } while (spread < 1.0 && !b.Contains(x));
        const double m = 0.01 + 0.01 * (u(rng) + 1.0);
        Eigen::Vector4d y(x.x(), x.y(), x.z(), 1.0);
        J += m * y * y.transpose();
        for (int k = 0; k < b.QuadricCount(); ++k) {
          double q = 1.0;
          const Vec3 d = (x - b.center).cwiseQuotient(b.half_extents);
          q -= b.kind == BoundingVolume::Kind::kBox ? d[k] * d[k] : d.squaredNorm();
          sums[static_cast<std::size_t>(k)] += m * q;
        }
      }
      for (int k = 0; k < b.QuadricCount(); ++k) {
        EXPECT_NEAR((J * b.Quadric(k)).trace(), sums[static_cast<std::size_t>(k)], 1e-12);
        if (spread < 1.0) EXPECT_GT((J * b.Quadric(k)).trace(), 0.0);
      }
      if (spread > 1.0) {  // uniform over 2x: E[d²] = 4/3 per axis
        double worst = INFINITY;
        for (double s : sums) worst = std::min(worst, s);
        EXPECT_LT(worst, 0.0) << "a cloud spread 2x the volume must violate a bound";
      }
    }
  }
}

/// A strictly feasible estimate is returned bit for bit, as ProjectToConsistent returns it.
TEST(BoundedEstimation, FeasibleEstimateIsReturnedUnchanged) {
  const RigidPayload p = BoxPayload(0.4, Vec3(0.05, 0.0, 0.02), Vec3(0.1, 0.02, 0.03));
  const Mat10 A = Information<10>(p, 2000, 11, 1.0);
  const Vector10d phi = PhiOf(p);
  const BoundingVolume b = BoundingVolume::Box(Vec3(-0.06, -0.03, -0.02), Vec3(0.16, 0.03, 0.06));
  for (const std::optional<BoundingVolume>& bounds : {std::optional<BoundingVolume>(), std::optional<BoundingVolume>(b)}) {
    const InteriorSolution<10> s = InteriorEstimate<10>(phi, A, bounds);
    EXPECT_TRUE(s.unchanged);
    EXPECT_EQ(s.theta, phi);
    EXPECT_EQ(s.theta, ProjectToConsistent<10>(phi, A).theta);
    EXPECT_GT(s.margin, 0.0);
    EXPECT_EQ(s.chi_square, 0.0);
  }
}

/// An estimate outside the bounds: the result is strictly feasible, stationary for the barrier
/// objective (gradient from its definition, and finite differences), a minimum along random
/// directions, and within ν·μ of the constrained optimum's negative log-likelihood.
TEST(BoundedEstimation, InfeasibleEstimateSatisfiesKktAndGapBound) {
  const RigidPayload p = BoxPayload(0.3, Vec3(0.08, 0.0, 0.01), Vec3(0.12, 0.015, 0.02));
  const BoundingVolume box = BoundingVolume::Box(Vec3(-0.05, -0.016, -0.011), Vec3(0.21, 0.016, 0.031));
  const BoundingVolume ell = BoundingVolume::Ellipsoid(Vec3(0.08, 0.0, 0.01), Vec3(0.21, 0.026, 0.035));
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal;
  for (const BoundingVolume& b : {box, ell}) {
    for (double noise : {1.0, 10.0}) {
      const Mat10 A = Information<10>(p, 1000, 21, noise);
      // Inflate the second moments 3x (outside every slab / the ellipsoid), and shift the COM.
      InertialParameters bad = FromPayload(p);
      Mat4 J = bad.PseudoInertia();
      J.topLeftCorner<3, 3>() *= 3.0;
      const Vector10d phi_hat = InertialParameters::FromPseudoInertia(J).vector();
      const InteriorSolution<10> s = InteriorEstimate<10>(phi_hat, A, b);
      ASSERT_FALSE(s.unchanged);
      EXPECT_TRUE(s.converged);
      const Vector10d phi = s.theta;
      const Mat4 Jr = InertialParameters(phi).PseudoInertia();
      EXPECT_GT(Eigen::SelfAdjointEigenSolver<Mat4>(Jr).eigenvalues()[0], 0.0);
      for (int k = 0; k < b.QuadricCount(); ++k) EXPECT_GT((Jr * b.Quadric(k)).trace(), 0.0);
      EXPECT_GT(s.margin, 0.0);
      EXPECT_GT(s.bounds_margin, 0.0);
      EXPECT_TRUE(InertialParameters(phi).CheckConsistency().consistent());
      EXPECT_TRUE(b.Contains(InertialParameters(phi).com()));

      // Stationarity, in the scaled metric (each component relative to the size of its terms).
      const Vector10d g = Gradient(phi, phi_hat, A, &b, 1.0);
      const Vector10d D = (Vector10d() << 1, 0.1, 0.1, 0.1, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01).finished();
      const Vector10d ga = (A * (phi - phi_hat)).cwiseProduct(D).cwiseAbs();
      EXPECT_LT(g.cwiseProduct(D).norm(), 1e-6 * std::max(1.0, ga.norm())) << g.transpose();
      // Finite differences of the objective agree with that gradient.
      // The step is halved until the central difference settles: near an active bound the barrier's
      // curvature is large (its slack small), so the first step may be too coarse.
      for (int i = 0; i < 10; ++i) {
        auto central = [&](double h) {
          Vector10d e = Vector10d::Zero();
          e[i] = h;
          return (Objective(phi + e, phi_hat, A, &b, 1.0) - Objective(phi - e, phi_hat, A, &b, 1.0)) / (2 * h);
        };
        double h = 1e-5 * D[i];
        double fd = central(h);
        for (int halving = 0; halving < 40; ++halving) {
          const double next = central(h / 4);
          const bool settled = std::isfinite(fd) && std::abs(next - fd) < 1e-3 * std::abs(next) + 1e-3 * std::max(1.0, ga.norm()) / D[i];
          fd = next;
          h /= 4;
          if (settled) break;
        }
        EXPECT_NEAR(fd * D[i], g[i] * D[i], 1e-2 * std::max(1.0, ga.norm())) << "component " << i << ", h " << h;
      }
      // A minimum: no random small step lowers it.
      const double f0 = Objective(phi, phi_hat, A, &b, 1.0);
      for (int trial = 0; trial < 50; ++trial) {
        Vector10d v;
        for (int i = 0; i < 10; ++i) v[i] = normal(rng) * D[i] * 1e-4;
        EXPECT_GE(Objective(phi + v, phi_hat, A, &b, 1.0), f0 - 1e-9 * std::abs(f0));
      }
      // Gap: the negative log-likelihood exceeds the (near-)constrained optimum's by at most ν·μ.
      InteriorEstimateOptions tight;
      tight.barrier_weight = 1e-6;
      const InteriorSolution<10> opt = InteriorEstimate<10>(phi_hat, A, b, tight);
      const double nu = 4.0 + b.QuadricCount();
      EXPECT_LE(0.5 * s.chi_square, 0.5 * opt.chi_square + nu * 1.0 + 1e-6 * opt.chi_square);
      EXPECT_GE(0.5 * s.chi_square, 0.5 * opt.chi_square - nu * 1e-6 - 1e-9 * opt.chi_square);
    }
  }
}

/// Without bounds and with a vanishing barrier weight the estimate tends to the existing projection
/// (the same constrained maximum likelihood, solved by a different path).
TEST(BoundedEstimation, SmallBarrierWeightReproducesTheProjection) {
  std::mt19937_64 rng(9);
  int compared = 0;
  for (int trial = 0; trial < 20 && compared < 5; ++trial) {
    const RigidPayload p = BoxPayload(0.1, Vec3(0.03, 0.01, 0.0), Vec3(0.1, 0.004, 0.004));
    const Mat10 A = Information<10>(p, 400, 100 + static_cast<std::uint64_t>(trial), 20.0);
    // A noisy estimate: the truth plus a draw from N(0, A⁻¹).
    const Eigen::LLT<Mat10> llt(A);
    Vector10d z;
    for (int i = 0; i < 10; ++i) z[i] = std::normal_distribution<double>()(rng);
    const Vector10d phi_hat = PhiOf(p) + llt.matrixU().solve(z);
    if (InertialParameters(phi_hat).CheckConsistency().consistent()) continue;
    ++compared;
    InteriorEstimateOptions o;
    o.barrier_weight = 1e-7;
    const InteriorSolution<10> s = InteriorEstimate<10>(phi_hat, A, std::nullopt, o);
    const ConsistentSolution<10> proj = ProjectToConsistent<10>(phi_hat, A);
    ASSERT_TRUE(s.converged);
    // Same cost to within the gap bound ν·μ (½χ² units), and the same point in the A metric.
    EXPECT_NEAR(0.5 * s.chi_square, 0.5 * proj.distance * proj.distance, 4e-7 + 1e-6 * s.chi_square);
    const Vector10d d = s.theta - proj.theta;
    EXPECT_LT(std::sqrt(d.dot(A * d)), 0.05 * std::max(1.0, proj.distance));
    // At μ = 1 the estimate sits strictly inside, with a larger margin than the projection's.
    const InteriorSolution<10> interior = InteriorEstimate<10>(phi_hat, A, std::nullopt);
    const Mat4 Jp = InertialParameters(Vector10d(proj.theta)).PseudoInertia();
    const Eigen::SelfAdjointEigenSolver<Mat4> ep(Jp);
    const Eigen::SelfAdjointEigenSolver<Mat4> ei(InertialParameters(Vector10d(interior.theta)).PseudoInertia());
    EXPECT_GT(ei.eigenvalues()[0] / ei.eigenvalues()[3], ep.eigenvalues()[0] / ep.eigenvalues()[3]);
  }
  EXPECT_EQ(compared, 5);
}

/// With 16 parameters the offsets follow φ as their conditional optimum, and the φ part equals the
/// 10-parameter solve on the Schur complement.
TEST(BoundedEstimation, OffsetsAreEliminated) {
  const RigidPayload p = BoxPayload(0.3, Vec3(0.08, 0.0, 0.01), Vec3(0.12, 0.015, 0.02));
  const BoundingVolume box = BoundingVolume::Box(Vec3(-0.05, -0.016, -0.011), Vec3(0.21, 0.016, 0.031));
  const ParamMatrix<16> A = Information<16>(p, 1000, 31, 1.0);
  Mat4 J = FromPayload(p).PseudoInertia();
  J.topLeftCorner<3, 3>() *= 3.0;
  Vector16d theta_hat;
  theta_hat << InertialParameters::FromPseudoInertia(J).vector(), 0.1, -0.2, 0.05, 0.01, 0.0, -0.01;
  const InteriorSolution<16> s = InteriorEstimate<16>(theta_hat, A, box);
  const Mat10 Ared = A.topLeftCorner<10, 10>() - A.topRightCorner<10, 6>() *
                                                     A.bottomRightCorner<6, 6>().ldlt().solve(A.bottomLeftCorner<6, 10>());
  const InteriorSolution<10> r = InteriorEstimate<10>(theta_hat.head<10>(), Ared, box);
  const Vector10d d = s.theta.head<10>() - r.theta;
  EXPECT_LT(std::sqrt(std::abs(d.dot(Ared * d))), 1e-3);
  // The offsets' gradient block vanishes: A_bφ(φ − φ̂) + A_bb(b − b̂) = 0.
  const Vector16d move = s.theta - theta_hat;
  const Vec6 gb = A.bottomRows<6>() * move;
  EXPECT_LT(gb.norm(), 1e-6 * (A.bottomRightCorner<6, 6>() * move.tail<6>()).norm() + 1e-9);
}

TEST(BoundedEstimation, RiemannianDistanceIsAffineInvariantAndZeroOnItself) {
  const RigidPayload p = BoxPayload(0.3, Vec3(0.08, 0.0, 0.01), Vec3(0.12, 0.015, 0.02));
  const Mat4 P = FromPayload(p).PseudoInertia();
  EXPECT_NEAR(PseudoInertiaDistance(P, P), 0.0, 1e-12);
  // 2·P: every eigenvalue of P⁻¹·2P is 2, distance √(½·4·log²2) = √2·log 2.
  EXPECT_NEAR(PseudoInertiaDistance(P, 2.0 * P), std::sqrt(2.0) * std::log(2.0), 1e-12);
  Mat4 X = Mat4::Identity();
  X(0, 3) = 0.3;
  X(1, 2) = -0.2;
  EXPECT_NEAR(PseudoInertiaDistance(X * P * X.transpose(), X * (3.0 * P) * X.transpose()),
              PseudoInertiaDistance(P, 3.0 * P), 1e-10);
  EXPECT_TRUE(std::isnan(PseudoInertiaDistance(P, -P)));
}

/// The solve is fast: median of many solves well under the 5 ms budget.
TEST(BoundedEstimation, SolveTakesWellUnderFiveMilliseconds) {
  const RigidPayload p = BoxPayload(0.3, Vec3(0.08, 0.0, 0.01), Vec3(0.12, 0.015, 0.02));
  const BoundingVolume box = BoundingVolume::Box(Vec3(-0.05, -0.016, -0.011), Vec3(0.21, 0.016, 0.031));
  const Mat10 A = Information<10>(p, 1000, 21, 1.0);
  Mat4 J = FromPayload(p).PseudoInertia();
  J.topLeftCorner<3, 3>() *= 3.0;
  const Vector10d phi_hat = InertialParameters::FromPseudoInertia(J).vector();
  std::vector<double> ms;
  for (int i = 0; i < 21; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const InteriorSolution<10> s = InteriorEstimate<10>(phi_hat, A, box);
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    ASSERT_TRUE(s.converged);
  }
  std::sort(ms.begin(), ms.end());
  EXPECT_LT(ms[ms.size() / 2], 5.0);
  std::printf("interior estimate with a box: median %.3f ms\n", ms[ms.size() / 2]);
}

}  // namespace
}  // namespace heft

namespace heft {
namespace {

/// The MAP objective from its definition: ½(φ − φ̂)ᵀA(φ − φ̂) + γ·D(J ‖ J₀) − μ·Σ log tr(J·Q_k).
double MapObjective(const Vector10d& phi, const Vector10d& phi_hat, const Mat10& A, const BoundingVolume* b,
                    double gamma, const Mat4& J0) {
  const Mat4 J = InertialParameters(phi).PseudoInertia();
  const double d = LogDetDivergence(J, J0);
  if (!std::isfinite(d)) return INFINITY;
  double f = 0.5 * (phi - phi_hat).dot(A * (phi - phi_hat)) + gamma * d;
  for (int k = 0; b && k < b->QuadricCount(); ++k) {
    const double s = (J * b->Quadric(k)).trace();
    if (!(s > 0)) return INFINITY;
    f -= std::log(s);
  }
  return f;
}

/// Its gradient: A(φ − φ̂) + γ·(tr(J₀⁻¹Eᵢ) − tr(J⁻¹Eᵢ)) − Σ tr(EᵢQ_k)/tr(JQ_k).
Vector10d MapGradient(const Vector10d& phi, const Vector10d& phi_hat, const Mat10& A, const BoundingVolume* b,
                      double gamma, const Mat4& J0) {
  const Mat4 J = InertialParameters(phi).PseudoInertia();
  const Mat4 K = J.inverse(), K0 = J0.inverse();
  Vector10d g = A * (phi - phi_hat);
  for (int i = 0; i < 10; ++i) {
    g[i] += gamma * ((K0 * PseudoInertiaBasis(i)).trace() - (K * PseudoInertiaBasis(i)).trace());
    for (int k = 0; b && k < b->QuadricCount(); ++k) {
      g[i] -= (PseudoInertiaBasis(i) * b->Quadric(k)).trace() / (J * b->Quadric(k)).trace();
    }
  }
  return g;
}

TEST(BoundedEstimation, LogDetDivergenceIsZeroAtTheNominalAndAffineInvariant) {
  const Mat4 J0 = FromPayload(BoxPayload(0.4, Vec3(0.05, 0.0, 0.02), Vec3(0.1, 0.02, 0.03))).PseudoInertia();
  const Mat4 J = FromPayload(BoxPayload(0.5, Vec3(0.04, 0.01, 0.02), Vec3(0.08, 0.03, 0.03))).PseudoInertia();
  EXPECT_NEAR(LogDetDivergence(J0, J0), 0.0, 1e-12);
  EXPECT_GT(LogDetDivergence(J, J0), 0.0);
  Mat4 S = Mat4::Identity();
  S.topLeftCorner<3, 3>() = Eigen::AngleAxisd(0.7, Vec3(1, 1, 0).normalized()).toRotationMatrix() * 2.0;
  S.topRightCorner<3, 1>() = Vec3(0.1, -0.2, 0.3);
  EXPECT_NEAR(LogDetDivergence(S * J * S.transpose(), S * J0 * S.transpose()), LogDetDivergence(J, J0), 1e-9);
  EXPECT_TRUE(std::isinf(LogDetDivergence(-J, J0)));
}

/// With a stated weight the MAP estimate is strictly inside, stationary for the objective written
/// from its definition, a minimum along random directions; a large weight gives the nominal, and
/// a feasible estimate is no longer returned unchanged.
TEST(BoundedEstimation, MapWithStatedWeightIsStationaryAndTendsToTheNominal) {
  const RigidPayload p = BoxPayload(0.3, Vec3(0.08, 0.0, 0.01), Vec3(0.12, 0.015, 0.02));
  const BoundingVolume box = BoundingVolume::Box(Vec3(-0.05, -0.016, -0.011), Vec3(0.21, 0.016, 0.031));
  const Mat4 J0 = FromPayload(BoxPayload(0.33, Vec3(0.07, 0.0, 0.01), Vec3(0.11, 0.012, 0.018))).PseudoInertia();
  const Vector10d D = (Vector10d() << 1, 0.1, 0.1, 0.1, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01).finished();
  std::mt19937_64 rng(17);
  std::normal_distribution<double> normal;
  const Mat10 A = Information<10>(p, 1000, 21, 10.0);
  Mat4 Jbad = FromPayload(p).PseudoInertia();
  Jbad.topLeftCorner<3, 3>() *= 3.0;
  const Vector10d phi_out = InertialParameters::FromPseudoInertia(Jbad).vector();  // outside the box
  for (const BoundingVolume* b : {static_cast<const BoundingVolume*>(nullptr), &box}) {
    for (double gamma : {0.5, 30.0}) {
      PseudoInertiaPrior prior;
      prior.nominal = J0;
      prior.weight = gamma;
      const std::optional<BoundingVolume> bounds = b ? std::optional<BoundingVolume>(*b) : std::nullopt;
      const InteriorSolution<10> s = InteriorEstimate<10>(phi_out, A, bounds, {}, prior);
      ASSERT_TRUE(s.converged);
      EXPECT_FALSE(s.unchanged);
      EXPECT_EQ(s.prior_weight, gamma);
      EXPECT_FALSE(s.prior_weight_by_evidence);
      const Vector10d phi = s.theta;
      EXPECT_GT(s.margin, 0.0);
      if (b) {
        for (int k = 0; k < 3; ++k) EXPECT_GT((InertialParameters(phi).PseudoInertia() * b->Quadric(k)).trace(), 0.0);
      }
      const Vector10d g = MapGradient(phi, phi_out, A, b, gamma, J0);
      const Vector10d ga = (A * (phi - phi_out)).cwiseProduct(D).cwiseAbs();
      EXPECT_LT(g.cwiseProduct(D).norm(), 1e-6 * std::max(1.0, ga.norm())) << "gamma " << gamma << ": " << g.transpose();
      const double f0 = MapObjective(phi, phi_out, A, b, gamma, J0);
      for (int trial = 0; trial < 50; ++trial) {
        Vector10d v;
        for (int i = 0; i < 10; ++i) v[i] = normal(rng) * D[i] * 1e-4;
        EXPECT_GE(MapObjective(phi + v, phi_out, A, b, gamma, J0), f0 - 1e-9 * std::abs(f0));
      }
      EXPECT_NEAR(s.prior_divergence, LogDetDivergence(InertialParameters(phi).PseudoInertia(), J0), 1e-9);
    }
  }
  // A feasible estimate moves too (towards the nominal), and an overwhelming weight gives the nominal.
  PseudoInertiaPrior strong;
  strong.nominal = J0;
  strong.weight = 1e12;
  const InteriorSolution<10> s = InteriorEstimate<10>(PhiOf(p), A, std::nullopt, {}, strong);
  EXPECT_FALSE(s.unchanged);
  EXPECT_LT(PseudoInertiaDistance(InertialParameters(Vector10d(s.theta)).PseudoInertia(), J0), 1e-3);
  // A unit-mass shape scaled by the estimate's mass.
  PseudoInertiaPrior shape;
  shape.nominal = J0 / J0(3, 3);
  shape.scale_by_mass = true;
  shape.weight = 1e12;
  const InteriorSolution<10> scaled = InteriorEstimate<10>(PhiOf(p), A, std::nullopt, {}, shape);
  EXPECT_NEAR(scaled.prior_nominal(3, 3), p.mass, 1e-12);
  EXPECT_NEAR(scaled.theta[kMass], p.mass, 1e-6 * p.mass);
}

/// The evidence chooses a large weight when the nominal is the truth's shape and a small one when
/// it is not; with the true shape the MAP is closer to the truth than the unconstrained estimate.
TEST(BoundedEstimation, EvidenceWeighsATrueShapeAboveAWrongOne) {
  const RigidPayload p = BoxPayload(0.3, Vec3(0.08, 0.0, 0.01), Vec3(0.12, 0.015, 0.02));
  const Mat4 Jt = FromPayload(p).PseudoInertia();
  const Mat4 right = Jt / p.mass;
  Mat4 wrong = FromPayload(BoxPayload(1.0, Vec3(0.08, 0.0, 0.01), Vec3(0.04, 0.04, 0.04))).PseudoInertia();  // a cube
  const BoundingVolume box = BoundingVolume::Box(Vec3(-0.04, -0.015, -0.01), Vec3(0.2, 0.015, 0.03));
  std::mt19937_64 rng(23);
  int closer = 0, heavier = 0;
  const int runs = 10;
  for (int run = 0; run < runs; ++run) {
    const Mat10 A = Information<10>(p, 1000, 300 + static_cast<std::uint64_t>(run), 10.0);
    const Eigen::LLT<Mat10> llt(A);
    Vector10d z;
    for (int i = 0; i < 10; ++i) z[i] = std::normal_distribution<double>()(rng);
    const Vector10d phi_hat = PhiOf(p) + llt.matrixU().solve(z);
    PseudoInertiaPrior pr, pw;
    pr.nominal = right;
    pw.nominal = wrong;
    pr.scale_by_mass = pw.scale_by_mass = true;
    const InteriorSolution<10> sr = InteriorEstimate<10>(phi_hat, A, box, {}, pr);
    const InteriorSolution<10> sw = InteriorEstimate<10>(phi_hat, A, box, {}, pw);
    EXPECT_TRUE(sr.prior_weight_by_evidence);
    EXPECT_TRUE(std::isfinite(sr.log_evidence));
    EXPECT_TRUE(sr.converged);
    EXPECT_TRUE(sw.converged);
    heavier += sr.prior_weight > 100.0 * sw.prior_weight ? 1 : 0;
    const double d_map = PseudoInertiaDistance(InertialParameters(Vector10d(sr.theta)).PseudoInertia(), Jt);
    const InteriorSolution<10> plain = InteriorEstimate<10>(phi_hat, A, box);
    const double d_plain = PseudoInertiaDistance(InertialParameters(Vector10d(plain.theta)).PseudoInertia(), Jt);
    closer += d_map < d_plain ? 1 : 0;
    // The wrong shape is not allowed to pull the estimate far from the data.
    EXPECT_LT(sw.chi_square, 30.0) << "run " << run;
  }
  EXPECT_EQ(heavier, runs);
  EXPECT_EQ(closer, runs);
}

}  // namespace
}  // namespace heft

#include <cstdio>
#include <filesystem>

#include "heft/estimation/parameter_uncertainty.hpp"
#include "heft/model/synthetic_log.hpp"
#include "heft/pipeline/log_estimation.hpp"
#include "support/test_tmp.hpp"

namespace heft {
namespace {

/// Per-quantity coverage of value ± 1.96·std (mass, COM, six inertia elements about the COM).
struct Coverage {
  Eigen::Matrix<int, 10, 1> inside = Eigen::Matrix<int, 10, 1>::Zero();
  int runs = 0;
  void Add(const EstimationResult& r, const RigidPayload& p) {
    Vector10d truth, value, sd;
    truth << p.mass, p.p_SoCm_S, ElementsFromInertia(p.I_Cm_S);
    value << r.consistent_phi.mass(), r.consistent_phi.com(), ElementsFromInertia(r.consistent_phi.inertia_com());
    sd << r.uncertainty.mass, r.uncertainty.com, ElementsFromInertia(r.uncertainty.inertia_com);
    for (int i = 0; i < 10; ++i) inside[i] += std::abs(value[i] - truth[i]) <= kZ95 * sd[i];
    ++runs;
  }
  void Print(const char* what) const {
    const char* names[10] = {"m", "cx", "cy", "cz", "Ixx", "Ixy", "Ixz", "Iyy", "Iyz", "Izz"};
    std::printf("[ coverage ] %s, %d runs:", what, runs);
    for (int i = 0; i < 10; ++i) std::printf(" %s %.1f%%", names[i], runs ? 100.0 * inside[i] / runs : NAN);
    std::printf("\n");
  }
};

/// With --bounds, over 200 logs of each of two payloads (2 s at 1 kHz,
/// wrench noise 0.05 N, 0.0025 N·m; the regressor exact, as in LogEstimation's coverage test, so
/// that no errors-in-variables bias enters), the 95 % intervals of the runs where no constraint is
/// active (the reported estimate the estimator's own) hold the truth in 90–98 % of them for every
/// quantity. A compact box payload is never constrained; a thin rod (2 cm thick, 0.1 kg) sometimes is:
/// its constrained runs are counted and printed (their std is the unconstrained one propagated at
/// the moved estimate, documented in docs/accuracy.md, and the result's std.source says so).
TEST(BoundedEstimation, MonteCarloCoverageWhereNoConstraintIsActive) {
  const std::string log = heft::test::TestTmpPath("coverage.csv");
  struct Case {
    const char* name;
    RigidPayload payload;
    Vec3 c, h;
  };
  const Vec3 c1(0.03, 0.01, 0.06), h1(0.06, 0.04, 0.05);
  const Vec3 c2(0.08, 0.0, 0.02), h2(0.1, 0.01, 0.01);
  const Case cases[2] = {{"compact box, 0.8 kg", BoxPayload(0.8, c1, h1), c1, h1},
                         {"thin rod, 0.1 kg", BoxPayload(0.1, c2, h2), c2, h2}};
  Coverage free_all;
  for (const Case& k : cases) {
    Coverage free, constrained;
    std::string constrained_source;
    for (int run = 0; run < 200; ++run) {
      SyntheticLogOptions so;
      so.duration_s = 2.0;
      so.motion.seed = 5;
      so.noise_seed = 7000 + static_cast<std::uint64_t>(run);
      so.sigma_accel = so.sigma_gyro = so.sigma_angular_accel = 0.0;
      WriteSyntheticLog(log, k.payload, so);
      LogEstimationOptions o;
      o.bounds = BoundingVolume::Box(k.c - 1.2 * k.h, k.c + 1.2 * k.h);
      const EstimationResult r = EstimateFromLog(log, o);
      ASSERT_TRUE(r.uncertainty.available);
      if (r.projection.projected) {
        constrained.Add(r, k.payload);
        constrained_source = r.uncertainty.source;
      } else {
        free.Add(r, k.payload);
        free_all.Add(r, k.payload);
      }
    }
    free.Print((std::string(k.name) + ", no constraint active").c_str());
    constrained.Print((std::string(k.name) + ", a constraint active").c_str());
    if (constrained.runs > 0) {
      EXPECT_NE(constrained_source.find("a constraint is active"), std::string::npos) << constrained_source;
    }
    if (std::string(k.name).rfind("compact", 0) == 0) EXPECT_EQ(free.runs, 200);
  }
  free_all.Print("both payloads, no constraint active");
  ASSERT_GE(free_all.runs, 200);
  for (int i = 0; i < 10; ++i) {
    const double share = 100.0 * free_all.inside[i] / free_all.runs;
    EXPECT_GE(share, 90.0) << "quantity " << i;
    EXPECT_LE(share, 98.0) << "quantity " << i;
  }
}

}  // namespace
}  // namespace heft
