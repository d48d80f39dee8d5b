#pragma once
/// @file
/// The rule by which `--cutoff auto` turns a wrench spectrum's band into a low-pass cutoff
/// (AutoCutoffFromLog, log_estimation.hpp).

#include <cstddef>

#include "heft/estimation/estimation_result.hpp"
#include "heft/signal/spectrum.hpp"

namespace heft {

/// The choice for a log of `rows` rows at `rate_hz` whose wrench spectrum has `band`: the cutoff is
/// the band, raised to the lowest cutoff whose filter edges (3·(L−1)/2 rows at each end) cost at most
/// a tenth of the log ("edge"; also when there is no band, "no band"), lowered to rate / 5
/// ("nyquist"); band_hz, channel, resolution_hz and segments are the band's.
AutoCutoffChoice AutoCutoffFromBand(const SignalBand& band, std::size_t rows, double rate_hz);

}  // namespace heft
