#pragma once
// Seeded generators of random physically consistent payloads and random sensor motions for tests.
#include <random>

#include "heft/core/types.hpp"
#include "heft/inertia/inertial_parameters.hpp"
#include "heft/model/regressor.hpp"
#include "heft/model/rigid_payload.hpp"
#include "heft/model/sensor_motion.hpp"

namespace heft::test {

/// The gravity the compliant-item and estimator tests simulate with (m/s²).
inline constexpr double kG = 9.81;

/// The inertia about its centre of a solid box of mass m and edges a, b, c along x, y, z.
inline Mat3 BoxInertia(double m, double a, double b, double c) {
  return (m / 12.0) * Vec3(b * b + c * c, a * a + c * c, a * a + b * b).asDiagonal().toDenseMatrix();
}

/// The regressor Y(m) of N parameters (10: inertial only, 16: with the sensor's offsets).
template <int N>
RegressorMatrix<N> Y(const SensorMotion& m) {
  RegressorMatrix<N> y;
  Regressor<N>(m, y);
  return y;
}

/// A random rotation (uniform on SO(3)).
Mat3 RandomRotation(std::mt19937_64& rng);

/// A random payload: mass in [0.2, 5] kg, COM within 0.15 m of the sensor origin, inertia of a
/// solid box with sides in [0.02, 0.3] m, randomly rotated (so always physically consistent).
RigidPayload RandomPayload(std::mt19937_64& rng);

/// A "gripper-class" payload, what a wrist sensor carries with a gripper and a part: mass 0.5–3 kg,
/// COM within 12 cm of the sensor, inertia of a solid box with sides 6–25 cm, randomly rotated.
RigidPayload GripperClassPayload(std::mt19937_64& rng);

/// The parameters φ of `payload` (about the sensor origin).
InertialParameters ParametersOf(const RigidPayload& payload);

/// Random sensor motion: specific force of magnitude up to ~20 m/s², angular velocity up to ~3 rad/s,
/// angular acceleration up to ~20 rad/s² in each component.
SensorMotion RandomMotion(std::mt19937_64& rng);

/// A uniform random number in [lo, hi].
double Uniform(std::mt19937_64& rng, double lo, double hi);
/// A random vector with components uniform in [-scale, scale].
Vec3 RandomVec3(std::mt19937_64& rng, double scale);

}  // namespace heft::test

#include <vector>

namespace heft::test {

/// One sample of an in-memory log.
struct Sample {
  double t;
  SensorMotion motion;
  Vec6 wrench;
};

/// Samples of `payload` along a SmoothMotion trajectory (seed `motion_seed`) at `rate_hz`, with
/// Gaussian noise of the given std on force and torque (N, N·m) and an optional offset.
std::vector<Sample> TrajectorySamples(const RigidPayload& payload, std::size_t count, double rate_hz,
                                      std::uint64_t motion_seed, double sigma_force = 0.0, double sigma_torque = 0.0,
                                      std::uint64_t noise_seed = 99, const Vec6& bias = Vec6::Zero());

}  // namespace heft::test
