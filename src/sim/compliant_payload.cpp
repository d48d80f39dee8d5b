#include "heft/sim/compliant_payload.hpp"

#include "../io/json_fields.hpp"

#include <Eigen/Eigenvalues>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "heft/core/number_text.hpp"
#include "heft/spatial/so3.hpp"

namespace heft {

namespace {


bool Finite(const Mat3& M) { return M.allFinite(); }

// Empty string when `M` is a symmetric matrix whose eigenvalues are ≥ 0 (positive semidefinite) or
// > 0 (definite); otherwise what is wrong.
std::string SymmetricProblem(const Mat3& M, bool definite) {
  if (!Finite(M)) return "not finite";
  const double scale = std::max(M.cwiseAbs().maxCoeff(), 1e-300);
  if ((M - M.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale) return "not symmetric";
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(0.5 * (M + M.transpose()), Eigen::EigenvaluesOnly);
  const Vec3 e = eig.eigenvalues();
  if (definite ? !(e.minCoeff() > 0.0) : (e.minCoeff() < -1e-12 * scale)) {
    return std::string("not positive ") + (definite ? "definite" : "semidefinite") + " (smallest eigenvalue " +
           ShortText(e.minCoeff()) + ")";
  }
  return {};
}

[[noreturn]] void Invalid(const std::string& field, const std::string& what) {
  throw std::invalid_argument("CompliantPayload: field '" + field + "': " + what);
}

// Inertia about the pivot in S for the item rotated by R, and the COM from the pivot in S.
void ItemInS(const CompliantPayload& p, const Mat3& R, Vec3& c_S, Mat3& I_A_S) noexcept {
  c_S = R * p.com_A;
  const Mat3 I_c_S = R * p.inertia_com * R.transpose();
  const Mat3 C = Skew(c_S);
  I_A_S = I_c_S - p.mass * C * C;
}

}  // namespace

void CompliantPayload::Validate() const {
  if (!std::isfinite(tool.mass) || tool.mass < 0.0)
    Invalid("tool.mass", "must be finite and ≥ 0, got " + ShortText(tool.mass));
  if (!tool.p_SoCm_S.allFinite()) Invalid("tool.p_SoCm_S", "not finite");
  if (const std::string e = SymmetricProblem(tool.I_Cm_S, false); !e.empty()) Invalid("tool.I_Cm_S", e);
  if (!pivot_S.allFinite()) Invalid("pivot_S", "not finite");
  if (!std::isfinite(mass) || !(mass > 0.0)) Invalid("mass", "must be positive, got " + ShortText(mass));
  if (!com_A.allFinite()) Invalid("com_A", "not finite");
  if (const std::string e = SymmetricProblem(inertia_com, true); !e.empty()) Invalid("inertia_com", e);
  {
    const Eigen::SelfAdjointEigenSolver<Mat3> eig(0.5 * (inertia_com + inertia_com.transpose()),
                                                  Eigen::EigenvaluesOnly);
    const Vec3 e = eig.eigenvalues();
    const double tol = 1e-12 * e.maxCoeff();
    if (e[2] > e[0] + e[1] + tol) {
      Invalid("inertia_com", "principal moments break the triangle inequality (" + ShortText(e[0]) + ", " +
                                 ShortText(e[1]) + ", " + ShortText(e[2]) + ")");
    }
  }
  if (const std::string e = SymmetricProblem(stiffness, false); !e.empty()) Invalid("stiffness", e);
  if (const std::string e = SymmetricProblem(damping, false); !e.empty()) Invalid("damping", e);
}

Mat3 CompliantPayload::InertiaAboutPivot() const noexcept {
  return inertia_com + mass * (com_A.squaredNorm() * Mat3::Identity() - com_A * com_A.transpose());
}

RigidPayload CompliantPayload::RigidAtRest() const noexcept {
  RigidPayload out;
  out.mass = tool.mass + mass;
  const Vec3 c_item = pivot_S + com_A;
  if (!(out.mass > 0.0)) return out;
  out.p_SoCm_S = (tool.mass * tool.p_SoCm_S + mass * c_item) / out.mass;
  const auto shifted = [&](double m, const Vec3& c, const Mat3& I) {
    const Vec3 d = c - out.p_SoCm_S;
    return Mat3(I + m * (d.squaredNorm() * Mat3::Identity() - d * d.transpose()));
  };
  out.I_Cm_S = shifted(tool.mass, tool.p_SoCm_S, tool.I_Cm_S) + shifted(mass, c_item, inertia_com);
  return out;
}

Vec3 RotationVector(const Eigen::Quaterniond& q_in) noexcept {
  Eigen::Quaterniond q = q_in.normalized();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const Vec3 v = q.vec();
  const double n = v.norm();
  if (n < 1e-8) {
    // 2·atan2(n, w)/n = (2/w)·(1 − n²/(3w²) + …); the next term is below 1e-16 here.
    return (2.0 / q.w()) * (1.0 - n * n / (3.0 * q.w() * q.w())) * v;
  }
  return (2.0 * std::atan2(n, q.w()) / n) * v;
}

Eigen::Quaterniond QuaternionFromRotationVector(const Vec3& theta) noexcept {
  const double angle = theta.norm();
  if (angle < 1e-12) return Eigen::Quaterniond(1.0, 0.5 * theta.x(), 0.5 * theta.y(), 0.5 * theta.z()).normalized();
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, theta / angle));
}

Vec3 SpringTorque(const CompliantPayload& payload, const CompliantItemState& state) noexcept {
  return -payload.stiffness * RotationVector(state.q_SI) - payload.damping * state.w_SI_I;
}

CompliantDynamics EvaluateCompliant(const CompliantPayload& payload, const CompliantItemState& state,
                                    const SensorMotion& motion) noexcept {
  CompliantDynamics out;
  const Mat3 R = state.q_SI.normalized().toRotationMatrix();
  Vec3 c;
  Mat3 I_A;
  ItemInS(payload, R, c, I_A);
  const Vec3& s = motion.specific_force_S;
  const Vec3& w = motion.w_WS_S;
  const Vec3& alpha = motion.alpha_WS_S;
  const Vec3& p = payload.pivot_S;
  const double m = payload.mass;

  out.spring_torque_I = SpringTorque(payload, state);
  const Vec3 tau_S = R * out.spring_torque_I;
  const Vec3 w_rel_S = R * state.w_SI_I;
  const Vec3 W = w + w_rel_S;  // the item's angular velocity in the world, in S
  const Vec3 s_A = s + alpha.cross(p) + w.cross(w.cross(p));
  // Euler's equation about the pivot, which accelerates with s_A (gravity inside s_A).
  const Vec3 rhs = tau_S - W.cross(I_A * W) - m * c.cross(s_A);
  const Vec3 dW = I_A.ldlt().solve(rhs);
  out.alpha_WI_S = dW;
  out.dw_SI_I = R.transpose() * (dW - alpha - w.cross(w_rel_S));
  // Newton at the item's COM: the force of the tool on the item at A (gravity inside s_A).
  const Vec3 F_j = m * (s_A + dW.cross(c) + W.cross(W.cross(c)));
  out.F_S = PayloadWrench(payload.tool, motion);
  out.F_S.head<3>() += F_j;
  out.F_S.tail<3>() += p.cross(F_j) + tau_S;
  return out;
}

Mat6 CompliantArticulatedInertia(const CompliantPayload& payload, const CompliantItemState& state) noexcept {
  const Mat3 R = state.q_SI.normalized().toRotationMatrix();
  Vec3 c;
  Mat3 I_A;
  ItemInS(payload, R, c, I_A);
  const double m = payload.mass;
  const Mat3 C = Skew(c), Pk = Skew(payload.pivot_S);
  // ∂F_j/∂s_A = m·(1 + m·[c×]·I_A⁻¹·[c×]) and s_A = s − [p×]·α + (terms in ω).
  const Mat3 P = m * (Mat3::Identity() + m * C * I_A.ldlt().solve(C));
  Mat6 L;
  L.block<3, 3>(0, 0) = P;
  L.block<3, 3>(0, 3) = -P * Pk;
  L.block<3, 3>(3, 0) = Pk * P;
  L.block<3, 3>(3, 3) = -Pk * P * Pk;
  // The tool's spatial inertia at So: f = m·s − [h×]·α, τ = [h×]·s + I_So·α.
  const RigidPayload& t = payload.tool;
  const Vec3 h = t.mass * t.p_SoCm_S;
  const Mat3 Ct = Skew(t.p_SoCm_S);
  L.block<3, 3>(0, 0) += t.mass * Mat3::Identity();
  L.block<3, 3>(0, 3) -= Skew(h);
  L.block<3, 3>(3, 0) += Skew(h);
  L.block<3, 3>(3, 3) += t.I_Cm_S - t.mass * Ct * Ct;
  return L;
}

Eigen::Vector4d QuaternionRate(const Eigen::Quaterniond& q, const Vec3& w) noexcept {
  const Eigen::Quaterniond d = q * Eigen::Quaterniond(0.0, w.x(), w.y(), w.z());
  return 0.5 * d.coeffs();
}

CompliantItemState StepCompliantItemRk4(const CompliantPayload& payload, const CompliantItemState& state,
                                        const SensorMotion& m0, const SensorMotion& mh, const SensorMotion& m1,
                                        double h) noexcept {
  return StepCompliantItemRk4From(payload, state, EvaluateCompliant(payload, state, m0).dw_SI_I, mh, m1, h);
}

CompliantItemState StepCompliantItemRk4From(const CompliantPayload& payload, const CompliantItemState& state,
                                            const Vec3& k1w, const SensorMotion& mh, const SensorMotion& m1,
                                            double h) noexcept {
  const auto advance = [](const CompliantItemState& base, const Eigen::Vector4d& dq, const Vec3& dw, double step) {
    CompliantItemState out;
    out.q_SI.coeffs() = base.q_SI.coeffs() + step * dq;
    out.w_SI_I = base.w_SI_I + step * dw;
    return out;
  };
  const Eigen::Vector4d k1q = QuaternionRate(state.q_SI, state.w_SI_I);
  const CompliantItemState s2 = advance(state, k1q, k1w, 0.5 * h);
  const Eigen::Vector4d k2q = QuaternionRate(s2.q_SI, s2.w_SI_I);
  const Vec3 k2w = EvaluateCompliant(payload, s2, mh).dw_SI_I;
  const CompliantItemState s3 = advance(state, k2q, k2w, 0.5 * h);
  const Eigen::Vector4d k3q = QuaternionRate(s3.q_SI, s3.w_SI_I);
  const Vec3 k3w = EvaluateCompliant(payload, s3, mh).dw_SI_I;
  const CompliantItemState s4 = advance(state, k3q, k3w, h);
  const Eigen::Vector4d k4q = QuaternionRate(s4.q_SI, s4.w_SI_I);
  const Vec3 k4w = EvaluateCompliant(payload, s4, m1).dw_SI_I;
  CompliantItemState out = advance(state, k1q + 2.0 * k2q + 2.0 * k3q + k4q, k1w + 2.0 * k2w + 2.0 * k3w + k4w, h / 6.0);
  out.q_SI.normalize();
  return out;
}

// ---------------------------------------------------------------------------------------------
// The item file.

namespace {

using detail::FailField;
using detail::JsonMember;
using detail::JsonNumber;
using detail::JsonVector3;

// A scalar (isotropic) or a 3×3 nested array; must be symmetric positive semidefinite.
Mat3 SpringMatrix(const nlohmann::json& j, const std::string& path, const std::string& field) {
  Mat3 M;
  if (j.is_number()) {
    M = JsonNumber(j, path, field) * Mat3::Identity();
  } else {
    if (!j.is_array() || j.size() != 3) FailField(path, field, "expected a number or a 3x3 nested array");
    for (int r = 0; r < 3; ++r) {
      const std::string row = field + "[" + std::to_string(r) + "]";
      if (!j[static_cast<std::size_t>(r)].is_array() || j[static_cast<std::size_t>(r)].size() != 3) {
        FailField(path, row, "expected an array of 3 numbers");
      }
      for (int c = 0; c < 3; ++c) {
        M(r, c) = JsonNumber(j[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)], path,
                         row + "[" + std::to_string(c) + "]");
      }
    }
  }
  if (const std::string e = SymmetricProblem(M, false); !e.empty()) FailField(path, field, e);
  return 0.5 * (M + M.transpose());
}

}  // namespace

CompliantPayload LoadCompliantPayloadJson(const std::string& path, const RigidPayload& tool) {
  nlohmann::json j = detail::ParseJsonFile(path, "compliant item file");
  if (!j.is_object()) throw std::runtime_error(path + ": expected a JSON object with pivot, stiffness, damping, item");
  CompliantPayload p;
  p.tool = tool;
  p.pivot_S = JsonVector3(JsonMember(j, "pivot", path, "pivot"), path, "pivot");
  p.stiffness = SpringMatrix(JsonMember(j, "stiffness", path, "stiffness"), path, "stiffness");
  p.damping = SpringMatrix(JsonMember(j, "damping", path, "damping"), path, "damping");
  const nlohmann::json& item = JsonMember(j, "item", path, "item");
  if (!item.is_object()) FailField(path, "item", "expected an object with mass, com, inertia_pivot");
  p.mass = JsonNumber(JsonMember(item, "mass", path, "item.mass"), path, "item.mass");
  if (!(p.mass > 0.0)) FailField(path, "item.mass", "must be positive, got " + ShortText(p.mass));
  p.com_A = JsonVector3(JsonMember(item, "com", path, "item.com"), path, "item.com");
  const nlohmann::json& ip = JsonMember(item, "inertia_pivot", path, "item.inertia_pivot");
  if (!ip.is_array() || ip.size() != 6) FailField(path, "item.inertia_pivot", "expected [ixx, ixy, ixz, iyy, iyz, izz]");
  double e[6];
  for (std::size_t k = 0; k < 6; ++k) e[k] = JsonNumber(ip[k], path, "item.inertia_pivot[" + std::to_string(k) + "]");
  Mat3 I_A;
  I_A << e[0], e[1], e[2], e[1], e[3], e[4], e[2], e[4], e[5];
  // Parallel-axis theorem (seed A.4): I_c = I_A − m·(|c|²·1 − c·cᵀ).
  p.inertia_com = I_A - p.mass * (p.com_A.squaredNorm() * Mat3::Identity() - p.com_A * p.com_A.transpose());
  try {
    p.Validate();
  } catch (const std::invalid_argument& err) {
    const std::string what = err.what();
    const auto field_of = [](const std::string& name) -> std::string {
      if (name == "inertia_com") return "item.inertia_pivot";
      if (name == "mass") return "item.mass";
      if (name == "com_A") return "item.com";
      if (name == "pivot_S") return "pivot";
      return name;
    };
    const std::size_t a = what.find('\''), b = what.find('\'', a + 1);
    const std::string name = (a != std::string::npos && b != std::string::npos) ? what.substr(a + 1, b - a - 1) : "";
    const std::string rest = b != std::string::npos && b + 3 <= what.size() ? what.substr(b + 3) : what;
    if (name.rfind("tool", 0) == 0) throw std::runtime_error(path + ": the tool: " + what);
    FailField(path, field_of(name), rest + (name == "inertia_com" ? " (inertia about the COM, from the pivot's)" : ""));
  }
  return p;
}

}  // namespace heft
