/// @file
/// Streaming CSV log reader and writer. The reader takes its lines from a LineReader (one reusable,
/// bounded buffer) and parses numbers in place with std::from_chars, so a row costs no heap
/// allocation unless it is bad and its error is stored.

#include "heft/io/csv_log.hpp"

#include "heft/io/line_reader.hpp"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <exception>
#include <limits>
#include <stdexcept>
#include <string_view>
#include <system_error>
#include <utility>

namespace heft {

namespace {

/// Longest field text quoted in an error message.
constexpr std::size_t kMaxQuotedField = 64;

// clang-format off
/// The columns the reader knows, in a fixed order. Values of a row are stored by this index.
enum Slot : int {
  kT = 0,
  kFx, kFy, kFz, kTx, kTy, kTz,
  kWx, kWy, kWz,
  kAx, kAy, kAz,
  kGx, kGy, kGz,
  kSx, kSy, kSz,
  kDwx, kDwy, kDwz,
  kQ1,                          // q1 … q<kMaxJoints>
  kDq1 = kQ1 + kMaxJoints,      // dq1 …
  kDdq1 = kDq1 + kMaxJoints,    // ddq1 …
  kNumSlots = kDdq1 + kMaxJoints
};
// clang-format on
constexpr int kNoSlot = -1;
/// Column-map terms that are scaled or summed are parsed into these extra value slots first.
constexpr int kMaxScratchSlots = 16;

const std::array<std::string, kNumSlots>& SlotNames() {
  static const std::array<std::string, kNumSlots> names = [] {
    std::array<std::string, kNumSlots> n{"t",  "fx", "fy", "fz", "tx", "ty", "tz",  "wx",  "wy",  "wz", "ax",
                                         "ay", "az", "gx", "gy", "gz", "sx", "sy",  "sz",  "dwx", "dwy", "dwz"};
    for (int j = 0; j < kMaxJoints; ++j) {
      // append, not "q" + to_string: g++ 12 at -O3 warns (-Wrestrict) falsely on the operator+ form
      const std::string index = std::to_string(j + 1);
      n[static_cast<std::size_t>(kQ1 + j)].assign("q").append(index);
      n[static_cast<std::size_t>(kDq1 + j)].assign("dq").append(index);
      n[static_cast<std::size_t>(kDdq1 + j)].assign("ddq").append(index);
    }
    return n;
  }();
  return names;
}

int SlotOf(std::string_view name) {
  const auto& names = SlotNames();
  for (int s = 0; s < kNumSlots; ++s) {
    if (names[static_cast<std::size_t>(s)] == name) return s;
  }
  return kNoSlot;
}

inline bool IsBlank(char c) { return c == ' ' || c == '\t'; }

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (IsBlank(s.front()) || s.front() == '\r')) s.remove_prefix(1);
  while (!s.empty() && (IsBlank(s.back()) || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

/// True for a line that is empty, only blanks, or a comment (first non-blank character '#').
inline bool IsBlankOrComment(const char* b, const char* e) {
  while (b != e && (IsBlank(*b) || *b == '\r')) ++b;
  return b == e || *b == '#';
}

/// Shortest text that reads back as `v`.
std::string FormatShortest(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string Quote(std::string_view text) { return "'" + PrintableText(text, kMaxQuotedField) + "'"; }

/// For a decimal number that std::from_chars reported out of range: true if its magnitude is too
/// large (overflow), false if too small (underflow). `text` is what from_chars consumed.
bool IsOverflow(std::string_view text) {
  std::size_t i = 0;
  if (i < text.size() && text[i] == '-') ++i;
  long long lead = 0;  // decimal exponent of the first non-zero digit, before the explicit exponent
  bool found = false;
  long long int_digits = 0;
  for (; i < text.size() && text[i] >= '0' && text[i] <= '9'; ++i) {
    if (found) {
      ++int_digits;
    } else if (text[i] != '0') {
      found = true;
      int_digits = 1;
    }
  }
  if (found) lead = int_digits - 1;
  if (i < text.size() && text[i] == '.') {
    ++i;
    long long pos = 0;
    for (; i < text.size() && text[i] >= '0' && text[i] <= '9'; ++i) {
      ++pos;
      if (!found && text[i] != '0') {
        found = true;
        lead = -pos;
      }
    }
  }
  long long exponent = 0;
  if (i < text.size() && (text[i] == 'e' || text[i] == 'E')) {
    ++i;
    bool negative = false;
    if (i < text.size() && (text[i] == '+' || text[i] == '-')) negative = text[i++] == '-';
    for (; i < text.size() && text[i] >= '0' && text[i] <= '9'; ++i) {
      if (exponent < 1'000'000'000) exponent = exponent * 10 + (text[i] - '0');
    }
    if (negative) exponent = -exponent;
  }
  return found && lead + exponent > 0;
}

std::string MissingColumnsMessage(const std::string& path, std::size_t line, const std::vector<std::string>& missing,
                                  bool required_missing, bool partial_dw) {
  std::string m = path + ":" + std::to_string(line) + ": missing column(s): ";
  for (std::size_t i = 0; i < missing.size(); ++i) {
    if (i > 0) m += ", ";
    m += missing[i];
  }
  m += " (";
  if (required_missing) m += "need t, fx..tz, wx..wz and either ax..az with gx..gz or sx..sz";
  if (required_missing && partial_dw) m += "; ";
  if (partial_dw) m += "the optional dwx..dwz must be given all three or not at all";
  m += ")";
  return m;
}

}  // namespace

// ---------------------------------------------------------------------------------------------------------------------
// LogReader

struct LogReader::Impl {
  std::unique_ptr<LineReader> lines;
  std::size_t line_number = 0;     ///< physical line of the line last read
  std::vector<int> slot_of_field;  ///< per header field: the Slot it feeds, or kNoSlot
  std::size_t t_field = 0;         ///< 0-based field index of `t`
  bool has_previous_time = false;
  double previous_time = 0.0;  ///< time of the last row returned
  bool has_step = false;
  double previous_step = 0.0;  ///< time step before the last row returned
  // A row held back by the time-outlier policy (kTimeJumpHoldFactor), and a row read after it that
  // is to be looked at again by the next call.
  bool has_held = false, has_pending = false;
  LogSample held, pending;
  std::size_t held_line = 0, pending_line = 0;
  std::array<double, kNumSlots + kMaxScratchSlots> values{};
  /// A heft column computed from scaled or summed file fields (a column map): values[slot] = Σ factor·values[scratch].
  struct Combination {
    int slot = 0;
    int first_scratch = 0, scratch_count = 0;
  };
  std::vector<Combination> combinations;
  std::array<double, kMaxScratchSlots> scratch_factor{};
  // A headerless file's first line, read to count its fields, is handed out again as the first row.
  bool has_replay = false;
  std::string replay;
  std::size_t replay_line = 0;
  bool replay_terminated = true;

  /// Next physical line. False at the end.
  bool NextLine(const char*& line_begin, const char*& line_end, bool& terminated) {
    if (has_replay) {
      has_replay = false;
      line_begin = replay.data();
      line_end = replay.data() + replay.size();
      terminated = replay_terminated;
      line_number = replay_line;
      return true;
    }
    TextLine line;
    if (!lines->Next(line)) return false;
    line_begin = line.text.data();
    line_end = line.text.data() + line.text.size();
    terminated = line.terminated;
    line_number = line.number;
    return true;
  }
};

namespace {

LineReaderOptions LineOptions(const LogReaderOptions& o) {
  LineReaderOptions lo;
  lo.max_line_bytes = o.max_line_bytes;
  lo.stop = o.stop;
  lo.display_name = o.display_name;
  return lo;
}

}  // namespace

LogReader::LogReader(const std::string& path, LogReaderOptions options)
    : impl_(std::make_unique<Impl>()),
      path_(!options.display_name.empty() ? options.display_name : path == "-" ? "stdin" : path),
      options_(options) {
  impl_->lines = std::make_unique<LineReader>(path, LineOptions(options_));
  ReadHeader();
}

LogReader::LogReader(int fd, const std::string& name, LogReaderOptions options)
    : impl_(std::make_unique<Impl>()), path_(name), options_(options) {
  impl_->lines = std::make_unique<LineReader>(fd, name, LineOptions(options_));
  ReadHeader();
}

void LogReader::ReadHeader() {
  Impl& im = *impl_;

  // Header: the first line that is neither blank nor a comment.
  const char* b = nullptr;
  const char* e = nullptr;
  bool terminated = true;
  bool found = false;
  while (im.NextLine(b, e, terminated)) {
    if (im.line_number == 1 && e - b >= 3 && std::memcmp(b, "\xEF\xBB\xBF", 3) == 0) b += 3;  // UTF-8 BOM
    if (!IsBlankOrComment(b, e)) {
      found = true;
      break;
    }
  }
  if (!found) throw LogFormatError(path_, 0, 0, "", path_ + ": empty file: no header line");
  const std::size_t header_line = im.line_number;
  if (const std::size_t bad = FirstInvalidUtf8(std::string_view(b, static_cast<std::size_t>(e - b)));
      bad != std::string_view::npos) {
    throw LogFormatError(path_, header_line, 0, "",
                         path_ + ":" + std::to_string(header_line) + ": the header is not UTF-8 text (byte " +
                             std::to_string(bad + 1) + ": '" +
                             PrintableText(std::string_view(b + bad, static_cast<std::size_t>(e - b) - bad), 16) +
                             "'); a log is a UTF-8 (or ASCII) CSV file");
  }

  const std::string_view header_text(b, static_cast<std::size_t>(e - b));
  const ColumnMap& map = options_.columns;
  if (map.headerless()) {
    // No header: the fields are named by position, and this line is the first row.
    const std::size_t fields = 1 + static_cast<std::size_t>(std::count(header_text.begin(), header_text.end(), ','));
    for (std::size_t i = 1; i <= fields; ++i) header_.push_back("#" + std::to_string(i));
    im.replay.assign(header_text);
    im.replay_line = header_line;
    im.replay_terminated = terminated;
    im.has_replay = true;
  } else {
    header_ = SplitHeaderLine(header_text);
  }

  // Map known names to fields; a known name given twice is ambiguous.
  static_assert(kNumSlots == kLogSlotCount, "csv_log.hpp's slot count is out of date");
  std::array<int, kNumSlots> field_of_slot;
  field_of_slot.fill(-1);
  im.slot_of_field.assign(header_.size(), kNoSlot);
  std::array<bool, kNumSlots> mapped{};
  if (!map.empty()) {
    std::vector<ResolvedColumn> resolved;
    try {
      resolved = ResolveColumnMap(map, header_, path_, header_line);
    } catch (const ColumnMapError& error) {
      throw LogFormatError(path_, header_line, 0, "", error.what());
    }
    int scratch = 0;
    for (const ResolvedColumn& r : resolved) {
      const int slot = SlotOf(r.heft);
      field_of_slot[slot] = static_cast<int>(r.terms.front().field);
      mapped[static_cast<std::size_t>(slot)] = true;
      if (r.terms.size() == 1 && r.terms.front().factor == 1.0) {
        im.slot_of_field[r.terms.front().field] = slot;
        continue;
      }
      if (scratch + static_cast<int>(r.terms.size()) > kMaxScratchSlots) {
        throw LogFormatError(path_, header_line, 0, r.heft,
                             path_ + ":" + std::to_string(header_line) + ": --columns: more than " +
                                 std::to_string(kMaxScratchSlots) + " scaled or summed terms");
      }
      im.combinations.push_back({slot, scratch, static_cast<int>(r.terms.size())});
      for (const ResolvedTerm& term : r.terms) {
        im.slot_of_field[term.field] = kNumSlots + scratch;
        im.scratch_factor[static_cast<std::size_t>(scratch)] = term.factor;
        ++scratch;
      }
    }
  }
  for (std::size_t i = 0; i < header_.size(); ++i) {
    if (im.slot_of_field[i] != kNoSlot) continue;  // fed by the column map
    const int slot = SlotOf(header_[i]);
    if (slot == kNoSlot) continue;
    if (mapped[static_cast<std::size_t>(slot)]) continue;  // the map gives it from elsewhere: this column is ignored
    if (field_of_slot[slot] >= 0) {
      throw LogFormatError(path_, header_line, i + 1, header_[i],
                           path_ + ":" + std::to_string(header_line) + ":" + std::to_string(i + 1) +
                               ": duplicate column '" + header_[i] + "' (also column " +
                               std::to_string(field_of_slot[slot] + 1) + ")");
    }
    field_of_slot[slot] = static_cast<int>(i);
    im.slot_of_field[i] = slot;
  }

  const auto count_missing = [&](int first, int last) {
    int n = 0;
    for (int s = first; s <= last; ++s) n += field_of_slot[s] < 0 ? 1 : 0;
    return n;
  };
  // A joint-space log: q1 … qN (N from the header, or as the robot requires), the motion comes from
  // the robot's kinematics and the sensor-frame motion columns are not needed.
  int header_joints = 0;
  while (header_joints < kMaxJoints && field_of_slot[kQ1 + header_joints] >= 0) ++header_joints;
  if (options_.joint_count > 0 || header_joints > 0) {
    ReadJointHeader(field_of_slot, header_joints, header_line);
    return;
  }
  const int missing_ag = count_missing(kAx, kGz);
  const int missing_s = count_missing(kSx, kSz);
  // Which motion set to use or, when neither is complete, to report: a/g unless s is closer to complete.
  bool use_ag = true;
  if (missing_ag != 0) {
    if (missing_s == 0 || missing_ag == 6) {
      use_ag = missing_s == 3;
    } else if (missing_s != 3) {
      use_ag = missing_ag <= missing_s;
    }
  }
  motion_ = use_ag ? MotionColumns::kAccelerationAndGravity : MotionColumns::kSpecificForce;

  std::vector<std::string> missing;
  const auto add_missing = [&](int first, int last) {
    for (int s = first; s <= last; ++s) {
      if (field_of_slot[s] < 0) missing.emplace_back(SlotNames()[static_cast<std::size_t>(s)]);
    }
  };
  add_missing(kT, kTz);
  if (use_ag) {
    add_missing(kAx, kGz);
  } else {
    add_missing(kSx, kSz);
  }
  add_missing(kWx, kWz);
  const bool required_missing = !missing.empty();
  const int missing_dw = count_missing(kDwx, kDwz);
  const bool partial_dw = missing_dw > 0 && missing_dw < 3;
  if (partial_dw) add_missing(kDwx, kDwz);
  if (!missing.empty()) {
    throw LogFormatError(path_, header_line, 0, missing.front(),
                         MissingColumnsMessage(path_, header_line, missing, required_missing, partial_dw) + "; " +
                             DescribeColumnsFound(header_, missing));
  }
  has_dw_ = missing_dw == 0;

  // Columns of the motion set not used are not parsed.
  const int unused_first = use_ag ? kSx : kAx;
  const int unused_last = use_ag ? kSz : kGz;
  for (int s = unused_first; s <= unused_last; ++s) {
    if (field_of_slot[s] >= 0) im.slot_of_field[field_of_slot[s]] = kNoSlot;
  }
  im.t_field = static_cast<std::size_t>(field_of_slot[kT]);
}

void LogReader::ReadJointHeader(const std::array<int, kLogSlotCount>& field_of_slot, int header_joints,
                                std::size_t header_line) {
  Impl& im = *impl_;
  const auto& names = SlotNames();
  const int n = options_.joint_count > 0 ? options_.joint_count : header_joints;
  if (n > kMaxJoints) {
    throw LogFormatError(path_, header_line, 0, "", path_ + ":" + std::to_string(header_line) + ": " +
                                                        std::to_string(n) + " joints, more than heft's maximum of " +
                                                        std::to_string(kMaxJoints));
  }
  if (options_.joint_count > 0 && header_joints != n) {
    const bool extra = header_joints > n;
    throw LogFormatError(path_, header_line, 0, extra ? names[static_cast<std::size_t>(kQ1 + n)] : "q1",
                         path_ + ":" + std::to_string(header_line) + ": the log has joint columns " +
                             (header_joints > 0 ? "q1..q" + std::to_string(header_joints) : std::string("none")) +
                             " but the robot has " + std::to_string(n) + " joints (q1..q" + std::to_string(n) + ")");
  }
  std::vector<std::string> missing;
  const auto count_missing = [&](int first, int count) {
    int m = 0;
    for (int s = first; s < first + count; ++s) m += field_of_slot[static_cast<std::size_t>(s)] < 0 ? 1 : 0;
    return m;
  };
  const auto add_missing = [&](int first, int count) {
    for (int s = first; s < first + count; ++s) {
      if (field_of_slot[static_cast<std::size_t>(s)] < 0) missing.push_back(names[static_cast<std::size_t>(s)]);
    }
  };
  add_missing(kT, kTz + 1);
  add_missing(kQ1, n);
  const int missing_dq = count_missing(kDq1, n), missing_ddq = count_missing(kDdq1, n);
  if (missing_dq > 0 && missing_dq < n) add_missing(kDq1, n);
  if (missing_ddq > 0 && missing_ddq < n) add_missing(kDdq1, n);
  if (!missing.empty()) {
    std::string m = path_ + ":" + std::to_string(header_line) + ": missing column(s): ";
    for (std::size_t i = 0; i < missing.size(); ++i) m += (i ? ", " : "") + missing[i];
    m += " (a joint-space log needs t, fx..tz and q1..q" + std::to_string(n) +
         "; dq1..dqN and ddq1..ddqN are optional, all or none); " + DescribeColumnsFound(header_, missing);
    throw LogFormatError(path_, header_line, 0, missing.front(), m);
  }
  joint_count_ = n;
  has_dq_ = missing_dq == 0;
  has_ddq_ = missing_ddq == 0;
  has_dw_ = false;
  // Only the columns used are parsed: the sensor-frame motion and joints beyond N are ignored.
  for (std::size_t i = 0; i < im.slot_of_field.size(); ++i) {
    const int slot = im.slot_of_field[i];
    if (slot == kNoSlot || slot >= kNumSlots) continue;  // scratch slots feed a mapped column
    const bool wrench_or_t = slot <= kTz;
    const bool q = slot >= kQ1 && slot < kQ1 + n;
    const bool dq = has_dq_ && slot >= kDq1 && slot < kDq1 + n;
    const bool ddq = has_ddq_ && slot >= kDdq1 && slot < kDdq1 + n;
    if (!(wrench_or_t || q || dq || ddq)) im.slot_of_field[i] = kNoSlot;
  }
  im.t_field = static_cast<std::size_t>(field_of_slot[kT]);
}

LogReader::~LogReader() = default;

std::size_t LogReader::bytes_read() const noexcept { return impl_->lines->bytes_consumed(); }

bool LogReader::NextReady() const noexcept {
  const Impl& im = *impl_;
  return im.has_pending || im.has_replay || im.lines->HasBufferedLine();
}

void LogReader::Reject(std::size_t line, std::size_t error_field, const std::string& description) {
  const std::size_t num_fields = header_.size();
  ++rows_skipped_;
  std::string field = error_field >= 1 && error_field <= num_fields ? header_[error_field - 1] : std::string();
  std::string message = path_ + ":" + std::to_string(line) + ":";
  if (error_field != 0) message += std::to_string(error_field) + ":";
  message += " ";
  if (!field.empty()) message += "column '" + field + "': ";
  message += description;
  if (errors_.size() < options_.max_stored_errors) errors_.push_back(RowError{line, error_field, field, message});
  if (options_.strict) throw LogFormatError(path_, line, error_field, std::move(field), message);
}

bool LogReader::ParseRow(LogSample& sample, std::size_t& line) {
  Impl& im = *impl_;
  const std::size_t num_fields = im.slot_of_field.size();
  const int* slots = im.slot_of_field.data();
  double* values = im.values.data();

  const char* b = nullptr;
  const char* e = nullptr;
  bool terminated = true;
  while (im.NextLine(b, e, terminated)) {
    if (b == e || !((*b >= '0' && *b <= '9') || *b == '-' || *b == '.')) {
      if (IsBlankOrComment(b, e)) continue;
    }
    if (!terminated) {
      Reject(im.line_number, 0,
             "the last line does not end in a newline: a row cut off (a crash, a full disk, an interrupted copy) "
             "can end in a cut-short number that still parses, so it is not used; if the row is complete, end the "
             "file with a newline");
      continue;
    }
    if (const std::size_t bad = FirstInvalidUtf8(std::string_view(b, static_cast<std::size_t>(e - b)));
        bad != std::string_view::npos) {
      const char* field_begin = b + bad;
      while (field_begin != b && field_begin[-1] != ',') --field_begin;
      const void* comma = std::memchr(b + bad, ',', static_cast<std::size_t>(e - (b + bad)));
      const char* field_end = comma != nullptr ? static_cast<const char*>(comma) : e;
      std::size_t field = 1;
      for (const char* p = b; p != field_begin; ++p) field += *p == ',' ? 1 : 0;
      Reject(im.line_number, field,
             "bytes that are not UTF-8 text " +
                 Quote(std::string_view(field_begin, static_cast<std::size_t>(field_end - field_begin))) +
                 " (a binary or corrupted row)");
      continue;
    }

    // Parse the fields left to right; the first problem rejects the row.
    std::size_t error_field = 0;  // 1-based field of the problem; 0 when none
    std::string description;
    const char* p = b;
    for (std::size_t i = 0; i < num_fields; ++i) {
      const char* field_begin = p;
      const int slot = slots[i];
      if (slot == kNoSlot) {
        const void* comma = std::memchr(p, ',', static_cast<std::size_t>(e - p));
        p = comma != nullptr ? static_cast<const char*>(comma) : e;
      } else {
        while (p != e && IsBlank(*p)) ++p;
        if (p != e && *p == '+' && p + 1 != e && p[1] != '-' && p[1] != '+') ++p;
        double v = 0.0;
        auto [ptr, ec] = std::from_chars(p, e, v);
        const char* number_end = ptr;
        while (ptr != e && IsBlank(*ptr)) ++ptr;
        const bool complete = ptr == e || *ptr == ',';
        if (ec == std::errc::result_out_of_range && complete) {
          if (IsOverflow(std::string_view(p, static_cast<std::size_t>(number_end - p)))) {
            v = std::numeric_limits<double>::infinity();
          } else {
            v = *p == '-' ? -0.0 : 0.0;
          }
          ec = std::errc();
        }
        if (ec != std::errc() || !complete || !std::isfinite(v)) {
          const void* comma = std::memchr(field_begin, ',', static_cast<std::size_t>(e - field_begin));
          const char* field_end = comma != nullptr ? static_cast<const char*>(comma) : e;
          const std::string_view text =
              Trim(std::string_view(field_begin, static_cast<std::size_t>(field_end - field_begin)));
          error_field = i + 1;
          description = (ec == std::errc() && complete ? "non-finite value " : "malformed number ") + Quote(text);
          break;
        }
        values[slot] = v;
        p = ptr;
      }
      // `p` is at the ',' after field i or at the end of the line.
      if (i + 1 < num_fields) {
        if (p == e) {
          error_field = i + 2;
          description = "row has " + std::to_string(i + 1) + " fields, header has " + std::to_string(num_fields);
          break;
        }
        ++p;
      } else if (p != e) {
        std::size_t fields = num_fields;
        for (; p != e; ++p) fields += *p == ',' ? 1 : 0;
        error_field = num_fields + 1;
        description = "row has " + std::to_string(fields) + " fields, header has " + std::to_string(num_fields);
      }
    }
    if (error_field != 0) {
      Reject(im.line_number, error_field, description);
      continue;
    }

    for (const Impl::Combination& c : im.combinations) {
      double sum = 0.0;
      for (int k = c.first_scratch; k < c.first_scratch + c.scratch_count; ++k) {
        sum += im.scratch_factor[static_cast<std::size_t>(k)] * values[kNumSlots + k];
      }
      values[c.slot] = sum;
    }
    line = im.line_number;
    sample.t = values[kT];
    sample.wrench << values[kFx], values[kFy], values[kFz], values[kTx], values[kTy], values[kTz];
    if (motion_ == MotionColumns::kAccelerationAndGravity) {
      sample.specific_force_S << values[kAx] - values[kGx], values[kAy] - values[kGy], values[kAz] - values[kGz];
    } else {
      sample.specific_force_S << values[kSx], values[kSy], values[kSz];
    }
    if (joint_count_ > 0) {
      sample.q = Eigen::Map<const JointVector>(values + kQ1, joint_count_);
      if (has_dq_) sample.dq = Eigen::Map<const JointVector>(values + kDq1, joint_count_);
      else sample.dq.setZero(joint_count_);
      if (has_ddq_) sample.ddq = Eigen::Map<const JointVector>(values + kDdq1, joint_count_);
      else sample.ddq.setZero(joint_count_);
      sample.specific_force_S.setZero();
      sample.w_WS_S.setZero();
      sample.alpha_WS_S.setZero();
      return true;
    }
    sample.w_WS_S << values[kWx], values[kWy], values[kWz];
    if (has_dw_) {
      sample.alpha_WS_S << values[kDwx], values[kDwy], values[kDwz];
    } else {
      sample.alpha_WS_S.setZero();
    }
    return true;
  }
  return false;
}

// The time policy: a row must come after the row returned before it. A row that jumps ahead (the
// first row, or a step beyond kTimeJumpHoldFactor times the previous one) is held until the next
// row: if that one lies before the held row but after the previous one, the held row is the outlier
// (one wild timestamp, e.g. t = 1e300 in a log at 1 kHz) and is dropped; refusing every row after it
// as "backwards" instead would lose the rest of the log. A held row at the end of the input is passed on.
bool LogReader::Next(LogSample& sample) {
  Impl& im = *impl_;
  const std::size_t t_column = im.t_field + 1;
  for (;;) {
    std::size_t line = 0;
    if (im.has_pending) {
      im.has_pending = false;
      sample = im.pending;
      line = im.pending_line;
    } else if (!ParseRow(sample, line)) {
      if (!im.has_held) return false;
      im.has_held = false;
      sample = im.held;
      im.has_step = im.has_previous_time;
      if (im.has_previous_time) im.previous_step = sample.t - im.previous_time;
      im.has_previous_time = true;
      im.previous_time = sample.t;
      ++rows_read_;
      return true;
    }
    const double t = sample.t;
    if (im.has_held) {
      if (t > im.held.t) {  // the held row is in line with the next one: pass it on, look at this one next
        im.pending = sample;
        im.pending_line = line;
        im.has_pending = true;
        sample = im.held;
        im.has_held = false;
        im.has_step = im.has_previous_time;
        if (im.has_previous_time) im.previous_step = sample.t - im.previous_time;
        im.has_previous_time = true;
        im.previous_time = sample.t;
        ++rows_read_;
        return true;
      }
      if (t != im.held.t && (!im.has_previous_time || t > im.previous_time)) {
        im.has_held = false;
        ++time_outliers_;
        Reject(im.held_line, t_column,
               "time " + FormatShortest(im.held.t) + " is out of line with its neighbours (" +
                   (im.has_previous_time ? "previous " + FormatShortest(im.previous_time) + ", " : std::string()) +
                   "next " + FormatShortest(t) + " on line " + std::to_string(line) +
                   "): a wild timestamp, the row is dropped");
        // This row is then checked against the previous one, below.
      } else {  // a duplicate of the held row, or before both: this row is the one out of order
        Reject(line, t_column,
               "time " + FormatShortest(t) + " is not after the previous time " +
                   FormatShortest(t == im.held.t ? im.held.t : im.previous_time) +
                   " (duplicated or backwards timestamp)");
        continue;
      }
    }
    if (im.has_previous_time && !(t > im.previous_time)) {
      Reject(line, t_column,
             "time " + FormatShortest(t) + " is not after the previous time " + FormatShortest(im.previous_time) +
                 " (duplicated or backwards timestamp)");
      continue;
    }
    // Not in strict mode: there the first bad row throws, and reading ahead would throw it before
    // the rows ahead of it are returned.
    const bool hold =
        !options_.strict &&
        (!im.has_previous_time || (im.has_step && t - im.previous_time > kTimeJumpHoldFactor * im.previous_step));
    if (hold) {
      im.held = sample;
      im.held_line = line;
      im.has_held = true;
      continue;
    }
    im.has_step = im.has_previous_time;
    if (im.has_previous_time) im.previous_step = t - im.previous_time;
    im.has_previous_time = true;
    im.previous_time = t;
    ++rows_read_;
    return true;
  }
}

// ---------------------------------------------------------------------------------------------------------------------
// LogWriter

namespace {

/// Room for one row: at most 22 numbers of at most 24 characters each, their commas and the newline.
constexpr std::size_t kMaxRowChars = (22 + 3 * kMaxJoints) * 25 + 2;

inline char* AppendNumber(char* p, char* end, double v) {
  return std::to_chars(p, end, v, std::chars_format::general, 17).ptr;
}

}  // namespace

LogWriter::LogWriter(const std::string& path, LogWriterOptions options)
    : uncaught_at_start_(std::uncaught_exceptions()), path_(path), options_(std::move(options)) {
  if (options_.joint_count > kMaxJoints) {
    throw std::invalid_argument(path + ": at most " + std::to_string(kMaxJoints) + " joints in a log");
  }
  OutputOptions oo;
  oo.inputs = options_.inputs;
  out_ = std::make_unique<OutputFile>(path, std::move(oo));
  std::string header = "t,fx,fy,fz,tx,ty,tz";
  if (options_.joint_count > 0) {
    const auto columns = [&](const char* prefix) {
      for (int j = 1; j <= options_.joint_count; ++j) header += "," + std::string(prefix) + std::to_string(j);
    };
    columns("q");
    if (options_.joint_velocities) columns("dq");
    if (options_.joint_accelerations) columns("ddq");
  } else {
    header += options_.motion == MotionColumns::kAccelerationAndGravity ? ",ax,ay,az,gx,gy,gz" : ",sx,sy,sz";
    header += ",wx,wy,wz";
    if (options_.angular_acceleration) header += ",dwx,dwy,dwz";
  }
  header += '\n';
  out_->Write(header);
  line_.resize(kMaxRowChars);
}

LogWriter::~LogWriter() {
  if (out_ != nullptr && std::uncaught_exceptions() == uncaught_at_start_) {
    try {
      out_->Commit();
    } catch (...) {
    }
  }
}

void LogWriter::Write(double t, const Vec6& wrench, const Vec3& a_WSo_S, const Vec3& g_S, const Vec3& w_WS_S,
                      const Vec3& alpha_WS_S) {
  if (out_ == nullptr) throw std::runtime_error(path_ + ": write after Close()");
  if (options_.joint_count > 0) throw std::invalid_argument(path_ + ": a joint-space log takes WriteJoint rows");
  char* const begin = line_.data();
  char* const end = begin + line_.size();
  char* p = AppendNumber(begin, end, t);
  const auto append3 = [&](const Vec3& v) {
    for (int k = 0; k < 3; ++k) {
      *p++ = ',';
      p = AppendNumber(p, end, v[k]);
    }
  };
  for (int k = 0; k < 6; ++k) {
    *p++ = ',';
    p = AppendNumber(p, end, wrench[k]);
  }
  if (options_.motion == MotionColumns::kAccelerationAndGravity) {
    append3(a_WSo_S);
    append3(g_S);
  } else {
    append3(a_WSo_S - g_S);
  }
  append3(w_WS_S);
  if (options_.angular_acceleration) append3(alpha_WS_S);
  *p++ = '\n';
  out_->Write(std::string_view(begin, static_cast<std::size_t>(p - begin)));
}

void LogWriter::WriteJoint(double t, const Vec6& wrench, const JointVector& q, const JointVector& dq,
                           const JointVector& ddq) {
  if (out_ == nullptr) throw std::runtime_error(path_ + ": write after Close()");
  const int n = options_.joint_count;
  if (n <= 0 || q.size() != n || (options_.joint_velocities && dq.size() != n) ||
      (options_.joint_accelerations && ddq.size() != n)) {
    throw std::invalid_argument(path_ + ": WriteJoint needs a joint-space log and " + std::to_string(n) +
                                " joint values");
  }
  char* const begin = line_.data();
  char* const end = begin + line_.size();
  char* p = AppendNumber(begin, end, t);
  const auto append = [&](const auto& v, int count) {
    for (int k = 0; k < count; ++k) {
      *p++ = ',';
      p = AppendNumber(p, end, v[k]);
    }
  };
  append(wrench, 6);
  append(q, n);
  if (options_.joint_velocities) append(dq, n);
  if (options_.joint_accelerations) append(ddq, n);
  *p++ = '\n';
  out_->Write(std::string_view(begin, static_cast<std::size_t>(p - begin)));
}

void LogWriter::Close() {
  if (out_ == nullptr) return;
  const std::unique_ptr<OutputFile> out = std::move(out_);
  out->Commit();
}

}  // namespace heft
