// The four estimators as scikit-learn-style Python classes: fit(Y, F) on whole arrays, partial_fit
// on a block or one sample, update on one sample, results in attributes ending in '_'.
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "common.hpp"
#include "heft/core/status.hpp"
#include "heft/estimation/batch_least_squares.hpp"
#include "heft/estimation/excitation.hpp"
#include "heft/estimation/parameter_kalman_filter.hpp"
#include "heft/estimation/recursive_least_squares.hpp"
#include "heft/estimation/recursive_total_least_squares.hpp"
#include "heft/inertia/inertial_parameters.hpp"

namespace heft::python {
namespace {

/// The common options every estimator takes.
/// An estimator's options with the keywords every estimator takes: channel_sigma (None: the default)
/// and the sample limits.
template <class Options>
Options CommonOptions(const std::optional<Array>& channel_sigma, double max_abs_wrench, double max_abs_regressor) {
  Options o;
  o.channel_sigma = DefaultChannelSigma();
  if (channel_sigma) o.channel_sigma = Vec6(VectorData(*channel_sigma, 6, "channel_sigma"));
  o.limits.max_abs_wrench = max_abs_wrench;
  o.limits.max_abs_regressor = max_abs_regressor;
  return o;
}

/// A recursive estimator's options: CommonOptions and its initial covariance.
template <class Options>
Options RecursiveOptions(double initial_covariance, const std::optional<Array>& channel_sigma, double max_abs_wrench,
                         double max_abs_regressor) {
  Options o = CommonOptions<Options>(channel_sigma, max_abs_wrench, max_abs_regressor);
  o.initial_covariance = initial_covariance;
  return o;
}

/// A Python estimator of either size: N = 10 or, with bias=True, 16. `Impl<N>` is the C++ estimator.
template <template <int> class Impl, class Options>
class PyEstimator {
 public:
  PyEstimator(bool bias, Options options, std::optional<Array> initial_theta)
      : bias_(bias), options_(std::move(options)) {
    if (initial_theta) {
      const double* p = VectorData(*initial_theta, n_params(), "initial_theta");
      theta0_ = Eigen::VectorXd::Map(p, n_params());
    }
    Reset();  // validates the options (the constructors throw std::invalid_argument)
  }

  int n_params() const noexcept { return bias_ ? kNumBiasedParams : kNumInertialParams; }
  bool bias() const noexcept { return bias_; }

  void Reset() {
    last_t_.reset();
    solution_valid_ = false;
    if (bias_) {
      e16_ = Make<kNumBiasedParams>();
    } else {
      e10_ = Make<kNumInertialParams>();
    }
  }

  /// Feeds every sample of (Y, F): Y (n, 6, N) or (6, N); F (n, 6) or (6,). `t` (n,) or `dt` only
  /// for the Kalman filter. Returns the number of samples rejected in this call.
  std::size_t Feed(const Array& Y, const Array& F, const std::optional<Array>& t, double dt) {
    const int N = n_params();
    py::ssize_t n = 0;
    if (Y.ndim() == 2 && Y.shape(0) == 6 && Y.shape(1) == N && F.ndim() == 1 && F.shape(0) == 6) {
      n = 1;
    } else if (Y.ndim() == 3 && Y.shape(1) == 6 && Y.shape(2) == N && F.ndim() == 2 && F.shape(1) == 6 &&
               F.shape(0) == Y.shape(0)) {
      n = Y.shape(0);
    } else {
      throw std::invalid_argument("expected Y of shape (n, 6, " + std::to_string(N) + ") and F of shape (n, 6), or Y (6, " +
                                  std::to_string(N) + ") and F (6,)");
    }
    const double* tp = nullptr;
    if (t) {
      if (!kIsKalman) throw std::invalid_argument("t applies to the Kalman filter only");
      tp = VectorData(*t, n, "t");
    }
    solution_valid_ = false;
    std::size_t rejected = 0;
    py::gil_scoped_release release;  // the arrays stay alive: the caller holds them
    for (py::ssize_t k = 0; k < n; ++k) {
      double step = dt;
      if (tp) {
        step = last_t_ ? tp[k] - *last_t_ : 0.0;
      }
      const UpdateStatus s = bias_ ? UpdateOne<kNumBiasedParams>(*e16_, Y.data() + 6 * N * k, F.data() + 6 * k, step)
                                   : UpdateOne<kNumInertialParams>(*e10_, Y.data() + 6 * N * k, F.data() + 6 * k, step);
      if (s != UpdateStatus::kOk) {
        ++rejected;
      } else if (tp) {
        last_t_ = tp[k];
      }
    }
    return rejected;
  }

  /// One sample; returns "ok" or why it was rejected.
  std::string Update(const Array& Y, const Array& F, double dt) {
    const int N = n_params();
    if (!(Y.ndim() == 2 && Y.shape(0) == 6 && Y.shape(1) == N && F.ndim() == 1 && F.shape(0) == 6)) {
      throw std::invalid_argument("update: expected Y of shape (6, " + std::to_string(N) + ") and F of shape (6,)");
    }
    solution_valid_ = false;
    const UpdateStatus s = bias_ ? UpdateOne<kNumBiasedParams>(*e16_, Y.data(), F.data(), dt)
                                 : UpdateOne<kNumInertialParams>(*e10_, Y.data(), F.data(), dt);
    return std::string(ToString(s));
  }

  Eigen::VectorXd Theta() const {
    if constexpr (kIsBatch) {
      return Solution().theta;
    } else {
      return bias_ ? Eigen::VectorXd(e16_->theta()) : Eigen::VectorXd(e10_->theta());
    }
  }
  Eigen::MatrixXd Covariance() const {
    if constexpr (kIsBatch) {
      return Solution().covariance;
    } else {
      return bias_ ? Eigen::MatrixXd(e16_->covariance()) : Eigen::MatrixXd(e10_->covariance());
    }
  }
  Eigen::MatrixXd Information() const {
    if constexpr (kIsRtls) {
      return bias_ ? Eigen::MatrixXd(e16_->augmented_information()) : Eigen::MatrixXd(e10_->augmented_information());
    } else {
      return bias_ ? Eigen::MatrixXd(e16_->information()) : Eigen::MatrixXd(e10_->information());
    }
  }
  std::size_t SamplesUsed() const { return bias_ ? e16_->samples_used() : e10_->samples_used(); }
  std::size_t SamplesRejected() const { return bias_ ? e16_->samples_rejected() : e10_->samples_rejected(); }

  /// The batch solution (cached until the next update).
  struct Solved {
    Eigen::VectorXd theta;
    Eigen::MatrixXd covariance;
    Vec6 channel_sigma = Vec6::Zero();
    Vec6 residual_rms = Vec6::Zero();
    ExcitationReport excitation;
  };
  const Solved& Solution() const {
    static_assert(kIsBatch);
    if (!solution_valid_) {
      if (SamplesUsed() == 0) throw std::runtime_error("BatchLeastSquares: no samples; call fit or partial_fit first");
      if (bias_) {
        Store(e16_->Solve());
      } else {
        Store(e10_->Solve());
      }
      solution_valid_ = true;
    }
    return solution_;
  }
  double NoiseRatio() const {
    static_assert(kIsRtls);
    return bias_ ? e16_->noise_ratio() : e10_->noise_ratio();
  }

  static constexpr bool kIsBatch = std::is_same_v<Impl<10>, BatchLeastSquares<10>>;
  static constexpr bool kIsRtls = std::is_same_v<Impl<10>, RecursiveTotalLeastSquares<10>>;
  static constexpr bool kIsKalman = std::is_same_v<Impl<10>, ParameterKalmanFilter<10>>;

 private:
  template <int N>
  std::unique_ptr<Impl<N>> Make() const {
    if constexpr (kIsBatch) {
      return std::make_unique<Impl<N>>(options_);
    } else {
      ParamVector<N> theta0 = ParamVector<N>::Zero();
      if (theta0_.size() == N) theta0 = theta0_;
      return std::make_unique<Impl<N>>(options_, theta0);
    }
  }
  template <int N>
  static UpdateStatus UpdateOne(Impl<N>& e, const double* Y_rowmajor, const double* F, double dt) noexcept {
    // C-order (6, N) rows: a fixed-size copy on the stack, no heap.
    const RegressorMatrix<N> Y = Eigen::Map<const Eigen::Matrix<double, 6, N, Eigen::RowMajor>>(Y_rowmajor);
    const Vec6 f = Eigen::Map<const Vec6>(F);
    if constexpr (kIsKalman) {
      return e.Update(Y, f, dt);
    } else {
      (void)dt;
      return e.Update(Y, f);
    }
  }
  template <class S>
  void Store(const S& s) const {
    solution_.theta = s.theta;
    solution_.covariance = s.covariance;
    solution_.channel_sigma = s.channel_sigma;
    solution_.residual_rms = s.residual_rms;
    solution_.excitation = s.excitation;
  }

  bool bias_;
  Options options_;
  Eigen::VectorXd theta0_;
  std::unique_ptr<Impl<kNumInertialParams>> e10_;
  std::unique_ptr<Impl<kNumBiasedParams>> e16_;
  std::optional<double> last_t_;
  mutable bool solution_valid_ = false;
  mutable Solved solution_;
};

py::dict ExcitationToDict(const ExcitationReport& r) {
  py::dict d;
  d["size"] = r.size;
  d["rank"] = r.rank;
  d["condition_number"] = r.condition_number;
  d["full_rank"] = r.full_rank();
  d["summary"] = r.Summary();
  py::list unexcited, weak;
  for (const auto& e : r.unexcited) unexcited.append(e.Describe());
  for (const auto& e : r.weak) weak.append(e.Describe());
  d["unexcited"] = unexcited;
  d["weak"] = weak;
  return d;
}

/// The methods and attributes every estimator class has.
template <class W, class C>
void DefineCommon(C& cls) {
  cls.def(
         "fit",
         [](W& self, const Array& Y, const Array& F, const std::optional<Array>& t, double dt) -> W& {
           self.Reset();
           self.Feed(Y, F, t, dt);
           return self;
         },
         py::arg("Y"), py::arg("F"), py::kw_only(), py::arg("t") = py::none(), py::arg("dt") = 0.0,
         py::return_value_policy::reference_internal,
         "Forgets everything, then feeds every sample: Y (n, 6, N), F (n, 6). Returns self.")
      .def(
          "partial_fit",
          [](W& self, const Array& Y, const Array& F, const std::optional<Array>& t, double dt) -> W& {
            self.Feed(Y, F, t, dt);
            return self;
          },
          py::arg("Y"), py::arg("F"), py::kw_only(), py::arg("t") = py::none(), py::arg("dt") = 0.0,
          py::return_value_policy::reference_internal,
          "Feeds a block (Y (n, 6, N), F (n, 6)) or one sample (Y (6, N), F (6,)) on top of what is in. Returns self.")
      .def("reset", &W::Reset, "Forgets every sample.")
      .def(
          "predict",
          [](const W& self, const Array& Y) {
            const int N = self.n_params();
            const Eigen::VectorXd theta = self.Theta();
            if (Y.ndim() == 2 && Y.shape(0) == 6 && Y.shape(1) == N) {
              return py::array_t<double>(py::cast(
                  Eigen::VectorXd(Eigen::Map<const Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::RowMajor>>(Y.data(), 6, N) *
                                  theta)));
            }
            if (!(Y.ndim() == 3 && Y.shape(1) == 6 && Y.shape(2) == N)) {
              throw std::invalid_argument("predict: expected Y of shape (n, 6, " + std::to_string(N) + ")");
            }
            const py::ssize_t n = Y.shape(0);
            py::array_t<double> out({n, py::ssize_t{6}});
            Eigen::Map<Eigen::VectorXd>(out.mutable_data(), 6 * n) =
                Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(Y.data(), 6 * n, N) *
                theta;
            return out;
          },
          py::arg("Y"), "The wrenches Y theta_ (n, 6) predicted by the current estimate.")
      .def_property_readonly("n_params_", &W::n_params)
      .def_property_readonly("bias", &W::bias)
      .def_property_readonly("theta_", &W::Theta, "The parameter estimate: [phi] (10) or [phi; b] (16).")
      .def_property_readonly("covariance_", &W::Covariance)
      .def_property_readonly("information_", &W::Information)
      .def_property_readonly("samples_used_", &W::SamplesUsed)
      .def_property_readonly("samples_rejected_", &W::SamplesRejected)
      .def_property_readonly(
          "parameters_", [](const W& self) { return InertialParameters(Vector10d(self.Theta().template head<10>())); },
          "theta_'s first ten entries as InertialParameters.")
      .def_property_readonly(
          "bias_",
          [](const W& self) -> py::object {
            if (!self.bias()) return py::none();
            return py::cast(Vec6(self.Theta().template tail<6>()));
          },
          "The six sensor offsets (bias=True), else None.");
}

}  // namespace

void InitEstimators(py::module_& m) {
  const SampleLimits default_limits;

  using Batch = PyEstimator<BatchLeastSquares, BatchLeastSquaresOptions>;
  py::class_<Batch> batch(m, "BatchLeastSquares",
                          "Batch weighted least squares with feasible re-weighting (batch_least_squares.hpp).");
  batch.def(py::init([](bool bias, std::optional<Array> channel_sigma, bool reweight, double rank_tolerance,
                        double max_abs_wrench, double max_abs_regressor) {
              auto o = CommonOptions<BatchLeastSquaresOptions>(channel_sigma, max_abs_wrench, max_abs_regressor);
              o.reweight = reweight;
              o.rank_tolerance = rank_tolerance;
              return std::make_unique<Batch>(bias, o, std::nullopt);
            }),
            py::arg("bias") = false, py::kw_only(), py::arg("channel_sigma") = py::none(), py::arg("reweight") = true,
            py::arg("rank_tolerance") = kDefaultRankTolerance, py::arg("max_abs_wrench") = default_limits.max_abs_wrench,
            py::arg("max_abs_regressor") = default_limits.max_abs_regressor);
  DefineCommon<Batch>(batch);
  batch.def_property_readonly("channel_sigma_", [](const Batch& b) { return b.Solution().channel_sigma; })
      .def_property_readonly("residual_rms_", [](const Batch& b) { return b.Solution().residual_rms; })
      .def_property_readonly("condition_number_", [](const Batch& b) { return b.Solution().excitation.condition_number; })
      .def_property_readonly("rank_", [](const Batch& b) { return b.Solution().excitation.rank; })
      .def_property_readonly("excitation_", [](const Batch& b) { return ExcitationToDict(b.Solution().excitation); });

  using Rls = PyEstimator<RecursiveLeastSquares, RecursiveLeastSquaresOptions>;
  py::class_<Rls> rls(m, "RecursiveLeastSquares",
                      "Recursive weighted least squares with forgetting, information form (recursive_least_squares.hpp).");
  rls.def(py::init([](bool bias, double forgetting, const std::string& forgetting_mode, double initial_covariance,
                      std::optional<Array> initial_theta, std::optional<Array> channel_sigma, double max_abs_wrench,
                      double max_abs_regressor) {
            auto o = RecursiveOptions<RecursiveLeastSquaresOptions>(initial_covariance, channel_sigma, max_abs_wrench,
                                                                    max_abs_regressor);
            o.forgetting = forgetting;
            o.forgetting_mode = ParseForgettingMode(forgetting_mode);
            return std::make_unique<Rls>(bias, o, initial_theta);
          }),
          py::arg("bias") = false, py::kw_only(), py::arg("forgetting") = 1.0,
          py::arg("forgetting_mode") = "exponential", py::arg("initial_covariance") = 1e4,
          py::arg("initial_theta") = py::none(), py::arg("channel_sigma") = py::none(),
          py::arg("max_abs_wrench") = default_limits.max_abs_wrench,
          py::arg("max_abs_regressor") = default_limits.max_abs_regressor);
  DefineCommon<Rls>(rls);
  rls.def("update", [](Rls& self, const Array& Y, const Array& F) { return self.Update(Y, F, 0.0); }, py::arg("Y"),
          py::arg("F"), "One sample: Y (6, N), F (6,). Returns 'ok' or why it was rejected (state unchanged).");

  using Rtls = PyEstimator<RecursiveTotalLeastSquares, RecursiveTotalLeastSquaresOptions>;
  py::class_<Rtls> rtls(m, "RecursiveTotalLeastSquares",
                        "Recursive total least squares, errors in Y and F (Kubus et al. 2008; "
                        "recursive_total_least_squares.hpp).");
  rtls.def(py::init([](bool bias, double forgetting, double initial_covariance, double sigma_specific_force,
                       double sigma_angular_velocity, double sigma_angular_acceleration, int iterations,
                       std::optional<Array> initial_theta, std::optional<Array> channel_sigma, double max_abs_wrench,
                       double max_abs_regressor) {
             auto o = RecursiveOptions<RecursiveTotalLeastSquaresOptions>(initial_covariance, channel_sigma,
                                                                          max_abs_wrench, max_abs_regressor);
             o.forgetting = forgetting;
             o.sigma_specific_force = sigma_specific_force;
             o.sigma_angular_velocity = sigma_angular_velocity;
             o.sigma_angular_acceleration = sigma_angular_acceleration;
             o.iterations = iterations;
             return std::make_unique<Rtls>(bias, o, initial_theta);
           }),
           py::arg("bias") = false, py::kw_only(), py::arg("forgetting") = 1.0, py::arg("initial_covariance") = 1e4,
           py::arg("sigma_specific_force") = 0.0, py::arg("sigma_angular_velocity") = 0.0,
           py::arg("sigma_angular_acceleration") = 0.0, py::arg("iterations") = 1, py::arg("initial_theta") = py::none(),
           py::arg("channel_sigma") = py::none(), py::arg("max_abs_wrench") = default_limits.max_abs_wrench,
           py::arg("max_abs_regressor") = default_limits.max_abs_regressor);
  DefineCommon<Rtls>(rtls);
  rtls.def("update", [](Rtls& self, const Array& Y, const Array& F) { return self.Update(Y, F, 0.0); }, py::arg("Y"),
           py::arg("F"), "One sample: Y (6, N), F (6,). Returns 'ok' or why it was rejected (state unchanged).")
      .def_property_readonly("noise_ratio_", &Rtls::NoiseRatio, "mu = v'Av / v'Cv (about 1 when the sigmas fit).");

  using Kf = PyEstimator<ParameterKalmanFilter, ParameterKalmanFilterOptions>;
  py::class_<Kf> kf(m, "ParameterKalmanFilter",
                    "Kalman filter on random-walk parameters, information form (parameter_kalman_filter.hpp). "
                    "fit/partial_fit take t= (sample times, dt from them) or a constant dt=.");
  kf.def(py::init([](bool bias, double q_mass, double q_first_moment, double q_inertia, double q_force_bias,
                     double q_torque_bias, double initial_covariance, std::optional<Array> initial_theta,
                     std::optional<Array> channel_sigma, double max_abs_wrench, double max_abs_regressor) {
           auto o = RecursiveOptions<ParameterKalmanFilterOptions>(initial_covariance, channel_sigma, max_abs_wrench,
                                                                   max_abs_regressor);
           o.process_noise = ParameterProcessNoise{q_mass, q_first_moment, q_inertia, q_force_bias, q_torque_bias};
           return std::make_unique<Kf>(bias, o, initial_theta);
         }),
         py::arg("bias") = false, py::kw_only(), py::arg("q_mass") = 0.0, py::arg("q_first_moment") = 0.0,
         py::arg("q_inertia") = 0.0, py::arg("q_force_bias") = 0.0, py::arg("q_torque_bias") = 0.0,
         py::arg("initial_covariance") = 1e4, py::arg("initial_theta") = py::none(),
         py::arg("channel_sigma") = py::none(), py::arg("max_abs_wrench") = default_limits.max_abs_wrench,
         py::arg("max_abs_regressor") = default_limits.max_abs_regressor);
  DefineCommon<Kf>(kf);
  kf.def("update", &Kf::Update, py::arg("Y"), py::arg("F"), py::arg("dt") = 0.0,
         "One sample with the time dt since the previous one. Returns 'ok' or why it was rejected.");
}

}  // namespace heft::python
