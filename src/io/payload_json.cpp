#include "heft/io/payload_json.hpp"

#include <Eigen/Eigenvalues>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "heft/core/number_text.hpp"
#include "json_fields.hpp"

namespace heft {

namespace {

using detail::FailField;
using detail::JsonNumber;
using detail::JsonVector3;

Mat3 Inertia(const nlohmann::json& j, const std::string& path, const std::string& field) {
  Mat3 I;
  if (j.is_array() && j.size() == 6 && !j[0].is_array()) {
    double e[6];
    for (int k = 0; k < 6; ++k) e[k] = JsonNumber(j[k], path, field + "[" + std::to_string(k) + "]");
    I << e[0], e[1], e[2], e[1], e[3], e[4], e[2], e[4], e[5];
    return I;
  }
  if (!j.is_array() || j.size() != 3) {
    FailField(path, field, "expected a 3x3 nested array or [ixx, ixy, ixz, iyy, iyz, izz]");
  }
  for (int r = 0; r < 3; ++r) {
    const std::string row = field + "[" + std::to_string(r) + "]";
    if (!j[r].is_array() || j[r].size() != 3) FailField(path, row, "expected an array of 3 numbers");
    for (int c = 0; c < 3; ++c) I(r, c) = JsonNumber(j[r][c], path, row + "[" + std::to_string(c) + "]");
  }
  if ((I - I.transpose()).cwiseAbs().maxCoeff() > 1e-9 * std::max(1e-12, I.cwiseAbs().maxCoeff())) {
    FailField(path, field, "not symmetric");
  }
  return 0.5 * (I + I.transpose());
}

}  // namespace

void ValidatePayloadParameters(const InertialParameters& phi, const std::string& path, const std::string& field) {
  for (int i = 0; i < kNumInertialParams; ++i) {
    if (!std::isfinite(phi.vector()[i])) {
      FailField(path, field + "[" + std::to_string(i) + "]", "not finite");
    }
  }
  if (!(phi.mass() > 0.0)) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.6g", phi.mass());
    FailField(path, field, std::string("mass must be positive, got ") + buf + " kg");
  }
  const ConsistencyReport report = phi.CheckConsistency(0.0);
  if (!report.consistent()) FailField(path, field, "not physically consistent: " + report.FailedSummary());
}

void ValidateParameterCovariance(const Eigen::MatrixXd& covariance, const std::string& path,
                                 const std::string& field) {
  const Eigen::Index n = covariance.rows();
  if (n != covariance.cols()) FailField(path, field, "not square");
  const auto at = [&](Eigen::Index r, Eigen::Index c) {
    return field + "[" + std::to_string(r) + "][" + std::to_string(c) + "]";
  };
  for (Eigen::Index r = 0; r < n; ++r) {
    for (Eigen::Index c = 0; c < n; ++c) {
      if (!std::isfinite(covariance(r, c))) FailField(path, at(r, c), "not finite");
    }
  }
  for (Eigen::Index r = 0; r < n; ++r) {
    if (covariance(r, r) < 0.0) FailField(path, at(r, r), "negative variance");
    for (Eigen::Index c = 0; c < r; ++c) {
      const double scale = std::sqrt(covariance(r, r) * covariance(c, c));
      if (std::abs(covariance(r, c) - covariance(c, r)) > 1e-9 * scale + 1e-300) {
        FailField(path, at(r, c), "not symmetric (differs from " + at(c, r) + ")");
      }
    }
  }
  // Positive semidefinite: the correlation matrix D^-1/2·C·D^-1/2 (the parameters' units differ by
  // orders of magnitude) has no eigenvalue below -1e-6, the rounding of a written covariance.
  if (n == 0) return;
  Eigen::VectorXd s(n);
  for (Eigen::Index i = 0; i < n; ++i) s[i] = covariance(i, i) > 0.0 ? 1.0 / std::sqrt(covariance(i, i)) : 1.0;
  const Eigen::MatrixXd R = s.asDiagonal() * (0.5 * (covariance + covariance.transpose())) * s.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(R, Eigen::EigenvaluesOnly);
  if (eig.eigenvalues()[0] < -1e-6) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.3g", eig.eigenvalues()[0]);
    FailField(path, field,
              std::string("not positive semidefinite (its correlation matrix has the eigenvalue ") + buf + ")");
  }
}

RigidPayload LoadPayloadJson(const std::string& path) {
  nlohmann::json j = detail::ParseJsonFile(path, "payload file");
  if (!j.is_object()) throw std::runtime_error(path + ": expected a JSON object with mass, com, inertia_com");
  for (const char* key : {"mass", "com", "inertia_com"}) {
    if (!j.contains(key)) FailField(path, key, "missing");
  }
  RigidPayload p;
  p.mass = JsonNumber(j["mass"], path, "mass");
  if (!(p.mass > 0.0)) FailField(path, "mass", "must be positive");
  p.p_SoCm_S = JsonVector3(j["com"], path, "com");
  p.I_Cm_S = Inertia(j["inertia_com"], path, "inertia_com");
  try {
    ValidatePayloadParameters(InertialParameters::FromMassComInertia(p.mass, p.p_SoCm_S, p.I_Cm_S), path,
                              "inertia_com");
  } catch (const std::invalid_argument& e) {  // FromMassComInertia: a value it cannot take
    FailField(path, "inertia_com", e.what());
  }
  return p;
}

std::string PayloadToJson(const RigidPayload& payload, const std::string& name) {
  auto vec = [&](const Vec3& v) {
    return "[" + RoundTripText(v.x()) + ", " + RoundTripText(v.y()) + ", " + RoundTripText(v.z()) + "]";
  };
  std::ostringstream o;
  o << "{\n";
  if (!name.empty()) o << "  \"name\": " << nlohmann::json(name).dump() << ",\n";
  o << "  \"mass\": " << RoundTripText(payload.mass) << ",\n";
  o << "  \"com\": " << vec(payload.p_SoCm_S) << ",\n";
  o << "  \"inertia_com\": [" << vec(payload.I_Cm_S.row(0).transpose()) << ", "
    << vec(payload.I_Cm_S.row(1).transpose()) << ", " << vec(payload.I_Cm_S.row(2).transpose()) << "],\n";
  const Vector10d phi = InertialParameters::FromMassComInertia(payload.mass, payload.p_SoCm_S, payload.I_Cm_S).vector();
  o << "  \"parameters\": [";
  for (int i = 0; i < 10; ++i) o << (i ? ", " : "") << RoundTripText(phi[i]);
  o << "]\n}\n";
  return o.str();
}

}  // namespace heft
