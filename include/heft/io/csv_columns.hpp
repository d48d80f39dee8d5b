#pragma once
/// @file
/// Named numeric columns of a CSV file read row by row (CsvColumnReader), and on it the wrench and
/// joint stream files `heft join` and `heft live --netft` read (WrenchCsvReader, JointCsvReader).

#include <csignal>
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "heft/core/types.hpp"
#include "heft/io/column_map.hpp"
#include "heft/io/line_reader.hpp"

namespace heft {

/// Reads named numeric columns of a CSV file with a header, row by row, in constant memory.
/// Fields are separated by commas, spaces and tabs around a field are ignored, empty lines are
/// skipped, extra columns are ignored. Any problem throws LogFormatError with "FILE:LINE:COL: ":
/// also bytes that are not UTF-8 and a last line without its newline (it may be cut mid-number); a
/// line beyond kDefaultMaxLineBytes throws LineTooLongError (line_reader.hpp).
class CsvColumnReader {
 public:
  /// Opens `path` and reads the header (quoted names allowed). `columns` maps the file's columns to
  /// the names Select asks for (heft/io/column_map.hpp; a headerless preset reads the first line as
  /// a row). `stop`: for live streams, as LineReaderOptions::stop (the input ends once *stop is
  /// non-zero, also while the header is awaited). @throws LogFormatError if it cannot be opened, is
  /// empty, or the map does not fit.
  explicit CsvColumnReader(const std::string& path, const ColumnMap& columns = {},
                           const volatile std::sig_atomic_t* stop = nullptr);
  /// Field index of a name (through the column map: its first term), or -1.
  int Find(const std::string& name) const noexcept;
  /// The columns Next returns, in this order. @throws LogFormatError naming every missing column
  /// and listing the file's columns.
  void Select(const std::vector<std::string>& names);
  /// Reads the next row's selected values into `values` (size() == selected count). Returns false
  /// at the end of the file. @throws LogFormatError for too few fields or a field that is not a
  /// finite number ("FILE:LINE:COL: column 'q3': not a number: 'abc'").
  bool Next(std::vector<double>& values);
  const std::string& path() const noexcept { return path_; }
  const std::vector<std::string>& header() const noexcept { return header_; }
  std::size_t line() const noexcept { return line_; }  ///< 1-based line of the last row read

 private:
  std::string path_;
  std::unique_ptr<LineReader> in_;
  std::vector<std::string> header_;
  std::vector<ResolvedColumn> mapped_;             // the column map against the header
  std::vector<std::vector<ResolvedTerm>> source_;  // per selected column: the fields and factors summed
  std::vector<std::string> selected_;
  std::vector<char> needed_;  // per field: parsed
  std::vector<double> row_;   // per field: the parsed value
  std::size_t max_field_ = 0;
  std::size_t line_ = 0;
  bool has_replay_ = false;  // headerless: the first line is handed out again
  std::string replay_;
  std::size_t replay_line_ = 0;
};

/// A wrench stream file: columns `t fx fy fz tx ty tz` (s, N, N·m).
class WrenchCsvReader {
 public:
  /// @throws LogFormatError (see CsvColumnReader).
  explicit WrenchCsvReader(const std::string& path, const ColumnMap& columns = {});
  bool Next(double& t, Vec6& wrench);
  const CsvColumnReader& csv() const noexcept { return csv_; }

 private:
  CsvColumnReader csv_;
  std::vector<double> values_;
};

/// A joint stream file: `t q1 … qN`, optionally `dq1 … dqN` and `ddq1 … ddqN`. N is the number of
/// consecutive q columns q1, q2, …; dq / ddq count only when all N are present.
class JointCsvReader {
 public:
  /// `expected_joints` > 0: the file must have exactly that many q columns (else LogFormatError
  /// naming the count found). `columns`, `stop`: as CsvColumnReader's. @throws LogFormatError.
  explicit JointCsvReader(const std::string& path, int expected_joints = 0, const ColumnMap& columns = {},
                          const volatile std::sig_atomic_t* stop = nullptr);
  bool Next(double& t, JointVector& q, JointVector& dq, JointVector& ddq);
  int joint_count() const noexcept { return n_; }
  bool has_dq() const noexcept { return has_dq_; }
  bool has_ddq() const noexcept { return has_ddq_; }
  const CsvColumnReader& csv() const noexcept { return csv_; }

 private:
  CsvColumnReader csv_;
  std::vector<double> values_;
  int n_ = 0;
  bool has_dq_ = false, has_ddq_ = false;
};

}  // namespace heft
