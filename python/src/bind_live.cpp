// heft.Live: heft live's estimation loop (heft/pipeline/live_estimator.hpp) fed one sample at a time
// from Python, e.g. from a ROS 2 callback.
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "common.hpp"
#include "heft/io/result_json.hpp"
#include "heft/io/state_archive.hpp"
#include "heft/pipeline/live_estimator.hpp"
#include "heft/robot/robot_model.hpp"

namespace heft::python {
namespace {

/// One estimation over a stream, as `heft live` runs it on its standard input.
class PyLive {
 public:
  PyLive(const EstimationSettings& settings, std::optional<RobotModel> robot, double report_every, bool compensate,
         bool joint_space, bool has_dw, bool has_dq, bool has_ddq) {
    LogEstimationOptions options = ResolveForPython(settings, std::move(robot));
    options.restart_on_change = options.detect_changes;  // a stream is not read twice (as heft live)
    if (!(report_every >= 0.0) || !std::isfinite(report_every)) {
      throw std::invalid_argument("Live: report_every must be a finite number of seconds >= 0 (0: none)");
    }
    StreamLayout layout;
    if (joint_space) {
      if (!options.robot) throw std::invalid_argument("Live: joint_space=True needs robot=");
      layout.joint_count = options.robot->dof();
      layout.has_joint_velocities = has_dq;
      layout.has_joint_accelerations = has_dq && has_ddq;
      if (has_ddq && !has_dq) throw std::invalid_argument("Live: has_ddq=True needs has_dq=True");
    } else {
      layout.has_angular_acceleration = has_dw;
    }
    layout_ = layout;
    LiveSchedule schedule;
    schedule.report_every_s = report_every;
    schedule.compensate = compensate;
    live_ = std::make_unique<LiveEstimator>(options, layout, "python", schedule);
  }

  /// One sample; the step as a dict.
  py::dict Push(double t, const Array& wrench, const std::optional<Array>& specific_force,
                const std::optional<Array>& a, const std::optional<Array>& g, const std::optional<Array>& w,
                const std::optional<Array>& dw, const std::optional<Array>& q, const std::optional<Array>& dq,
                const std::optional<Array>& ddq) {
    if (!std::isfinite(t)) throw std::invalid_argument("Live.push: t is not a finite number");
    LogSample s;
    s.t = t;
    s.wrench = Eigen::Map<const Vec6>(VectorData(wrench, 6, "Live.push: wrench"));
    if (layout_.joint_count == 0) {
      if (q || dq || ddq) throw std::invalid_argument("Live.push: q, dq, ddq given to a sensor-frame stream");
      if (specific_force && (a || g))
        throw std::invalid_argument("Live.push: give specific_force or a and g, not both");
      if (!specific_force && !(a && g)) throw std::invalid_argument("Live.push: missing specific_force (or a and g)");
      if (!w) throw std::invalid_argument("Live.push: missing w");
      if (layout_.has_angular_acceleration != dw.has_value()) {
        throw std::invalid_argument(layout_.has_angular_acceleration ? "Live.push: missing dw (the stream has dw; "
                                                                       "Live(..., has_dw=False) for one without)"
                                                                     : "Live.push: dw given to a stream without dw");
      }
      s.specific_force_S =
          specific_force
              ? Vec3(Eigen::Map<const Vec3>(VectorData(*specific_force, 3, "specific_force")))
              : Vec3(Eigen::Map<const Vec3>(VectorData(*a, 3, "a")) - Eigen::Map<const Vec3>(VectorData(*g, 3, "g")));
      s.w_WS_S = Eigen::Map<const Vec3>(VectorData(*w, 3, "w"));
      if (dw) s.alpha_WS_S = Eigen::Map<const Vec3>(VectorData(*dw, 3, "dw"));
    } else {
      if (specific_force || a || g || w || dw) {
        throw std::invalid_argument("Live.push: sensor-frame motion given to a joint-space stream");
      }
      const int n = layout_.joint_count;
      if (!q) throw std::invalid_argument("Live.push: missing q");
      if (layout_.has_joint_velocities != dq.has_value() || layout_.has_joint_accelerations != ddq.has_value()) {
        throw std::invalid_argument(
            "Live.push: dq and ddq must be given exactly as the stream's has_dq and has_ddq say");
      }
      s.q = ToJointVector(*q, n, "q");
      s.dq = dq ? ToJointVector(*dq, n, "dq") : JointVector::Zero(n);
      s.ddq = ddq ? ToJointVector(*ddq, n, "ddq") : JointVector::Zero(n);
    }
    if (t <= resume_t_) {
      // At or before the loaded checkpoint's last sample: already in its state (a stream replayed
      // from its start), skipped and counted as heft live --resume does.
      CompensatedSample unused;
      (void)live_->Push(s, unused);
      return StepWithoutEstimate(true, false);
    }
    ++rows_;
    if (rows_ > 1 && !(t > last_t_)) {
      // As heft live's reader: a row whose time is not after the previous row's is skipped, counted
      // (rows_skipped, and the result's diagnostic for them) and leaves the estimate as it was.
      ++skipped_for_time_;
      if (row_errors_.size() < 20) {
        row_errors_.push_back("push " + std::to_string(rows_) + ": time " + std::to_string(t) +
                              " s is not after the previous sample's " + std::to_string(last_t_) + " s: skipped");
      }
      return StepWithoutEstimate(false, true);
    }
    last_t_ = t;
    CompensatedSample contact;
    const LiveStep step = live_->Push(s, contact);
    py::dict out;
    out["replayed"] = step.replayed;
    out["skipped"] = false;
    out["report_due"] = step.report_due;
    if (step.contact) {
      out["contact"] = py::array_t<double>(6, contact.contact.data());
      out["contact_std"] = py::array_t<double>(6, contact.std.data());
      out["contact_t"] = contact.t;
    } else {
      out["contact"] = py::none();
    }
    return out;
  }

  /// The estimate so far (the result JSON as text); with compensation the contact wrenches of the
  /// samples after it follow it.
  std::string Result() {
    StreamCounts counts;
    counts.rows_read = rows_;
    counts.rows_skipped = skipped_for_time_;
    counts.rows_skipped_for_time = skipped_for_time_;
    counts.row_errors = row_errors_;
    const EstimationResult r = live_->session().Result(counts);
    std::string text = ResultToJson(r);
    live_->CompensateWith(r);
    return text;
  }

  std::size_t samples() const noexcept { return live_->session().samples_pushed(); }
  std::size_t replayed() const noexcept { return live_->rows_replayed(); }

  /// The whole state into a checkpoint file (heft/io/state_archive.hpp: written atomically, with a
  /// CRC), as `heft live --checkpoint` writes one.
  void Save(const std::string& path) {
    StateWriter w;
    w.Tag("heft.Live");
    VisitCounts(w);
    live_->session().SaveState(w);
    WriteCheckpointFile(path, Fingerprint(), w.bytes());
  }

  /// Restores a state Save wrote from a Live with the same options and columns (else a RuntimeError
  /// naming the mismatch); only into one that has taken no sample. Samples up to the saved last
  /// one are skipped from then on.
  void Load(const std::string& path) {
    if (rows_ > 0 || live_->rows_replayed() > 0 || live_->session().samples_pushed() > 0) {
      throw std::invalid_argument("Live.load: only into a Live that has taken no sample");
    }
    const std::vector<std::uint8_t> payload = ReadCheckpointFile(path, Fingerprint());
    StateReader r(payload, path);
    r.Tag("heft.Live");
    VisitCounts(r);
    live_->session().LoadState(r);
    r.ExpectEnd();
    live_->Resumed();
    if (rows_ > 0) resume_t_ = last_t_;
  }

 private:
  StreamLayout layout_;
  std::unique_ptr<LiveEstimator> live_;
  /// The step of a sample that reached no estimator (replayed, or skipped for its time).
  static py::dict StepWithoutEstimate(bool replayed, bool skipped) {
    py::dict out;
    out["replayed"] = replayed;
    out["skipped"] = skipped;
    out["report_due"] = false;
    out["contact"] = py::none();
    return out;
  }
  std::string Fingerprint() const { return "heft.Live " + live_->session().Fingerprint(); }
  /// The counts a checkpoint carries besides the session (StateWriter / StateReader).
  template <class Archive>
  void VisitCounts(Archive& ar) {
    ar.Value(rows_);
    ar.Value(skipped_for_time_);
    ar.Value(row_errors_);
    ar.Value(last_t_);
  }

  std::size_t rows_ = 0;              // push calls with a finite t
  std::size_t skipped_for_time_ = 0;  // of those, skipped for a time not after the previous one
  std::vector<std::string> row_errors_;
  double last_t_ = 0.0;  // of the last sample taken
  double resume_t_ = -std::numeric_limits<double>::infinity();  // a loaded checkpoint's last sample
};

}  // namespace

void InitLive(py::module_& m) {
  py::class_<PyLive>(m, "_Live")
      .def(py::init<const EstimationSettings&, std::optional<RobotModel>, double, bool, bool, bool, bool, bool>(),
           py::arg("options"), py::arg("robot"), py::arg("report_every"), py::arg("compensate"), py::arg("joint_space"),
           py::arg("has_dw"), py::arg("has_dq"), py::arg("has_ddq"))
      .def("push", &PyLive::Push, py::arg("t"), py::arg("wrench"), py::arg("specific_force") = py::none(),
           py::arg("a") = py::none(), py::arg("g") = py::none(), py::arg("w") = py::none(), py::arg("dw") = py::none(),
           py::arg("q") = py::none(), py::arg("dq") = py::none(), py::arg("ddq") = py::none())
      .def("result", &PyLive::Result)
      .def("save", &PyLive::Save, py::arg("path"))
      .def("load", &PyLive::Load, py::arg("path"))
      .def_property_readonly("samples", &PyLive::samples)
      .def_property_readonly("replayed", &PyLive::replayed);
}

}  // namespace heft::python
