// The heft Python module: the module itself, inertial parameters and their converters, the rigid
// payload's forward model and the regressor.
#include <cmath>
#include <stdexcept>
#include <string>

#include "common.hpp"
#include "heft/version.hpp"
#include "heft/inertia/converters.hpp"
#include "heft/inertia/inertial_parameters.hpp"
#include "heft/io/csv_log.hpp"
#include "heft/model/regressor.hpp"
#include "heft/model/rigid_payload.hpp"
#include "heft/model/sensor_motion.hpp"
#include "heft/robot/robot_loader.hpp"

namespace heft::python {

Pose PoseFromMatrix(const Eigen::Matrix4d& T, const char* what) {
  if (!T.allFinite()) throw std::invalid_argument(std::string(what) + ": non-finite entry");
  if ((T.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 0.0) {
    throw std::invalid_argument(std::string(what) + ": last row must be [0, 0, 0, 1]");
  }
  const Mat3 R = T.topLeftCorner<3, 3>();
  if ((R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff() > 1e-9 || R.determinant() < 0.0) {
    throw std::invalid_argument(std::string(what) + ": the 3x3 block is not a rotation");
  }
  Pose X = Pose::Identity();
  X.linear() = R;
  X.translation() = T.topRightCorner<3, 1>();
  return X;
}

const double* VectorData(const Array& a, py::ssize_t n, const char* what) {
  if (a.ndim() != 1 || a.shape(0) != n) {
    throw std::invalid_argument(std::string(what) + ": expected a 1-D array of " + std::to_string(n) + " values");
  }
  return a.data();
}

JointVector ToJointVector(const Array& a, int dof, const char* what) {
  const double* p = VectorData(a, dof, what);
  JointVector v(dof);
  for (int j = 0; j < dof; ++j) v[j] = p[j];
  return v;
}

namespace {

/// Number of rows of an (n, k) or (k,) array, checking k. @throws std::invalid_argument.
py::ssize_t Rows(const Array& a, py::ssize_t k, const char* what) {
  if (a.ndim() == 1 && a.shape(0) == k) return -1;  // one row, no leading axis
  if (a.ndim() == 2 && a.shape(1) == k) return a.shape(0);
  throw std::invalid_argument(std::string(what) + ": expected shape (" + std::to_string(k) + ",) or (n, " +
                              std::to_string(k) + ")");
}

/// Regressors for every row of s, w, alpha: (n, 6, N), or (6, N) for 1-D inputs.
template <int N>
py::array_t<double> RegressorArray(const Array& s, const Array& w, const Array& alpha) {
  const py::ssize_t ns = Rows(s, 3, "specific_force"), nw = Rows(w, 3, "w"), na = Rows(alpha, 3, "alpha");
  if (ns != nw || ns != na) throw std::invalid_argument("specific_force, w and alpha must have the same shape");
  const py::ssize_t n = ns < 0 ? 1 : ns;
  py::array_t<double> out = ns < 0 ? py::array_t<double>({py::ssize_t{6}, py::ssize_t{N}})
                                   : py::array_t<double>({n, py::ssize_t{6}, py::ssize_t{N}});
  double* o = out.mutable_data();
  const double *ps = s.data(), *pw = w.data(), *pa = alpha.data();
  RegressorMatrix<N> Y;
  for (py::ssize_t k = 0; k < n; ++k) {
    const SensorMotion motion{Vec3(ps + 3 * k), Vec3(pw + 3 * k), Vec3(pa + 3 * k)};
    Regressor<N>(motion, Y);
    Eigen::Map<Eigen::Matrix<double, 6, N, Eigen::RowMajor>>(o + 6 * N * k) = Y;
  }
  return out;
}

py::dict ConsistencyToDict(const ConsistencyReport& r) {
  py::dict d;
  py::list checks;
  for (const ConsistencyCheck& c : r.checks) {
    py::dict cd;
    cd["name"] = c.name;
    cd["holds"] = c.holds;
    cd["margin"] = c.margin;
    checks.append(cd);
  }
  d["consistent"] = r.consistent();
  d["checks"] = checks;
  d["failed"] = r.FailedSummary();
  return d;
}

}  // namespace

void InitInertia(py::module_& m) {
  py::class_<InertialParameters>(m, "InertialParameters",
                                 "The ten inertial parameters [m, mcx, mcy, mcz, Ixx, Ixy, Ixz, Iyy, Iyz, Izz] "
                                 "about the reference origin (docs/conventions.md).")
      .def(py::init<>(), "All zero.")
      .def(py::init([](const Array& phi) {
             return InertialParameters(Vector10d(VectorData(phi, 10, "InertialParameters: phi")));
           }),
           py::arg("phi"), "From the 10-vector in heft's order.")
      .def_static("from_mass_com_inertia", &InertialParameters::FromMassComInertia, py::arg("mass"), py::arg("com"),
                  py::arg("inertia_com"), "From mass (kg), COM (m) and inertia about the COM (kg m^2).")
      .def_static("from_mass_com_inertia_at_origin", &InertialParameters::FromMassComInertiaAtOrigin,
                  py::arg("mass"), py::arg("com"), py::arg("inertia_origin"))
      .def_static("from_pseudo_inertia", &InertialParameters::FromPseudoInertia, py::arg("J"))
      .def_property_readonly(
          "vector", [](const InertialParameters& p) -> const Vector10d& { return p.vector(); },
          py::return_value_policy::reference_internal, "The 10-vector: a read-only view of the object's storage.")
      .def_property_readonly("mass", &InertialParameters::mass)
      .def_property_readonly("first_moment", &InertialParameters::first_moment)
      .def_property_readonly("com", &InertialParameters::com)
      .def_property_readonly("inertia_origin", &InertialParameters::inertia_origin)
      .def_property_readonly("inertia_com", &InertialParameters::inertia_com)
      .def("pseudo_inertia", &InertialParameters::PseudoInertia)
      .def(
          "transformed",
          [](const InertialParameters& p, const Eigen::Matrix4d& X_AB) {
            return p.Transformed(PoseFromMatrix(X_AB, "transformed: X_AB"));
          },
          py::arg("X_AB"), "The parameters with respect to frame A, given X_AB (4x4) the pose of B in A.")
      .def(
          "check_consistency",
          [](const InertialParameters& p, double tolerance) { return ConsistencyToDict(p.CheckConsistency(tolerance)); },
          py::arg("tolerance") = 0.0, "Physical-consistency checks: {'consistent', 'checks', 'failed'}.")
      .def("__eq__", [](const InertialParameters& a, const InertialParameters& b) { return a == b; })
      .def("__array__", [](const InertialParameters& p, py::object /*dtype*/) { return Vector10d(p.vector()); },
           py::arg("dtype") = py::none())
      .def("__repr__", [](const InertialParameters& p) {
        std::string s = "InertialParameters([";
        for (int i = 0; i < 10; ++i) s += (i ? ", " : "") + std::to_string(p.vector()[i]);
        return s + "])";
      });
  m.def("inertial_parameter_names", &InertialParameterNames);
  m.def("inertia_from_elements", [](const Array& e) {
    return InertiaFromElements(Eigen::Matrix<double, 6, 1>(VectorData(e, 6, "inertia_from_elements")));
  });
  m.def("elements_from_inertia", &ElementsFromInertia);

  m.def("to_pinocchio", &ToPinocchio, py::arg("p"));
  m.def("from_pinocchio", [](const Array& v) { return FromPinocchio(Vector10d(VectorData(v, 10, "from_pinocchio"))); },
        py::arg("v"));
  py::class_<UrdfInertial>(m, "UrdfInertial", "A URDF <inertial>: COM origin xyz/rpy, mass, inertia about the COM.")
      .def(py::init<>())
      .def_readwrite("xyz", &UrdfInertial::xyz)
      .def_readwrite("rpy", &UrdfInertial::rpy)
      .def_readwrite("mass", &UrdfInertial::mass)
      .def_readwrite("ixx", &UrdfInertial::ixx)
      .def_readwrite("ixy", &UrdfInertial::ixy)
      .def_readwrite("ixz", &UrdfInertial::ixz)
      .def_readwrite("iyy", &UrdfInertial::iyy)
      .def_readwrite("iyz", &UrdfInertial::iyz)
      .def_readwrite("izz", &UrdfInertial::izz);
  m.def("to_urdf", py::overload_cast<const InertialParameters&>(&ToUrdf), py::arg("p"));
  m.def("from_urdf", &FromUrdf, py::arg("u"));
  m.def("to_urdf_xml", py::overload_cast<const UrdfInertial&>(&ToUrdfXml), py::arg("u"));
  m.def("parse_urdf_inertial_xml", &ParseUrdfInertialXml, py::arg("xml"));
  py::class_<MujocoInertial>(m, "MujocoInertial", "A MuJoCo <inertial pos mass fullinertia>.")
      .def(py::init<>())
      .def_readwrite("pos", &MujocoInertial::pos)
      .def_readwrite("mass", &MujocoInertial::mass)
      .def_readwrite("fullinertia", &MujocoInertial::fullinertia);
  m.def("to_mujoco", &ToMujoco, py::arg("p"));
  m.def("from_mujoco", &FromMujoco, py::arg("m"));
  m.def("to_mujoco_xml", &ToMujocoXml, py::arg("m"));

  py::class_<RigidPayload>(m, "RigidPayload", "A rigid payload in the sensor frame: mass, p_SoCm_S, I_Cm_S.")
      .def(py::init([](double mass, const Vec3& com, const Mat3& inertia_com) {
             return RigidPayload{mass, com, inertia_com};
           }),
           py::arg("mass") = 0.0, py::arg("com") = Vec3::Zero(), py::arg("inertia_com") = Mat3::Zero())
      .def_readwrite("mass", &RigidPayload::mass)
      .def_readwrite("com", &RigidPayload::p_SoCm_S)
      .def_readwrite("inertia_com", &RigidPayload::I_Cm_S)
      .def("parameters",
           [](const RigidPayload& p) { return InertialParameters::FromMassComInertia(p.mass, p.p_SoCm_S, p.I_Cm_S); },
           "The InertialParameters about the sensor origin.");
  m.def(
      "payload_wrench",
      [](const RigidPayload& payload, const Array& s, const Array& w, const Array& alpha) {
        const py::ssize_t ns = Rows(s, 3, "specific_force"), nw = Rows(w, 3, "w"), na = Rows(alpha, 3, "alpha");
        if (ns != nw || ns != na) throw std::invalid_argument("specific_force, w and alpha must have the same shape");
        const py::ssize_t n = ns < 0 ? 1 : ns;
        py::array_t<double> out = ns < 0 ? py::array_t<double>(py::ssize_t{6}) : py::array_t<double>({n, py::ssize_t{6}});
        double* o = out.mutable_data();
        for (py::ssize_t k = 0; k < n; ++k) {
          const SensorMotion motion{Vec3(s.data() + 3 * k), Vec3(w.data() + 3 * k), Vec3(alpha.data() + 3 * k)};
          Eigen::Map<Vec6>(o + 6 * k) = PayloadWrench(payload, motion);
        }
        return out;
      },
      py::arg("payload"), py::arg("specific_force"), py::arg("w"), py::arg("alpha"),
      "Newton-Euler wrench F_S (N, N m) the sensor exerts on the payload; rows of (n, 3) inputs give (n, 6).");
  m.def(
      "regressor",
      [](const Array& s, const Array& w, const Array& alpha, bool bias) -> py::array_t<double> {
        return bias ? RegressorArray<kNumBiasedParams>(s, w, alpha) : RegressorArray<kNumInertialParams>(s, w, alpha);
      },
      py::arg("specific_force"), py::arg("w"), py::arg("alpha"), py::arg("bias") = false,
      "The 6x10 (6x16 with bias) regressor Y with F_S = Y phi; (n, 3) inputs give an (n, 6, N) array.");
}

}  // namespace heft::python

PYBIND11_MODULE(_heft, m) {
  namespace py = pybind11;
  m.doc() = "heft: robot payload inertial parameters from wrist force/torque data (C++ bindings)";
  m.attr("__version__") = std::string(heft::kVersion);
  py::register_exception<heft::LogFormatError>(m, "LogFormatError", PyExc_RuntimeError);
  py::register_exception<heft::RobotModelError>(m, "RobotModelError", PyExc_ValueError);
  heft::python::InitInertia(m);
  heft::python::InitEstimators(m);
  heft::python::InitEstimationOptions(m);
  heft::python::InitLive(m);
  heft::python::InitRobotSimIo(m);
}
