// ns per sample of the regressor (6×10 and 6×16), with the Newton-Euler forward model as the
// reference in the same run.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "heft/model/regressor.hpp"
#include "heft/model/rigid_payload.hpp"
#include "heft/sim/smooth_motion.hpp"

namespace {

std::vector<heft::SensorMotion> Motions() {
  const heft::SmoothMotion trajectory;
  std::vector<heft::SensorMotion> m;
  for (int k = 0; k < 1024; ++k) m.push_back(trajectory.Evaluate(k * 1e-3).motion());
  return m;
}

/// ns per call of `build(motion, Y)` into a regressor of type RegressorT, over 1024 motions in turn.
template <class RegressorT, class Build>
void RunRegressor(benchmark::State& state, Build build) {
  const auto motions = Motions();
  RegressorT Y;
  std::size_t k = 0;
  for (auto _ : state) {
    build(motions[k++ & 1023], Y);
    benchmark::DoNotOptimize(Y.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_RigidRegressor(benchmark::State& state) {
  const auto build = [](const heft::SensorMotion& m, heft::Regressor10& Y) { heft::RigidRegressor(m, Y); };
  RunRegressor<heft::Regressor10>(state, build);
}
BENCHMARK(BM_RigidRegressor);

void BM_BiasedRegressor(benchmark::State& state) {
  const auto build = [](const heft::SensorMotion& m, heft::Regressor16& Y) { heft::BiasedRegressor(m, Y); };
  RunRegressor<heft::Regressor16>(state, build);
}
BENCHMARK(BM_BiasedRegressor);

// Reference: the Newton-Euler wrench of a known payload (what a regressor row times φ computes).
void BM_ReferenceNewtonEulerWrench(benchmark::State& state) {
  const auto motions = Motions();
  const heft::RigidPayload payload{1.2, heft::Vec3(0.01, -0.02, 0.07), heft::Vec3(4e-3, 3e-3, 2e-3).asDiagonal()};
  std::size_t k = 0;
  for (auto _ : state) {
    heft::Vec6 F = heft::PayloadWrench(payload, motions[k++ & 1023]);
    benchmark::DoNotOptimize(F.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ReferenceNewtonEulerWrench);

}  // namespace
