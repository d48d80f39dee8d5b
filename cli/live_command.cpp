// heft live: estimation on a live stream. Samples come as CSV lines (standard input or UDP
// datagrams, the log format of heft estimate) or as wrenches from an ATI Net F/T box joined with
// joint states from standard input; JSON lines go out.
#include <arpa/inet.h>
#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <exception>
#include <csignal>
#include <cstdio>
#include <chrono>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "bag_input.hpp"
#include "commands.hpp"
#include "estimation_options.hpp"
#include "heft/io/csv_log.hpp"
#include "heft/io/netft.hpp"
#include "heft/io/output_file.hpp"
#include "heft/io/result_json.hpp"
#include "heft/io/state_archive.hpp"
#include "heft/pipeline/compensation.hpp"
#include "heft/pipeline/estimation_session.hpp"
#include "heft/pipeline/live_estimator.hpp"
#include "heft/pipeline/synchronizer.hpp"
#include "live_io.hpp"

namespace heft::cli {

namespace {

using Json = nlohmann::json;

volatile std::sig_atomic_t g_stop = 0;
extern "C" void OnStopSignal(int) { g_stop = 1; }

/// SIGINT / SIGTERM end the run cleanly (final checkpoint and estimate); installed without
/// SA_RESTART so that a blocked read returns, and unblocked (a parent may have started heft with
/// them blocked: a stop signal would then never arrive; one already pending arrives here). Every
/// read of the input looks at the flag also before it blocks (LogReaderOptions::stop), so a signal
/// at any moment ends the run within one poll slice.
void InstallStopHandlers() {
  struct sigaction sa {};
  sa.sa_handler = OnStopSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  std::signal(SIGPIPE, SIG_IGN);  // a vanished reader of our output is an error on write, not a kill
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_UNBLOCK, &stop_signals, nullptr);
}

struct LiveArgs {
  EstimationArgs estimation;
  std::string udp;             // [ADDRESS:]PORT
  std::string header;          // header line for UDP input
  std::string netft;           // ADDRESS of a Net F/T box
  int netft_port = kRdtPort;
  double counts_per_force = kRdtDefaultCountsPerUnit;
  double counts_per_torque = kRdtDefaultCountsPerUnit;
  double joint_offset = 0.0;
  double netft_rate = 0.0;
  double report_every = 0.5;
  bool compensate = false;
  std::string checkpoint;
  double checkpoint_every = 1.0;
  bool resume = false;
  std::string output;
  std::string final_result;
  std::size_t output_queue_kib = 16384;  // the output lines' queue (AsyncLineWriter)
  std::string bag;             // --bag FILE: a ROS bag replayed instead of standard input
  BagArgs topics;
};

constexpr const char* kLiveStateTag = "heft-live/1";
/// The batches of rows between the reader and the estimator (RowBatchQueue): at most
/// kBatches * kRowsPerBatch rows parsed ahead of the estimator.
constexpr std::size_t kBatches = 16, kRowsPerBatch = 256;
/// --netft: the sleep between two batches of records while records arrive (the latency it adds,
/// at most), and the longest wait for the socket when none came (docs/netft.md, "CPU and latency").
constexpr double kNetFtBatchWaitS = 0.002, kNetFtIdleWaitS = 0.002;
/// --netft: while the box stays silent, stderr says so again this often (after the first second).
constexpr double kNetFtReminderS = 5.0;
/// The diagnostic code heft live adds when input was lost before the estimator (docs/diagnostics.md,
/// "input_dropped"); only heft live raises it.
inline constexpr std::string_view kDiagnosticInputDropped = "input_dropped";

/// --udp [ADDRESS:]PORT: an IPv4 address (default 0.0.0.0, every interface) and a port 0..65535
/// (0: any free one). False, with `error` naming the option and the value, when it is not that.
bool ParseUdpEndpoint(const std::string& text, std::string& address, int& port, std::string& error) {
  address = "0.0.0.0";
  std::string digits = text;
  if (const auto colon = text.rfind(':'); colon != std::string::npos) {
    address = text.substr(0, colon);
    digits = text.substr(colon + 1);
    if (address.empty()) address = "0.0.0.0";  // ":PORT": every interface
  }
  const auto bad = [&](const std::string& why) {
    error = "--udp '" + text + "': " + why + " (expected [ADDRESS:]PORT, e.g. 127.0.0.1:5005)";
    return false;
  };
  if (digits.empty() || digits.size() > 5 || digits.find_first_not_of("0123456789") != std::string::npos) {
    return bad("the port '" + digits + "' is not a number 0..65535");
  }
  port = std::stoi(digits);  // at most 5 digits: no overflow
  if (port > 65535) return bad("the port " + digits + " is beyond 65535");
  in_addr parsed{};
  if (::inet_pton(AF_INET, address.c_str(), &parsed) != 1) {
    return bad("'" + address + "' is not an IPv4 address (dotted quad)");
  }
  return true;
}

/// What `heft live` carries across a restart besides the session: the reader's counts.
struct LiveCounts {
  std::size_t rows_read = 0;
  std::size_t rows_skipped = 0;
  std::vector<std::string> row_errors;
  template <class Archive>
  void VisitState(Archive& ar) {
    ar.Tag("LiveCounts");
    ar.Value(rows_read);
    ar.Value(rows_skipped);
    ar.BoundedLength(row_errors, 20);
  }
};

class LiveRun {
 public:
  LiveRun(const LiveArgs& args, const CLI::App* cmd) : args_(args), cmd_(cmd) {}
  int Run();

 private:
  void Open(const StreamLayout& layout, const std::string& source);
  /// The reader of standard input or of --udp's datagrams; it reads the header.
  void OpenReader(const LogReaderOptions& ro, std::unique_ptr<LogReader>& reader);
  void Process(const LogSample& s);
  void Report(const char* type, double t);
  void Checkpoint(bool wait);
  /// The reader's counts as of the last sample processed (reader_mark_, reader_errors_), with those
  /// restored from a checkpoint.
  StreamCounts Counts() const;
  /// Main thread: reads and parses rows into `queue`'s batches until the input ends, fails or a
  /// stop comes. Consumer thread: processes them (Consume).
  void Produce(LogReader& reader, RowBatchQueue& queue);
  void Consume(RowBatchQueue& queue);
  /// What the run reads, never to be written: standard input and the checkpoint.
  std::vector<std::string> FinalInputs() const { return {"-", args_.checkpoint, args_.bag}; }
  Json LiveJson() const;
  /// The session's result with what heft live adds: the input_dropped diagnostic.
  EstimationResult Result() const;
  /// Input samples lost before the estimator because a queue in front of it was full: lines of
  /// UDP datagrams dropped whole (the pipe from the receiver full), wrenches pushed out of the
  /// synchroniser's queue.
  std::uint64_t InputSamplesDropped() const;
  /// Whether any input was lost so: the samples above, UDP datagrams the kernel dropped (the
  /// socket's buffer full while the receiver waited for room in the pipe), joint states (--netft).
  bool InputDropped() const;
  /// Says on standard error, once each, that output lines or input samples are being dropped.
  void WarnOfDrops();
  /// Whether anything the run should have written is missing: output lines dropped from the
  /// queue, and with --compensate the contact lines of dropped input. Says so on standard error.
  bool LostOutput() const;
  int Finish();
  int StoppedBeforeAnySample();
  /// --netft: tells on stderr that no record came for a second (none yet, or none any more).
  void ReportNetFtSilence(bool had_records) const;
  /// --netft: tells on stderr that the silence goes on, `seconds` after the last record (or the start).
  void ReportNetFtSilenceGoesOn(bool had_records, double seconds) const;

  const LiveArgs& args_;
  const CLI::App* cmd_;
  LogEstimationOptions options_;
  int CloseOutput(int code);
  std::uint64_t output_dropped_ = 0;  // the writer's count, kept when it is closed
  std::atomic<std::size_t> joints_dropped_{0};  // --netft: joint states the reader thread's full queue dropped
  bool warned_output_drop_ = false, warned_input_drop_ = false;

  std::unique_ptr<LiveEstimator> live_;
  std::unique_ptr<OutputFile> out_file_;  // outlives out_, whose thread writes to it
  std::unique_ptr<AsyncLineWriter> out_;
  std::unique_ptr<CheckpointWriter> checkpoints_;
  std::unique_ptr<UdpLineFeeder> udp_;
  std::unique_ptr<LogInput> bag_input_;  // --bag: the bag joined into a temporary log, read as a stream
  std::unique_ptr<NetFtClient> netft_;
  std::unique_ptr<StreamSynchronizer> sync_;
  std::unique_ptr<RdtStampClock> rdt_clock_;
  const LogReader* reader_ = nullptr;  // set once the rows go through Consume (its counts: reader_mark_)
  ReaderMark reader_mark_;               // the reader's counts right after the last row processed
  std::vector<RowError> reader_errors_;  // its errors() up to then (and beyond: reader_mark_.errors counts)
  std::exception_ptr input_error_;       // what the reader threw (strict mode, a line too long)
  std::exception_ptr consumer_error_;    // what processing threw
  bool output_stop_ = false;             // Process stopped the run: the output was lost
  LiveCounts saved_;                     // counts restored from a checkpoint
  double cpu_mark_ = 0.0;
  std::size_t samples_mark_ = 0;
  double cpu_per_sample_us_ = 0.0;
  LatencyHistogram push_latency_;
  int input_fd_ = STDIN_FILENO;
  std::size_t joint_lines_bad_ = 0;
  std::size_t reports_ = 0;
  std::size_t report_failures_ = 0;
  std::string last_report_error_;
  bool fail_on_fired_ = false;  // --fail-on: the final estimate's diagnostics reach its severity
  char line_[512];
};

StreamCounts LiveRun::Counts() const {
  StreamCounts c;
  c.rows_read = saved_.rows_read;
  c.rows_skipped = saved_.rows_skipped;
  c.row_errors = saved_.row_errors;
  if (reader_) {
    c.rows_read += reader_mark_.rows_read - live_->rows_replayed();
    c.rows_skipped += reader_mark_.rows_skipped;
    const std::size_t errors = std::min(reader_mark_.errors, reader_errors_.size());
    for (std::size_t i = 0; i < errors; ++i) {
      const RowError& e = reader_errors_[i];
      if (c.row_errors.size() < 20) c.row_errors.push_back(e.message);
      if (e.field == "t") ++c.rows_skipped_for_time;
    }
  }
  return c;
}

Json LiveRun::LiveJson() const {
  Json j;
  const StreamCounts c = Counts();
  j["rows_read"] = c.rows_read;
  j["rows_skipped"] = c.rows_skipped;
  j["rows_replayed"] = live_ ? live_->rows_replayed() : 0;
  j["samples_pushed"] = live_ ? live_->session().samples_pushed() : 0;
  // Wall time minus stream time since the first sample: flat for a stream heft keeps up with,
  // growing if it falls behind a real-time source.
  j["lag_s"] = live_ && live_->started()
                   ? (SteadySeconds() - live_->first_wall_s()) - (live_->last_t() - live_->first_t())
                   : 0.0;
  j["input_backlog_bytes"] = PendingInputBytes(input_fd_);
  j["cpu_per_sample_us"] = cpu_per_sample_us_;
  j["rss_kib"] = ResidentKib();
  j["output_lines_dropped"] = out_ ? out_->dropped() : output_dropped_;
  j["samples_dropped"] = InputSamplesDropped();
  j["reports"] = reports_;
  j["report_failures"] = report_failures_;
  if (!last_report_error_.empty()) j["last_report_error"] = last_report_error_;
  if (checkpoints_) {
    j["checkpoints_written"] = checkpoints_->written();
    j["checkpoints_skipped"] = checkpoints_->skipped();
    const std::string err = checkpoints_->last_error();
    if (!err.empty()) j["checkpoint_error"] = err;
  }
  if (udp_) {
    j["udp"] = {{"port", udp_->port()},
                {"datagrams", udp_->datagrams()},
                {"overflowed", udp_->overflowed()},
                {"overflowed_lines", udp_->overflowed_lines()},
                {"socket_dropped", udp_->socket_dropped()}};
  }
  if (netft_) {
    const NetFtStatistics& s = netft_->statistics();
    j["netft_rate_hz"] = rdt_clock_ ? rdt_clock_->rate_hz() : 0.0;
    j["netft"] = {{"datagrams", s.datagrams}, {"received", s.received},         {"dropped", s.dropped},
                  {"out_of_order", s.out_of_order}, {"status_errors", s.status_errors}, {"malformed", s.malformed},
                  {"resyncs", s.resyncs},           {"junk", s.junk}};
    if (rdt_clock_) {
      const RdtStampClockCounters& c = rdt_clock_->counters();
      j["netft_clock"] = {{"stamped", c.stamped},
                          {"anchored_epoch", c.anchored_epoch},
                          {"anchored_ahead", c.anchored_ahead},
                          {"anchored_behind", c.anchored_behind},
                          {"restamped", c.restamped}};
    }
  }
  if (sync_) {
    const SynchronizerCounters& k = sync_->counters();
    j["sync"] = {{"joints_accepted", k.joints_accepted},     {"joints_out_of_order", k.joints_out_of_order},
                 {"joints_duplicate", k.joints_duplicate},   {"joint_lines_malformed", joint_lines_bad_},
                 {"wrenches_emitted", k.wrenches_emitted},   {"wrenches_stale", k.wrenches_stale},
                 {"wrenches_gap", k.wrenches_gap},           {"wrenches_out_of_order", k.wrenches_out_of_order},
                 {"wrenches_overflow", k.wrenches_overflow}, {"joints_dropped", joints_dropped_.load()}};
  }
  return j;
}

void LiveRun::Report(const char* type, double t) {
  const double cpu = ProcessCpuSeconds();
  const std::size_t pushed = live_->session().samples_pushed();
  if (pushed > samples_mark_) cpu_per_sample_us_ = 1e6 * (cpu - cpu_mark_) / static_cast<double>(pushed - samples_mark_);
  cpu_mark_ = cpu;
  samples_mark_ = pushed;
  // Periodic lines carry only the latest changes (a long run with many would grow every line, and
  // the memory behind it); the final line and --final carry them all. They are cut before the result
  // is serialised: building the whole list's JSON for every line made the heap's high-water mark, and
  // so RSS, grow with the number of changes (+4.2 MiB/h in the soak, scripts/soak.sh).
  constexpr std::size_t kChangesPerLine = 8;
  std::size_t changes_omitted = 0;
  Json j;
  try {
    EstimationResult r = Result();
    if (std::string(type) == "final") fail_on_fired_ = FailOnFires(args_.estimation, r.diagnostics);
    if (std::string(type) != "final") changes_omitted = KeepLatestChanges(r, kChangesPerLine);
    j = Json::parse(ResultToJson(r, -1));
    live_->CompensateWith(r);
  } catch (const std::exception& e) {
    ++report_failures_;
    last_report_error_ = e.what();
    if (std::string(type) != "final") return;  // nothing to report yet (e.g. no sample used so far)
    j = Json::object();
    j["error"] = e.what();
  }
  ++reports_;
  Json line;
  line["type"] = type;
  line["t"] = t;
  for (auto it = j.begin(); it != j.end(); ++it) line[it.key()] = it.value();
  if (changes_omitted > 0) line["changes_omitted"] = changes_omitted;
  line["live"] = LiveJson();
  // The wall time of each EstimationSession::Push since the previous line (the soak test's latency).
  line["live"]["push_us_p50"] = push_latency_.QuantileUs(0.5);
  line["live"]["push_us_p99"] = push_latency_.QuantileUs(0.99);
  line["live"]["push_us_max"] = push_latency_.MaxUs();
  push_latency_.Reset();
  const std::string text = line.dump();
  if (std::string(type) == "final") {
    out_->PushWaiting(text);
  } else {
    (void)out_->Push(text);
  }
}

void LiveRun::Checkpoint(bool wait) {
  if (!checkpoints_) return;
  StateWriter w;
  w.Tag(kLiveStateTag);
  LiveCounts counts;
  const StreamCounts c = Counts();
  counts.rows_read = c.rows_read;
  counts.rows_skipped = c.rows_skipped;
  counts.row_errors = c.row_errors;
  w.Value(counts);
  live_->session().SaveState(w);
  if (wait) {
    checkpoints_->WriteNow(w.Take());
  } else {
    (void)checkpoints_->Offer(w.Take());
  }
}

void LiveRun::Open(const StreamLayout& layout, const std::string& source) {
  LiveSchedule schedule;
  schedule.report_every_s = args_.report_every;
  schedule.checkpoints = !args_.checkpoint.empty();
  schedule.checkpoint_every_s = args_.checkpoint_every;
  schedule.compensate = args_.compensate;
  live_ = std::make_unique<LiveEstimator>(options_, layout, source, schedule);
  if (args_.checkpoint.empty()) return;
  EstimationSession& session = live_->session();
  const std::string fingerprint = std::string(kLiveStateTag) + " " + session.Fingerprint();
  if (args_.resume) {
    try {
      const std::vector<std::uint8_t> payload = ReadCheckpointFile(args_.checkpoint, fingerprint);
      StateReader r(payload, args_.checkpoint);
      r.Tag(kLiveStateTag);
      r.Value(saved_);
      session.LoadState(r);
      r.ExpectEnd();
      live_->Resumed();
      std::fprintf(stderr, "heft live: resumed from %s: %zu samples, up to t = %.9g s\n", args_.checkpoint.c_str(),
                   session.samples_pushed(), session.samples_pushed() > 0 ? session.last_time() : 0.0);
    } catch (const CheckpointError& e) {
      if (e.failure() != CheckpointFailure::kMissing) throw;
      std::fprintf(stderr, "heft live: no checkpoint at %s yet: starting afresh\n", args_.checkpoint.c_str());
    }
  }
  checkpoints_ = std::make_unique<CheckpointWriter>(args_.checkpoint, fingerprint);
}

void LiveRun::Process(const LogSample& s) {
  if (out_->failed()) {
    g_stop = 1;  // the output is lost: end the run (final checkpoint, exit 1)
    output_stop_ = true;
  }
  if (!warned_output_drop_ || !warned_input_drop_) WarnOfDrops();
  CompensatedSample contact;
  const LiveStep step = live_->Push(s, contact);
  if (step.replayed) return;
  push_latency_.Add(step.push_seconds);
  if (step.contact) {
    const std::size_t n = FormatContactLine(contact, line_, sizeof line_);
    if (n > 0) (void)out_->Push(std::string_view(line_, n));
  }
  if (step.report_due) Report("estimate", s.t);
  if (step.checkpoint_due) Checkpoint(false);
}

std::uint64_t LiveRun::InputSamplesDropped() const {
  std::uint64_t n = 0;
  if (udp_) n += udp_->overflowed_lines();
  if (sync_) n += sync_->counters().wrenches_overflow;
  return n;
}

bool LiveRun::InputDropped() const {
  return InputSamplesDropped() > 0 || joints_dropped_.load() > 0 || (udp_ && udp_->socket_dropped() > 0);
}

EstimationResult LiveRun::Result() const {
  EstimationResult r = live_->session().Result(Counts());
  if (!InputDropped()) return r;
  const std::size_t joints = joints_dropped_.load();
  std::string what;
  const auto add = [&](const std::string& part) { what += (what.empty() ? "" : "; ") + part; };
  if (udp_ && udp_->socket_dropped() > 0) {
    add(std::to_string(udp_->socket_dropped()) +
        " UDP datagram(s) dropped by the kernel: the socket's receive buffer was full (their lines are not known)");
  }
  if (udp_ && udp_->overflowed() > 0) {
    add(std::to_string(udp_->overflowed_lines()) + " line(s) in " + std::to_string(udp_->overflowed()) +
        " UDP datagram(s) dropped whole: the pipe from the receiver was full");
  }
  if (sync_ && sync_->counters().wrenches_overflow > 0) {
    add(std::to_string(sync_->counters().wrenches_overflow) +
        " wrench(es) pushed out of the synchroniser's queue while they waited for joint states");
  }
  if (joints > 0) add(std::to_string(joints) + " joint state(s) dropped: the joint reader's queue was full");
  Diagnostic d;
  d.code = std::string(kDiagnosticInputDropped);
  d.severity = DiagnosticSeverity::kWarning;
  d.message = "input lost before the estimator, which fell behind the stream (" + what +
              "): the estimate is from the samples that reached it" +
              (args_.compensate ? ", and the contact lines of the lost samples are missing" : "");
  d.remedy = "give heft live more CPU (a core of its own; a lighter --method, a larger --report-every, no "
             "--detect-changes) or feed the stream slower; lag_s and input_backlog_bytes on each line show it "
             "falling behind, live.samples_dropped counts the loss";
  r.diagnostics.push_back(std::move(d));
  return r;
}

void LiveRun::WarnOfDrops() {
  if (!warned_output_drop_ && out_ && out_->dropped() > 0) {
    warned_output_drop_ = true;
    std::fprintf(stderr,
                 "heft live: error: output lines are being dropped: the output cannot keep up and its queue "
                 "(--output-queue %zu KiB) is full; the run goes on and will exit 1\n",
                 args_.output_queue_kib);
  }
  if (!warned_input_drop_ && InputDropped()) {
    warned_input_drop_ = true;
    std::fprintf(stderr, "heft live: %s: input samples are being dropped: the estimator is behind the stream%s\n",
                 args_.compensate ? "error" : "warning",
                 args_.compensate ? " (their contact lines are missing); the run goes on and will exit 1"
                                  : " (counted: live.samples_dropped, diagnostic input_dropped)");
  }
}

bool LiveRun::LostOutput() const {
  bool lost = false;
  if (output_dropped_ > 0) {
    std::fprintf(stderr,
                 "heft live: error: %llu output line(s) dropped: the output could not keep up and its queue "
                 "(--output-queue %zu KiB) was full; the lines written are incomplete\n",
                 static_cast<unsigned long long>(output_dropped_), args_.output_queue_kib);
    lost = true;
  }
  if (args_.compensate && InputDropped()) {
    std::fprintf(stderr,
                 "heft live: error: --compensate: input was lost before the estimator (it fell behind the stream: "
                 "live.samples_dropped %llu, udp.socket_dropped %llu datagrams, sync.joints_dropped %zu): the "
                 "contact lines of the lost samples are missing\n",
                 static_cast<unsigned long long>(InputSamplesDropped()),
                 static_cast<unsigned long long>(udp_ ? udp_->socket_dropped() : 0), joints_dropped_.load());
    lost = true;
  }
  return lost;
}

void LiveRun::ReportNetFtSilence(bool had_records) const {
  const NetFtStatistics& s = netft_->statistics();
  if (had_records) {
    std::fprintf(stderr,
                 "heft live: the Net F/T at %s:%d sent no record for 1 s; asking it to start again every second "
                 "(was the box restarted, or its cable pulled?)\n",
                 args_.netft.c_str(), args_.netft_port);
    return;
  }
  std::fprintf(stderr,
               "heft live: no record from the Net F/T at %s:%d within 1 s of the start request "
               "(%llu datagrams received, %llu failed receives); still waiting, asking again every second. "
               "Check the address, that the box's RDT output is enabled, and that UDP port %d is not blocked "
               "(docs/netft.md)\n",
               args_.netft.c_str(), args_.netft_port, static_cast<unsigned long long>(s.datagrams),
               static_cast<unsigned long long>(s.socket_errors), args_.netft_port);
}

void LiveRun::ReportNetFtSilenceGoesOn(bool had_records, double seconds) const {
  std::fprintf(stderr,
               "heft live: still no record from the Net F/T at %s:%d, %.0f s after %s (%llu datagrams received)\n",
               args_.netft.c_str(), args_.netft_port, seconds, had_records ? "its last one" : "the start request",
               static_cast<unsigned long long>(netft_->statistics().datagrams));
}

int LiveRun::StoppedBeforeAnySample() {
  // Stopping is not an error (exit 0, as after any SIGINT / SIGTERM), but a reader of the lines
  // must learn that nothing was estimated: the final line says so.
  std::fprintf(stderr, "heft live: stopped by a signal before any sample: nothing estimated\n");
  Json line;
  line["type"] = "final";
  line["t"] = nullptr;
  line["error"] = "stopped by a signal before any sample: nothing estimated";
  line["live"] = LiveJson();
  out_->PushWaiting(line.dump());
  return CloseOutput(kExitOk);
}

int LiveRun::CloseOutput(int code) {
  out_->Flush();
  output_dropped_ = out_->dropped();
  out_.reset();  // its thread stopped: the OutputFile is ours again
  try {
    out_file_->Commit();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "heft live: error: %s\n", e.what());
    return kExitFailure;
  }
  return code;
}

int LiveRun::Finish() {
  const bool none = !live_ || live_->session().samples_pushed() == 0;
  if (none && g_stop) return StoppedBeforeAnySample();
  if (none) {
    if (netft_ && netft_->statistics().received == 0) {
      std::fprintf(stderr, "heft live: the input ended before any sample: no record came from the Net F/T at %s:%d\n",
                   args_.netft.c_str(), args_.netft_port);
    } else {
      std::fprintf(stderr, "heft live: the input ended before any sample\n");
    }
    return CloseOutput(kExitFailure);
  }
  Report("final", live_->last_t());
  if (checkpoints_) Checkpoint(true);
  int code = kExitOk;
  if (!args_.final_result.empty()) {
    try {
      WriteResultJson(args_.final_result, Result(), FinalInputs());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "heft live: error: %s\n", e.what());
      code = kExitFailure;
    }
  }
  code = CloseOutput(code);
  if (LostOutput()) code = kExitFailure;
  if (checkpoints_ && !checkpoints_->last_error().empty()) {
    std::fprintf(stderr, "heft live: checkpoint: %s\n", checkpoints_->last_error().c_str());
    return kExitFailure;
  }
  if (code == kExitOk && fail_on_fired_) {
    std::fprintf(stderr, "heft live: the final estimate has a diagnostic at or above --fail-on %s\n",
                 args_.estimation.fail_on.c_str());
    return kExitDiagnostic;
  }
  return code;
}

int LiveRun::Run() {
  InstallStopHandlers();
  options_ = ToLogEstimationOptions(args_.estimation);
  // --detect-changes: restart the estimate at each change from the detector's buffer (a stream
  // cannot be read a second time, as heft estimate reads its file).
  options_.restart_on_change = options_.detect_changes;
  if (!args_.netft.empty() && cmd_->count("--wrench-sign") == 0) {
    options_.wrench_sign = -1.0;  // the Net F/T reports the load on the sensor (docs/netft.md)
  }
  // The lines: a stream written in place, whole lines only; with --resume appended to what the
  // interrupted run left (its partial last line cut), else the file starts empty.
  OutputOptions oo;
  oo.mode = args_.resume ? OutputMode::kAppend : OutputMode::kTruncate;
  oo.inputs = FinalInputs();
  if (!args_.final_result.empty()) RefuseInputAsOutput(args_.final_result, oo.inputs);
  out_file_ = std::make_unique<OutputFile>(args_.output.empty() ? "-" : args_.output, std::move(oo));
  out_ = std::make_unique<AsyncLineWriter>(*out_file_, args_.output_queue_kib * 1024);

  if (!args_.netft.empty()) {
    if (!options_.robot) throw std::invalid_argument("--netft needs --robot: the joint states on standard input give the motion");
    // Joint states: CSV lines t,q1..qN[,dq..][,ddq..] on standard input, stamped on the host's steady
    // clock (CLOCK_MONOTONIC, as the Net F/T client stamps the wrenches).
    std::optional<JointCsvReader> header_read;
    try {
      header_read.emplace("/dev/stdin", options_.robot->dof(), options_.columns, &g_stop);
    } catch (const LogFormatError&) {
      if (g_stop) return StoppedBeforeAnySample();  // the signal ended the input before its header
      throw;
    }
    JointCsvReader& joints = *header_read;
    SynchronizerOptions so;
    so.joint_count = joints.joint_count();
    so.have_dq = joints.has_dq();
    so.have_ddq = joints.has_ddq();
    so.offset_s = args_.joint_offset;
    // Room for the clock fit's first records, released at once, and for a second of joint states.
    so.joint_capacity = 4096;
    so.wrench_capacity = 8192;
    so.output_capacity = 8192;
    sync_ = std::make_unique<StreamSynchronizer>(so);
    StreamLayout layout;
    layout.joint_count = so.joint_count;
    layout.has_joint_velocities = so.have_dq;
    layout.has_joint_accelerations = so.have_ddq;
    Open(layout, "netft:" + args_.netft);
    NetFtOptions no;
    no.address = args_.netft;
    no.port = args_.netft_port;
    no.counts_per_force = args_.counts_per_force;
    no.counts_per_torque = args_.counts_per_torque;
    netft_ = std::make_unique<NetFtClient>(no);
    // The joint lines are read on their own thread (reads block); the loop below takes them.
    struct JointState {
      double t;
      JointVector q, dq, ddq;
    };
    // A fixed ring (allocated here, never per state) under one lock the loop below takes once per
    // wake-up to move every state queued.
    constexpr std::size_t kJointQueue = 4096;
    std::mutex mutex;
    std::vector<JointState> queue(kJointQueue);
    std::size_t queue_head = 0, queue_size = 0;  // under `mutex`
    std::atomic<bool> joints_done{false};
    std::atomic<std::size_t> bad{0};
    std::thread reader([&] {
      JointState js;
      for (;;) {
        try {
          if (!joints.Next(js.t, js.q, js.dq, js.ddq)) break;
        } catch (const LineTooLongError& e) {
          ++bad;  // not a stream of lines: the joint states end here
          std::fprintf(stderr, "heft live: joint states: %s\n", e.what());
          break;
        } catch (const LogFormatError& e) {
          if (g_stop) break;  // a stop ended the input mid-line: not a malformed line
          ++bad;  // malformed line: counted and skipped
          continue;
        }
        {
          std::lock_guard<std::mutex> lock(mutex);
          if (queue_size < kJointQueue) {
            queue[(queue_head + queue_size) % kJointQueue] = js;
            ++queue_size;
          } else {
            ++joints_dropped_;  // the loop fell behind: counted (input_dropped)
          }
        }
        if (g_stop) break;
      }
      joints_done.store(true);
    });
    RdtStampClockOptions clock_options;
    clock_options.rate_hz = args_.netft_rate;
    rdt_clock_ = std::make_unique<RdtStampClock>(clock_options);
    netft_->Start();
    double last_data = SteadySeconds();
    // A silence is told on stderr after a second, again every kNetFtReminderS while it lasts, and its end.
    bool any_record = false, silence_reported = false;
    double silent_since = last_data, next_reminder = 0.0;
    NetFtSample ft;
    LogSample joined;
    std::vector<JointState> taken;
    taken.reserve(4096);
    std::vector<std::pair<double, Vec6>> stamped;
    stamped.reserve(2048);
    // One wake-up per batch, not per datagram: take every record that has arrived (the client reads
    // the socket kNetFtBatch datagrams per system call), every joint state queued, estimate what the
    // synchroniser pairs, then sleep kNetFtBatchWaitS while the next ones gather. The records keep
    // the kernel's arrival stamps, so the wait adds latency (at most about kNetFtBatchWaitS) but no
    // jitter to their times. With nothing arrived the loop waits for the socket instead (up to
    // kNetFtIdleWaitS).
    while (!g_stop) {
      std::size_t records = 0;
      for (;;) {
        if (netft_->Receive(ft, 0.0) != NetFtReceiveStatus::kOk) {
          if (netft_->buffered()) continue;  // a datagram without a record to return ended that call
          break;
        }
        rdt_clock_->Push(ft, stamped);
        for (const auto& [t, w] : stamped) sync_->PushWrench(t, w);
        stamped.clear();
        ++records;
      }
      if (records > 0) {
        last_data = SteadySeconds();
        if (silence_reported) {
          std::fprintf(stderr, "heft live: the Net F/T at %s:%d sends records again\n", args_.netft.c_str(),
                       args_.netft_port);
          silence_reported = false;
        }
        any_record = true;
      } else if (const double now = SteadySeconds(); now - last_data > 1.0) {
        netft_->Start();  // the start request may have been lost
        if (!silence_reported) {
          ReportNetFtSilence(any_record);
          silent_since = last_data;
          next_reminder = now + kNetFtReminderS;
        } else if (now >= next_reminder) {
          ReportNetFtSilenceGoesOn(any_record, now - silent_since);
          next_reminder += kNetFtReminderS;
        }
        last_data = now;
        silence_reported = true;
      }
      bool joints_left = false;
      {
        std::lock_guard<std::mutex> lock(mutex);
        for (; queue_size > 0; --queue_size, queue_head = (queue_head + 1) % kJointQueue) {
          taken.push_back(queue[queue_head]);
        }
      }
      for (const JointState& js : taken) sync_->PushJoint(js.t, js.q, js.dq, js.ddq);
      taken.clear();
      joint_lines_bad_ = bad.load();
      while (sync_->Pop(joined)) Process(joined);
      if (joints_done.load()) {
        std::lock_guard<std::mutex> lock(mutex);
        joints_left = queue_size > 0;
        if (!joints_left) break;
      }
      if (joints_left || g_stop) continue;
      if (records > 0) {
        std::this_thread::sleep_for(std::chrono::duration<double>(kNetFtBatchWaitS));
      } else if (netft_->Receive(ft, kNetFtIdleWaitS) == NetFtReceiveStatus::kOk) {
        rdt_clock_->Push(ft, stamped);  // the first of the next batch
        for (const auto& [t, w] : stamped) sync_->PushWrench(t, w);
        stamped.clear();
        last_data = SteadySeconds();
      }
    }
    netft_->Stop();
    rdt_clock_->Flush(stamped);
    for (const auto& [t, w] : stamped) sync_->PushWrench(t, w);
    stamped.clear();
    sync_->Finish();
    while (sync_->Pop(joined)) Process(joined);
    if (reader.joinable()) {
      if (!joints_done.load()) reader.detach();  // blocked on standard input; the process ends anyway
      else reader.join();
    }
    return Finish();
  }

  LogReaderOptions ro;
  ro.strict = options_.strict;
  ro.stop = &g_stop;
  if (options_.robot) ro.joint_count = options_.robot->dof();
  ro.columns = options_.columns;
  std::unique_ptr<LogReader> reader;
  try {
    OpenReader(ro, reader);
  } catch (const LogFormatError&) {
    if (g_stop) return StoppedBeforeAnySample();  // the signal ended the input before its header
    throw;
  }
  Open(StreamLayout::Of(*reader), bag_input_ ? args_.bag : reader->path());
  reader_ = reader.get();
  RowBatchQueue queue(kBatches, kRowsPerBatch);
  // The consumer runs with the stop signals blocked: they go to this thread, whose reads they end.
  sigset_t stop_signals, previous;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, &previous);
  std::thread consumer([&] { Consume(queue); });
  pthread_sigmask(SIG_SETMASK, &previous, nullptr);
  Produce(*reader, queue);
  consumer.join();
  if (udp_) udp_->Stop();
  if (consumer_error_) std::rethrow_exception(consumer_error_);
  if (input_error_) std::rethrow_exception(input_error_);
  return Finish();
}

void LiveRun::Produce(LogReader& reader, RowBatchQueue& queue) {
  std::size_t errors_sent = 0;
  for (;;) {
    RowBatchQueue::Batch* b = queue.Acquire();
    if (b == nullptr) return;  // the consumer ended (it failed)
    try {
      // A batch takes the rows already in (a burst, a file) and is handed on before a read that may
      // wait (a trickle: row by row, no added latency).
      while (b->count < queue.rows_per_batch() && (b->count == 0 || reader.NextReady())) {
        if (g_stop || !reader.Next(b->rows[b->count])) {
          b->last = true;
          break;
        }
        b->marks[b->count] = ReaderMark{reader.rows_read(), reader.rows_skipped(), reader.errors().size()};
        ++b->count;
      }
    } catch (...) {
      b->last = true;
      b->error = std::current_exception();
    }
    b->end = ReaderMark{reader.rows_read(), reader.rows_skipped(), reader.errors().size()};
    for (; errors_sent < reader.errors().size(); ++errors_sent) b->errors.push_back(reader.errors()[errors_sent]);
    const bool last = b->last;
    queue.Publish();
    if (last) return;
  }
}

void LiveRun::Consume(RowBatchQueue& queue) {
  try {
    while (RowBatchQueue::Batch* b = queue.Take()) {
      // Errors are few (the reader keeps the first max_stored_errors): copying them allocates only then.
      for (RowError& e : b->errors) reader_errors_.push_back(std::move(e));
      // Every row handed over is processed, as each row read was before a stop signal was looked at;
      // a lost output ends the run at once.
      for (std::size_t i = 0; i < b->count && !output_stop_; ++i) {
        reader_mark_ = b->marks[i];
        Process(b->rows[i]);
      }
      const bool last = b->last || output_stop_;
      if (!output_stop_) {
        reader_mark_ = b->end;
        input_error_ = b->error;
      }
      queue.Release();
      if (last) break;
    }
  } catch (...) {
    consumer_error_ = std::current_exception();
  }
  queue.Close();
}

void LiveRun::OpenReader(const LogReaderOptions& ro, std::unique_ptr<LogReader>& reader) {
  if (!args_.udp.empty()) {
    std::string address, error;
    int port = 0;
    if (!ParseUdpEndpoint(args_.udp, address, port, error)) throw std::invalid_argument(error);  // checked before
    udp_ = std::make_unique<UdpLineFeeder>(address, port, args_.header);
    std::fprintf(stderr, "heft live: listening on udp %s:%d\n", address.c_str(), udp_->port());
    input_fd_ = udp_->read_fd();
    reader = std::make_unique<LogReader>(input_fd_, "udp:" + std::to_string(udp_->port()), ro);
  } else if (!args_.bag.empty()) {
    bag_input_ = std::make_unique<LogInput>("heft live", args_.bag, args_.topics,
                                            options_.robot ? options_.robot->joint_names : std::vector<std::string>{},
                                            false);
    if (!bag_input_->is_bag()) throw BagUsageError("--bag " + args_.bag + ": not a ROS bag (MCAP or ROS 1)");
    reader = std::make_unique<LogReader>(bag_input_->path(), ro);
  } else {
    // A pipe on standard input: 1 MiB instead of 64 KiB (best effort; the unprivileged maximum,
    // /proc/sys/fs/pipe-max-size), so that a driver and heft hand over 16 times fewer chunks, each a
    // wake-up of the other (on a loaded machine the wait for it, not the parsing, sets the rate).
    struct stat st {};
    if (::fstat(STDIN_FILENO, &st) == 0 && S_ISFIFO(st.st_mode)) (void)::fcntl(STDIN_FILENO, F_SETPIPE_SZ, 1 << 20);
    reader = std::make_unique<LogReader>("-", ro);
  }
}

}  // namespace

Runner AddLiveCommand(CLI::App& app) {
  auto args = std::make_shared<LiveArgs>();
  CLI::App* cmd = app.add_subcommand(
      "live", "Estimate online from a live stream (CSV lines on stdin or UDP, or an ATI Net F/T); write JSON lines");
  cmd->footer(
      "INPUT: CSV lines with the header and columns of a log file (see 'heft estimate --help'), on standard\n"
      "input (any driver can pipe into it) or, with --udp, in UDP datagrams (one or more whole lines each;\n"
      "the header first, or given with --header). With --netft ADDRESS the wrench comes from an ATI Net F/T\n"
      "box (RDT over UDP port 49152, docs/netft.md) and standard input carries joint states t,q1..qN[,dq..]\n"
      "stamped on the host's monotonic clock; --robot gives the kinematics.\n"
      "OUTPUT: one JSON object per line (stdout or -o): {\"type\":\"estimate\", \"t\", the keys of the result\n"
      "JSON, \"live\": {rows_read, lag_s, input_backlog_bytes, cpu_per_sample_us, rss_kib, ...}} every\n"
      "--report-every seconds of stream time, {\"type\":\"contact\", \"t\", \"wrench\", \"std\"} per sample with\n"
      "--compensate, and {\"type\":\"final\", ...} when the input ends or on SIGINT/SIGTERM. Output never\n"
      "blocks the estimator: lines that do not fit the queue (--output-queue) are dropped, counted, and the run\n"
      "exits 1 (lost output). Input dropped because the estimator fell behind (the UDP socket or pipe, a queue\n"
      "full) are counted (live.samples_dropped) and raise the warning input_dropped; with --compensate their\n"
      "contact lines are missing, so the run exits 1. A write that fails (full\n"
      "disk, file-size limit, closed pipe) ends the run: final checkpoint, exit 1. -o FILE gets whole lines\n"
      "only; with --resume it is appended to (a partial last line left by a killed run is cut first).\n"
      "Malformed lines are skipped and counted (rows_skipped, row_errors), or fatal with --strict.\n"
      "CHECKPOINTS: --checkpoint FILE saves the whole estimator state every --checkpoint-every seconds (on\n"
      "a background thread, atomically, with a checksum) and at the end; --resume continues from it, and\n"
      "lines at or before its last sample's time are skipped, so replaying the stream from its start\n"
      "after a crash gives the estimate an uninterrupted run gives.\n"
      "EXIT: 0 at the input's end or on SIGINT/SIGTERM (stopped before any sample: a final line with \"error\"),\n"
      "1 bad input, an input without a sample, or lost output (a failed write, dropped lines), 2 usage (also a\n"
      "bad --udp, --netft or --netft-port, --netft without --robot), 3 with --fail-on. See docs/live.md.");
  AddEstimationOptions(cmd, args->estimation, "Make any malformed line fatal instead of skipping it");
  cmd->add_option("--bag", args->bag,
                  "Replay a ROS bag (MCAP or ROS 1) instead of reading standard input: --wrench-topic with "
                  "--joint-topic (and --robot) or --imu-topic, joined as 'heft estimate' joins them");
  AddBagOptions(cmd, args->topics);
  cmd->add_option("--udp", args->udp, "Read CSV lines from UDP datagrams on [ADDRESS:]PORT (IPv4, default 0.0.0.0; port 0-65535, 0: any free) instead of stdin");
  cmd->add_option("--header", args->header, "--udp: the CSV header line, if the datagrams do not start with one");
  cmd->add_option("--netft", args->netft, "Take the wrench from the ATI Net F/T at this IPv4 address (needs --robot)");
  cmd->add_option("--netft-port", args->netft_port, "--netft: the device's RDT port")
      ->check(CLI::Range(1, 65535))
      ->capture_default_str();
  cmd->add_option("--counts-per-force", args->counts_per_force, "--netft: counts per N of the calibration")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--counts-per-torque", args->counts_per_torque, "--netft: counts per N m of the calibration")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--netft-rate", args->netft_rate,
                  "--netft: the box's RDT output rate (Hz); 0: fitted to the first 500 records' arrival times")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--joint-offset", args->joint_offset,
                  "--netft: the wrench stamps are late by this against the joint stamps (s; docs/synchronization.md)")
      ->capture_default_str();
  cmd->add_option("--report-every", args->report_every, "Seconds of stream time between estimate lines; 0: final only")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_flag("--compensate", args->compensate,
                "Also write the contact wrench of every sample (the reading minus the current estimate's payload "
                "wrench, in the sensor's sign) with its std");
  cmd->add_option("--checkpoint", args->checkpoint, "Save the estimator state to this file");
  cmd->add_option("--checkpoint-every", args->checkpoint_every, "Seconds of stream time between checkpoints")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_flag("--resume", args->resume, "Start from --checkpoint's state if the file exists");
  cmd->add_option("-o,--output", args->output,
                  "Write the JSON lines here instead of standard output (whole lines as they come; emptied at the "
                  "start, or appended to with --resume)");
  cmd->add_option("--final", args->final_result, "Also write the final estimate as a result JSON (as heft estimate -o)");
  cmd->add_option("--output-queue", args->output_queue_kib,
                  "KiB of output lines held for the writer thread; a line that does not fit is dropped, counted "
                  "(live.output_lines_dropped), and the run exits 1")
      ->check(CLI::Range(std::size_t{64}, std::size_t{1} << 20))
      ->capture_default_str();
  return [args, cmd]() -> int {
    if (args->resume && args->checkpoint.empty()) {
      std::fprintf(stderr, "heft live: error: --resume needs --checkpoint FILE\n");
      return kExitUsage;
    }
    if (!args->netft.empty() && !args->udp.empty()) {
      std::fprintf(stderr, "heft live: error: --netft and --udp are two different inputs; give one\n");
      return kExitUsage;
    }
    if (!args->bag.empty() && (!args->netft.empty() || !args->udp.empty())) {
      std::fprintf(stderr, "heft live: error: --bag and --%s are two different inputs; give one\n",
                   args->udp.empty() ? "netft" : "udp");
      return kExitUsage;
    }
    if (args->bag.empty() &&
        (!args->topics.wrench_topic.empty() || !args->topics.joint_topic.empty() || !args->topics.imu_topic.empty() ||
         !args->topics.ignore_joints.empty())) {
      std::fprintf(stderr, "heft live: error: --wrench-topic, --joint-topic, --imu-topic and --ignore-joints go with --bag FILE\n");
      return kExitUsage;
    }
    if (!args->udp.empty()) {
      std::string address, error;
      int port = 0;
      if (!ParseUdpEndpoint(args->udp, address, port, error)) {
        std::fprintf(stderr, "heft live: error: %s\n", error.c_str());
        return kExitUsage;
      }
    }
    if (!args->netft.empty()) {
      in_addr parsed{};
      if (::inet_pton(AF_INET, args->netft.c_str(), &parsed) != 1) {
        std::fprintf(stderr,
                     "heft live: error: --netft '%s': not an IPv4 address (expected a dotted quad, e.g. 192.168.1.1)\n",
                     args->netft.c_str());
        return kExitUsage;
      }
      if (args->estimation.robot.robot.empty()) {
        std::fprintf(stderr,
                     "heft live: error: --netft needs --robot: the joint states on standard input give the motion\n");
        return kExitUsage;
      }
    }
    try {
      LiveRun run(*args, cmd);
      return run.Run();
    } catch (const BagUsageError& e) {
      std::fprintf(stderr, "heft live: error: %s\n", e.what());
      return kExitUsage;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "heft live: error: %s\n", e.what());
    }
    return kExitFailure;
  };
}

}  // namespace heft::cli
