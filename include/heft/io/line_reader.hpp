#pragma once
/// @file
/// The one reader of text lines behind every text input of heft (sensor-frame logs, the wrench and
/// joint files of `heft join`, trajectory files, `heft live`'s standard input and UDP lines, the
/// trace of `heft report`): lines of at most a fixed length, read in constant memory from a file, a
/// pipe or a socket, each told whether its '\n' arrived. The limits are documented in
/// docs/log_format.md ("Limits").

#include <csignal>
#include <cstddef>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>

namespace heft {

/// A file-level or (in strict mode) row-level problem of a text input, with where it is.
class LogFormatError : public std::runtime_error {
 public:
  /// `what` is the complete message, returned verbatim by what(); by convention it starts with
  /// "FILE:LINE:COL: ", "FILE:LINE: " or "FILE: " (as much of the location as is known).
  LogFormatError(std::string file, std::size_t line, std::size_t column, std::string field, const std::string& what);
  const std::string& file() const noexcept { return file_; }
  std::size_t line() const noexcept { return line_; }      ///< 1-based; 0 when not tied to a line
  std::size_t column() const noexcept { return column_; }  ///< 1-based field index; 0 when not tied to one
  const std::string& field() const noexcept { return field_; }  ///< column name; empty when none

 private:
  std::string file_;
  std::size_t line_;
  std::size_t column_;
  std::string field_;
};

/// A line longer than LineReaderOptions::max_line_bytes: the input is not a text file of lines
/// (e.g. /dev/zero, a binary file), so reading stops. Always fatal, also where bad rows are skipped.
class LineTooLongError : public LogFormatError {
 public:
  using LogFormatError::LogFormatError;
};

/// Longest line heft reads (bytes, without the '\n'): 1 MiB. A log row of every column heft knows
/// takes under 2 KiB.
inline constexpr std::size_t kDefaultMaxLineBytes = std::size_t{1} << 20;

struct LineReaderOptions {
  /// A longer line throws LineTooLongError (file and line named) once that many bytes are in
  /// without a '\n'; memory stays below about twice this plus 1 MiB.
  std::size_t max_line_bytes = kDefaultMaxLineBytes;
  /// For live streams: once *stop is non-zero the input ends there (a partial line: terminated == false),
  /// within 50 ms however it is set (an interrupted read returns; waits for input are 50 ms poll slices).
  const volatile std::sig_atomic_t* stop = nullptr;
  /// If not empty: the input's name in messages instead of the path opened.
  std::string display_name;
};

/// One physical line of the input.
struct TextLine {
  std::string_view text;   ///< without its '\n' and a '\r' before it; valid until the next Next()
  std::size_t number = 0;  ///< 1-based, counting every physical line
  /// False for a last line that the input ended before its '\n' came: a row cut off by a crash or a
  /// full disk, whose last number may be cut short and still parse. Readers refuse such a line.
  bool terminated = true;
};

/// Reads lines from a file, standard input or a caller's descriptor. Not thread-safe.
class LineReader {
 public:
  /// Opens `path` ("-": standard input, named "stdin" in messages). @throws LogFormatError if it
  /// cannot be opened.
  explicit LineReader(const std::string& path, LineReaderOptions options = {});
  /// Reads the open descriptor `fd`, which stays the caller's; `name` stands for it in messages.
  LineReader(int fd, std::string name, LineReaderOptions options = {});
  ~LineReader();
  LineReader(const LineReader&) = delete;
  LineReader& operator=(const LineReader&) = delete;

  /// The next line; false at the end of the input. read(2) is used, so on a pipe a line is returned
  /// as soon as its '\n' is in. @throws LineTooLongError (and again on every later call) for a line
  /// beyond the limit; LogFormatError on a read error.
  bool Next(TextLine& line);
  /// True when Next() would return without reading the input: a whole line is buffered, or the
  /// input has ended (or failed). A consumer that batches lines hands its batch on when this is
  /// false, before a Next() that may wait for input.
  bool HasBufferedLine() const noexcept;
  /// Name used in messages: the path, "stdin", or the descriptor's name.
  const std::string& name() const noexcept { return name_; }
  /// Bytes of the input consumed by the lines returned so far.
  std::size_t bytes_consumed() const noexcept;
  /// Number of the last line returned (0 before the first).
  std::size_t line_number() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string name_;
};

/// True if `text` is well-formed UTF-8 (RFC 3629: no overlong forms, no surrogates, at most U+10FFFF).
bool IsValidUtf8(std::string_view text) noexcept;
/// Offset of the first byte of `text` that is not part of well-formed UTF-8, or npos.
std::size_t FirstInvalidUtf8(std::string_view text) noexcept;
/// `text` for a message: well-formed UTF-8 kept, every other byte and every control character
/// written as \xHH, so that a message can always go into JSON; at most `max_bytes` of the input are
/// shown, then "...".
std::string PrintableText(std::string_view text, std::size_t max_bytes = 64);

/// The whole content of a small text file (a robot description, a payload or result JSON):
/// @throws LogFormatError naming the file if it cannot be opened or read, or holds more than
/// `max_bytes` (checked while reading, so /dev/zero or a FIFO fails quickly too).
std::string ReadBoundedFile(const std::string& path, std::size_t max_bytes, const char* what = "file");

/// Largest JSON input heft reads (a payload, a result, a compliant payload): 64 MiB.
inline constexpr std::size_t kMaxJsonFileBytes = std::size_t{64} << 20;

}  // namespace heft
