#pragma once
/// @file
/// The window WelchSpectrum (spectrum.hpp) weights its segments by.

#include <vector>

namespace heft {

/// The 4-term Blackman–Harris window of `length` samples, periodic form (Harris 1978, "On the use of
/// windows for harmonic analysis with the discrete Fourier transform", Proc. IEEE 66(1), table I):
/// w_n = a0 − a1·cos x + a2·cos 2x − a3·cos 3x, x = 2πn/length, n = 0 … length − 1. Empty for length ≤ 0.
std::vector<double> BlackmanHarrisWindow(int length);

}  // namespace heft
