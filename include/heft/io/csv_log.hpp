#pragma once
/// @file
/// Streaming reader and writer of sensor-frame logs (CSV with a header). The format is documented
/// in docs/log_format.md. Columns are found by name, in any order; unknown columns are ignored.
///
/// Required: `t` (s, strictly increasing), `fx fy fz` (N), `tx ty tz` (N·m) — the wrench the sensor
/// exerts on the payload at the sensor origin in the sensor frame, as the sensor reports it — and
/// the motion, either `ax ay az` with `gx gy gz` (acceleration of the sensor origin without gravity,
/// and the gravity vector, both in S, m/s²) or `sx sy sz` (specific force a − g, m/s²), and
/// `wx wy wz` (rad/s). Optional: `dwx dwy dwz` (rad/s²).
///
/// Rows that cannot be used — a malformed or non-finite number, too few fields, bytes that are not
/// UTF-8, a last line without its newline (possibly cut mid-number), a time that does not increase,
/// a wild timestamp (out of line with both neighbours) — are skipped, counted and described with
/// file, line (1-based, counting the header and every physical line) and column (1-based field
/// index); in strict mode the first one throws. A line longer than max_line_bytes is fatal
/// (LineTooLongError), so a binary file or /dev/zero fails at once, in bounded memory.

#include <array>
#include <csignal>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "heft/core/log_sample.hpp"
#include "heft/core/types.hpp"
#include "heft/io/column_map.hpp"
#include "heft/io/line_reader.hpp"
#include "heft/io/output_file.hpp"

namespace heft {

/// One skipped row: where, and why. `message` is the full text "FILE:LINE:COL: column 'fy': …".
struct RowError {
  std::size_t line = 0;
  std::size_t column = 0;
  std::string field;
  std::string message;
};

/// Number of column slots the reader knows (t, wrench, motion, and q/dq/ddq for kMaxJoints joints).
inline constexpr int kLogSlotCount = 22 + 3 * kMaxJoints;

/// How the log gives the linear motion.
enum class MotionColumns { kAccelerationAndGravity, kSpecificForce };

struct LogReaderOptions {
  bool strict = false;               ///< throw LogFormatError at the first bad row instead of skipping it
  std::size_t max_stored_errors = 1000;  ///< errors beyond this are counted but not stored
  /// Joints a joint-space log must have (the robot's dof); 0: a sensor-frame log, unless the header
  /// has q1 (then a joint-space log with as many joints as consecutive q columns).
  int joint_count = 0;
  /// For live streams: once *stop is non-zero the reader ends as at the end of the file, within 50 ms
  /// however the flag is set (a SIGTERM handler's stops a blocked read, or one not begun; LineReaderOptions).
  const volatile std::sig_atomic_t* stop = nullptr;
  /// Longest line read (LineReaderOptions::max_line_bytes); a longer one throws LineTooLongError.
  std::size_t max_line_bytes = kDefaultMaxLineBytes;
  /// If not empty: the name of the input in messages and path(), instead of the path opened (a
  /// spooled copy of a pipe names the pipe).
  std::string display_name;
  /// How the file's columns feed heft's (heft/io/column_map.hpp); empty: by heft's own names.
  ColumnMap columns;
};

/// The first row, and a row whose time jumps ahead by more than this many times the previous step,
/// is held back until the next row shows whether it is a wild timestamp (the next row's time lies
/// before the held one's but after the previous row's, or it is the first row: the held row is
/// dropped, counted in time_outliers()) or a real gap (it is passed on). Holding delays only such a
/// row; a row in order with its neighbours is never dropped.
inline constexpr double kTimeJumpHoldFactor = 10.0;

/// Reads a log row by row in constant memory. Not thread-safe.
class LogReader {
 public:
  /// Opens `path` and parses the header. @throws LogFormatError if the file cannot be opened, is
  /// empty, or lacks a required column (the message names every missing column).
  /// `path` "-" reads standard input (named "stdin" in messages). Lines are parsed as they arrive,
  /// so a pipe from a live driver works: Next blocks only until the next complete line is in.
  explicit LogReader(const std::string& path, LogReaderOptions options = {});
  /// Reads the open descriptor `fd` (a pipe, a socket pair, a file), which the caller keeps and
  /// closes; `name` stands for it in messages. Parses the header as the path constructor does.
  LogReader(int fd, const std::string& name, LogReaderOptions options = {});
  ~LogReader();
  LogReader(const LogReader&) = delete;
  LogReader& operator=(const LogReader&) = delete;

  /// Reads the next usable row into `sample`. Returns false at the end of the file. Skipped rows are
  /// recorded in errors(). @throws LogFormatError in strict mode, on the first bad row.
  bool Next(LogSample& sample);
  /// True when Next() would return without reading the input (a row held back or buffered, or the
  /// end of the input reached), so that a caller that batches rows can hand its batch on before a
  /// Next() that may wait. A buffered line that turns out to be a bad row or a comment still makes
  /// it true: Next() then reads on (and may wait).
  bool NextReady() const noexcept;

  const std::string& path() const noexcept { return path_; }
  bool has_angular_acceleration() const noexcept { return has_dw_; }
  /// Joints of a joint-space log (q1 … qN), 0 for a sensor-frame log.
  int joint_count() const noexcept { return joint_count_; }
  bool has_joint_velocities() const noexcept { return has_dq_; }
  bool has_joint_accelerations() const noexcept { return has_ddq_; }
  MotionColumns motion_columns() const noexcept { return motion_; }
  /// Names of the header's columns, in file order.
  const std::vector<std::string>& header() const noexcept { return header_; }
  std::size_t rows_read() const noexcept { return rows_read_; }        ///< usable rows returned so far
  std::size_t rows_skipped() const noexcept { return rows_skipped_; }  ///< bad rows skipped so far
  /// Of rows_skipped(): rows dropped as wild timestamps (a time out of line with both neighbours).
  std::size_t time_outliers() const noexcept { return time_outliers_; }
  /// Bytes of the input consumed so far (the header and every line returned or skipped), for progress.
  std::size_t bytes_read() const noexcept;
  const std::vector<RowError>& errors() const noexcept { return errors_; }  ///< the first max_stored_errors

 private:
  struct Impl;
  void ReadHeader();
  void ReadJointHeader(const std::array<int, kLogSlotCount>& field_of_slot, int header_joints, std::size_t header_line);
  bool ParseRow(LogSample& sample, std::size_t& line);
  void Reject(std::size_t line, std::size_t field, const std::string& description);
  std::unique_ptr<Impl> impl_;
  std::string path_;
  LogReaderOptions options_;
  std::vector<std::string> header_;
  MotionColumns motion_ = MotionColumns::kSpecificForce;
  bool has_dw_ = false;
  int joint_count_ = 0;
  bool has_dq_ = false;
  bool has_ddq_ = false;
  std::size_t rows_read_ = 0;
  std::size_t rows_skipped_ = 0;
  std::size_t time_outliers_ = 0;
  std::vector<RowError> errors_;
};

/// Which motion columns a LogWriter writes.
struct LogWriterOptions {
  MotionColumns motion = MotionColumns::kAccelerationAndGravity;
  bool angular_acceleration = true;  ///< write `dwx dwy dwz`
  /// > 0: a joint-space log `t, fx…tz, q1…qN [, dq1…dqN] [, ddq1…ddqN]` written with WriteJoint
  /// (the motion options above are then unused).
  int joint_count = 0;
  bool joint_velocities = true;     ///< write `dq1…dqN`
  bool joint_accelerations = true;  ///< write `ddq1…ddqN`
  /// The files the log is made from: refused as its path (heft/io/output_file.hpp).
  std::vector<std::string> inputs;
};

/// Writes a log in the format LogReader reads, numbers with 17 significant digits (exact round trip),
/// through an OutputFile (heft/io/output_file.hpp): the rows go to a temporary beside `path` that
/// Close() renames over it, so `path` holds the old file or the whole new log, never a part.
class LogWriter {
 public:
  /// @throws std::runtime_error (OutputError) if `path` cannot be created or is one of options.inputs.
  LogWriter(const std::string& path, LogWriterOptions options = {});
  /// Puts the log in place as Close() does, but silently (call Close() to see errors); when an
  /// exception is unwinding, discards it instead and leaves `path` as it was.
  ~LogWriter();
  LogWriter(const LogWriter&) = delete;
  LogWriter& operator=(const LogWriter&) = delete;

  /// One row. `a_WSo_S` and `g_S` are used with kAccelerationAndGravity, their difference with
  /// kSpecificForce.
  void Write(double t, const Vec6& wrench, const Vec3& a_WSo_S, const Vec3& g_S, const Vec3& w_WS_S,
             const Vec3& alpha_WS_S);
  /// One row of a joint-space log (options.joint_count > 0); q, dq, ddq have joint_count entries
  /// (dq, ddq are ignored when their columns are off).
  void WriteJoint(double t, const Vec6& wrench, const JointVector& q, const JointVector& dq, const JointVector& ddq);
  /// Writes the rest, fsyncs and puts the log in place. @throws std::runtime_error (OutputError) on
  /// any write error, naming the path.
  void Close();

 private:
  std::unique_ptr<OutputFile> out_;
  int uncaught_at_start_ = 0;
  std::string path_;
  LogWriterOptions options_;
  std::string line_;
};

}  // namespace heft
