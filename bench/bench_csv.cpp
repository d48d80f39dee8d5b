/// @file
/// Throughput of LogReader on a 200000-row log (22 columns, 17 significant digits) written once by
/// LogWriter; and `heft estimate`'s file path end to end beside awk and std::from_chars (below).

#include <benchmark/benchmark.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <string>
#include <vector>

#include "heft/io/csv_log.hpp"
#include "heft/pipeline/log_estimation.hpp"
#include "heft/robot/robot_loader.hpp"
#include "heft/sim/ft_sensor.hpp"
#include "heft/sim/payload_source.hpp"
#include "heft/sim/simulation.hpp"
#include "heft/sim/trajectory.hpp"

namespace {

/// A log a benchmark reads, /tmp/heft_bench_<name>_<pid>.csv: written by `write(path)` when made (a
/// function-local static: on first use), removed at exit.
class TempLog {
 public:
  template <class Write>
  TempLog(const std::string& name, Write write)
      : path_("/tmp/heft_bench_" + name + "_" + std::to_string(::getpid()) + ".csv") {
    write(path_);
    bytes_ = std::filesystem::file_size(path_);
  }
  ~TempLog() { std::remove(path_.c_str()); }
  TempLog(const TempLog&) = delete;
  TempLog& operator=(const TempLog&) = delete;

  const std::string& path() const { return path_; }
  std::uintmax_t bytes() const { return bytes_; }

 private:
  std::string path_;
  std::uintmax_t bytes_ = 0;
};

constexpr int kBenchRows = 200000;

/// The log BM_CsvParse reads.
const TempLog& BenchLog() {
  static const TempLog log("csv", [](const std::string& path) {
    heft::LogWriter writer(path, {heft::MotionColumns::kAccelerationAndGravity, true});
    constexpr double kDt = 1e-3;
    for (int i = 0; i < kBenchRows; ++i) {
      const double t = i * kDt;
      heft::Vec6 wrench;
      wrench << 10.0 * std::sin(t), -3.0 * std::cos(0.7 * t), -19.62 + 0.5 * std::sin(1.3 * t), 0.2 * std::cos(t),
          -0.15 * std::sin(2.1 * t), 0.01 * std::sin(0.3 * t);
      const heft::Vec3 a(0.4 * std::sin(2.0 * t), 0.3 * std::cos(1.5 * t), 0.1 * std::sin(t));
      const heft::Vec3 g(9.81 * std::sin(0.2 * t), 0.0, -9.81 * std::cos(0.2 * t));
      const heft::Vec3 w(0.5 * std::cos(t), 0.8 * std::sin(0.9 * t), -0.3 * std::cos(1.1 * t));
      const heft::Vec3 dw(-0.5 * std::sin(t), 0.72 * std::cos(0.9 * t), 0.33 * std::sin(1.1 * t));
      writer.Write(t, wrench, a, g, w, dw);
    }
    writer.Close();
  });
  return log;
}

void BM_CsvParse(benchmark::State& state) {
  const TempLog& log = BenchLog();
  std::size_t rows = 0;
  for (auto _ : state) {
    heft::LogReader reader(log.path());
    heft::LogSample sample;
    std::size_t n = 0;
    while (reader.Next(sample)) ++n;
    benchmark::DoNotOptimize(sample);
    if (n != static_cast<std::size_t>(kBenchRows)) {
      state.SkipWithError("the reader did not return every row");
      break;
    }
    rows += n;
  }
  state.SetItemsProcessed(static_cast<int64_t>(rows));
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(log.bytes()));
}
BENCHMARK(BM_CsvParse)->Unit(benchmark::kMillisecond);

}  // namespace

// The file path end to end against its references: `heft estimate`'s default path (the
// automatic cutoff; EstimateFromLog with auto_cutoff_by_default, what the CLI calls) and
// `--cutoff none` on a 600 000-row sensor-frame log from heft's simulator (a UR5e carrying the hammer
// along a random Fourier excitation, nadeau-moderate noise, 1 kHz, as `heft simulate --robot ur5e
// --payload hammer --sensor nadeau-moderate --frame sensor --duration 600` writes it), beside `awk`
// summing every field of the same file and a plain std::from_chars loop doing the same. One round
// runs the four in turn; the counters are the medians over the rounds (seconds) and their ratios,
// from CPU time (the process's, awk's from its rusage) and from wall time. The machine is shared, so
// read the CPU figures first.

namespace {

constexpr int kEstimateRows = 600000;

/// The simulated log the end-to-end benchmark reads.
const TempLog& SimulatedLog() {
  static const TempLog log("estimate", [](const std::string& path) {
    const heft::RobotModel robot = heft::RobotPreset("ur5e");
    const int n = static_cast<int>(robot.links.size());
    heft::JointVector q0 = heft::JointVector::Zero(n);
    for (int j = 0; j < n; ++j) {
      const heft::JointLimits& l = robot.links[static_cast<std::size_t>(j)].limits;
      if (std::isfinite(l.q_min) && std::isfinite(l.q_max)) q0[j] = 0.5 * (l.q_min + l.q_max);
    }
    heft::SimulationOptions so;
    so.rate_hz = 1000.0;
    so.duration_s = (kEstimateRows - 1) / so.rate_hz;
    so.sensor = heft::FtSensorPreset("nadeau-moderate");
    so.frame = heft::LogFrame::kSensor;
    heft::FourierSpec spec;
    spec.dof = n;
    spec.periods = static_cast<int>(std::ceil(so.duration_s / spec.period - 1e-9));
    heft::FourierTrajectory trajectory = heft::FourierTrajectory::Random(spec, q0, 1);
    heft::ScaleToLimits(trajectory, robot, 0.9);
    heft::SimulateToLog(robot, heft::MountedPayload(heft::FindWorkshopTool("hammer")), trajectory, so, path);
  });
  return log;
}

double CpuSeconds() {
  timespec ts{};
  ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double ChildCpuSeconds() {
  rusage ru{};
  ::getrusage(RUSAGE_CHILDREN, &ru);
  return static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

double WallSeconds() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

/// Sums every field of every data row with std::from_chars, reading the file in 1 MiB blocks.
double FromCharsSum(const std::string& path, std::size_t& fields) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return 0.0;
  std::vector<char> block(std::size_t{1} << 20);
  std::size_t kept = 0;  // bytes of an unfinished line at the block's start
  bool header = true;
  double sum = 0.0;
  for (;;) {
    const std::size_t got = std::fread(block.data() + kept, 1, block.size() - kept, f);
    if (got == 0) break;
    const char* p = block.data();
    const char* const end = block.data() + kept + got;
    for (;;) {
      const char* eol = static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)));
      if (eol == nullptr) break;
      if (header) {
        header = false;
      } else {
        while (p < eol) {
          double v = 0.0;
          const auto [next, ec] = std::from_chars(p, eol, v);
          if (ec == std::errc()) {
            sum += v;
            ++fields;
          }
          p = next < eol && *next == ',' ? next + 1 : std::max(next, p + 1);
        }
      }
      p = eol + 1;
    }
    kept = static_cast<std::size_t>(end - p);
    std::memmove(block.data(), p, kept);
  }
  std::fclose(f);
  return sum;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 == 1 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

void BM_EstimateFilePath(benchmark::State& state) {
  const std::string& path = SimulatedLog().path();
  heft::LogEstimationOptions by_default;
  by_default.auto_cutoff_by_default = true;  // `heft estimate LOG`
  heft::LogEstimationOptions none;           // `heft estimate LOG --cutoff none`
  const std::string awk = "awk -F, 'NR > 1 { for (i = 1; i <= NF; ++i) s += $i } END { print s }' '" + path +
                          "' > /dev/null";
  std::vector<double> cpu[4], wall[4];  // default, none, awk, from_chars
  for (auto _ : state) {
    for (int k = 0; k < 4; ++k) {
      const double c0 = CpuSeconds(), a0 = ChildCpuSeconds(), w0 = WallSeconds();
      if (k == 0 || k == 1) {
        const heft::EstimationResult r = heft::EstimateFromLog(path, k == 0 ? by_default : none);
        benchmark::DoNotOptimize(r.phi);
        if ((k == 0) != r.filtered) {
          state.SkipWithError("the default path did not filter, or --cutoff none did");
          return;
        }
      } else if (k == 2) {
        const int status = std::system(awk.c_str());
        if (status == -1 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
          state.SkipWithError("awk failed");
          return;
        }
      } else {
        std::size_t fields = 0;
        benchmark::DoNotOptimize(FromCharsSum(path, fields));
        if (fields != 16 * static_cast<std::size_t>(kEstimateRows)) {
          state.SkipWithError("the from_chars loop did not read every field");
          return;
        }
      }
      wall[k].push_back(WallSeconds() - w0);
      cpu[k].push_back(k == 2 ? ChildCpuSeconds() - a0 : CpuSeconds() - c0);
    }
  }
  const char* names[4] = {"default", "none", "awk", "from_chars"};
  for (int k = 0; k < 4; ++k) {
    state.counters[std::string(names[k]) + "_cpu_s"] = Median(cpu[k]);
    state.counters[std::string(names[k]) + "_wall_s"] = Median(wall[k]);
  }
  state.counters["default/none_cpu"] = Median(cpu[0]) / Median(cpu[1]);
  state.counters["default/awk_cpu"] = Median(cpu[0]) / Median(cpu[2]);
  state.counters["default/none_wall"] = Median(wall[0]) / Median(wall[1]);
  state.counters["default/awk_wall"] = Median(wall[0]) / Median(wall[2]);
  state.counters["none/from_chars_cpu"] = Median(cpu[1]) / Median(cpu[3]);
}
BENCHMARK(BM_EstimateFilePath)->Unit(benchmark::kSecond)->Iterations(5);

}  // namespace
