#include "heft/io/result_json.hpp"

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "heft/io/output_file.hpp"

namespace heft {

namespace {

using Json = nlohmann::ordered_json;

Json Vector3Json(const Vec3& v) { return Json::array({v.x(), v.y(), v.z()}); }

Json Matrix3Json(const Mat3& m) {
  Json rows = Json::array();
  for (int r = 0; r < 3; ++r) rows.push_back(Json::array({m(r, 0), m(r, 1), m(r, 2)}));
  return rows;
}

/// NaN and Inf are not JSON: they become null.
Json Number(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

Json ExcitationJson(const ExcitationReport& e) {
  Json j;
  j["rank"] = e.rank;
  j["parameters"] = e.size;
  j["summary"] = e.Summary();
  auto directions = [](const std::vector<ExcitationDirection>& dirs) {
    Json arr = Json::array();
    for (const auto& d : dirs) {
      Json comp = Json::object();
      for (const auto& [name, w] : d.components) comp[name] = w;
      arr.push_back({{"strength", d.relative_strength}, {"components", comp}, {"description", d.Describe()}});
    }
    return arr;
  };
  j["unexcited"] = directions(e.unexcited);
  j["weak"] = directions(e.weak);
  return j;
}

Json ChecksJson(const ConsistencyReport& report) {
  Json checks = Json::array();
  for (const auto& c : report.checks) checks.push_back({{"name", c.name}, {"holds", c.holds}, {"margin", Number(c.margin)}});
  return checks;
}

Json PhiJson(const InertialParameters& p) {
  Json phi = Json::array();
  for (int i = 0; i < kNumInertialParams; ++i) phi.push_back(p.vector()[i]);
  return phi;
}

Json ChangesJson(const ChangeDetectionReport& report) {
  Json changes = Json::array();
  for (const DetectedChange& c : report.changes) {
    changes.push_back(
        {{"t", c.t},
         {"change", std::string(ToString(c.change))},
         {"t_alarm", c.t_alarm},
         {"t_run_start", c.t_run_start},
         {"t_classified", c.change == PayloadChange::kPending ? Json(nullptr) : Json(c.t_classified)},
         {"mass_before", c.mass_before},
         {"mass_after", c.change == PayloadChange::kPending ? Json(nullptr) : Json(c.mass_after)},
         {"std_mass_before", c.sigma_mass_before},
         {"std_mass_after", c.change == PayloadChange::kPending ? Json(nullptr) : Json(c.sigma_mass_after)},
         {"com_before", c.com_before ? Vector3Json(*c.com_before) : Json(nullptr)},
         {"com_after", c.com_after ? Vector3Json(*c.com_after) : Json(nullptr)},
         {"samples_replayed", c.samples_replayed}});
  }
  return changes;
}

Json DiagnosticsJson(const std::vector<Diagnostic>& diagnostics) {
  Json out = Json::array();
  for (const Diagnostic& d : diagnostics) {
    out.push_back({{"code", d.code},
                   {"severity", std::string(ToString(d.severity))},
                   {"channels", d.channels},
                   {"message", d.message},
                   {"remedy", d.remedy}});
  }
  return out;
}

Json IdentifiabilityJson(const IdentifiabilityReport& r) {
  Json j;
  j["summary"] = r.summary;
  j["available"] = r.available;
  if (!r.available) return j;
  j["all_determined"] = r.all_determined;
  const IdentifiabilityTolerances& t = r.tolerances;
  j["tolerances"] = {{"mass_relative", t.mass_relative},
                     {"com", t.com},
                     {"inertia_relative", t.inertia_relative},
                     {"bias_force", t.bias_force},
                     {"bias_torque", t.bias_torque},
                     {"weak_direction", t.weak_direction},
                     {"payload_size", t.payload_size ? Json(*t.payload_size) : Json(nullptr)}};
  Json quantities = Json::array();
  for (const IdentifiedQuantity& q : r.quantities) {
    quantities.push_back({{"name", q.name},
                          {"group", q.group},
                          {"value", Number(q.value)},
                          {"std", Number(q.std)},
                          {"relative", Number(q.relative)},
                          {"tolerance", q.tolerance},
                          {"excited", q.excited},
                          {"determined", q.determined}});
  }
  j["quantities"] = quantities;
  if (t.payload_size) j["com_relative_to_size"] = Number(r.com_relative_to_size);
  Json dirs = Json::array();
  for (const ExcitationDirection& d : r.poorly_excited) {
    Json comp = Json::object();
    for (const auto& [name, w] : d.components) comp[name] = w;
    dirs.push_back({{"strength", d.relative_strength}, {"components", comp}, {"description", d.Describe()}});
  }
  j["poorly_excited"] = dirs;
  return j;
}

}  // namespace

std::string ResultToJson(const EstimationResult& r, int indent) {
  Json j;
  // Everything heft reports is the physically consistent estimate (EstimationResult::consistent_phi).
  const InertialParameters& p = r.consistent_phi;
  const double m = p.mass();
  j["method"] = ToString(r.method);
  j["mass"] = m;
  if (m > 0.0) {
    j["com"] = Vector3Json(p.com());
    j["inertia_com"] = Matrix3Json(p.inertia_com());
  } else {
    j["com"] = nullptr;
    j["inertia_com"] = nullptr;
  }
  j["inertia_origin"] = Matrix3Json(p.inertia_origin());
  // Whether the log bounds each quantity (identifiability: every element excited). A quantity that
  // is not determined keeps its key and type above, with the value heft can defend: the consistent
  // estimate nearest the data, i.e. for an unexcited inertia the least the mass and COM allow.
  if (r.identifiability.available) {
    const IdentifiabilityReport& id = r.identifiability;
    j["determined"] = {{"mass", id.Bounded("mass")}, {"com", id.Bounded("com")}, {"inertia", id.Bounded("inertia")}};
    if (r.bias) j["determined"]["bias"] = id.Bounded("bias");
  } else {
    j["determined"] = {{"mass", false}, {"com", false}, {"inertia", false}};
    if (r.bias) j["determined"]["bias"] = false;
  }
  j["phi"] = PhiJson(p);
  j["phi_order"] = InertialParameterNames();
  if (r.uncertainty.available) {
    const PayloadUncertainty& u = r.uncertainty;
    Json sd = {{"mass", u.mass}, {"com", Vector3Json(u.com)}, {"inertia_com", Matrix3Json(u.inertia_com)}};
    if (u.bias) sd["bias"] = {{"force", Vector3Json(u.bias->head<3>())}, {"torque", Vector3Json(u.bias->tail<3>())}};
    sd["z95"] = kZ95;
    sd["source"] = u.source;
    j["std"] = sd;
  } else {
    j["std"] = nullptr;
  }
  // The covariance of the estimated parameters [phi] or [phi; b] (bias in heft's sign convention,
  // i.e. of the offsets b of sign*reading), rows and columns in `covariance_order`.
  if (r.covariance.size() > 0 && r.covariance.allFinite()) {
    Json rows = Json::array();
    for (Eigen::Index i = 0; i < r.covariance.rows(); ++i) {
      Json row = Json::array();
      for (Eigen::Index k = 0; k < r.covariance.cols(); ++k) row.push_back(r.covariance(i, k));
      rows.push_back(row);
    }
    j["covariance"] = rows;
    j["covariance_order"] = ParameterNames(static_cast<int>(r.covariance.rows()));
  } else {
    j["covariance"] = nullptr;
  }
  if (r.bias) {
    j["bias"] = {{"force", Vector3Json(r.bias->head<3>())}, {"torque", Vector3Json(r.bias->tail<3>())}};
  }
  if (r.bias_drift) {
    // --bias-drift: the offset at time t is bias + rate·(t − t_ref).
    const OffsetDriftEstimate& d = *r.bias_drift;
    j["bias_drift"] = {{"rate", {{"force", Vector3Json(d.rate.head<3>())}, {"torque", Vector3Json(d.rate.tail<3>())}}},
                       {"std", {{"force", Vector3Json(d.rate_std.head<3>())}, {"torque", Vector3Json(d.rate_std.tail<3>())}}},
                       {"t_ref", d.t_ref}};
  }
  j["samples_used"] = r.samples_used;
  j["samples_rejected"] = r.samples_rejected;
  j["condition_number"] = Number(r.excitation.condition_number);
  const ConsistencyReport reported = p.CheckConsistency();
  j["physically_consistent"] = reported.consistent();
  j["consistency"] = {{"projected", r.projection.projected},
                      {"distance", Number(r.projection.distance)},
                      {"relative_distance", Number(r.projection.relative_distance)},
                      {"iterations", r.projection.iterations},
                      {"converged", r.projection.converged},
                      {"regularized", r.projection.regularized},
                      {"checks", ChecksJson(reported)},
                      {"unconstrained_phi", PhiJson(r.phi)},
                      {"unconstrained_checks", ChecksJson(r.consistency)}};
  if (!r.projection.bounds.empty() || !r.projection.prior.empty()) {
    if (!r.projection.bounds.empty()) j["consistency"]["bounds"] = r.projection.bounds;
    j["consistency"]["margin"] = Number(r.projection.margin);
    j["consistency"]["bounds_margin"] = Number(r.projection.bounds_margin);
    j["consistency"]["chi_square"] = Number(r.projection.chi_square);
    j["consistency"]["riemannian_distance"] = Number(r.projection.riemannian_distance);
  }
  if (!r.projection.prior.empty()) {
    j["consistency"]["prior"] = {{"source", r.projection.prior},
                                 {"weight", Number(r.projection.prior_weight)},
                                 {"weight_rule", r.projection.prior_weight_rule},
                                 {"log_evidence", Number(r.projection.prior_log_evidence)},
                                 {"divergence", Number(r.projection.prior_divergence)},
                                 {"riemannian_distance", Number(r.projection.prior_distance)}};
  }
  // null: change detection was not run; [] : it ran and found none.
  j["changes"] = r.change_detection.enabled ? ChangesJson(r.change_detection) : Json(nullptr);
  if (r.change_detection.enabled) {
    const ChangeDetectionReport& c = r.change_detection;
    j["change_detection"] = {{"changes_detected", c.changes_detected},
                             {"estimate_from_t", c.estimate_from_t},
                             {"threshold", c.threshold},
                             {"false_alarm_interval_s", c.false_alarm_interval_s},
                             {"max_statistic", c.max_statistic},
                             {"samples_rejected", c.samples_rejected}};
  }
  // null: estimated as a moving log; else how the static poses were used.
  if (r.static_poses.enabled) {
    const StaticPoseReport& sp = r.static_poses;
    j["static_poses"] = {{"detected", sp.detected}, {"reason", sp.reason}, {"poses", sp.poses},
                         {"moving_rows", sp.moving_rows}, {"noise", sp.noise}};
  } else {
    j["static_poses"] = nullptr;
  }
  j["excitation"] = ExcitationJson(r.excitation);
  j["identifiability"] = IdentifiabilityJson(r.identifiability);
  j["residual_rms"] = {{"force", Vector3Json(r.residual_rms.head<3>())}, {"torque", Vector3Json(r.residual_rms.tail<3>())}};
  j["noise_sigma"] = {{"force", Vector3Json(r.channel_sigma.head<3>())}, {"torque", Vector3Json(r.channel_sigma.tail<3>())}};
  j["rows_read"] = r.rows_read;
  j["rows_skipped"] = r.rows_skipped;
  j["samples_filter_edge"] = r.samples_filter_edge;
  j["row_errors"] = r.row_errors;
  j["sample_rate_hz"] = r.sample_rate_hz;
  j["duration_s"] = r.duration_s;
  j["filter"] = {{"applied", r.filtered},
                 {"derived_angular_acceleration", r.derived_angular_acceleration},
                 {"cutoff_hz", r.filter_cutoff_hz},
                 {"length", r.filter_length},
                 {"restarts", r.filter_restarts}};
  if (r.auto_cutoff) {
    static const char* const kChannels[] = {"fx", "fy", "fz", "tx", "ty", "tz"};
    j["filter"]["auto"] = {{"band_hz", r.auto_cutoff->band_hz},
                           {"channel", r.auto_cutoff->channel >= 0 && r.auto_cutoff->channel < 6
                                           ? nlohmann::json(kChannels[r.auto_cutoff->channel])
                                           : nlohmann::json(nullptr)},
                           {"resolution_hz", r.auto_cutoff->resolution_hz},
                           {"segments", r.auto_cutoff->segments},
                           {"set_by", std::string(ToString(r.auto_cutoff->set_by))},
                           {"by_default", r.auto_cutoff->by_default}};
  }
  if (!r.robot.empty()) {
    j["robot"] = {{"name", r.robot},
                  {"derived_joint_velocity", r.derived_joint_velocity},
                  {"derived_joint_acceleration", r.derived_joint_acceleration}};
  }
  if (r.method == EstimationMethod::kRls || r.method == EstimationMethod::kRtls) j["forgetting"] = r.forgetting;
  if (!r.forgetting_mode.empty()) j["forgetting_mode"] = r.forgetting_mode;
  if (r.huber_threshold > 0.0) j["huber_threshold"] = r.huber_threshold;
  j["wrench_sign"] = r.wrench_sign;
  j["warnings"] = r.warnings;
  j["diagnostics"] = DiagnosticsJson(r.diagnostics);
  j["units"] = "SI: kg, m, kg*m^2, N, N*m; frame: sensor frame S, inertia_origin about its origin";
  return indent < 0 ? j.dump() : j.dump(indent) + "\n";
}

void WriteFileAtomically(const std::string& path, const std::string& text, const std::vector<std::string>& inputs) {
  WriteOutputFile(path, text, inputs);
}

void WriteResultJson(const std::string& path, const EstimationResult& result, const std::vector<std::string>& inputs) {
  WriteOutputFile(path, ResultToJson(result), inputs);
}

}  // namespace heft
