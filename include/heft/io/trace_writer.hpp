#pragma once
/// @file
/// The estimate over time as CSV (`heft estimate --trace`, `heft live --trace`): one row per trace
/// interval, written through OutputFile (put in place by Close, removed if never closed).

#include <memory>
#include <string>

#include "heft/core/types.hpp"
#include "heft/io/output_file.hpp"

namespace heft {

class TraceWriter {
 public:
  /// Opens `path` and writes the header for n = 10 or 16 parameters. Columns: t, the n parameters,
  /// mass, cx, cy, cz, std_<parameter> for each, std_mass, std_cx, std_cy, std_cz, res_fx … res_tz
  /// (the RMS a-priori residual since the previous row), condition_number.
  /// @throws OutputError as OutputFile.
  TraceWriter(const std::string& path, int n);
  /// One row. `covariance` of θ may be null or not finite (then the std columns are empty); a
  /// condition number that is not finite leaves its column empty.
  template <int N>
  void Write(double t, const ParamVector<N>& theta, const ParamMatrix<N>* covariance, const Vec6& residual_rms,
             double condition_number);
  /// Writes the rest and puts the trace in place (OutputFile::Commit). @throws OutputError.
  void Close() { out_->Commit(); }

 private:
  std::unique_ptr<OutputFile> out_;  // without Close(), its temporary is removed
};

extern template void TraceWriter::Write<kNumInertialParams>(double, const ParamVector<kNumInertialParams>&,
                                                            const ParamMatrix<kNumInertialParams>*, const Vec6&,
                                                            double);
extern template void TraceWriter::Write<kNumBiasedParams>(double, const ParamVector<kNumBiasedParams>&,
                                                          const ParamMatrix<kNumBiasedParams>*, const Vec6&, double);

}  // namespace heft
