#include "heft/io/trace_writer.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "heft/estimation/excitation.hpp"
#include "heft/estimation/parameter_uncertainty.hpp"
#include "heft/inertia/inertial_parameters.hpp"

namespace heft {

TraceWriter::TraceWriter(const std::string& path, int n) : out_(std::make_unique<OutputFile>(path)) {
  const std::vector<std::string>& names = ParameterNames(n);
  out_->Write("t");
  for (int i = 0; i < n; ++i) out_->Printf(",%s", names[static_cast<std::size_t>(i)].c_str());
  out_->Write(",mass,cx,cy,cz");
  for (int i = 0; i < n; ++i) out_->Printf(",std_%s", names[static_cast<std::size_t>(i)].c_str());
  out_->Write(",std_mass,std_cx,std_cy,std_cz,res_fx,res_fy,res_fz,res_tx,res_ty,res_tz,condition_number\n");
}

template <int N>
void TraceWriter::Write(double t, const ParamVector<N>& theta, const ParamMatrix<N>* covariance,
                        const Vec6& residual_rms, double condition_number) {
  OutputFile& f = *out_;
  f.Printf("%.9f", t);
  for (int i = 0; i < N; ++i) f.Printf(",%.10g", theta[i]);
  const double m = theta[kMass];
  for (int i = 0; i < 4; ++i) {
    const double v = i == 0 ? m : (m > 0 ? theta[i] / m : std::nan(""));
    f.Printf(",%.10g", v);
  }
  if (covariance != nullptr && covariance->allFinite()) {
    for (int i = 0; i < N; ++i) f.Printf(",%.6g", std::sqrt(std::max(0.0, (*covariance)(i, i))));
    const PayloadUncertainty u = PropagateUncertainty(theta, *covariance);
    if (u.available) {
      f.Printf(",%.6g,%.6g,%.6g,%.6g", u.mass, u.com.x(), u.com.y(), u.com.z());
    } else {
      f.Write(",,,,");
    }
  } else {
    for (int i = 0; i < N + 4; ++i) f.Write(",");
  }
  for (int c = 0; c < 6; ++c) f.Printf(",%.6g", residual_rms[c]);
  if (std::isfinite(condition_number)) {
    f.Printf(",%.6g\n", condition_number);
  } else {
    f.Write(",\n");
  }
}

template void TraceWriter::Write<kNumInertialParams>(double, const ParamVector<kNumInertialParams>&,
                                                     const ParamMatrix<kNumInertialParams>*, const Vec6&, double);
template void TraceWriter::Write<kNumBiasedParams>(double, const ParamVector<kNumBiasedParams>&,
                                                   const ParamMatrix<kNumBiasedParams>*, const Vec6&, double);

}  // namespace heft
