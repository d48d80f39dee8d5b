// heft_bench's main: Google Benchmark's, with a console reporter that ends the run with the ratios
// registered through CompareToReference (bench_reference.hpp). Only the console output carries
// them (--benchmark_out writes the plain runs; --benchmark_format is not consulted: the table is
// always the console one).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "bench_reference.hpp"

namespace heft::bench {
namespace {

struct Comparison {
  std::string prefix, reference;
  double max_ratio;
};

std::vector<Comparison>& Comparisons() {
  static std::vector<Comparison> comparisons;
  return comparisons;
}

/// CPU and real time per iteration (ns) of one benchmark: its single run, the median aggregate, or
/// the median of its repetitions when the aggregates were not reported.
struct Timing {
  std::vector<double> cpu, real;
  double median_cpu = -1.0, median_real = -1.0;
  int repetitions = 0;
  static double Median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  }
  double Cpu() const { return median_cpu >= 0.0 ? median_cpu : Median(cpu); }
  double Real() const { return median_real >= 0.0 ? median_real : Median(real); }
};

class RatioReporter : public benchmark::ConsoleReporter {
 public:
  RatioReporter() : benchmark::ConsoleReporter(isatty(fileno(stdout)) ? OO_Defaults : OO_Tabular) {}

  void ReportRuns(const std::vector<Run>& runs) override {
    benchmark::ConsoleReporter::ReportRuns(runs);
    for (const Run& run : runs) {
      if (run.error_occurred) continue;
      const double to_ns = 1e9 / benchmark::GetTimeUnitMultiplier(run.time_unit);
      Timing& t = timings_[run.run_name.str()];
      if (run.run_type == Run::RT_Aggregate) {
        if (run.aggregate_name == "median") {
          t.median_cpu = run.GetAdjustedCPUTime() * to_ns;
          t.median_real = run.GetAdjustedRealTime() * to_ns;
          t.repetitions = static_cast<int>(run.repetitions);
        }
      } else {
        t.cpu.push_back(run.GetAdjustedCPUTime() * to_ns);
        t.real.push_back(run.GetAdjustedRealTime() * to_ns);
        t.repetitions = std::max<int>(t.repetitions, static_cast<int>(t.cpu.size()));
      }
    }
  }

  void Finalize() override {
    std::FILE* out = stdout;
    bool header = false;
    for (const Comparison& c : Comparisons()) {
      const auto ref = timings_.find(c.reference);
      for (const auto& [name, t] : timings_) {
        if (name.compare(0, c.prefix.size(), c.prefix) != 0 || name == c.reference) continue;
        if (!header) {
          std::fflush(nullptr);
          std::fprintf(out,
                       "\nRatios to the reference in this run (CPU time per iteration; medians when repeated; "
                       "real-time ratio in brackets):\n");
          header = true;
        }
        if (ref == timings_.end()) {
          std::fprintf(out, "  %-40s %9.1f ns   (reference %s not run)\n", name.c_str(), t.Cpu(), c.reference.c_str());
          continue;
        }
        const double ratio = t.Cpu() / ref->second.Cpu();
        const double real_ratio = t.Real() / ref->second.Real();
        std::fprintf(out, "  %-40s %9.1f ns / %-28s %9.1f ns = %5.2f  [%5.2f]", name.c_str(), t.Cpu(),
                     c.reference.c_str(), ref->second.Cpu(), ratio, real_ratio);
        if (c.max_ratio > 0.0) std::fprintf(out, "   must be <= %.2f: %s", c.max_ratio, ratio <= c.max_ratio ? "ok" : "OVER");
        std::fprintf(out, "  (n=%d)\n", t.repetitions);
      }
    }
    std::fflush(out);
    benchmark::ConsoleReporter::Finalize();
  }

 private:
  std::map<std::string, Timing> timings_;
};

}  // namespace

bool CompareToReference(const std::string& prefix, const std::string& reference, double max_ratio) {
  Comparisons().push_back({prefix, reference, max_ratio});
  return true;
}

}  // namespace heft::bench

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  heft::bench::RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
