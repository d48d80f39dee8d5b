// Internal to Robot (src/robot/robot*.cpp): the joint rotations and the Newton-Euler passes the
// kinematics, dynamics and mass-matrix translation units share. Not installed; no stable interface.
#pragma once

#include <cmath>

#include "heft/robot/robot.hpp"

namespace heft::robot_detail {

/// a × b in scalar arithmetic: for 3-vectors it beats Eigen's SSE version, which spends its time
/// shuffling (measured in bench/bench_robot.cpp).
inline Vec3 Cross(const Vec3& a, const Vec3& b) noexcept {
  return Vec3(a.y() * b.z() - a.z() * b.y(), a.z() * b.x() - a.x() * b.z(), a.x() * b.y() - a.y() * b.x());
}

/// cos and sin of n angles at once. Cody-Waite reduction by k·π/2 (π/2 split in 33 + 33 + 53 bits,
/// so that k·kPio2_1 and k·kPio2_2 are exact for |k| < 2²⁰) to r in [−π/4, π/4], then the Taylor
/// series of sin r to r¹⁷ and of cos r to r¹⁶ (coefficients ±1/n!, rounded; the first terms left
/// out are below 1e-19 on that interval), and the quadrant k mod 4 by exact arithmetic on k. No
/// branches and no calls, so the compiler runs two angles per SSE2 instruction and the outward
/// pass does not wait on libm's sincos joint by joint (measured: the RNEA ran 16–19 % faster).
/// Agrees with std::cos and std::sin to 2.3e-16 for |x| ≤ 1e5 (checked during development on 4
/// million random angles and near every multiple of π/4 up to ±500π; the robot tests check it only
/// through the algorithms); larger or non-finite angles are handed to std::cos and std::sin.
inline void SinCosBatch(const double* x, int n, double* c, double* s) noexcept {
  constexpr double kTwoOverPi = 0x1.45f306dc9c883p-1;
  constexpr double kPio2_1 = 0x1.921fb544p+0;       // π/2 to 33 bits: k·kPio2_1 exact for |k| < 2²⁰
  constexpr double kPio2_2 = 0x1.0b4611a6p-34;      // the next 33 bits
  constexpr double kPio2_3 = 0x1.3198a2e037073p-69; // the rest, to 53 bits
  constexpr double kRound = 0x1.8p52;               // x + kRound − kRound rounds x to an integer
  // sin r = r + r³·Σ kSin[t]·r^(2t), cos r = 1 + r²·Σ kCos[t]·r^(2t): kSin[t] = (−1)^(t+1)/(2t+3)!,
  // kCos[t] = (−1)^(t+1)/(2t+2)!.
  constexpr double kSin[8] = {-0.16666666666666666, 0.008333333333333333, -0.0001984126984126984, 2.7557319223985893e-06,
                              -2.505210838544172e-08, 1.6059043836821613e-10, -7.647163731819816e-13, 2.8114572543455206e-15};
  constexpr double kCos[8] = {-0.5, 0.041666666666666664, -0.001388888888888889, 2.48015873015873e-05,
                              -2.755731922398589e-07, 2.08767569878681e-09, -1.1470745597729725e-11, 4.779477332387385e-14};
  for (int i = 0; i < n; ++i) {
    const double k = (x[i] * kTwoOverPi + kRound) - kRound;
    const double r = ((x[i] - k * kPio2_1) - k * kPio2_2) - k * kPio2_3;
    const double r2 = r * r;
    // Horner from the highest term; the coefficients are ±1/n!, correctly rounded.
    double ps = kSin[7], pc = kCos[7];
    for (int t = 6; t >= 0; --t) {
      ps = kSin[t] + r2 * ps;
      pc = kCos[t] + r2 * pc;
    }
    const double sr = r + r * r2 * ps;
    const double cr = 1.0 + r2 * pc;
    // Quadrant k mod 4 by exact arithmetic on the integer k: odd = k mod 2, j = ⌊k/2⌋ and its parity.
    const double half = 0.5 * k;
    const double odd = 2.0 * std::abs(half - ((half + kRound) - kRound));
    const double j = 0.5 * (k - odd);
    const double jhalf = 0.5 * j;
    const double jodd = 2.0 * std::abs(jhalf - ((jhalf + kRound) - kRound));
    const double cos_odd = jodd + odd - 2.0 * jodd * odd;  // parity of ⌊(k + 1)/2⌋
    s[i] = (1.0 - 2.0 * jodd) * ((1.0 - odd) * sr + odd * cr);
    c[i] = (1.0 - 2.0 * cos_odd) * ((1.0 - odd) * cr + odd * sr);
  }
  for (int i = 0; i < n; ++i) {
    if (!(std::abs(x[i]) <= 1e5)) {
      c[i] = std::cos(x[i]);
      s[i] = std::sin(x[i]);
    }
  }
}

/// The tilt Rx(α) of a DH joint: identity, Rx(±π/2) (a signed swap of y and z), or any other α.
/// |cos α| or |sin α| below kTiltSnap counts as zero: cos(π/2) rounds to 6e-17, not 0.
enum TiltKind : int { kNoTilt, kTiltPlusQuarter, kTiltMinusQuarter, kTiltGeneral };
constexpr double kTiltSnap = 1e-15;

/// The rotation R_PJ(q) of a DH joint. R_PJ0 is Rx(α)·Rz(θ0) in both DH conventions (standard: α
/// of the previous row, θ0 the row's offset; modified: the row's α and θ0; see the constructor), so
/// R_PJ(q) = Rx(α)·Rz(φ) with φ = θ0 + q (revolute) or θ0 (prismatic), applied as a planar rotation
/// and the tilt: 4 products per vector for the usual α of 0 and ±π/2, 8 otherwise, instead of the
/// 9 of a matrix product plus the 12 of forming R0·Rz(q).
template <int kTilt>
struct DhRotation {
  double c, s;    // cos φ, sin φ
  double ca, sa;  // cos α, sin α (used by kTiltGeneral only)

  /// R·v = Rx(α)·(Rz(φ)·v).
  Vec3 Times(const Vec3& v) const noexcept {
    const double ux = c * v.x() - s * v.y(), uy = s * v.x() + c * v.y();
    if constexpr (kTilt == kNoTilt) return Vec3(ux, uy, v.z());
    if constexpr (kTilt == kTiltPlusQuarter) return Vec3(ux, -v.z(), uy);
    if constexpr (kTilt == kTiltMinusQuarter) return Vec3(ux, v.z(), -uy);
    if constexpr (kTilt == kTiltGeneral) return Vec3(ux, ca * uy - sa * v.z(), sa * uy + ca * v.z());
  }
  /// Rᵀ·v = Rz(φ)ᵀ·(Rx(α)ᵀ·v).
  Vec3 TransposeTimes(const Vec3& v) const noexcept {
    double uy, uz;
    if constexpr (kTilt == kNoTilt) {
      uy = v.y();
      uz = v.z();
    } else if constexpr (kTilt == kTiltPlusQuarter) {
      uy = v.z();
      uz = -v.y();
    } else if constexpr (kTilt == kTiltMinusQuarter) {
      uy = -v.z();
      uz = v.y();
    } else {
      uy = ca * v.y() + sa * v.z();
      uz = ca * v.z() - sa * v.y();
    }
    return Vec3(c * v.x() + s * uy, c * uy - s * v.x(), uz);
  }
  /// The matrix [[c, −s, 0], [cα·s, cα·c, −sα], [sα·s, sα·c, cα]] (α snapped as above).
  void ToMatrix(Mat3& R) const noexcept {
    double cat = ca, sat = sa;
    if constexpr (kTilt == kNoTilt) {
      cat = 1.0;
      sat = 0.0;
    } else if constexpr (kTilt == kTiltPlusQuarter) {
      cat = 0.0;
      sat = 1.0;
    } else if constexpr (kTilt == kTiltMinusQuarter) {
      cat = 0.0;
      sat = -1.0;
    }
    R(0, 0) = c;
    R(1, 0) = cat * s;
    R(2, 0) = sat * s;
    R(0, 1) = -s;
    R(1, 1) = cat * c;
    R(2, 1) = sat * c;
    R(0, 2) = 0.0;
    R(1, 2) = -sat;
    R(2, 2) = cat;
  }
};

/// Calls body(rotation) with the DhRotation of the right tilt for cos φ, sin φ and the matrix
/// entries cos α = R(2, 2), sin α = −R(1, 2) (of R_PJ0 or of R_PJ(q): Rz(φ) leaves them alone).
template <class Matrix, class Body>
inline void VisitDhRotation(const Matrix& R, double c, double s, Body&& body) noexcept {
  const double ca = R(2, 2), sa = -R(1, 2);
  if (std::abs(sa) < kTiltSnap && ca > 0.0) {
    body(DhRotation<kNoTilt>{c, s, 1.0, 0.0});
  } else if (std::abs(ca) < kTiltSnap) {
    if (sa > 0.0) {
      body(DhRotation<kTiltPlusQuarter>{c, s, 0.0, 1.0});
    } else {
      body(DhRotation<kTiltMinusQuarter>{c, s, 0.0, -1.0});
    }
  } else {
    body(DhRotation<kTiltGeneral>{c, s, ca, sa});
  }
}

/// The DH joints' rotations: R_PJ0 = Rx(α)·Rz(θ0), cos(θ0 + q), sin(θ0 + q) by the sum rule from
/// R_PJ0(0, 0) = cos θ0, R_PJ0(0, 1) = −sin θ0 and the joint's cos q, sin q (1, 0 if prismatic).
struct DhRotations {
  template <class Matrix, class Body>
  static void VisitFixed(const Matrix& R0, double cq, double sq, Body&& body) noexcept {
    VisitDhRotation(R0, R0(0, 0) * cq + R0(0, 1) * sq, R0(0, 0) * sq - R0(0, 1) * cq, body);
  }
  /// From R_PJ(q) as DhRotation::ToMatrix wrote it.
  template <class Body>
  static void VisitMatrix(const Mat3& R, Body&& body) noexcept {
    VisitDhRotation(R, R(0, 0), -R(0, 1), body);
  }
};

/// Any joint rotation R_PJ(q) = R0·Rz(q), formed explicitly (joint-origin chains).
struct GeneralRotation {
  Mat3 R;
  Vec3 Times(const Vec3& v) const noexcept { return R * v; }
  Vec3 TransposeTimes(const Vec3& v) const noexcept { return R.transpose() * v; }
  void ToMatrix(Mat3& out) const noexcept { out = R; }
};

struct GeneralRotations {
  template <class Matrix, class Body>
  static void VisitFixed(const Matrix& R0, double cq, double sq, Body&& body) noexcept {
    GeneralRotation r;
    r.R.col(0) = cq * R0.col(0) + sq * R0.col(1);
    r.R.col(1) = cq * R0.col(1) - sq * R0.col(0);
    r.R.col(2) = R0.col(2);
    body(r);
  }
  template <class Body>
  static void VisitMatrix(const Mat3& R, Body&& body) noexcept {
    body(GeneralRotation{R});
  }
};

/// Joint k's offset p_PJ(q) from its parent's frame, and the cosine and sine of its rotation about
/// its z axis (1 and 0 for a prismatic joint, which moves q along z instead). `cos_q`, `sin_q`: of
/// every joint's q (SinCosBatch).
template <class Joint>
inline Vec3 JointOffset(const Joint& j, double q, double cos_q, double sin_q, double& cq, double& sq) noexcept {
  Vec3 p = j.X_PJ0.translation();
  cq = 1.0;
  sq = 0.0;
  if (j.type == JointType::kRevolute) {
    cq = cos_q;
    sq = sin_q;
  } else {
    p += j.X_PJ0.linear().col(2) * q;
  }
  return p;
}

/// The outward Newton-Euler pass (Robot::OutwardPass) for one kind of joint rotation. `joints` is
/// Robot's private joint table (its type deduced, not named).
template <class Rotations, class Joints>
void OutwardPassImpl(const Joints& joints, int dof, const Pose& X_JnS, const JointVector& q, const JointVector& dq,
                     const JointVector& ddq, const Vec3& gravity_B, RobotData& data, bool velocities,
                     bool poses) noexcept {
  // Base: at rest, accelerating upwards at −g (formula sheet 8.3: gravity by the base acceleration).
  Vec3 w_p = Vec3::Zero(), alpha_p = Vec3::Zero(), v_p = Vec3::Zero(), a_p = -gravity_B;
  Pose X_BP = Pose::Identity();
  double cos_q[kMaxJoints], sin_q[kMaxJoints];
  SinCosBatch(q.data(), dof, cos_q, sin_q);
  for (int k = 0; k < dof; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    const auto& j = joints[ks];
    const auto R0 = j.X_PJ0.linear();
    const bool revolute = j.type == JointType::kRevolute;
    double cq, sq;
    const Vec3 p = JointOffset(j, q[k], cos_q[ks], sin_q[ks], cq, sq);
    data.p_PJ[ks] = p;
    Rotations::VisitFixed(R0, cq, sq, [&](const auto& rot) {
      rot.ToMatrix(data.R_PJ[ks]);
      Vec3 w = rot.TransposeTimes(w_p);
      Vec3 alpha = rot.TransposeTimes(alpha_p);
      Vec3 a = rot.TransposeTimes(a_p + Cross(alpha_p, p) + Cross(w_p, Cross(w_p, p)));
      if (velocities) {
        Vec3 v = rot.TransposeTimes(v_p + Cross(w_p, p));
        if (!revolute) v.z() += dq[k];
        data.v[ks] = v_p = v;
      }
      // The joint's own motion along or about its z axis.
      if (revolute) {
        alpha += Vec3(w.y() * dq[k], -w.x() * dq[k], ddq[k]);  // w × (q̇·z) + q̈·z
        w.z() += dq[k];
      } else {
        a += Vec3(2.0 * w.y() * dq[k], -2.0 * w.x() * dq[k], ddq[k]);  // 2·w × (q̇·z) + q̈·z
      }
      data.w[ks] = w_p = w;
      data.alpha[ks] = alpha_p = alpha;
      data.a[ks] = a_p = a;
    });
    if (poses) {
      X_BP.translation() += X_BP.linear() * p;
      X_BP.linear() = X_BP.linear() * data.R_PJ[ks];
      data.X_BJ[ks] = X_BP;
      data.X_BL[ks] = X_BP * j.X_JL;
    }
  }
  if (poses) data.X_BS = X_BP * X_JnS;
}

/// The inward pass of the RNEA after OutwardPassImpl (data.w, alpha, a, R_PJ, p_PJ filled).
template <class Rotations, class Joints>
void InwardPassImpl(const Joints& joints, int dof, const Pose& X_JnS, const Vec6& F_S, RobotData& data,
                    JointVector& tau) noexcept {
  // What the last link exerts on the carried body, at the last joint frame's origin, in it.
  const auto R = X_JnS.linear();
  Vec3 f_child = R * F_S.head<3>();
  Vec3 n_child = R * F_S.tail<3>() + Cross(X_JnS.translation(), f_child);
  for (int k = dof - 1; k >= 0; --k) {
    const auto ks = static_cast<std::size_t>(k);
    const auto& j = joints[ks];
    const Vec3& w = data.w[ks];
    const Vec3& alpha = data.alpha[ks];
    // Newton and Euler at the COM (formula sheet 8.3), a includes gravity.
    const Vec3 F = j.mass * (data.a[ks] + Cross(alpha, j.com_J) + Cross(w, Cross(w, j.com_J)));
    const Vec3 N = j.inertia_com_J * alpha + Cross(w, j.inertia_com_J * w);
    const Vec3 f = F + f_child;
    const Vec3 n = N + n_child + Cross(j.com_J, F);
    data.f[ks] = f;
    data.n[ks] = n;
    tau[k] = j.type == JointType::kRevolute ? n.z() : f.z();
    if (k > 0) {  // child k seen from its parent k−1
      Rotations::VisitMatrix(data.R_PJ[ks], [&](const auto& rot) {
        f_child = rot.Times(f);
        n_child = rot.Times(n) + Cross(data.p_PJ[ks], f_child);
      });
    }
  }
}

}  // namespace heft::robot_detail
