#pragma once
/// @file
/// Payload compensation: subtracts the payload's gravity and inertia wrench (and, if asked, the
/// sensor's offset) from each reading, leaving what the sensor would read if the payload weighed
/// nothing — the contact wrench, in the sensor's own convention (docs/compensation.md).
///
/// Signs (docs/conventions.md). heft's model is `sign·reading = Y·φ + b_heft − F_env`, where
/// `F_env` is the wrench the environment exerts on the payload (at So, in S) and `sign` the log's
/// wrench sign. The raw offset is `bias = sign·b_heft` (the result JSON's "bias"), so
///
///     contact = reading − sign·(Y·φ) − bias   (= −sign·F_env, in the reading's convention)
///
/// and its predicted standard deviation from the parameter uncertainty Σ is
/// `std = sqrt(diag(Yₑ·Σ·Yₑᵀ))` with `Yₑ = Y` (10×10 Σ, or its φ block when the bias is not
/// subtracted) or `Yₑ = [Y  k·1₆]` (16×16 Σ with the bias subtracted; k = sign·sign_est, +1 when the
/// log has the sign of the log the payload was estimated from). The std covers the parameters
/// only, not the sensor's own noise, which the contact still carries.

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "heft/core/types.hpp"
#include "heft/io/column_map.hpp"
#include "heft/inertia/inertial_parameters.hpp"
#include "heft/pipeline/sample_conditioner.hpp"
#include "heft/robot/robot_model.hpp"

namespace heft {

/// What compensation needs to know about the payload.
struct CompensationPayload {
  InertialParameters phi;   ///< about So, in S (the seed's order)
  /// The offset of the raw reading (the result JSON's "bias"); unset when not known.
  std::optional<Vec6> bias;
  /// Covariance of [φ] (10×10) or [φ; b_heft] (16×16, the bias in heft's sign convention: offsets
  /// of sign·reading), rows in ParameterNames order; 0×0 when unknown.
  Eigen::MatrixXd covariance;
  /// The wrench sign of the log the payload was estimated from (the result JSON's "wrench_sign"),
  /// which relates the covariance's bias block to the raw reading; +1 when the file has none.
  double estimate_wrench_sign = 1.0;
  bool has_wrench_sign = false;  ///< the file gave "wrench_sign"
};

/// Reads a result JSON (`heft estimate -o`: "phi", optional "bias" {force, torque},
/// "covariance" with "covariance_order", "wrench_sign") or a payload JSON (LoadPayloadJson:
/// "mass", "com", "inertia_com"; optional "bias"). "phi" wins when both are present.
/// @throws std::runtime_error "FILE: field 'covariance[3][2]': …" naming the file and the field.
CompensationPayload LoadCompensationPayload(const std::string& path);

struct CompensatorOptions {
  double wrench_sign = 1.0;     ///< of the log being compensated: +1 heft's convention, −1 the opposite
  bool subtract_bias = false;   ///< also subtract CompensationPayload::bias (which must then be set)
};

/// One compensated sample.
struct CompensatedSample {
  double t = 0.0;               ///< s (of the sample a filtered output is centred on)
  Vec6 contact = Vec6::Zero();  ///< [f; τ] the sensor would read without the payload (reading's sign)
  Vec6 std = Vec6::Zero();      ///< predicted std of `contact` from the parameter covariance; 0 without one
};

/// The per-sample compensator. Construction validates and copies; every other call is
/// allocation-free and thread-compatible (const).
class PayloadCompensator {
 public:
  /// @throws std::invalid_argument for a wrench sign other than ±1, subtract_bias without a bias,
  /// or a covariance that is not 10×10 or 16×16.
  PayloadCompensator(const CompensationPayload& payload, const CompensatorOptions& options);

  /// The payload's share of the reading: sign·(Y·φ) (+ bias when subtracted).
  void PredictReading(const Regressor10& Y, Vec6& predicted) const noexcept;
  /// contact = reading − PredictReading(Y): `reading` raw (the log's sign), `Y` of the motion at the
  /// same instant.
  void Compensate(const Vec6& reading, const Regressor10& Y, Vec6& contact) const noexcept;
  /// sqrt(diag(Yₑ·Σ·Yₑᵀ)) of the prediction; zeros when no covariance is known.
  void StandardDeviation(const Regressor10& Y, Vec6& std) const noexcept;
  /// From a conditioned sample (F in heft's sign, filtered or not, Y filtered alike): contact and std.
  void Compensate(const ConditionedSample& in, CompensatedSample& out) const noexcept;

  bool has_std() const noexcept { return covariance_size_ > 0; }
  /// Whether the std includes the bias's uncertainty (16×16 covariance and the bias subtracted).
  bool std_includes_bias() const noexcept { return covariance_size_ == kNumBiasedParams; }
  const CompensatorOptions& options() const noexcept { return options_; }

 private:
  Vector10d phi_;
  Vec6 bias_ = Vec6::Zero();  // subtracted (zero when not asked)
  double sign_;
  double bias_column_scale_ = 1.0;  // k in docs: sign·estimate_wrench_sign
  int covariance_size_ = 0;         // 0, 10 or 16 (the part used)
  ParamMatrix<kNumBiasedParams> covariance_ = ParamMatrix<kNumBiasedParams>::Zero();
  CompensatorOptions options_;
};

struct LogCompensationOptions {
  double wrench_sign = 1.0;      ///< of the log (as LogEstimationOptions::wrench_sign)
  bool subtract_bias = false;    ///< subtract the payload's bias (error if it has none)
  bool strict = false;           ///< a malformed row is fatal instead of skipped
  ColumnMap columns;             ///< how the log's columns map to heft's (heft/io/column_map.hpp)
  /// Low-pass cutoff (Hz), as for `heft estimate`. Unset: no filter when the log has its motion
  /// derivatives (dw*, or dq and ddq), kDefaultDerivativeCutoffHz when they must be derived. With a
  /// filter the contact is low-passed too, at this cutoff (docs/compensation.md).
  std::optional<double> cutoff_hz;
  /// The robot, for joint-space logs (q1 … qN).
  std::optional<RobotModel> robot;
};

/// What a CompensateLog run did.
struct LogCompensationReport {
  std::size_t rows_read = 0;       ///< usable rows in
  std::size_t rows_skipped = 0;    ///< malformed rows skipped by the reader
  std::size_t rows_rejected = 0;   ///< rows the conditioner refused (non-finite)
  std::size_t rows_written = 0;    ///< output rows
  std::size_t samples_filter_edge = 0;  ///< rows lost to the filter's fill (start and after gaps)
  std::size_t filter_restarts = 0;
  bool filtered = false;
  double filter_cutoff_hz = 0.0;   ///< when filtered
  int filter_length = 1;
  double sample_rate_hz = 0.0;     ///< median, of the first rows
  bool std_written = false;        ///< the output has std_fx … std_tz
  bool std_includes_bias = false;
  std::vector<std::string> row_errors;  ///< the first 20 reader messages "FILE:LINE:COL: …"
};

/// Compensates the log at `log_path` row by row in constant memory and writes `out_csv_path`:
/// `t,fx,fy,fz,tx,ty,tz` and, when the payload has a covariance, `std_fx,…,std_tz`.
/// @throws LogFormatError (file, header, joint columns, strict row errors), std::invalid_argument
/// (bad options, a joint-space log without a robot, --bias without a bias), std::runtime_error
/// (no usable row, the output cannot be written).
LogCompensationReport CompensateLog(const std::string& log_path, const CompensationPayload& payload,
                                    const LogCompensationOptions& options, const std::string& out_csv_path);

/// As above, the payload read by LoadCompensationPayload(payload_json_path).
LogCompensationReport CompensateLog(const std::string& log_path, const std::string& payload_json_path,
                                    const LogCompensationOptions& options, const std::string& out_csv_path);

}  // namespace heft
