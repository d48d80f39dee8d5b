#pragma once
/// @file
/// Shared pieces of the heft Python module (_heft): the per-area init functions and conversions
/// between numpy arrays and heft's fixed-size types.

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <string>

#include "heft/core/types.hpp"
#include "heft/pipeline/estimation_settings.hpp"

namespace heft::python {

namespace py = pybind11;

/// A C-contiguous float64 array; anything else (another dtype, a strided view) is converted, i.e.
/// copied, by pybind11 on the way in.
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

void InitInertia(py::module_& m);      // bind_core.cpp: parameters, converters, payload, regressor
void InitEstimators(py::module_& m);   // bind_estimators.cpp
void InitRobotSimIo(py::module_& m);   // bind_robot_sim.cpp: robot models, simulator, logs, estimate
void InitEstimationOptions(py::module_& m);  // bind_options.cpp: heft.EstimationOptions
void InitLive(py::module_& m);               // bind_live.cpp: heft.Live

/// ResolveEstimationSettings, a malformed column map as ValueError (bind_options.cpp).
LogEstimationOptions ResolveForPython(const EstimationSettings& settings, std::optional<RobotModel> robot);

/// A 4×4 homogeneous matrix as a Pose. @throws std::invalid_argument if the last row is not
/// [0 0 0 1] or the rotation block is not orthonormal (to 1e-9).
Pose PoseFromMatrix(const Eigen::Matrix4d& T, const char* what);
inline Eigen::Matrix4d MatrixFromPose(const Pose& X) { return X.matrix(); }

/// A 1-D array of exactly `n` entries as a pointer to its data. @throws std::invalid_argument
/// naming `what` otherwise.
const double* VectorData(const Array& a, py::ssize_t n, const char* what);

/// A joint vector of the robot's size from a 1-D array. @throws std::invalid_argument.
JointVector ToJointVector(const Array& a, int dof, const char* what);

}  // namespace heft::python
