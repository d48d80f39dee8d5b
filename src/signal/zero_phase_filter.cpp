#include "heft/signal/zero_phase_filter.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace heft {

double MovingAverageCascadeNoiseGain(int length) {
  if (length < 1) throw std::invalid_argument("moving-average length must be at least 1");
  std::vector<double> h(1, 1.0);
  for (int stage = 0; stage < 3; ++stage) {  // h ← h * box(length) / length
    std::vector<double> next(h.size() + static_cast<std::size_t>(length) - 1, 0.0);
    for (std::size_t i = 0; i < h.size(); ++i) {
      for (int k = 0; k < length; ++k) next[i + static_cast<std::size_t>(k)] += h[i] / length;
    }
    h.swap(next);
  }
  double sum = 0.0;
  for (const double v : h) sum += v * v;
  return sum;
}

double MovingAverageCascadeCutoff(int length, double rate_hz) {
  if (length <= 1) return rate_hz / 2.0;
  // Solve |H(f)|³ = 1/√2 for one stage |H| = 2^(-1/6) by bisection on (0, fs/L).
  const double target = std::pow(0.5, 1.0 / 6.0);
  double lo = 0.0, hi = rate_hz / length;
  for (int i = 0; i < 100; ++i) {
    const double f = 0.5 * (lo + hi);
    const double x = std::numbers::pi * f / rate_hz;
    const double gain = std::abs(std::sin(length * x) / (length * std::sin(x)));
    (gain > target ? lo : hi) = f;
  }
  return 0.5 * (lo + hi);
}

int MovingAverageLengthForCutoff(double cutoff_hz, double rate_hz) {
  if (!(cutoff_hz > 0.0) || !(rate_hz > 0.0) || !std::isfinite(cutoff_hz) || !std::isfinite(rate_hz)) {
    throw std::invalid_argument("filter cutoff (" + std::to_string(cutoff_hz) + " Hz) and sample rate (" +
                                std::to_string(rate_hz) + " Hz) must be positive");
  }
  int best = 1;
  double best_err = std::abs(std::log(MovingAverageCascadeCutoff(1, rate_hz) / cutoff_hz));
  const int max_length = static_cast<int>(rate_hz / cutoff_hz) + 3;
  for (int L = 3; L <= max_length; L += 2) {
    const double err = std::abs(std::log(MovingAverageCascadeCutoff(L, rate_hz) / cutoff_hz));
    if (err < best_err) {
      best = L;
      best_err = err;
    }
  }
  return best;
}

template <int Dim>
MovingAverageCascade<Dim>::MovingAverageCascade(int length) : length_(length) {
  if (length < 1 || length % 2 == 0) {
    throw std::invalid_argument("MovingAverageCascade: length must be odd and >= 1, got " + std::to_string(length));
  }
  for (auto& ring : ring_) ring.assign(static_cast<std::size_t>(length), Vector::Zero());
  Reset();
}

template <int Dim>
void MovingAverageCascade<Dim>::Reset() noexcept {
  for (int s = 0; s < kStages; ++s) {
    sum_[s].setZero();
    count_[s] = 0;
    head_[s] = 0;
  }
}

template <int Dim>
bool MovingAverageCascade<Dim>::Push(const Vector& input, Vector& output) noexcept {
  // Full rings and no re-summation due: each stage in one expression, with the general path's
  // operations (below) in the same order.
  if (count_[0] == length_ && count_[1] == length_ && count_[2] == length_ && head_[0] + 1 < length_ &&
      head_[1] + 1 < length_ && head_[2] + 1 < length_) {
    const double L = static_cast<double>(length_);
    Vector x = input;  // a copy: output may be input
    for (int s = 0; s < kStages; ++s) {
      Vector& slot = ring_[s][static_cast<std::size_t>(head_[s]++)];
      sum_[s] = (sum_[s] - slot) + x;  // coefficient-wise: sum − slot, then + x
      slot = x;
      x = sum_[s] / L;
    }
    output = x;
    return true;
  }
  Vector x = input;
  for (int s = 0; s < kStages; ++s) {
    std::vector<Vector>& ring = ring_[s];
    Vector& slot = ring[static_cast<std::size_t>(head_[s])];
    if (count_[s] == length_) sum_[s] -= slot;
    slot = x;
    sum_[s] += x;
    if (++head_[s] == length_) {
      head_[s] = 0;
      if (count_[s] == length_) {  // exact re-summation once per L samples: no drift
        sum_[s].setZero();
        for (const Vector& v : ring) sum_[s] += v;
      }
    }
    if (count_[s] < length_) {
      if (++count_[s] < length_) return false;
    }
    x = sum_[s] / static_cast<double>(length_);
  }
  output = x;
  return true;
}

template class MovingAverageCascade<3>;
template class MovingAverageCascade<6>;
template class MovingAverageCascade<22>;
template class MovingAverageCascade<1 + 6 + 2 * kMaxJoints>;

}  // namespace heft
