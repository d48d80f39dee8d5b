#include "heft/pipeline/compensation.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "../io/json_fields.hpp"
#include "heft/estimation/excitation.hpp"
#include "heft/io/csv_log.hpp"
#include "heft/io/output_file.hpp"
#include "heft/pipeline/joint_conditioner.hpp"
#include "heft/pipeline/log_estimation.hpp"
#include "heft/robot/robot.hpp"
#include "heft/io/payload_json.hpp"

namespace heft {

namespace {

using detail::FailField;
using detail::JsonMember;
using detail::JsonNumber;
using detail::JsonVector3;

nlohmann::json ReadJsonFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open (" + std::strerror(errno) + ")");
  std::stringstream text;
  text << in.rdbuf();
  try {
    return nlohmann::json::parse(text.str());
  } catch (const nlohmann::json::exception& e) {  // parse_error, or out_of_range 406: a number beyond double
    throw std::runtime_error(path + ": not valid JSON: " + e.what());
  }
}

Vec6 ReadBias(const nlohmann::json& j, const std::string& path) {
  if (!j.is_object()) FailField(path, "bias", "expected an object {\"force\": [3 numbers], \"torque\": [3 numbers]}");
  Vec6 b;
  b.head<3>() = JsonVector3(JsonMember(j, "force", path, "bias.force"), path, "bias.force");
  b.tail<3>() = JsonVector3(JsonMember(j, "torque", path, "bias.torque"), path, "bias.torque");
  return b;
}

Eigen::MatrixXd ReadCovariance(const nlohmann::json& root, const std::string& path) {
  const nlohmann::json& c = root.at("covariance");
  if (!c.is_array() || (c.size() != kNumInertialParams && c.size() != kNumBiasedParams)) {
    FailField(path, "covariance", "expected a 10x10 or 16x16 array of arrays");
  }
  const int n = static_cast<int>(c.size());
  const nlohmann::json& order = JsonMember(root, "covariance_order", path, "covariance_order");
  const std::vector<std::string>& names = ParameterNames(n);
  if (!order.is_array() || order.size() != names.size()) {
    FailField(path, "covariance_order", "expected " + std::to_string(n) + " parameter names");
  }
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (!order[i].is_string() || order[i].get<std::string>() != names[i]) {
      FailField(path, "covariance_order[" + std::to_string(i) + "]", "expected \"" + names[i] + "\"");
    }
  }
  Eigen::MatrixXd P(n, n);
  for (int r = 0; r < n; ++r) {
    const std::string row_field = "covariance[" + std::to_string(r) + "]";
    const nlohmann::json& row = c[static_cast<std::size_t>(r)];
    if (!row.is_array() || static_cast<int>(row.size()) != n) {
      FailField(path, row_field, "expected an array of " + std::to_string(n) + " numbers");
    }
    for (int k = 0; k < n; ++k) {
      P(r, k) = JsonNumber(row[static_cast<std::size_t>(k)], path, row_field + "[" + std::to_string(k) + "]");
    }
  }
  ValidateParameterCovariance(P, path, "covariance");
  return P;
}

constexpr std::size_t kLookahead = 256;  // rows read ahead to measure the sample rate (as EstimateFromLog)

/// The output CSV (an OutputFile: put in place by Close, never if the run fails).
class ContactWriter {
 public:
  ContactWriter(const std::string& path, bool with_std, const std::string& input) : with_std_(with_std) {
    OutputOptions oo;
    oo.inputs = {input};
    out_ = std::make_unique<OutputFile>(path, std::move(oo));
    out_->Write(with_std ? "t,fx,fy,fz,tx,ty,tz,std_fx,std_fy,std_fz,std_tx,std_ty,std_tz\n" : "t,fx,fy,fz,tx,ty,tz\n");
  }
  void Write(const CompensatedSample& s) noexcept {
    OutputFile& f = *out_;
    f.Printf("%.17g", s.t);
    for (int i = 0; i < 6; ++i) f.Printf(",%.12g", s.contact[i]);
    if (with_std_) {
      for (int i = 0; i < 6; ++i) f.Printf(",%.6g", s.std[i]);
    }
    f.Write("\n");
  }
  /// @throws OutputError naming the file on any write error.
  void Close() { out_->Commit(); }

 private:
  bool with_std_;
  std::unique_ptr<OutputFile> out_;
};

}  // namespace

CompensationPayload LoadCompensationPayload(const std::string& path) {
  const nlohmann::json root = ReadJsonFile(path);
  if (!root.is_object()) throw std::runtime_error(path + ": expected a JSON object");
  CompensationPayload p;
  if (root.contains("phi")) {
    const nlohmann::json& phi = root.at("phi");
    if (!phi.is_array() || phi.size() != kNumInertialParams) FailField(path, "phi", "expected an array of 10 numbers");
    if (root.contains("phi_order")) {
      const nlohmann::json& order = root.at("phi_order");
      const std::vector<std::string>& names = InertialParameterNames();
      if (!order.is_array() || order.size() != names.size()) FailField(path, "phi_order", "expected 10 parameter names");
      for (std::size_t i = 0; i < names.size(); ++i) {
        if (!order[i].is_string() || order[i].get<std::string>() != names[i]) {
          FailField(path, "phi_order[" + std::to_string(i) + "]", "expected \"" + names[i] + "\"");
        }
      }
    }
    Vector10d v;
    for (int i = 0; i < kNumInertialParams; ++i) {
      v[i] = JsonNumber(phi[static_cast<std::size_t>(i)], path, "phi[" + std::to_string(i) + "]");
    }
    p.phi = InertialParameters(v);
    ValidatePayloadParameters(p.phi, path, "phi");
  } else {
    const RigidPayload payload = LoadPayloadJson(path);  // its errors name the file and the field
    p.phi = InertialParameters::FromMassComInertia(payload.mass, payload.p_SoCm_S, payload.I_Cm_S);
  }
  if (root.contains("bias") && !root.at("bias").is_null()) p.bias = ReadBias(root.at("bias"), path);
  if (root.contains("covariance") && !root.at("covariance").is_null()) p.covariance = ReadCovariance(root, path);
  if (root.contains("wrench_sign")) {
    const double s = JsonNumber(root.at("wrench_sign"), path, "wrench_sign");
    if (s != 1.0 && s != -1.0) FailField(path, "wrench_sign", "expected 1 or -1");
    p.estimate_wrench_sign = s;
    p.has_wrench_sign = true;
  }
  if (p.covariance.rows() == kNumBiasedParams && !p.bias) {
    FailField(path, "bias", "missing, but the covariance has 16 parameters (with the bias)");
  }
  return p;
}

PayloadCompensator::PayloadCompensator(const CompensationPayload& payload, const CompensatorOptions& options)
    : phi_(payload.phi.vector()), sign_(options.wrench_sign), options_(options) {
  if (options.wrench_sign != 1.0 && options.wrench_sign != -1.0) {
    throw std::invalid_argument("wrench sign must be +1 or -1, got " + std::to_string(options.wrench_sign));
  }
  if (!phi_.allFinite()) throw std::invalid_argument("payload parameters are not finite");
  if (options.subtract_bias) {
    if (!payload.bias) throw std::invalid_argument("the payload has no bias to subtract (estimate with --bias)");
    if (!payload.bias->allFinite()) throw std::invalid_argument("the payload's bias is not finite");
    bias_ = *payload.bias;
  }
  if (payload.estimate_wrench_sign != 1.0 && payload.estimate_wrench_sign != -1.0) {
    throw std::invalid_argument("the payload's wrench sign must be +1 or -1");
  }
  bias_column_scale_ = sign_ * payload.estimate_wrench_sign;
  const Eigen::Index n = payload.covariance.rows();
  if (n == 0 && payload.covariance.cols() == 0) {
    covariance_size_ = 0;
  } else if ((n == kNumInertialParams || n == kNumBiasedParams) && payload.covariance.cols() == n) {
    if (!payload.covariance.allFinite()) throw std::invalid_argument("the payload's covariance is not finite");
    // Without the bias subtracted the prediction is sign·Y·φ alone: only the φ block matters.
    covariance_size_ = (n == kNumBiasedParams && options.subtract_bias) ? kNumBiasedParams : kNumInertialParams;
    covariance_.topLeftCorner(covariance_size_, covariance_size_) =
        payload.covariance.topLeftCorner(covariance_size_, covariance_size_);
  } else {
    throw std::invalid_argument("the payload's covariance must be 10x10 or 16x16, got " + std::to_string(n) + "x" +
                                std::to_string(payload.covariance.cols()));
  }
}

void PayloadCompensator::PredictReading(const Regressor10& Y, Vec6& predicted) const noexcept {
  predicted.noalias() = Y * phi_;
  predicted *= sign_;
  predicted += bias_;
}

void PayloadCompensator::Compensate(const Vec6& reading, const Regressor10& Y, Vec6& contact) const noexcept {
  PredictReading(Y, contact);
  contact = reading - contact;
}

void PayloadCompensator::StandardDeviation(const Regressor10& Y, Vec6& std) const noexcept {
  if (covariance_size_ == 0) {
    std.setZero();
    return;
  }
  // The overall sign of the regressor part does not change the variance: Yₑ = [Y  k·1₆].
  const auto& S = covariance_;
  Eigen::Matrix<double, 6, kNumInertialParams> YS;
  YS.noalias() = Y * S.topLeftCorner<kNumInertialParams, kNumInertialParams>();
  for (int c = 0; c < 6; ++c) {
    double v = YS.row(c).dot(Y.row(c));
    if (covariance_size_ == kNumBiasedParams) {
      const int b = kNumInertialParams + c;
      v += 2.0 * bias_column_scale_ * Y.row(c).dot(S.block<1, kNumInertialParams>(b, 0)) + S(b, b);
    }
    std[c] = std::sqrt(std::max(0.0, v));
  }
}

void PayloadCompensator::Compensate(const ConditionedSample& in, CompensatedSample& out) const noexcept {
  out.t = in.t;
  // The conditioner's F is sign·reading (filtered when filtering): undo the sign.
  Vec6 reading = in.F;
  reading *= sign_;
  Compensate(reading, in.Y, out.contact);
  StandardDeviation(in.Y, out.std);
}

LogCompensationReport CompensateLog(const std::string& log_path, const std::string& payload_json_path,
                                    const LogCompensationOptions& options, const std::string& out_csv_path) {
  return CompensateLog(log_path, LoadCompensationPayload(payload_json_path), options, out_csv_path);
}

LogCompensationReport CompensateLog(const std::string& log_path, const CompensationPayload& payload,
                                    const LogCompensationOptions& options, const std::string& out_csv_path) {
  if (options.cutoff_hz && !(*options.cutoff_hz > 0.0)) {
    throw std::invalid_argument("--cutoff must be positive, got " + std::to_string(*options.cutoff_hz));
  }
  CompensatorOptions co;
  co.wrench_sign = options.wrench_sign;
  co.subtract_bias = options.subtract_bias;
  const PayloadCompensator compensator(payload, co);  // validates sign and bias before any file is touched
  RefuseInputAsOutput(out_csv_path, {log_path});

  LogReaderOptions reader_options;
  reader_options.strict = options.strict;
  if (options.robot) reader_options.joint_count = options.robot->dof();
  reader_options.columns = options.columns;
  LogReader reader(log_path, reader_options);
  std::vector<LogSample> lookahead;
  lookahead.reserve(kLookahead);
  LogSample sample;
  while (lookahead.size() < kLookahead && reader.Next(sample)) lookahead.push_back(sample);
  if (lookahead.empty()) {
    std::string msg = log_path + ": no usable data rows";
    if (reader.rows_skipped() > 0) {
      msg += " (" + std::to_string(reader.rows_skipped()) + " skipped; first: " + reader.errors().front().message + ")";
    }
    throw std::runtime_error(msg);
  }
  LogCompensationReport report;
  report.sample_rate_hz = MedianSampleRate(lookahead);
  const double rate = report.sample_rate_hz > 0 ? report.sample_rate_hz : 1000.0;

  report.std_written = compensator.has_std();
  report.std_includes_bias = compensator.std_includes_bias();
  const auto run = [&](auto& conditioner) {
    report.filtered = conditioner.filtering();
    report.filter_length = conditioner.filter_length();
    report.filter_cutoff_hz = conditioner.filtering() ? conditioner.filter_cutoff_hz() : 0.0;
    ContactWriter writer(out_csv_path, compensator.has_std(), log_path);
    ConditionedSample conditioned;
    CompensatedSample out;
    const auto feed = [&](const LogSample& s) {
      const ConditionerStatus status = conditioner.Push(s, conditioned);
      if (status == ConditionerStatus::kRejected) {
        ++report.rows_rejected;
      } else if (status == ConditionerStatus::kReady) {
        compensator.Compensate(conditioned, out);
        writer.Write(out);
        ++report.rows_written;
      }
    };
    for (const LogSample& s : lookahead) feed(s);
    lookahead.clear();
    while (reader.Next(sample)) feed(sample);
    writer.Close();
    report.samples_filter_edge = conditioner.pending();
    report.filter_restarts = conditioner.restarts();
  };
  if (reader.joint_count() > 0) {
    if (!options.robot) {
      throw std::invalid_argument(log_path + ": a joint-space log (columns q1..q" +
                                  std::to_string(reader.joint_count()) + ") needs a robot model (--robot)");
    }
    const Robot robot(*options.robot);
    const JointConditionerOptions jo =
        JointConditionerOptionsFor(options.wrench_sign, reader.has_joint_velocities(), reader.has_joint_accelerations(),
                                   options.cutoff_hz, rate, "the log");
    JointSampleConditioner conditioner(robot, jo);
    run(conditioner);
  } else {
    const SampleConditionerOptions so = SampleConditionerOptionsFor(
        options.wrench_sign, reader.has_angular_acceleration(), options.cutoff_hz, rate, "the log");
    SampleConditioner conditioner(so);
    run(conditioner);
  }
  report.rows_read = reader.rows_read();
  report.rows_skipped = reader.rows_skipped();
  for (const RowError& e : reader.errors()) {
    if (report.row_errors.size() >= 20) break;
    report.row_errors.push_back(e.message);
  }
  return report;
}

}  // namespace heft
