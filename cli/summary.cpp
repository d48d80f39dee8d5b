#include "summary.hpp"

#include <algorithm>
#include <cmath>

namespace heft::cli {

namespace {

void PrintVec(std::FILE* out, const char* label, const Vec3& v, const char* unit) {
  std::fprintf(out, "  %-22s [% .6f, % .6f, % .6f] %s\n", label, v.x(), v.y(), v.z(), unit);
}

void PrintMat(std::FILE* out, const char* label, const Mat3& m) {
  std::fprintf(out, "  %-22s [% .6e, % .6e, % .6e]\n", label, m(0, 0), m(0, 1), m(0, 2));
  for (int r = 1; r < 3; ++r) std::fprintf(out, "  %-22s [% .6e, % .6e, % .6e]\n", "", m(r, 0), m(r, 1), m(r, 2));
}

void PrintPlusMinus(std::FILE* out, const Vec3& sd, const char* unit) {
  std::fprintf(out, "  %-22s [ %.6f,  %.6f,  %.6f] %s (1 std)\n", "  +/-", sd.x(), sd.y(), sd.z(), unit);
}

}  // namespace

void PrintSummary(std::FILE* out, const EstimationResult& r, const std::optional<RigidPayload>& truth,
                  const std::optional<Vec6>& true_bias) {
  std::fprintf(out, "method %s, %zu samples used, %zu rejected", ToString(r.method), r.samples_used,
               r.samples_rejected);
  std::fprintf(out, " (log: %zu rows at %.1f Hz over %.2f s", r.rows_read, r.sample_rate_hz, r.duration_s);
  if (r.filtered) {
    std::fprintf(out, "; zero-phase low-pass at %.2f Hz%s", r.filter_cutoff_hz,
                 r.derived_angular_acceleration ? ", angular acceleration derived from the gyro" : "");
    if (r.auto_cutoff) {
      static const char* const kChannels[] = {"fx", "fy", "fz", "tx", "ty", "tz"};
      const char* const how = r.auto_cutoff->by_default ? "automatically (the default; --cutoff none: no filter)"
                                                        : "by --cutoff auto";
      if (r.auto_cutoff->set_by == CutoffSetBy::kBand) {
        std::fprintf(out, ", set %s: the wrench's band (%s 10 dB above its noise up to %.2f Hz)", how,
                     kChannels[std::clamp(r.auto_cutoff->channel, 0, 5)], r.auto_cutoff->band_hz);
      } else {
        std::fprintf(out, ", set %s (the wrench's band %.2f Hz; limited: %s)", how, r.auto_cutoff->band_hz,
                     std::string(ToString(r.auto_cutoff->set_by)).c_str());
      }
    }
  }
  std::fprintf(out, ")\n");
  if (!r.robot.empty()) {
    std::fprintf(out, "  %-22s %s (joint-space log%s)\n", "robot", r.robot.c_str(),
                 r.derived_joint_velocity       ? "; joint velocities and accelerations derived"
                 : r.derived_joint_acceleration ? "; joint accelerations derived"
                                                : "");
  }
  const InertialParameters& p = r.consistent_phi;  // what heft reports: always physically consistent
  const PayloadUncertainty& u = r.uncertainty;
  const double m = p.mass();
  // A quantity the log does not bound (identifiability: not excited) is not printed as a number.
  const IdentifiabilityReport& id = r.identifiability;
  const auto undetermined = [&](const char* group) { return id.available && !id.Bounded(group); };
  const char* const kNotDetermined = "not determined";
  if (undetermined("mass")) {
    std::fprintf(out, "  %-22s %s (the log does not bound it: %s)\n", "mass", kNotDetermined,
                 r.static_poses.enabled ? "static poses with too little spread of gravity's direction"
                                        : "the motion does not excite it");
  } else {
    std::fprintf(out, "  %-22s %.6f kg", "mass", m);
    if (u.available) std::fprintf(out, " +/- %.6f (1 std)", u.mass);
    if (truth) std::fprintf(out, "   (true %.6f, error %+.3f %%)", truth->mass, 100.0 * (m - truth->mass) / truth->mass);
    std::fprintf(out, "\n");
  }
  if (m > 0) {
    const Vec3 c = p.com();
    if (undetermined("com")) {
      std::fprintf(out, "  %-22s %s (%s not bounded by the log)\n", "centre of mass", kNotDetermined,
                   id.Unbounded("com").c_str());
    } else {
      PrintVec(out, "centre of mass", c, "m");
      if (u.available) PrintPlusMinus(out, u.com, "m");
    }
    if (truth) {
      PrintVec(out, "  true", truth->p_SoCm_S, "m");
      std::fprintf(out, "  %-22s %.3f mm\n", "  error", 1000.0 * (c - truth->p_SoCm_S).norm());
    }
    const Mat3 I = p.inertia_com();
    if (undetermined("inertia")) {
      std::fprintf(out, "  %-22s %s (%s)\n", "inertia about COM", kNotDetermined,
                   r.static_poses.enabled
                       ? "static poses determine mass, centre of mass and offsets only; a moving log determines it"
                       : ("not excited by the motion: " + id.Unbounded("inertia") +
                          "; a log that rotates the payload about every axis determines it (heft excite)")
                             .c_str());
    } else {
      PrintMat(out, "inertia about COM", I);
      if (u.available) PrintMat(out, "  +/- (1 std)", u.inertia_com);
    }
    if (truth) {
      PrintMat(out, "  true (kg m^2)", truth->I_Cm_S);
      std::fprintf(out, "  %-22s %.3f %% (Frobenius, relative)\n", "  error",
                   100.0 * (I - truth->I_Cm_S).norm() / truth->I_Cm_S.norm());
    }
  } else {
    std::fprintf(out, "  mass is not positive: no centre of mass or inertia about it\n");
  }
  if (r.static_poses.enabled) {
    std::fprintf(out, "  %-22s %s; %s\n", "static poses", r.static_poses.detected ? r.static_poses.reason.c_str() : "--static",
                 r.static_poses.noise.c_str());
  }
  if (r.bias && undetermined("bias")) {
    std::fprintf(out, "  %-22s %s (%s not bounded by the log)\n", "bias", kNotDetermined, id.Unbounded("bias").c_str());
  } else if (r.bias) {
    PrintVec(out, "bias force", r.bias->head<3>(), "N");
    if (u.available && u.bias) PrintPlusMinus(out, u.bias->head<3>(), "N");
    if (true_bias) PrintVec(out, "  true", true_bias->head<3>(), "N");
    PrintVec(out, "bias torque", r.bias->tail<3>(), "N m");
    if (u.available && u.bias) PrintPlusMinus(out, u.bias->tail<3>(), "N m");
    if (true_bias) PrintVec(out, "  true", true_bias->tail<3>(), "N m");
  }
  if (r.bias_drift) {
    std::fprintf(out, "  %-22s the bias above holds at t = %.6g s; offset at t: bias + rate (t - %.6g s)\n",
                 "bias drift", r.bias_drift->t_ref, r.bias_drift->t_ref);
    PrintVec(out, "bias force rate", r.bias_drift->rate.head<3>(), "N/s");
    PrintPlusMinus(out, r.bias_drift->rate_std.head<3>(), "N/s");
    PrintVec(out, "bias torque rate", r.bias_drift->rate.tail<3>(), "N m/s");
    PrintPlusMinus(out, r.bias_drift->rate_std.tail<3>(), "N m/s");
  }
  PrintVec(out, "residual rms force", r.residual_rms.head<3>(), "N");
  PrintVec(out, "residual rms torque", r.residual_rms.tail<3>(), "N m");
  std::fprintf(out, "  %-22s %s\n", "excitation", r.excitation.Summary().c_str());
  std::fprintf(out, "  %-22s %s\n", "identifiability", r.identifiability.summary.c_str());
  const ConsistencyReport reported = p.CheckConsistency();
  if (!r.projection.prior.empty()) {
    std::fprintf(out, "  %-22s %s, MAP estimate with the %s%s%s (log-det divergence, weight %.3g by %s; divergence "
                 "%.3g, Riemannian distance %.3g from the nominal; margin %.3g; moved %.3g std; std: Laplace "
                 "posterior)\n",
                 "physically consistent", reported.consistent() ? "yes" : "no", r.projection.prior.c_str(),
                 r.projection.bounds.empty() ? "" : ", inside --bounds ", r.projection.bounds.c_str(),
                 r.projection.prior_weight, r.projection.prior_weight_rule.c_str(), r.projection.prior_divergence,
                 r.projection.prior_distance, r.projection.margin, r.projection.distance);
  } else if (!r.projection.bounds.empty()) {
    std::fprintf(out, "  %-22s %s, inside --bounds %s (%s; margin %.3g, bounds margin %.3g, moved %.3g std)\n",
                 "physically consistent", reported.consistent() ? "yes" : "no", r.projection.bounds.c_str(),
                 r.projection.projected ? "the barrier estimate strictly inside: the unconstrained one was outside"
                                        : "the unconstrained estimate, inside already",
                 r.projection.margin, r.projection.bounds_margin, r.projection.distance);
  } else if (r.projection.projected) {
    std::fprintf(out, "  %-22s %s (projected: the estimator's own estimate failed %s; moved %.3g in the information "
                 "metric)\n", "physically consistent", reported.consistent() ? "yes" : "no",
                 r.consistency.FailedSummary().c_str(), r.projection.distance);
  } else {
    std::fprintf(out, "  %-22s %s\n", "physically consistent",
                 reported.consistent() ? "yes" : ("no: " + reported.FailedSummary()).c_str());
  }
  if (u.available) {
    std::fprintf(out, "  %-22s 95 %% interval = value +/- %.2f std; std from the %s\n", "uncertainty", kZ95,
                 u.source.c_str());
  }
  if (r.change_detection.enabled) {
    const ChangeDetectionReport& c = r.change_detection;
    if (c.changes.empty()) {
      std::fprintf(out, "  %-22s none (threshold %.1f for a false alarm every %.3g s; largest statistic %.2f)\n",
                   "changes", c.threshold, c.false_alarm_interval_s, c.max_statistic);
    } else {
      std::fprintf(out, "  %-22s %zu detected; the estimate above uses the samples from t = %.4f s on\n", "changes",
                   c.changes_detected, c.estimate_from_t);
      for (const DetectedChange& e : c.changes) {
        std::fprintf(out, "  %-22s t %.4f s: %s (alarm at %.4f s), mass %.4f", "", e.t,
                     std::string(ToString(e.change)).c_str(), e.t_alarm, e.mass_before);
        if (e.change == PayloadChange::kPending) {
          std::fprintf(out, " kg -> not converged yet\n");
        } else {
          std::fprintf(out, " -> %.4f kg\n", e.mass_after);
        }
      }
    }
  }
  // The diagnostics, errors first, each with its remedy; then the warnings they do not already say
  // (the stuck-reading and consistency warnings are kept in the JSON's `warnings` for scripts, and
  // said here by the stuck, saturation and projection_large diagnostics).
  bool readings_diagnosed = false, projection_diagnosed = false;
  for (const Diagnostic& d : r.diagnostics) {
    readings_diagnosed = readings_diagnosed || d.code == kDiagnosticStuck || d.code == kDiagnosticSaturation;
    projection_diagnosed = projection_diagnosed || d.code == kDiagnosticProjectionLarge;
  }
  for (const DiagnosticSeverity severity :
       {DiagnosticSeverity::kError, DiagnosticSeverity::kWarning, DiagnosticSeverity::kInfo}) {
    for (const Diagnostic& d : r.diagnostics) {
      if (d.severity != severity) continue;
      std::fprintf(out, "%s [%s]: %s\n", std::string(ToString(d.severity)).c_str(), d.code.c_str(), d.message.c_str());
      if (!d.remedy.empty()) std::fprintf(out, "  remedy: %s\n", d.remedy.c_str());
    }
  }
  for (const auto& w : r.warnings) {
    const bool said = (readings_diagnosed && (w.rfind("sensor reading stuck", 0) == 0 ||
                                              w.find("read exactly 0 on all six wrench channels") != std::string::npos)) ||
                      (projection_diagnosed && w.rfind("estimate is not physically consistent", 0) == 0);
    if (!said) std::fprintf(out, "warning: %s\n", w.c_str());
  }
}

}  // namespace heft::cli
