// Robot's composite-rigid-body mass matrix and forward dynamics.
#include "heft/robot/robot.hpp"

#include <Eigen/Cholesky>

#include "robot_passes.hpp"

namespace heft {

namespace {

using robot_detail::Cross;
using robot_detail::DhRotations;
using robot_detail::GeneralRotations;
using robot_detail::JointOffset;
using robot_detail::SinCosBatch;

/// R_PJ(q) and p_PJ(q) of every joint into data (the mass matrix's first step).
template <class Rotations, class Joints>
void JointTransformsImpl(const Joints& joints, int dof, const JointVector& q, RobotData& data) noexcept {
  double cos_q[kMaxJoints], sin_q[kMaxJoints];
  SinCosBatch(q.data(), dof, cos_q, sin_q);
  for (int k = 0; k < dof; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    const auto& j = joints[ks];
    double cq, sq;
    data.p_PJ[ks] = JointOffset(j, q[k], cos_q[ks], sin_q[ks], cq, sq);
    Rotations::VisitFixed(j.X_PJ0.linear(), cq, sq, [&](const auto& rot) { rot.ToMatrix(data.R_PJ[ks]); });
  }
}

/// f ← R_PJ·f, n ← R_PJ·n + p_PJ × f: a wrench at joint frame k seen at its parent's.
template <class Rotations>
inline void WrenchToParent(const Mat3& R, const Vec3& p, Vec3& f, Vec3& n) noexcept {
  Rotations::VisitMatrix(R, [&](const auto& rot) {
    f = rot.Times(f);
    n = rot.Times(n) + Cross(p, f);
  });
}

/// The composite-rigid-body mass matrix (Robot::MassMatrix) for one kind of joint rotation.
template <class Rotations, class Joints>
void MassMatrixImpl(const Joints& joints, int dof, const JointVector& q, RobotData& data, JointMatrix& M) noexcept {
  M.resize(dof, dof);
  JointTransformsImpl<Rotations>(joints, dof, q, data);
  for (int k = 0; k < dof; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    const auto& j = joints[ks];
    // The link's own mass, first moment and inertia about its joint frame's origin.
    data.composite_mass[ks] = j.mass;
    data.composite_h[ks] = j.mass * j.com_J;
    data.composite_I[ks] = j.inertia_com_J + j.mass * (j.com_J.squaredNorm() * Mat3::Identity() - j.com_J * j.com_J.transpose());
  }
  for (int k = dof - 1; k >= 0; --k) {
    const auto ks = static_cast<std::size_t>(k);
    const double m = data.composite_mass[ks];
    const Vec3& h = data.composite_h[ks];
    const Mat3& I = data.composite_I[ks];
    // Force of a unit acceleration of joint k on the composite body k (at frame k's origin, in it):
    // revolute, α = z: f = z × h, n = I·z; prismatic, a = z: f = m·z, n = h × z.
    Vec3 f, n;
    if (joints[ks].type == JointType::kRevolute) {
      f = Vec3(-h.y(), h.x(), 0.0);
      n = I.col(2);
    } else {
      f = Vec3(0.0, 0.0, m);
      n = Vec3(h.y(), -h.x(), 0.0);
    }
    M(k, k) = joints[ks].type == JointType::kRevolute ? n.z() : f.z();
    for (int i = k; i > 0; --i) {  // carry it down to the joints below, frame by frame
      const auto is = static_cast<std::size_t>(i);
      WrenchToParent<Rotations>(data.R_PJ[is], data.p_PJ[is], f, n);
      const double value = joints[is - 1].type == JointType::kRevolute ? n.z() : f.z();
      M(i - 1, k) = M(k, i - 1) = value;
    }
    if (k > 0) {
      // Add composite k to its parent, re-expressed about the parent's origin (r_P = R·r_k + p):
      // h_P = R·h + m·p; I_P = R·I·Rᵀ + m(|p|²1 − p·pᵀ) + 2(p·h')1 − (p·h'ᵀ + h'·pᵀ), h' = R·h.
      const auto ps = ks - 1;
      const Mat3& R = data.R_PJ[ks];
      const Vec3& p = data.p_PJ[ks];
      const Vec3 hr = R * h;
      data.composite_mass[ps] += m;
      data.composite_h[ps] += hr + m * p;
      data.composite_I[ps] += R * I * R.transpose() + m * (p.squaredNorm() * Mat3::Identity() - p * p.transpose()) +
                              2.0 * p.dot(hr) * Mat3::Identity() - (p * hr.transpose() + hr * p.transpose());
    }
  }
}

}  // namespace

void Robot::MassMatrix(const JointVector& q, RobotData& data, JointMatrix& M) const noexcept {
  if (model_.convention == DhConvention::kJointOrigins) {
    MassMatrixImpl<GeneralRotations>(joints_, dof_, q, data, M);
  } else {
    MassMatrixImpl<DhRotations>(joints_, dof_, q, data, M);
  }
}

bool Robot::ForwardDynamics(const JointVector& q, const JointVector& dq, const JointVector& tau, const Vec6& F_S,
                            RobotData& data, JointVector& ddq) const noexcept {
  JointMatrix M;
  MassMatrix(q, data, M);
  JointVector bias;
  InverseDynamics(q, dq, JointVector::Zero(dof_), F_S, data, bias);
  const Eigen::LLT<JointMatrix> llt(M);
  if (llt.info() != Eigen::Success) return false;
  ddq = llt.solve(tau - bias);
  return ddq.allFinite();
}

}  // namespace heft
