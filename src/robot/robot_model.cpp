#include "heft/robot/robot_model.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <iomanip>
#include <sstream>
#include <stdexcept>
#include <string>

namespace heft {

const char* ToString(DhConvention c) noexcept {
  switch (c) {
    case DhConvention::kStandard: return "standard";
    case DhConvention::kModified: return "modified";
    case DhConvention::kJointOrigins: return "joint_origins";
  }
  return "unknown";
}
const char* ToString(JointType t) noexcept { return t == JointType::kRevolute ? "revolute" : "prismatic"; }

namespace {

[[noreturn]] void FailLink(const RobotModel& m, int link, const std::string& field, const std::string& what) {
  std::string msg = "robot model";
  if (!m.name.empty()) msg += " '" + m.name + "'";
  if (link >= 0) msg += ", link " + std::to_string(link + 1);
  if (!field.empty()) msg += ", field '" + field + "'";
  throw std::invalid_argument(msg + ": " + what);
}

void Finite(const RobotModel& m, int link, const char* field, double v) {
  if (!std::isfinite(v)) FailLink(m, link, field, "is not finite (" + std::to_string(v) + ")");
}

}  // namespace

void RobotModel::Validate() const {
  if (links.empty()) FailLink(*this, -1, "links", "the chain has no joints");
  if (dof() > kMaxJoints) {
    FailLink(*this, -1, "links",
             std::to_string(dof()) + " joints, more than heft's maximum of " + std::to_string(kMaxJoints));
  }
  if (!joint_names.empty() && joint_names.size() != links.size()) {
    FailLink(*this, -1, "joint_names",
             std::to_string(joint_names.size()) + " names for " + std::to_string(dof()) + " joints");
  }
  for (int i = 0; i < 3; ++i) Finite(*this, -1, "gravity", gravity_B[i]);
  if (!X_NS.matrix().allFinite()) FailLink(*this, -1, "sensor", "pose is not finite");
  if ((X_NS.linear().transpose() * X_NS.linear() - Mat3::Identity()).cwiseAbs().maxCoeff() > 1e-9) {
    FailLink(*this, -1, "sensor", "rotation is not orthonormal");
  }
  for (int i = 0; i < dof(); ++i) {
    const LinkParameters& l = links[static_cast<std::size_t>(i)];
    Finite(*this, i, "a", l.a);
    Finite(*this, i, "alpha", l.alpha);
    Finite(*this, i, "d", l.d);
    Finite(*this, i, "theta_offset", l.theta_offset);
    Finite(*this, i, "mass", l.mass);
    if (l.mass < 0) FailLink(*this, i, "mass", "is negative (" + std::to_string(l.mass) + " kg)");
    for (int k = 0; k < 3; ++k) Finite(*this, i, "com", l.com[k]);
    if (!l.inertia_com.allFinite()) FailLink(*this, i, "inertia", "is not finite");
    if ((l.inertia_com - l.inertia_com.transpose()).cwiseAbs().maxCoeff() > 1e-12) {
      FailLink(*this, i, "inertia", "is not symmetric");
    }
    // Principal moments, ascending. Any rigid body's satisfy A + B >= C (the mass's distances from one axis squared
    // are at most the sums of its distances from the other two): a tensor that breaks this, often a CAD export's
    // rounding or a tensor taken about the wrong point, is no body's, and physics engines (MuJoCo) refuse it.
    const Vec3 moments = Eigen::SelfAdjointEigenSolver<Mat3>(l.inertia_com, Eigen::EigenvaluesOnly).eigenvalues();
    if (moments[0] < -1e-12) {
      FailLink(*this, i, "inertia", "is not positive semidefinite (eigenvalue " + std::to_string(moments[0]) + ")");
    }
    if (moments[0] + moments[1] < moments[2] - 1e-12) {
      std::ostringstream os;
      os << std::setprecision(6) << "is not a rigid body's: its principal moments " << moments[0] << ", " << moments[1]
         << ", " << moments[2] << " kg·m² break the triangle inequality A + B >= C (" << moments[0] << " + "
         << moments[1] << " < " << moments[2] << "); correct the link's inertia tensor (about its COM, in the link "
         << "frame)";
      FailLink(*this, i, "inertia", os.str());
    }
    if (convention == DhConvention::kJointOrigins) {
      if (!l.origin.matrix().allFinite()) FailLink(*this, i, "origin", "is not finite");
      if (!l.axis.allFinite() || std::abs(l.axis.norm() - 1.0) > 1e-9)
        FailLink(*this, i, "axis", "must be a unit vector");
    }
    if (l.limits.q_min > l.limits.q_max) FailLink(*this, i, "q_min", "is above q_max");
    for (const auto& [name, v] : {std::pair{"dq_max", l.limits.dq_max}, std::pair{"ddq_max", l.limits.ddq_max},
                                  std::pair{"tau_max", l.limits.tau_max}}) {
      if (!(v > 0)) FailLink(*this, i, name, "must be positive");
    }
  }
}

}  // namespace heft
