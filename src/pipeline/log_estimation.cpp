#include "heft/pipeline/log_estimation.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <stdexcept>
#include <system_error>
#include <thread>
#include <vector>

#include "heft/io/csv_log.hpp"
#include "heft/io/output_file.hpp"
#include "heft/pipeline/auto_cutoff.hpp"
#include "heft/pipeline/estimation_session.hpp"
#include "heft/signal/spectrum.hpp"
#include "heft/signal/zero_phase_filter.hpp"

namespace heft {

namespace {

/// A log that can be opened once per pass. A regular file is opened by its path. Anything else (a
/// pipe, `<(cmd)`, a FIFO, a character device, "-" for standard input) is read once, through the
/// bounded line reader, into an unlinked temporary file in $TMPDIR (or /tmp), which each pass opens
/// as /proc/self/fd/N; messages still name the given path. So the passes the automatic cutoff and
/// the change detector make see the same bytes, and input without lines fails at its first line.
class ReopenableLog {
 public:
  ReopenableLog(const std::string& path, std::size_t max_line_bytes) : name_(path == "-" ? "stdin" : path) {
    struct stat st {};
    if (path != "-" && ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode)) {
      open_path_ = path;
      return;
    }
    LineReaderOptions lo;
    lo.max_line_bytes = max_line_bytes;
    LineReader in(path, lo);  // throws naming the path if it cannot be opened
    const char* env = std::getenv("TMPDIR");
    const std::string dir = env != nullptr && *env != '\0' ? env : "/tmp";
    std::string pattern = dir + "/heft-spool-XXXXXX";
    fd_ = ::mkstemp(pattern.data());
    if (fd_ < 0) {
      const int err = errno;
      throw std::runtime_error(in.name() + ": is not a regular file, and heft cannot create a temporary copy in " +
                               dir + " (set TMPDIR): " + std::strerror(err));
    }
    ::unlink(pattern.c_str());
    std::string buffer;
    buffer.reserve(std::size_t{1} << 20);
    const auto flush = [&] {
      std::size_t done = 0;
      while (done < buffer.size()) {
        const ssize_t w = ::write(fd_, buffer.data() + done, buffer.size() - done);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) {
          const int err = errno;
          ::close(fd_);
          fd_ = -1;
          throw std::runtime_error(in.name() + ": cannot copy it to a temporary file in " + dir +
                                   " (it is not a regular file; set TMPDIR): " + std::strerror(err));
        }
        done += static_cast<std::size_t>(w);
      }
      buffer.clear();
    };
    TextLine line;
    while (in.Next(line)) {
      buffer.append(line.text);
      if (line.terminated) buffer += '\n';  // an unterminated last line stays so: the reader refuses it
      if (buffer.size() >= (std::size_t{1} << 20)) flush();
    }
    flush();
    open_path_ = "/proc/self/fd/" + std::to_string(fd_);
  }
  ~ReopenableLog() {
    if (fd_ >= 0) ::close(fd_);
  }
  ReopenableLog(const ReopenableLog&) = delete;
  ReopenableLog& operator=(const ReopenableLog&) = delete;
  /// What a pass opens.
  const std::string& open_path() const noexcept { return open_path_; }
  /// What messages name.
  const std::string& name() const noexcept { return name_; }

 private:
  std::string name_, open_path_;
  int fd_ = -1;
};

LogReaderOptions ReaderOptionsFor(const LogEstimationOptions& options, const std::string& name) {
  LogReaderOptions reader_options;
  reader_options.strict = options.strict;
  if (options.robot) reader_options.joint_count = options.robot->dof();
  reader_options.display_name = name;
  reader_options.columns = options.columns;
  return reader_options;
}

/// Reads the log to its end, calling `row` on each sample, with options.progress (if set) told the
/// share of the file read.
template <class Row>
void ReadLog(LogReader& reader, const ReopenableLog& log, const LogEstimationOptions& options, Row&& row) {
  LogSample sample;
  if (options.progress) {
    std::error_code ec;
    const auto size = std::filesystem::file_size(log.open_path(), ec);
    const std::size_t file_bytes = ec ? 0 : static_cast<std::size_t>(size);
    const std::size_t every = std::max<std::size_t>(1, options.progress_rows);
    std::size_t rows = 0;
    while (reader.Next(sample)) {
      row(sample);
      if (++rows % every == 0) options.progress(reader.bytes_read(), file_bytes);
    }
    options.progress(reader.bytes_read(), file_bytes);
  } else {
    while (reader.Next(sample)) row(sample);
  }
}

/// The pass's options: the change detector as `detect` says, and no restart (the second pass over
/// the file does it, so the trace stays whole).
LogEstimationOptions PassOptions(const LogEstimationOptions& options, bool detect) {
  LogEstimationOptions pass_options = options;
  pass_options.detect_changes = detect;
  pass_options.restart_on_change = false;
  return pass_options;
}

/// The result of a pass whose reader has read the whole log: the session's, with the reader's counts.
EstimationResult FinishPass(EstimationSession& session, const LogReader& reader, const std::string& path,
                            double t_from, bool skip_before) {
  if (session.samples_pushed() == 0 && skip_before && reader.rows_read() > 0) {
    throw std::runtime_error(path + ": no sample after the last detected change (t = " + std::to_string(t_from) + " s)");
  }
  if (session.samples_pushed() == 0) {
    std::string msg = path + ": no usable data rows";
    if (reader.rows_skipped() > 0) {
      msg += " (" + std::to_string(reader.rows_skipped()) + " skipped; first: " + reader.errors().front().message + ")";
    }
    throw std::runtime_error(msg);
  }
  session.CloseTrace();
  StreamCounts counts;
  counts.rows_read = reader.rows_read();
  counts.rows_skipped = reader.rows_skipped();
  for (const RowError& e : reader.errors()) {
    if (counts.row_errors.size() < 20) counts.row_errors.push_back(e.message);
    if (e.field == "t") ++counts.rows_skipped_for_time;
  }
  EstimationResult result = session.Result(counts);
  if (reader.time_outliers() > 0) {
    std::string first;
    for (const RowError& e : reader.errors()) {
      if (e.message.find("a wild timestamp") != std::string::npos) {
        first = e.message;
        break;
      }
    }
    Diagnostic d;
    d.code = std::string(kDiagnosticTime);
    d.severity = DiagnosticSeverity::kInfo;
    d.channels = {"t"};
    d.message = std::to_string(reader.time_outliers()) +
                " wild timestamp(s) dropped: a row whose time is out of line with both neighbours" +
                (first.empty() ? std::string() : " (first: " + first + ")") + "; the rows after it are used";
    d.remedy = "check the logger's clock or time stamps; the estimate stands";
    result.diagnostics.push_back(std::move(d));
  }
  return result;
}

/// One pass over the file through an EstimationSession; `detect` runs the change detector. Samples
/// before t_from are not estimated from (used without a filter, where each sample is conditioned on
/// its own, so the cut is exact).
EstimationResult EstimatePass(const ReopenableLog& log, const LogEstimationOptions& options, double t_from,
                              bool detect, bool skip_before) {
  const std::string& path = log.name();
  LogReader reader(log.open_path(), ReaderOptionsFor(options, path));
  EstimationSession session(PassOptions(options, detect), StreamLayout::Of(reader), path, t_from);
  ReadLog(reader, log, options, [&](const LogSample& sample) {
    if (!(skip_before && sample.t < t_from)) session.Push(sample);
  });
  return FinishPass(session, reader, path, t_from, skip_before);
}

}  // namespace

namespace {

// Where auto_cutoff_by_default applies: sensor-frame logs with dw* only. There the regressor is
// linear in the logged signals and the filter runs over the regressor itself, so it biases nothing;
// a joint-space log's regressor is built from the filtered joint state, which the nonlinear
// kinematics make inexact (17 % inertia error at a 2.4 Hz cutoff on a 10 s hammer log, against 1 %
// unfiltered), and its motion is usually the encoders' and exact enough not to need it.
bool AutoCutoffByDefaultApplies(const StreamLayout& layout) noexcept {
  return layout.joint_count == 0 && layout.has_angular_acceleration;
}

/// Whether a pass over the whole log must first resolve an automatic cutoff, and how a log too
/// short for a spectrum is then treated.
enum class AutoCutoffMode {
  kNone,       ///< no spectrum: a cutoff in Hz, none, or a layout the default does not apply to
  kAsked,      ///< auto_cutoff: a log too short for a spectrum is refused
  kByDefault,  ///< auto_cutoff_by_default: a log too short is estimated unfiltered, with a warning
};

AutoCutoffMode AutoCutoffModeFor(const LogEstimationOptions& options, const StreamLayout& layout) noexcept {
  if (options.auto_cutoff) return AutoCutoffMode::kAsked;
  if (options.auto_cutoff_by_default && !options.cutoff_hz && !options.detect_changes &&
      AutoCutoffByDefaultApplies(layout)) {
    return AutoCutoffMode::kByDefault;
  }
  return AutoCutoffMode::kNone;
}

/// Rows whose samples a single pass keeps (CutoffSpectrumPass with keep_samples): 16 doubles each,
/// 256 MiB in all. At least twice the longest segment, so that a log longer than this has three
/// segments of the longest length and only that spectrum needs to be streamed.
constexpr std::size_t kMaxRowsInMemory = std::size_t{1} << 21;
constexpr int kMaxSegmentLength = 1 << 20;
static_assert(kMaxRowsInMemory >= 2 * static_cast<std::size_t>(kMaxSegmentLength));

/// The automatic cutoff's reading of a log, one sample at a time (AutoCutoffFromLog's rule). The rate
/// is the median step of the first 257 rows (EstimationSession measures it the same way over the
/// whole log; the spectrum needs it before its segments are sized). The spectrum: Welch's with
/// segments of 8 s (0.125 Hz bins) where the log holds three of them, else the longest length (a
/// power of two, at least 16) with three segments, or with fewer if none has. Up to
/// kMaxRowsInMemory rows the wrench is kept and only that one spectrum taken at the end; a longer log
/// streams the 8 s spectrum (which then has at least three segments) and keeps nothing. With
/// keep_samples the rows keep the whole sensor-frame sample too (t, wrench, specific force, ω, α),
/// for an estimate from them without reading the log again (Sample).
///
/// Beside the parse (Reserve, for a log of kAheadRows or more, on a machine with two or more
/// hardware threads): a second thread faults the reserved rows' pages in (MADV_POPULATE_WRITE,
/// which leaves what is in them alone) ahead of the parser, then pushes the rows, as they are kept, into the Welch spectrum of the longest
/// segment length, the one Choose takes for any log of three such segments. Choose uses that
/// spectrum only where it would take the same length of the same rows at the same rate (Push and
/// PushRows give the same spectrum to the last bit), so the cutoff is the same with or without the
/// thread; it only takes the page zeroing and the spectrum off the parse's path. The thread is
/// stopped before the rows would move (a log longer than reserved) and joined by EndOfInput or
/// the destructor.
class CutoffSpectrumPass {
 public:
  explicit CutoffSpectrumPass(bool keep_samples) : stride_(keep_samples ? kSampleStride : kWrenchStride) {}
  ~CutoffSpectrumPass() { StopAhead(); }
  CutoffSpectrumPass(const CutoffSpectrumPass&) = delete;
  CutoffSpectrumPass& operator=(const CutoffSpectrumPass&) = delete;

  /// Room for `rows` rows (at most kMaxRowsInMemory), to spare the kept rows' reallocations.
  void Reserve(std::size_t rows) {
    rows_.reserve(std::min(rows, kMaxRowsInMemory) * stride_);
#ifdef MADV_HUGEPAGE
    // Transparent huge pages where the system gives them on request: a page fault per 2 MiB
    // instead of per 4 KiB as the rows fill the buffer (at 16 doubles a row, the faults cost as
    // much as the rest of keeping them). Advice only; nothing depends on it.
    constexpr std::uintptr_t kHuge = std::uintptr_t{1} << 21;
    const auto begin = reinterpret_cast<std::uintptr_t>(rows_.data());
    const std::uintptr_t end = begin + rows_.capacity() * sizeof(double);
    const std::uintptr_t first = (begin + kHuge - 1) & ~(kHuge - 1), last = end & ~(kHuge - 1);
    if (last > first) ::madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
#endif
    StartAhead();
  }

  /// The input ended: the thread beside the parse (if any) finishes the spectrum of the rows kept
  /// and is joined. Choose afterwards.
  void EndOfInput() {
    if (!ahead_thread_.joinable()) return;
    parse_done_.store(true, std::memory_order_release);
    ahead_thread_.join();
  }

  void Add(const LogSample& s) {
    ++count_;
    if (head_t_.size() < kRateRows) head_t_.push_back(s.t);
    if (streaming_) {
      streaming_->Push(s.wrench.data());
      return;
    }
    if (count_ > kMaxRowsInMemory) {
      StopAhead();
      if (StartStreaming()) {
        streaming_->Push(s.wrench.data());
        return;
      }
    }
    double row[kSampleStride];
    if (stride_ == kSampleStride) {
      row[0] = s.t;
      std::copy_n(s.wrench.data(), 6, row + 1);
      std::copy_n(s.specific_force_S.data(), 3, row + 7);
      std::copy_n(s.w_WS_S.data(), 3, row + 10);
      std::copy_n(s.alpha_WS_S.data(), 3, row + 13);
    } else {
      std::copy_n(s.wrench.data(), 6, row);
    }
    if (ahead_thread_.joinable() && rows_.size() + stride_ > rows_.capacity()) StopAhead();  // the rows would move
    rows_.insert(rows_.end(), row, row + stride_);
    if (ahead_thread_.joinable()) kept_.store(count_, std::memory_order_release);
  }

  /// Whether every row is kept (false once the log outgrew kMaxRowsInMemory or no rate could be measured).
  bool kept() const noexcept { return !overflowed_; }
  std::size_t rows() const noexcept { return count_; }

  /// Row i as the sensor-frame LogSample it came from (keep_samples and kept() only): t, wrench and
  /// the motion set, the joint vectors left as they are.
  void Sample(std::size_t i, LogSample& s) const noexcept {
    const double* row = rows_.data() + i * stride_;
    s.t = row[0];
    s.wrench = Eigen::Map<const Vec6>(row + 1);
    s.specific_force_S = Eigen::Map<const Vec3>(row + 7);
    s.w_WS_S = Eigen::Map<const Vec3>(row + 10);
    s.alpha_WS_S = Eigen::Map<const Vec3>(row + 13);
  }

  /// The cutoff from the rows added; none for a log too short for a spectrum, and why in `why`.
  std::optional<AutoCutoffChoice> Choose(const std::string& source, std::string& why) const {
    if (head_t_.size() < 32) {
      why = source + ": --cutoff auto needs at least 32 usable rows to measure the wrench's spectrum, the log has " +
            std::to_string(head_t_.size());
      return std::nullopt;
    }
    const std::optional<double> rate = Rate();
    if (!rate) {
      why = source + ": --cutoff auto: the first rows' times do not increase";
      return std::nullopt;
    }
    std::optional<WelchSpectrum> in_memory;
    const WelchSpectrum* chosen = nullptr;
    if (streaming_) {
      if (streaming_->segments() >= 1) chosen = &*streaming_;
    } else if (!overflowed_) {
      const int length = ChosenLength(*rate);
      if (length > 0 && ahead_complete_ && ahead_rows_ == count_ && ahead_->segment_length() == length &&
          ahead_->rate_hz() == *rate) {
        chosen = &*ahead_;
      } else if (length > 0) {
        in_memory.emplace(6, length, *rate);
        in_memory->PushRows(rows_.data() + (stride_ == kSampleStride ? 1 : 0), count_, stride_);
        chosen = &*in_memory;
      }
    }
    if (chosen == nullptr) {
      why = source + ": --cutoff auto: the log is too short for a spectrum";
      return std::nullopt;
    }
    return ChoiceFrom(*chosen, *rate);
  }

 private:
  static constexpr std::size_t kRateRows = 257;
  static constexpr std::size_t kWrenchStride = 6;
  static constexpr std::size_t kSampleStride = 16;

  std::optional<double> Rate() const {
    std::vector<double> steps;
    for (std::size_t i = 1; i < head_t_.size(); ++i) {
      if (head_t_[i] > head_t_[i - 1]) steps.push_back(head_t_[i] - head_t_[i - 1]);
    }
    if (steps.empty()) return std::nullopt;
    std::nth_element(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2), steps.end());
    return 1.0 / steps[steps.size() / 2];
  }

  static int LongestLength(double rate) {
    int longest = 16;
    while (longest < 8.0 * rate && longest < kMaxSegmentLength) longest *= 2;
    return longest;
  }

  /// Welch segments of `length` in `rows` rows (WelchSpectrum: the first at `length`, then every half).
  static std::size_t Segments(std::size_t length, std::size_t rows) {
    return rows < length ? 0 : 1 + (rows - length) / (length / 2);
  }

  /// The segment length read: the longest with three segments, else the longest with one; 0: none.
  int ChosenLength(double rate) const {
    const int longest = LongestLength(rate);
    for (const std::size_t wanted : {std::size_t{3}, std::size_t{1}}) {
      for (int length = longest; length >= 16; length /= 2) {
        if (Segments(static_cast<std::size_t>(length), count_) >= wanted) return length;
      }
    }
    return 0;
  }

  /// Past kMaxRowsInMemory: the longest segment length's spectrum from the rows kept so far, then
  /// streamed; the rows are dropped. false (and nothing kept) when no rate can be measured.
  bool StartStreaming() {
    overflowed_ = true;
    const std::optional<double> rate = Rate();
    if (rate) {
      streaming_.emplace(6, LongestLength(*rate), *rate);
      streaming_->PushRows(rows_.data() + (stride_ == kSampleStride ? 1 : 0), rows_.size() / stride_, stride_);
    }
    std::vector<double>().swap(rows_);
    return streaming_.has_value();
  }

  /// Fewest rows reserved for which Reserve starts the thread: below, the page faults and the
  /// spectrum take a few milliseconds, and a thread per estimate would only add to the load of a
  /// machine that runs many small ones at once.
  static constexpr std::size_t kAheadRows = std::size_t{1} << 16;

  /// Reserve's thread (see the class comment), where there is a second hardware thread, the room
  /// reserved is kAheadRows or more, the rate is known and nothing streams.
  void StartAhead() {
    if (ahead_thread_.joinable() || overflowed_ || streaming_ || head_t_.size() < kRateRows ||
        rows_.capacity() < kAheadRows * stride_ || std::thread::hardware_concurrency() < 2) {
      return;
    }
    const std::optional<double> rate = Rate();
    if (!rate) return;
    try {
      ahead_.emplace(6, LongestLength(*rate), *rate);
    } catch (const std::exception&) {
      return;
    }
    kept_.store(count_, std::memory_order_release);
    constexpr std::uintptr_t kPage = 4096;
    const auto begin = reinterpret_cast<std::uintptr_t>(rows_.data());
    const std::uintptr_t first = (begin + rows_.size() * sizeof(double)) & ~(kPage - 1);
    const std::uintptr_t last = (begin + rows_.capacity() * sizeof(double)) & ~(kPage - 1);
    const double* rows = rows_.data() + (stride_ == kSampleStride ? 1 : 0);
    try {
      ahead_thread_ = std::thread([this, first, last, rows] { Ahead(first, last, rows); });
    } catch (const std::system_error&) {
      ahead_.reset();  // no thread: Choose computes the spectrum itself
    }
  }

  /// The thread: the pages in [first, last), then the wrench rows (at `rows`, stride_ apart) as
  /// kept_ grows, until the input ends or StopAhead.
  void Ahead(std::uintptr_t first, std::uintptr_t last, const double* rows) noexcept {
#ifdef MADV_POPULATE_WRITE
    constexpr std::uintptr_t kChunk = std::uintptr_t{8} << 20;
    for (std::uintptr_t p = first; p < last && !stop_.load(std::memory_order_relaxed); p += kChunk) {
      if (::madvise(reinterpret_cast<void*>(p), std::min(kChunk, last - p), MADV_POPULATE_WRITE) != 0) break;
    }
#else
    (void)first;
    (void)last;
#endif
    std::size_t done = 0;
    try {
      for (;;) {
        const bool ended = parse_done_.load(std::memory_order_acquire);  // before kept_: then kept_ is final
        const std::size_t kept = kept_.load(std::memory_order_acquire);
        if (kept > done) {
          ahead_->PushRows(rows + done * stride_, kept - done, stride_);
          done = kept;
          continue;
        }
        if (ended || stop_.load(std::memory_order_relaxed)) break;
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
    } catch (...) {
      return;  // ahead_complete_ stays false: Choose computes the spectrum itself
    }
    ahead_rows_ = done;
    ahead_complete_ = !stop_.load(std::memory_order_relaxed);
  }

  /// Stops and joins the thread; its spectrum is then not used.
  void StopAhead() noexcept {
    if (!ahead_thread_.joinable()) return;
    stop_.store(true, std::memory_order_relaxed);
    ahead_thread_.join();
    ahead_complete_ = false;
  }

  AutoCutoffChoice ChoiceFrom(const WelchSpectrum& spectrum, double rate) const {
    return AutoCutoffFromBand(FindSignalBand(spectrum, 10.0), count_, rate);
  }

  std::size_t stride_;
  std::size_t count_ = 0;
  std::vector<double> head_t_;
  std::vector<double> rows_;               // count_ rows of stride_ doubles while kept
  bool overflowed_ = false;
  std::optional<WelchSpectrum> streaming_;  // past kMaxRowsInMemory
  // Beside the parse (StartAhead): the thread's spectrum, its rows and whether it saw them all.
  std::optional<WelchSpectrum> ahead_;
  std::size_t ahead_rows_ = 0;
  bool ahead_complete_ = false;
  std::atomic<std::size_t> kept_{0};  // rows the thread may read
  std::atomic<bool> parse_done_{false}, stop_{false};
  std::thread ahead_thread_;
};

/// The automatic cutoff over any source of samples, in one read; none for a log too short for a
/// spectrum, and why in `why`.
std::optional<AutoCutoffChoice> TryAutoCutoff(const std::string& source, const SampleSource& next, std::string& why) {
  CutoffSpectrumPass spectrum(false);
  LogSample sample;
  while (next(sample)) spectrum.Add(sample);
  return spectrum.Choose(source, why);
}

/// ResolveCutoff's outcome once the automatic cutoff (if mode asks for one) has been tried.
ResolvedCutoff ResolvedFrom(const LogEstimationOptions& given, AutoCutoffMode mode,
                            std::optional<AutoCutoffChoice> automatic, const std::string& why) {
  ResolvedCutoff resolved;
  resolved.options = given;
  LogEstimationOptions& options = resolved.options;
  if (mode == AutoCutoffMode::kAsked && !automatic) throw std::runtime_error(why);
  if (mode == AutoCutoffMode::kByDefault) {
    if (automatic) {
      automatic->by_default = true;
    } else {
      resolved.warnings.push_back(why + "; estimated unfiltered (with noise in the logged motion the estimate is then "
                                        "biased beyond its std)");
    }
  }
  if (mode != AutoCutoffMode::kNone && automatic) {
    resolved.choice = std::move(automatic);
    options.cutoff_hz = resolved.choice->cutoff_hz;
    if (resolved.choice->set_by == CutoffSetBy::kNoBand) {
      resolved.warnings.push_back(std::string(resolved.choice->by_default ? "the automatic cutoff" : "--cutoff auto") +
                                  ": no wrench channel rises 10 dB above its noise floor; the cutoff is the lowest "
                                  "whose filter edges keep 90 % of the log");
    }
  }
  options.auto_cutoff = false;
  options.auto_cutoff_by_default = false;
  return resolved;
}

constexpr double kWholeLog = -std::numeric_limits<double>::infinity();

/// A pass that reads the log once for both the automatic cutoff and the estimate: the resolved
/// cutoff, and the estimate unless the log was too long to keep in memory (the caller's pass then
/// reads it again, behind the resolved cutoff).
struct SinglePassOutcome {
  ResolvedCutoff resolved;
  std::optional<EstimationResult> result;
};
using SinglePass = std::function<SinglePassOutcome(const LogEstimationOptions& given, AutoCutoffMode mode)>;

/// The single pass over a sensor-frame log: every sample kept (up to kMaxRowsInMemory, 16 doubles a
/// row), the cutoff from their wrench, then the same samples pushed through the session as
/// EstimatePass would push them from a second read of the file.
SinglePassOutcome ReadOnceAndEstimate(const ReopenableLog& log, const LogEstimationOptions& given, AutoCutoffMode mode) {
  const std::string& path = log.name();
  LogReader reader(log.open_path(), ReaderOptionsFor(given, path));
  CutoffSpectrumPass spectrum(true);
  std::error_code ec;
  const auto file_bytes = std::filesystem::file_size(log.open_path(), ec);
  std::size_t rows = 0;
  ReadLog(reader, log, given, [&](const LogSample& s) {
    spectrum.Add(s);
    // The rows to expect from the first thousand's bytes (room for 5 % more; more grows the rows).
    constexpr std::size_t kSizingRows = 1024;
    if (++rows == kSizingRows && !ec && reader.bytes_read() > 0) {
      const double per_row = static_cast<double>(reader.bytes_read()) / kSizingRows;
      spectrum.Reserve(static_cast<std::size_t>(1.05 * static_cast<double>(file_bytes) / per_row) + kSizingRows);
    }
  });
  spectrum.EndOfInput();
  std::string why;
  SinglePassOutcome outcome;
  outcome.resolved = ResolvedFrom(given, mode, spectrum.Choose(path, why), why);
  if (!spectrum.kept()) return outcome;
  EstimationSession session(PassOptions(outcome.resolved.options, false), StreamLayout::Of(reader), path, kWholeLog);
  LogSample sample;
  for (std::size_t i = 0; i < spectrum.rows(); ++i) {
    spectrum.Sample(i, sample);
    session.Push(sample);
  }
  outcome.result = FinishPass(session, reader, path, kWholeLog, false);
  return outcome;
}

/// EstimateWithPasses, with `single` (may be empty) as the pass that resolves the automatic cutoff
/// and estimates in one read where there is no change detector.
EstimationResult EstimateWithPassesImpl(const LogEstimationOptions& given, const StreamLayout& layout,
                                        const std::string& source, const SampleSourceFactory& open,
                                        const EstimationPass& pass, const SinglePass& single);

}  // namespace

AutoCutoffChoice AutoCutoffFromBand(const SignalBand& band, std::size_t rows, double rate_hz) {
  AutoCutoffChoice choice;
  choice.band_hz = band.band_hz;
  choice.channel = band.channel;
  choice.resolution_hz = band.resolution_hz;
  choice.segments = band.segments;
  // The filter's edges (3·(L−1)/2 rows at each end) may cost at most a tenth of the log.
  const int max_length = std::max(1, static_cast<int>(static_cast<double>(rows) / 30.0) + 1);
  int edge_length = max_length % 2 == 1 ? max_length : max_length - 1;
  const double edge_cutoff = edge_length > 1 ? MovingAverageCascadeCutoff(edge_length, rate_hz) : 0.2 * rate_hz;
  const double nyquist_cutoff = 0.2 * rate_hz;
  if (band.band_hz <= 0.0) {
    choice.cutoff_hz = std::min(edge_cutoff, nyquist_cutoff);
    choice.set_by = CutoffSetBy::kNoBand;
  } else if (band.band_hz < edge_cutoff) {
    choice.cutoff_hz = std::min(edge_cutoff, nyquist_cutoff);
    choice.set_by = CutoffSetBy::kEdge;
  } else if (band.band_hz > nyquist_cutoff) {
    choice.cutoff_hz = nyquist_cutoff;
    choice.set_by = CutoffSetBy::kNyquist;
  } else {
    choice.cutoff_hz = band.band_hz;
    choice.set_by = CutoffSetBy::kBand;
  }
  return choice;
}

AutoCutoffChoice AutoCutoffFromLog(const std::string& path, const LogEstimationOptions& options) {
  const ReopenableLog log(path, kDefaultMaxLineBytes);
  LogReader reader(log.open_path(), ReaderOptionsFor(options, path));
  std::string why;
  std::optional<AutoCutoffChoice> choice =
      TryAutoCutoff(path, [&reader](LogSample& s) { return reader.Next(s); }, why);
  if (!choice) throw std::runtime_error(why);
  return *choice;
}

StaticLogCheck DetectStaticLog(const StreamLayout& layout, const SampleSource& samples, const StillLimits& limits) {
  StaticLogCheck check;
  LogSample sample, previous;
  char buf[240];
  const bool joint = layout.joint_count > 0;
  while (samples(sample)) {
    ++check.rows;
    if (!RowIsStill(sample, layout, limits)) {
      const double w = joint ? sample.dq.cwiseAbs().maxCoeff() : sample.w_WS_S.cwiseAbs().maxCoeff();
      std::snprintf(buf, sizeof buf, "row %zu (t = %.6g s) moves: |%s| = %.3g above %.3g rad/s", check.rows, sample.t,
                    joint ? "dq" : "w", w, limits.angular_velocity);
      check.reason = buf;
      return check;
    }
    if (joint && !layout.has_joint_velocities && check.rows > 1 && sample.q.size() == previous.q.size()) {
      const double dt = sample.t - previous.t;
      const double step = (sample.q - previous.q).cwiseAbs().maxCoeff();
      if (dt < limits.pose_interval && step > std::max(limits.angular_velocity * dt, limits.joint_step)) {
        std::snprintf(buf, sizeof buf, "row %zu (t = %.6g s) moves: a joint moved %.3g in %.3g s", check.rows, sample.t,
                      step, dt);
        check.reason = buf;
        return check;
      }
    }
    previous = sample;
  }
  if (check.rows == 0) {
    check.reason = "no rows";
    return check;
  }
  check.is_static = true;
  if (joint && !layout.has_joint_velocities) {
    std::snprintf(buf, sizeof buf,
                  "every row still: no joint moved more than max(%.3g rad/s * dt, %.3g) between rows less than %.3g "
                  "s apart",
                  limits.angular_velocity, limits.joint_step, limits.pose_interval);
  } else {
    std::snprintf(buf, sizeof buf, "every row still: %s <= %.3g rad/s on each of %zu rows", joint ? "|dq|" : "|w|",
                  limits.angular_velocity, check.rows);
  }
  check.reason = buf;
  return check;
}

ResolvedCutoff ResolveCutoff(const LogEstimationOptions& given, const StreamLayout& layout, const std::string& source,
                             const SampleSource& samples) {
  const AutoCutoffMode mode = AutoCutoffModeFor(given, layout);
  std::optional<AutoCutoffChoice> automatic;
  std::string why;
  if (mode != AutoCutoffMode::kNone) automatic = TryAutoCutoff(source, samples, why);
  return ResolvedFrom(given, mode, std::move(automatic), why);
}

void ResolvedCutoff::AddTo(EstimationResult& result) const {
  result.auto_cutoff = choice;
  result.warnings.insert(result.warnings.end(), warnings.begin(), warnings.end());
}

EstimationResult EstimateWithPasses(const LogEstimationOptions& given, const StreamLayout& layout,
                                    const std::string& source, const SampleSourceFactory& open,
                                    const EstimationPass& pass) {
  return EstimateWithPassesImpl(given, layout, source, open, pass, SinglePass());
}

namespace {

EstimationResult EstimateWithPassesImpl(const LogEstimationOptions& given, const StreamLayout& layout,
                                        const std::string& source, const SampleSourceFactory& open,
                                        const EstimationPass& pass, const SinglePass& single) {
  ValidateLogEstimationOptions(given);
  if (given.static_poses || (given.detect_static && !given.detect_changes)) {
    // Static poses: no filter, no spectrum; one pass. Detected when every row is still.
    std::optional<StaticLogCheck> check;
    if (!given.static_poses) {
      check = DetectStaticLog(layout, open());
    }
    if (given.static_poses || check->is_static) {
      LogEstimationOptions options = given;
      options.static_poses = true;
      options.auto_cutoff = false;
      options.auto_cutoff_by_default = false;
      options.cutoff_hz.reset();
      EstimationResult result = pass(options, kWholeLog, false, false);
      result.static_poses.detected = check.has_value();
      result.static_poses.reason = check ? check->reason : "--static";
      if (given.cutoff_hz || given.auto_cutoff) {
        result.warnings.push_back("static poses: --cutoff ignored (nothing is filtered or differentiated at rest)");
      }
      return result;
    }
  }
  if (!given.detect_changes) {
    const AutoCutoffMode mode = AutoCutoffModeFor(given, layout);
    if (mode != AutoCutoffMode::kNone && single) {
      SinglePassOutcome outcome = single(given, mode);
      if (!outcome.result) outcome.result = pass(outcome.resolved.options, kWholeLog, false, false);
      outcome.resolved.AddTo(*outcome.result);
      return std::move(*outcome.result);
    }
    ResolvedCutoff resolved;
    if (given.auto_cutoff || given.auto_cutoff_by_default) {
      resolved = ResolveCutoff(given, layout, source, open());
    } else {
      resolved.options = given;
    }
    EstimationResult result = pass(resolved.options, kWholeLog, false, false);
    resolved.AddTo(result);
    return result;
  }
  // With the change detector: the first pass, unfiltered (the detector needs it so), finds the
  // changes; the estimate must describe the payload after the last one. Behind the automatic cutoff
  // (asked for, or heft estimate's default for a sensor-frame log with dw*) a second pass filters
  // only the samples from that change on (the filter starts there, so nothing of the payload before
  // it leaks in); unfiltered, a second pass feeds the estimator only those samples (each sample is
  // conditioned on its own, so the cut is exact) — or, without a change, the first pass is the estimate.
  LogEstimationOptions unfiltered = given;
  unfiltered.auto_cutoff = false;
  unfiltered.auto_cutoff_by_default = false;
  EstimationResult first = pass(unfiltered, kWholeLog, true, false);
  ChangeDetectionReport report = std::move(first.change_detection);
  const double t_from = report.changes.empty() ? kWholeLog : report.changes.back().t;
  const bool filter_after =
      !given.cutoff_hz && (given.auto_cutoff || (given.auto_cutoff_by_default && AutoCutoffByDefaultApplies(layout)));
  std::optional<EstimationResult> result;
  std::vector<std::string> cutoff_warnings;
  if (filter_after) {
    LogEstimationOptions after_options = given;
    after_options.detect_changes = false;
    SampleSource all = open();
    const SampleSource after = [&all, t_from](LogSample& s) {
      while (all(s)) {
        if (s.t >= t_from) return true;
      }
      return false;
    };
    const ResolvedCutoff resolved =
        ResolveCutoff(after_options, layout, report.changes.empty() ? source : source + " after the last change", after);
    if (resolved.choice) {
      LogEstimationOptions second = resolved.options;
      second.trace_path.clear();  // the trace is the first pass's
      result = pass(second, t_from, false, true);
      resolved.AddTo(*result);
    } else {
      cutoff_warnings = resolved.warnings;
    }
  }
  if (!result) {
    if (report.changes.empty()) {
      result = std::move(first);
    } else {
      LogEstimationOptions second = unfiltered;
      second.trace_path.clear();
      result = pass(second, t_from, false, false);
    }
    result->warnings.insert(result->warnings.end(), cutoff_warnings.begin(), cutoff_warnings.end());
  }
  if (!report.changes.empty()) {
    report.estimate_from_t = t_from;
    if (report.changes_detected > report.changes.size()) {
      result->warnings.push_back(std::to_string(report.changes_detected) + " changes detected, only the first " +
                                 std::to_string(report.changes.size()) +
                                 " listed; the estimate starts at the last listed one, not at the last change");
    }
    if (report.changes.back().change == PayloadChange::kPending) {
      result->warnings.push_back("the last change (t = " + std::to_string(report.changes.back().t) +
                                 " s) is not classified: the restarted estimate had not converged by the end of the log");
    }
  }
  result->change_detection = std::move(report);
  return std::move(*result);
}

}  // namespace

EstimationResult EstimateFromLog(const std::string& path, const LogEstimationOptions& given) {
  ValidateLogEstimationOptions(given);
  if (!given.trace_path.empty()) RefuseInputAsOutput(given.trace_path, {path});
  const ReopenableLog log(path, kDefaultMaxLineBytes);
  const StreamLayout layout = StreamLayout::Of(LogReader(log.open_path(), ReaderOptionsFor(given, path)));
  const SampleSourceFactory open = [&log, &path, &given]() -> SampleSource {
    auto reader = std::make_shared<LogReader>(log.open_path(), ReaderOptionsFor(given, path));
    return [reader](LogSample& s) { return reader->Next(s); };
  };
  const EstimationPass pass = [&log](const LogEstimationOptions& options, double t_from, bool detect, bool skip_before) {
    return EstimatePass(log, options, t_from, detect, skip_before);
  };
  // A sensor-frame log is read once where the automatic cutoff applies (its samples kept for the
  // estimate); a joint-space one, whose samples carry the joint vectors, twice.
  SinglePass single;
  if (layout.joint_count == 0) {
    single = [&log](const LogEstimationOptions& options, AutoCutoffMode mode) {
      return ReadOnceAndEstimate(log, options, mode);
    };
  }
  return EstimateWithPassesImpl(given, layout, path, open, pass, single);
}

}  // namespace heft
