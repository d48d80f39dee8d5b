#pragma once
/// @file
/// Ratios to a reference in the same run: a benchmark registers which other benchmark it is to be
/// compared with (and the ratio it must not exceed, if any); heft_bench's main (bench_main.cpp)
/// prints, after the usual table, each such benchmark's CPU time per iteration divided by its
/// reference's, both taken from this run (the medians when --benchmark_repetitions > 1).
#include <string>

namespace heft::bench {

/// Every benchmark whose name (as printed, without the aggregate suffix) starts with `prefix` is
/// reported as a ratio to the benchmark named exactly `reference`. `max_ratio` > 0 is printed
/// beside it with "ok" or "OVER"; 0: no bound. Returns true, for use in a static initialiser.
bool CompareToReference(const std::string& prefix, const std::string& reference, double max_ratio = 0.0);

}  // namespace heft::bench
