#include "heft/io/csv_columns.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <string_view>

namespace heft {

namespace {

std::string_view CsvFieldTrim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

bool CsvBlank(std::string_view s) { return CsvFieldTrim(s).empty(); }

/// prefix + index ("q3"); built by append (g++ 12 warns falsely, -Wrestrict, on "q" + to_string).
std::string CsvColumnName(const char* prefix, int index) {
  std::string name(prefix);
  name.append(std::to_string(index));
  return name;
}

[[noreturn]] void CsvFail(const std::string& path, std::size_t line, std::size_t column, const std::string& field,
                          const std::string& message) {
  std::string where = path;
  if (line > 0) where += ":" + std::to_string(line);
  if (column > 0) where += ":" + std::to_string(column);
  throw LogFormatError(path, line, column, field, where + ": " + message);
}

/// The next line that is not blank, checked: UTF-8 and terminated by its newline. False at the end.
bool CsvNextTextLine(LineReader& in, const std::string& path, std::size_t& line_no, std::string_view& text) {
  TextLine line;
  while (in.Next(line)) {
    line_no = line.number;
    if (CsvBlank(line.text)) continue;
    if (const std::size_t bad = FirstInvalidUtf8(line.text); bad != std::string_view::npos) {
      CsvFail(path, line_no, 0, "",
              "bytes that are not UTF-8 text ('" + PrintableText(line.text.substr(bad), 16) + "' at byte " +
                  std::to_string(bad + 1) + "): a CSV file is UTF-8 (or ASCII) text");
    }
    if (!line.terminated) {
      CsvFail(path, line_no, 0, "",
              "the last line does not end in a newline: a row cut off (a crash, a full disk, an interrupted copy) can "
              "end in a cut-short number that still parses; if the row is complete, end the file with a newline");
    }
    text = line.text;
    return true;
  }
  return false;
}

}  // namespace

CsvColumnReader::CsvColumnReader(const std::string& path, const ColumnMap& columns,
                                 const volatile std::sig_atomic_t* stop)
    : path_(path) {
  LineReaderOptions options;
  options.stop = stop;
  in_ = std::make_unique<LineReader>(path, options);
  std::string_view text;
  if (!CsvNextTextLine(*in_, path_, line_, text)) CsvFail(path_, 0, 0, "", "empty file (no header)");
  if (columns.headerless()) {
    const std::size_t fields = 1 + static_cast<std::size_t>(std::count(text.begin(), text.end(), ','));
    for (std::size_t i = 1; i <= fields; ++i) header_.push_back("#" + std::to_string(i));
    replay_.assign(text);
    replay_line_ = line_;
    has_replay_ = true;
  } else {
    header_ = SplitHeaderLine(text);
  }
  if (!columns.empty()) {
    try {
      mapped_ = ResolveColumnMap(columns, header_, path_, line_);
    } catch (const ColumnMapError& error) {
      throw LogFormatError(path_, line_, 0, "", error.what());
    }
  }
}

int CsvColumnReader::Find(const std::string& name) const noexcept {
  for (const ResolvedColumn& m : mapped_) {
    if (m.heft == name) return static_cast<int>(m.terms.front().field);
  }
  for (std::size_t i = 0; i < header_.size(); ++i) {
    if (header_[i] != name) continue;
    bool taken = false;  // a field the map feeds elsewhere, or a name the map gives from elsewhere
    for (const ResolvedColumn& m : mapped_) {
      for (const ResolvedTerm& t : m.terms) taken = taken || t.field == i;
    }
    if (!taken) return static_cast<int>(i);
  }
  return -1;
}

void CsvColumnReader::Select(const std::vector<std::string>& names) {
  std::vector<std::string> missing;
  source_.clear();
  for (const std::string& name : names) {
    const ResolvedColumn* m = nullptr;
    for (const ResolvedColumn& r : mapped_) {
      if (r.heft == name) m = &r;
    }
    if (m != nullptr) {
      source_.push_back(m->terms);
      continue;
    }
    const int f = Find(name);
    if (f < 0) missing.push_back(name);
    source_.push_back({ResolvedTerm{static_cast<std::size_t>(std::max(f, 0)), 1.0}});
  }
  if (!missing.empty()) {
    std::string list;
    for (const std::string& m : missing) list += (list.empty() ? "'" : ", '") + m + "'";
    CsvFail(path_, line_, 0, missing.front(),
            "missing column(s) " + list + "; " + DescribeColumnsFound(header_, missing));
  }
  selected_ = names;
  needed_.assign(header_.size(), 0);
  max_field_ = 0;
  for (const auto& terms : source_) {
    for (const ResolvedTerm& t : terms) {
      needed_[t.field] = 1;
      max_field_ = std::max(max_field_, t.field);
    }
  }
  row_.assign(header_.size(), 0.0);
}

bool CsvColumnReader::Next(std::vector<double>& values) {
  values.resize(source_.size());
  std::string_view text;
  const auto next_line = [&] {
    if (has_replay_) {
      has_replay_ = false;
      line_ = replay_line_;
      text = replay_;
      return true;
    }
    return CsvNextTextLine(*in_, path_, line_, text);
  };
  // The name of a field for messages: the selected column it feeds.
  const auto field_name = [&](std::size_t field) {
    for (std::size_t k = 0; k < source_.size(); ++k) {
      for (const ResolvedTerm& t : source_[k]) {
        if (t.field == field) return selected_[k];
      }
    }
    return header_[field];
  };
  while (next_line()) {
    // Split into fields; parse each field a selected column needs.
    std::string_view rest(text);
    std::size_t index = 0;
    bool reached = source_.empty();
    while (true) {
      const std::size_t comma = rest.find(',');
      if (index < needed_.size() && needed_[index] != 0) {
        const std::string_view field = CsvFieldTrim(rest.substr(0, comma));
        double v = 0.0;
        const auto [ptr, ec] = std::from_chars(field.data(), field.data() + field.size(), v);
        if (field.empty() || ec != std::errc() || ptr != field.data() + field.size() || !std::isfinite(v)) {
          const std::string name = field_name(index);
          CsvFail(
              path_, line_, index + 1, name,
              "column '" + name + "': " +
                  (field.empty() ? std::string("empty field") : "not a finite number: '" + PrintableText(field) + "'"));
        }
        row_[index] = v;
      }
      if (index == max_field_) reached = true;
      ++index;
      if (comma == std::string_view::npos || index > max_field_) break;
      rest.remove_prefix(comma + 1);
    }
    if (!reached) {  // the row ended before a selected column: name the first missing one
      std::size_t first = max_field_;
      for (std::size_t f = index; f <= max_field_; ++f) {
        if (needed_[f] != 0) {
          first = f;
          break;
        }
      }
      const std::string name = field_name(first);
      CsvFail(path_, line_, first + 1, name,
              "column '" + name + "': missing (the row has " + std::to_string(index) + " field(s), the header " +
                  std::to_string(header_.size()) + ")");
    }
    for (std::size_t k = 0; k < source_.size(); ++k) {
      double sum = 0.0;
      for (const ResolvedTerm& t : source_[k]) sum += t.factor * row_[t.field];
      values[k] = sum;
    }
    return true;
  }
  return false;
}

WrenchCsvReader::WrenchCsvReader(const std::string& path, const ColumnMap& columns) : csv_(path, columns) {
  csv_.Select({"t", "fx", "fy", "fz", "tx", "ty", "tz"});
}

bool WrenchCsvReader::Next(double& t, Vec6& wrench) {
  if (!csv_.Next(values_)) return false;
  t = values_[0];
  for (int i = 0; i < 6; ++i) wrench[i] = values_[1 + i];
  return true;
}

JointCsvReader::JointCsvReader(const std::string& path, int expected_joints, const ColumnMap& columns,
                               const volatile std::sig_atomic_t* stop)
    : csv_(path, columns, stop) {
  while (n_ < kMaxJoints && csv_.Find(CsvColumnName("q", n_ + 1)) >= 0) ++n_;
  if (n_ == 0) CsvFail(path, 1, 0, "", "missing column(s) 'q1' (a joint file has t, q1 … qN [, dq…] [, ddq…])");
  if (expected_joints > 0 && n_ != expected_joints) {
    CsvFail(path, 1, 0, "",
            "the robot has " + std::to_string(expected_joints) + " joints but the header has " + std::to_string(n_) +
                " q column(s)");
  }
  const auto all = [&](const char* prefix) {
    for (int i = 1; i <= n_; ++i) {
      if (csv_.Find(CsvColumnName(prefix, i)) < 0) return false;
    }
    return true;
  };
  has_dq_ = all("dq");
  has_ddq_ = has_dq_ && all("ddq");
  std::vector<std::string> names{"t"};
  for (int i = 1; i <= n_; ++i) names.push_back(CsvColumnName("q", i));
  if (has_dq_) {
    for (int i = 1; i <= n_; ++i) names.push_back(CsvColumnName("dq", i));
  }
  if (has_ddq_) {
    for (int i = 1; i <= n_; ++i) names.push_back(CsvColumnName("ddq", i));
  }
  csv_.Select(names);
}

bool JointCsvReader::Next(double& t, JointVector& q, JointVector& dq, JointVector& ddq) {
  if (!csv_.Next(values_)) return false;
  t = values_[0];
  q.resize(n_);
  dq = JointVector::Zero(n_);
  ddq = JointVector::Zero(n_);
  for (int i = 0; i < n_; ++i) q[i] = values_[1 + i];
  if (has_dq_) {
    for (int i = 0; i < n_; ++i) dq[i] = values_[1 + n_ + i];
  }
  if (has_ddq_) {
    for (int i = 0; i < n_; ++i) ddq[i] = values_[1 + 2 * n_ + i];
  }
  return true;
}

}  // namespace heft
