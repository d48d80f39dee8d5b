// Robot models and their kinematics and dynamics, the simulator, log reading, and the whole
// estimation (`heft estimate`) from a path or from arrays.
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "common.hpp"
#include "heft/compliant/spring_identification.hpp"
#include "heft/io/csv_log.hpp"
#include "heft/io/result_json.hpp"
#include "heft/pipeline/bag_input.hpp"
#include "heft/pipeline/estimation_session.hpp"
#include "heft/pipeline/log_estimation.hpp"
#include "heft/pipeline/payload_prior.hpp"
#include "heft/pipeline/spring_log.hpp"
#include "heft/robot/robot.hpp"
#include "heft/robot/robot_loader.hpp"
#include "heft/robot/robot_model.hpp"
#include "heft/sim/ft_sensor.hpp"
#include "heft/sim/motion_sensors.hpp"
#include "heft/sim/payload_source.hpp"
#include "heft/sim/simulation.hpp"
#include "heft/sim/trajectory.hpp"
#include "heft/spatial/so3.hpp"

namespace heft::python {
namespace {

/// A Robot with its own workspace. Not thread-safe (one RobotData).
class PyRobot {
 public:
  explicit PyRobot(const RobotModel& model) : robot_(model), data_(std::make_unique<RobotData>()) {}
  const Robot& robot() const noexcept { return robot_; }
  RobotData& data() const noexcept { return *data_; }
  int dof() const noexcept { return robot_.dof(); }
  JointVector Joints(const Array& a, const char* what) const { return ToJointVector(a, dof(), what); }

 private:
  Robot robot_;
  std::unique_ptr<RobotData> data_;
};

/// Rows of an (n, dof) joint array, or -1 for a 1-D (dof,) one.
py::ssize_t JointRows(const Array& a, int dof, const char* what) {
  if (a.ndim() == 1 && a.shape(0) == dof) return -1;
  if (a.ndim() == 2 && a.shape(1) == dof) return a.shape(0);
  throw std::invalid_argument(std::string(what) + ": expected shape (" + std::to_string(dof) + ",) or (n, " +
                              std::to_string(dof) + ")");
}

JointVector RowOf(const Array& a, py::ssize_t k, int dof) {
  JointVector v(dof);
  for (int j = 0; j < dof; ++j) v[j] = a.data()[k * dof + j];
  return v;
}

py::array_t<double> NewArray(py::ssize_t rows, py::ssize_t cols) {
  return rows < 0 ? py::array_t<double>(cols) : py::array_t<double>({rows, cols});
}

/// A numpy array that owns `v` (moved into a capsule): no copy of the data.
py::array_t<double> Adopt(std::vector<double>&& v, std::vector<py::ssize_t> shape) {
  auto* owned = new std::vector<double>(std::move(v));
  py::capsule free_when_done(owned, [](void* p) { delete static_cast<std::vector<double>*>(p); });
  return py::array_t<double>(shape, owned->data(), free_when_done);
}

/// Log columns given as arrays, checked once; row k becomes a LogSample.
struct ArrayLog {
  py::ssize_t n = 0;
  int joints = 0;
  const double *t = nullptr, *wrench = nullptr, *s = nullptr, *a = nullptr, *g = nullptr, *w = nullptr,
               *dw = nullptr, *q = nullptr, *dq = nullptr, *ddq = nullptr;
  StreamLayout layout;

  void Fill(py::ssize_t k, LogSample& x) const {
    x.t = t[k];
    x.wrench = Eigen::Map<const Vec6>(wrench + 6 * k);
    if (joints == 0) {
      x.specific_force_S = s ? Vec3(Eigen::Map<const Vec3>(s + 3 * k))
                             : Vec3(Eigen::Map<const Vec3>(a + 3 * k) - Eigen::Map<const Vec3>(g + 3 * k));
      x.w_WS_S = Eigen::Map<const Vec3>(w + 3 * k);
      x.alpha_WS_S = dw ? Vec3(Eigen::Map<const Vec3>(dw + 3 * k)) : Vec3::Zero();
      x.q.resize(0);
      x.dq.resize(0);
      x.ddq.resize(0);
    } else {
      x.specific_force_S.setZero();
      x.w_WS_S.setZero();
      x.alpha_WS_S.setZero();
      x.q = Eigen::Map<const JointVector>(q + joints * k, joints);
      x.dq = dq ? JointVector(Eigen::Map<const JointVector>(dq + joints * k, joints)) : JointVector::Zero(joints);
      x.ddq = ddq ? JointVector(Eigen::Map<const JointVector>(ddq + joints * k, joints)) : JointVector::Zero(joints);
    }
  }
};

const double* Column(const std::optional<Array>& a, py::ssize_t n, py::ssize_t width, const char* name) {
  if (!a) return nullptr;
  const bool ok = width == 1 ? (a->ndim() == 1 && a->shape(0) == n) : (a->ndim() == 2 && a->shape(0) == n && a->shape(1) == width);
  if (!ok) {
    throw std::invalid_argument("estimate: array '" + std::string(name) + "' must have shape (" + std::to_string(n) +
                                (width == 1 ? "" : ", " + std::to_string(width)) + ")");
  }
  for (py::ssize_t i = 0; i < n * width; ++i) {
    if (!std::isfinite(a->data()[i])) {
      throw std::invalid_argument("estimate: array '" + std::string(name) + "' row " + std::to_string(i / width) +
                                  ": non-finite value");
    }
  }
  return a->data();
}

/// One pass of the session over the arrays (as EstimateFromLog's pass over a file).
EstimationResult ArrayPass(const ArrayLog& log, const LogEstimationOptions& options, double t_from, bool detect,
                           bool skip_before) {
  LogEstimationOptions pass_options = options;
  pass_options.detect_changes = detect;
  EstimationSession session(pass_options, log.layout, "arrays", t_from);
  LogSample sample;
  for (py::ssize_t k = 0; k < log.n; ++k) {
    log.Fill(k, sample);
    if (!(skip_before && sample.t < t_from)) session.Push(sample);
  }
  if (session.samples_pushed() == 0) {
    throw std::runtime_error("arrays: no sample after the last detected change (t = " + std::to_string(t_from) + " s)");
  }
  session.CloseTrace();
  StreamCounts counts;
  counts.rows_read = static_cast<std::size_t>(log.n);
  return session.Result(counts);
}

/// EstimateFromLog for arrays: the same session, the same second pass after a detected change.
std::string EstimateArrays(const std::optional<Array>& t, const std::optional<Array>& wrench,
                           const std::optional<Array>& specific_force, const std::optional<Array>& a,
                           const std::optional<Array>& g, const std::optional<Array>& w, const std::optional<Array>& dw,
                           const std::optional<Array>& q, const std::optional<Array>& dq, const std::optional<Array>& ddq,
                           const EstimationSettings& settings, std::optional<RobotModel> robot) {
  const LogEstimationOptions given = ResolveForPython(settings, std::move(robot));
  const BagSource& bag = settings.bag;
  if (!bag.wrench_topic.empty() || !bag.joint_topic.empty() || !bag.imu_topic.empty() || !bag.ignore_joints.empty()) {
    throw std::invalid_argument("estimate: wrench_topic, joint_topic, imu_topic and ignore_joints apply to a ROS bag "
                                "given as the log's path, not to arrays");
  }
  if (!t || !wrench) throw std::invalid_argument("estimate: arrays 't' and 'wrench' are required");
  if (t->ndim() != 1 || t->shape(0) == 0) throw std::invalid_argument("estimate: array 't' must be 1-D and not empty");
  ArrayLog log;
  log.n = t->shape(0);
  log.t = Column(t, log.n, 1, "t");
  for (py::ssize_t k = 1; k < log.n; ++k) {
    if (!(log.t[k] > log.t[k - 1])) {
      throw std::invalid_argument("estimate: array 't' row " + std::to_string(k) + ": time does not increase");
    }
  }
  log.wrench = Column(wrench, log.n, 6, "wrench");
  if (q) {
    if (specific_force || a || g || w || dw) {
      throw std::invalid_argument("estimate: give either joint arrays (q, dq, ddq) or sensor-frame motion, not both");
    }
    if (!given.robot) throw std::invalid_argument("estimate: joint-space arrays (q) need robot=");
    log.joints = q->ndim() == 2 ? static_cast<int>(q->shape(1)) : 0;
    if (log.joints != given.robot->dof()) {
      throw std::invalid_argument("estimate: array 'q' must have shape (n, " + std::to_string(given.robot->dof()) +
                                  ") for robot '" + given.robot->name + "'");
    }
    log.q = Column(q, log.n, log.joints, "q");
    log.dq = Column(dq, log.n, log.joints, "dq");
    log.ddq = Column(ddq, log.n, log.joints, "ddq");
    if (!log.dq && log.ddq) throw std::invalid_argument("estimate: 'ddq' given without 'dq'");
  } else {
    if (dq || ddq) throw std::invalid_argument("estimate: 'dq'/'ddq' given without 'q'");
    if (specific_force && (a || g)) throw std::invalid_argument("estimate: give 'specific_force' or 'a' and 'g', not both");
    if (!specific_force && !(a && g)) {
      throw std::invalid_argument("estimate: missing motion arrays: 'specific_force' (or 'a' and 'g') and 'w'");
    }
    if (!w) throw std::invalid_argument("estimate: missing motion array 'w'");
    log.s = Column(specific_force, log.n, 3, "specific_force");
    log.a = Column(a, log.n, 3, "a");
    log.g = Column(g, log.n, 3, "g");
    log.w = Column(w, log.n, 3, "w");
    log.dw = Column(dw, log.n, 3, "dw");
  }
  log.layout.joint_count = log.joints;
  log.layout.has_angular_acceleration = log.dw != nullptr;
  log.layout.has_joint_velocities = log.dq != nullptr;
  log.layout.has_joint_accelerations = log.ddq != nullptr;

  // The same passes as EstimateFromLog over a file: the automatic cutoff's spectrum, the estimate,
  // and the estimate after the last detected change.
  const SampleSourceFactory open = [&log]() -> SampleSource {
    auto row = std::make_shared<py::ssize_t>(0);
    return [&log, row](LogSample& sample) {
      if (*row >= log.n) return false;
      log.Fill((*row)++, sample);
      return true;
    };
  };
  const EstimationPass pass = [&log](const LogEstimationOptions& o, double t_from, bool detect, bool skip_before) {
    return ArrayPass(log, o, t_from, detect, skip_before);
  };
  return ResultToJson(EstimateWithPasses(given, log.layout, "arrays", open, pass));
}

/// A log file as numpy arrays (each column block one array, built without a second copy).
py::dict ReadLog(const std::string& path, bool strict, int joint_count, const std::string& columns) {
  LogReaderOptions ro;
  ro.strict = strict;
  ro.joint_count = joint_count;
  try {
    if (!columns.empty()) ro.columns = ParseColumnMap(columns);
  } catch (const ColumnMapError& error) {
    throw py::value_error(error.what());
  }
  LogReader reader(path, ro);
  const int J = reader.joint_count();
  std::vector<double> t, wrench, s, w, dw, q, dq, ddq;
  LogSample x;
  {
    py::gil_scoped_release release;
    while (reader.Next(x)) {
      t.push_back(x.t);
      wrench.insert(wrench.end(), x.wrench.data(), x.wrench.data() + 6);
      if (J == 0) {
        s.insert(s.end(), x.specific_force_S.data(), x.specific_force_S.data() + 3);
        w.insert(w.end(), x.w_WS_S.data(), x.w_WS_S.data() + 3);
        if (reader.has_angular_acceleration()) dw.insert(dw.end(), x.alpha_WS_S.data(), x.alpha_WS_S.data() + 3);
      } else {
        q.insert(q.end(), x.q.data(), x.q.data() + J);
        if (reader.has_joint_velocities()) dq.insert(dq.end(), x.dq.data(), x.dq.data() + J);
        if (reader.has_joint_accelerations()) ddq.insert(ddq.end(), x.ddq.data(), x.ddq.data() + J);
      }
    }
  }
  const py::ssize_t n = static_cast<py::ssize_t>(t.size());
  py::dict d;
  d["t"] = Adopt(std::move(t), {n});
  d["wrench"] = Adopt(std::move(wrench), {n, 6});
  if (J == 0) {
    d["specific_force"] = Adopt(std::move(s), {n, 3});
    d["w"] = Adopt(std::move(w), {n, 3});
    if (reader.has_angular_acceleration()) d["dw"] = Adopt(std::move(dw), {n, 3});
  } else {
    d["q"] = Adopt(std::move(q), {n, J});
    if (reader.has_joint_velocities()) d["dq"] = Adopt(std::move(dq), {n, J});
    if (reader.has_joint_accelerations()) d["ddq"] = Adopt(std::move(ddq), {n, J});
  }
  py::dict info;
  info["path"] = reader.path();
  info["header"] = reader.header();
  info["rows_read"] = reader.rows_read();
  info["rows_skipped"] = reader.rows_skipped();
  py::list errors;
  for (const RowError& e : reader.errors()) errors.append(e.message);
  info["errors"] = errors;
  info["joint_count"] = J;
  info["motion_columns"] = reader.motion_columns() == MotionColumns::kSpecificForce ? "specific_force" : "a,g";
  d["info"] = info;
  return d;
}

Pose GraspPose(const std::optional<Array>& grasp) {
  Pose X = Pose::Identity();
  if (!grasp) return X;
  if (grasp->ndim() == 2) return PoseFromMatrix(Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(grasp->data()), "grasp");
  if (grasp->ndim() != 1 || (grasp->shape(0) != 3 && grasp->shape(0) != 6)) {
    throw std::invalid_argument("grasp: expected x,y,z or x,y,z,roll,pitch,yaw (or a 4x4 pose)");
  }
  const double* v = grasp->data();
  X.translation() = Vec3(v[0], v[1], v[2]);
  if (grasp->shape(0) == 6) X.linear() = RotationFromRpy(Vec3(v[3], v[4], v[5]));
  return X;
}

/// As `heft simulate` (MakeTrajectory); sine_joint 0 is the last joint.
std::unique_ptr<Trajectory> MakeTrajectory(const std::string& kind, const RobotModel& robot, std::optional<Array> q0_arg,
                                           double duration, int harmonics, double period, std::uint64_t seed,
                                           int waypoints, int sine_joint, double sine_amplitude, double sine_frequency) {
  TrajectorySpec spec;
  spec.kind = kind;
  if (q0_arg) spec.q0 = ToJointVector(*q0_arg, robot.dof(), "q0");
  spec.duration = duration;
  spec.harmonics = harmonics;
  spec.period = period;
  spec.seed = seed;
  spec.waypoints = waypoints;
  spec.sine_joint = sine_joint == 0 ? robot.dof() : sine_joint;
  spec.sine_amplitude = sine_amplitude;
  spec.sine_frequency = sine_frequency;
  return heft::MakeTrajectory(spec, robot);
}

}  // namespace

void InitRobotSimIo(py::module_& m) {
  // ---- robot models
  py::class_<RobotModel>(m, "RobotModel", "A robot description (DH or URDF chain, inertials, limits, sensor pose).")
      .def_readonly("name", &RobotModel::name)
      .def_readonly("source", &RobotModel::source)
      .def_readwrite("gravity", &RobotModel::gravity_B)
      .def_property_readonly("dof", &RobotModel::dof)
      .def_property_readonly("convention", [](const RobotModel& r) { return std::string(ToString(r.convention)); })
      .def_property(
          "X_NS", [](const RobotModel& r) { return MatrixFromPose(r.X_NS); },
          [](RobotModel& r, const Eigen::Matrix4d& T) { r.X_NS = PoseFromMatrix(T, "X_NS"); })
      .def_property_readonly("q_min", [](const RobotModel& r) {
        Eigen::VectorXd v(r.dof());
        for (int j = 0; j < r.dof(); ++j) v[j] = r.links[static_cast<std::size_t>(j)].limits.q_min;
        return v;
      })
      .def_property_readonly("q_max", [](const RobotModel& r) {
        Eigen::VectorXd v(r.dof());
        for (int j = 0; j < r.dof(); ++j) v[j] = r.links[static_cast<std::size_t>(j)].limits.q_max;
        return v;
      })
      .def("to_yaml", &RobotModelToYaml)
      .def("__repr__", [](const RobotModel& r) { return "RobotModel('" + r.name + "', dof=" + std::to_string(r.dof()) + ")"; });
  m.def("robot_preset", &RobotPreset, py::arg("name"), "A built-in robot, by a name robot_preset_names() lists.");
  m.def("robot_preset_names", &RobotPresetNames);
  m.def("load_robot_model", &LoadRobotModel, py::arg("spec"), "A preset name, a .yaml/.yml or a .urdf path.");
  m.def("load_robot_yaml", &LoadRobotYaml, py::arg("path"));

  py::class_<PyRobot>(m, "Robot", "A compiled robot chain with its own workspace (FK, Jacobians, dynamics).")
      .def(py::init([](const py::object& model) {
             if (py::isinstance<py::str>(model)) return std::make_unique<PyRobot>(LoadRobotModel(model.cast<std::string>()));
             return std::make_unique<PyRobot>(model.cast<RobotModel>());
           }),
           py::arg("model"), "From a RobotModel or a spec string (preset name or file path).")
      .def_property_readonly("dof", &PyRobot::dof)
      .def_property_readonly("model", [](const PyRobot& r) { return r.robot().model(); })
      .def(
          "sensor_pose",
          [](const PyRobot& r, const Array& q) {
            return MatrixFromPose(r.robot().SensorPose(r.Joints(q, "q"), r.data()));
          },
          py::arg("q"), "X_BS (4x4): the sensor's pose in the base frame.")
      .def(
          "forward_kinematics",
          [](const PyRobot& r, const Array& q) {
            r.robot().ForwardKinematics(r.Joints(q, "q"), r.data());
            std::vector<Eigen::Matrix4d> links;
            for (int k = 0; k < r.dof(); ++k) links.push_back(r.data().X_BL[static_cast<std::size_t>(k)].matrix());
            py::dict d;
            d["links"] = links;
            d["sensor"] = MatrixFromPose(r.data().X_BS);
            return d;
          },
          py::arg("q"), "{'links': [X_B1 … X_BN] (4x4 each), 'sensor': X_BS}.")
      .def(
          "sensor_jacobian",
          [](const PyRobot& r, const Array& q, const std::string& frame) {
            Jacobian J;
            if (frame == "base") {
              r.robot().SensorJacobian(r.Joints(q, "q"), r.data(), J);
            } else if (frame == "sensor") {
              r.robot().SensorJacobianInSensorFrame(r.Joints(q, "q"), r.data(), J);
            } else {
              throw std::invalid_argument("sensor_jacobian: frame must be 'base' or 'sensor', got '" + frame + "'");
            }
            return Eigen::MatrixXd(J);
          },
          py::arg("q"), py::arg("frame") = "base", "6 x dof, rows [linear; angular], reference point So.")
      .def(
          "sensor_motion",
          [](const PyRobot& r, const Array& q, const Array& dq, const Array& ddq) {
            const int n = r.dof();
            const py::ssize_t rows = JointRows(q, n, "q");
            if (JointRows(dq, n, "dq") != rows || JointRows(ddq, n, "ddq") != rows) {
              throw std::invalid_argument("sensor_motion: q, dq and ddq must have the same shape");
            }
            py::array_t<double> s = NewArray(rows, 3), w = NewArray(rows, 3), al = NewArray(rows, 3),
                                a = NewArray(rows, 3), g = NewArray(rows, 3), v = NewArray(rows, 3);
            for (py::ssize_t k = 0; k < std::max<py::ssize_t>(rows, 1); ++k) {
              const SensorKinematics kin =
                  r.robot().SensorMotionFromJointState(RowOf(q, k, n), RowOf(dq, k, n), RowOf(ddq, k, n), r.data(), false);
              Eigen::Map<Vec3>(s.mutable_data() + 3 * k) = kin.motion().specific_force_S;
              Eigen::Map<Vec3>(w.mutable_data() + 3 * k) = kin.w_BS_S;
              Eigen::Map<Vec3>(al.mutable_data() + 3 * k) = kin.alpha_BS_S;
              Eigen::Map<Vec3>(a.mutable_data() + 3 * k) = kin.a_BSo_S;
              Eigen::Map<Vec3>(g.mutable_data() + 3 * k) = kin.g_S;
              Eigen::Map<Vec3>(v.mutable_data() + 3 * k) = kin.v_BSo_S;
            }
            py::dict d;
            d["specific_force"] = s;
            d["w"] = w;
            d["alpha"] = al;
            d["a"] = a;
            d["g"] = g;
            d["v"] = v;
            return d;
          },
          py::arg("q"), py::arg("dq"), py::arg("ddq"),
          "The sensor's motion in S (outward Newton-Euler): specific_force, w, alpha, a, g, v; rows for (n, dof) inputs.")
      .def(
          "inverse_dynamics",
          [](const PyRobot& r, const Array& q, const Array& dq, const Array& ddq, std::optional<Array> F) {
            const int n = r.dof();
            const py::ssize_t rows = JointRows(q, n, "q");
            if (JointRows(dq, n, "dq") != rows || JointRows(ddq, n, "ddq") != rows) {
              throw std::invalid_argument("inverse_dynamics: q, dq and ddq must have the same shape");
            }
            if (F && !((rows < 0 && F->ndim() == 1 && F->shape(0) == 6) ||
                       (rows >= 0 && F->ndim() == 2 && F->shape(0) == rows && F->shape(1) == 6))) {
              throw std::invalid_argument("inverse_dynamics: F must have shape (6,) or (n, 6) like q");
            }
            py::array_t<double> tau = NewArray(rows, n);
            JointVector t;
            for (py::ssize_t k = 0; k < std::max<py::ssize_t>(rows, 1); ++k) {
              const Vec6 f = F ? Vec6(Eigen::Map<const Vec6>(F->data() + 6 * k)) : Vec6::Zero();
              r.robot().InverseDynamics(RowOf(q, k, n), RowOf(dq, k, n), RowOf(ddq, k, n), f, r.data(), t);
              std::copy(t.data(), t.data() + n, tau.mutable_data() + n * k);
            }
            return tau;
          },
          py::arg("q"), py::arg("dq"), py::arg("ddq"), py::arg("F") = py::none(),
          "tau = M ddq + V + G + J_S' F_S (F_S: what the sensor exerts on what it carries).")
      .def(
          "mass_matrix",
          [](const PyRobot& r, const Array& q) {
            JointMatrix M;
            r.robot().MassMatrix(r.Joints(q, "q"), r.data(), M);
            return Eigen::MatrixXd(M);
          },
          py::arg("q"))
      .def(
          "gravity_torques",
          [](const PyRobot& r, const Array& q) {
            JointVector G;
            r.robot().GravityTorques(r.Joints(q, "q"), r.data(), G);
            return Eigen::VectorXd(G);
          },
          py::arg("q"))
      .def(
          "velocity_torques",
          [](const PyRobot& r, const Array& q, const Array& dq) {
            JointVector V;
            r.robot().VelocityTorques(r.Joints(q, "q"), r.Joints(dq, "dq"), r.data(), V);
            return Eigen::VectorXd(V);
          },
          py::arg("q"), py::arg("dq"))
      .def(
          "forward_dynamics",
          [](const PyRobot& r, const Array& q, const Array& dq, const Array& tau, std::optional<Array> F) {
            JointVector ddq;
            const Vec6 f = F ? Vec6(VectorData(*F, 6, "F")) : Vec6::Zero();
            if (!r.robot().ForwardDynamics(r.Joints(q, "q"), r.Joints(dq, "dq"), r.Joints(tau, "tau"), f, r.data(), ddq)) {
              throw std::runtime_error("forward_dynamics: the mass matrix is not positive definite");
            }
            return Eigen::VectorXd(ddq);
          },
          py::arg("q"), py::arg("dq"), py::arg("tau"), py::arg("F") = py::none());

  // ---- simulator
  m.def("ft_sensor_preset_names", &FtSensorPresetNames);
  m.def("imu_preset_names", &ImuPresetNames);
  m.def("encoder_preset_names", &EncoderPresetNames);
  m.def("workshop_tool_names", []() {
    std::vector<std::string> names;
    for (const WorkshopTool& t : WorkshopTools()) names.push_back(t.name);
    return names;
  });
  m.def(
      "resolve_payload",
      [](const std::string& spec, std::optional<Array> grasp) { return ResolvePayload(spec, GraspPose(grasp)); },
      py::arg("spec"), py::arg("grasp") = py::none(),
      "A workshop tool name or a payload .json path, mounted at grasp (x,y,z[,r,p,y] or 4x4) in S.");
  m.def(
      "_simulate",
      [](const std::string& output, const py::object& robot_arg, const py::object& payload_arg,
         std::optional<Array> grasp, const std::string& trajectory, double duration, double rate,
         const std::string& sensor, std::optional<Array> sensor_bias, const std::string& encoder,
         const std::string& imu, std::uint64_t seed, const std::string& frame, bool write_dq, bool write_ddq,
         std::optional<Array> q0, int harmonics, double period, int waypoints, int sine_joint, double sine_amplitude,
         double sine_frequency, double controller_error, std::optional<Array> sensor_drift) {
        const RobotModel robot = py::isinstance<py::str>(robot_arg) ? LoadRobotModel(robot_arg.cast<std::string>())
                                                                    : robot_arg.cast<RobotModel>();
        RigidPayload payload;
        std::string payload_name;
        if (py::isinstance<py::str>(payload_arg)) {
          payload_name = payload_arg.cast<std::string>();
          payload = ResolvePayload(payload_name, GraspPose(grasp));
        } else {
          if (grasp) throw std::invalid_argument("grasp applies to a payload given by name or file");
          payload = payload_arg.cast<RigidPayload>();
        }
        if (frame != "joint" && frame != "sensor") throw std::invalid_argument("frame must be 'joint' or 'sensor'");
        const std::unique_ptr<Trajectory> traj = MakeTrajectory(trajectory, robot, q0, duration, harmonics, period, seed,
                                                                waypoints, sine_joint, sine_amplitude, sine_frequency);
        SimulationOptions o;
        o.duration_s = duration > 0 ? duration : traj->duration();
        o.rate_hz = rate;
        o.sensor = FtSensorPreset(sensor);
        if (sensor_bias) o.sensor.bias += Vec6(VectorData(*sensor_bias, 6, "sensor_bias"));
        if (sensor_drift) o.sensor.ramp_per_s += Vec6(VectorData(*sensor_drift, 6, "sensor_drift"));
        o.encoder = EncoderPreset(encoder, robot.dof());
        if (!imu.empty()) {
          if (frame != "sensor") throw std::invalid_argument("imu applies to frame='sensor' logs");
          o.imu = ImuPreset(imu);
        }
        o.seed = seed;
        o.frame = frame == "sensor" ? LogFrame::kSensor : LogFrame::kJoint;
        o.write_dq = write_dq;
        o.write_ddq = write_ddq;
        o.controller_payload_error = controller_error;
        SimulationReport report;
        {
          py::gil_scoped_release release;
          report = SimulateToLog(robot, payload, *traj, o, output);
        }
        py::dict d;
        d["path"] = output;
        d["steps"] = report.steps;
        d["rows"] = report.rows;
        d["torque_limit_hits"] = report.torque_limit_hits;
        d["saturated_readings"] = report.saturated_readings;
        d["max_tracking_error"] = report.max_tracking_error;
        d["initial_offset"] = report.initial_offset;
        d["final_offset"] = report.final_offset;
        d["duration"] = o.duration_s;
        d["truth_json"] = TruthJson(payload, report, payload_name);
        d["payload"] = payload;
        return d;
      },
      py::arg("output"), py::arg("robot"), py::arg("payload"), py::arg("grasp"), py::arg("trajectory"),
      py::arg("duration"), py::arg("rate"), py::arg("sensor"), py::arg("sensor_bias"), py::arg("encoder"), py::arg("imu"),
      py::arg("seed"), py::arg("frame"), py::arg("write_dq"), py::arg("write_ddq"), py::arg("q0"), py::arg("harmonics"),
      py::arg("period"), py::arg("waypoints"), py::arg("sine_joint"), py::arg("sine_amplitude"),
      py::arg("sine_frequency"), py::arg("controller_error"), py::arg("sensor_drift") = py::none());

  // ---- heft spring: an item on a spring-damped ball joint (docs/compliant_payload.md)
  m.def(
      "_spring_path",
      [](const std::string& path, const RigidPayload& tool, std::optional<Vec3> pivot, const std::string& method,
         std::optional<RobotModel> robot, std::optional<double> cutoff_hz, double wrench_sign, bool strict,
         const std::string& columns, bool diagonal, double max_relative_std, double settle, double max_frequency_hz) {
        SpringLogOptions lo;
        lo.wrench_sign = wrench_sign;
        lo.strict = strict;
        try {
          if (!columns.empty()) lo.columns = ParseColumnMap(columns);
        } catch (const ColumnMapError& error) {
          throw py::value_error(error.what());
        }
        lo.robot = std::move(robot);
        lo.cutoff_hz = cutoff_hz;
        SpringOptions o;
        o.tool = tool;
        o.estimate_pivot = !pivot.has_value();
        if (pivot) o.pivot_S = *pivot;
        o.diagonal = diagonal;
        o.max_relative_std = max_relative_std;
        o.settle_s = settle;
        o.max_frequency_hz = max_frequency_hz;
        const SpringMethod spring_method = ParseSpringMethod(method);
        if (o.estimate_pivot && spring_method != SpringMethod::kTime) {
          throw py::value_error("method '" + method + "' needs the pivot; only method 'time' estimates it");
        }
        std::string json;
        {
          py::gil_scoped_release release;
          const SpringLog log = ReadSpringSamples(path, lo);
          const SpringEstimate e = IdentifySpring(spring_method, log.samples, o);
          json = SpringEstimateJson(e, e.pivot_estimated ? e.pivot : o.pivot_S);
        }
        return json;
      },
      py::arg("path"), py::arg("tool"), py::arg("pivot"), py::arg("method"), py::arg("robot"), py::arg("cutoff_hz"),
      py::arg("wrench_sign"), py::arg("strict"), py::arg("columns"), py::arg("diagonal"), py::arg("max_relative_std"),
      py::arg("settle"), py::arg("max_frequency_hz"));
  py::register_exception<SpringIdentificationError>(m, "SpringIdentificationError", PyExc_RuntimeError);

  // ---- logs and the whole estimation
  m.def("read_log", &ReadLog, py::arg("path"), py::arg("strict") = false, py::arg("joint_count") = 0,
        py::arg("columns") = "",
        "A log file as numpy arrays: t, wrench, then specific_force, w[, dw] or q[, dq][, ddq]; plus 'info'.");
  m.def(
      "_estimate_path",
      [](const std::string& path, const EstimationSettings& settings, std::optional<RobotModel> robot) {
        const LogEstimationOptions o = ResolveForPython(settings, std::move(robot));
        EstimationResult r;
        {
          py::gil_scoped_release release;
          // A ROS bag is joined into a temporary log first, as heft estimate does; a CSV is read as it is.
          const LogInput input(path, settings.bag, o.robot ? o.robot->joint_names : std::vector<std::string>{});
          r = EstimateFromLog(input.path(), o);
        }
        return ResultToJson(r);
      },
      py::arg("path"), py::arg("options"), py::arg("robot"));
  m.def("_estimate_arrays", &EstimateArrays, py::arg("t"), py::arg("wrench"), py::arg("specific_force"), py::arg("a"),
        py::arg("g"), py::arg("w"), py::arg("dw"), py::arg("q"), py::arg("dq"), py::arg("ddq"), py::arg("options"),
        py::arg("robot"));
}

}  // namespace heft::python
