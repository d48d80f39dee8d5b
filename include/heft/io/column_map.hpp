#pragma once
/// @file
/// Column maps: how the columns of a foreign CSV (PlotJuggler's export, ROS 1's `rostopic echo -p`,
/// ROS 2's `ros2 topic echo --csv`, a lab's own names) feed heft's columns (docs/log_format.md,
/// "Foreign CSVs"). A map is written as `--columns SPEC`:
///
///     SPEC  := ITEM { "," ITEM }
///     ITEM  := PRESET | HEFT "=" TERM { "+" TERM }
///     TERM  := SOURCE [ "*" FACTOR ]
///     SOURCE:= a header name (surrounding double quotes allowed) | "#" K  (the K-th field, 1-based)
///
/// e.g. `fx=/ft/wrench/force/x,t=sec+nanosec*1e-9,wx=gyro_x*0.017453292519943295`. HEFT is one of
/// the names of docs/log_format.md (t, fx … tz, wx … wz, ax … gz, sx … sz, dwx … dwz, q1 …, dq1 …,
/// ddq1 …). A heft column the map gives is read only from its source; a file column that carries a
/// heft name the map also gives is ignored. Explicit items override a preset's.

#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace heft {

/// A malformed SPEC, or a map that does not fit a file's header: the message says which item and
/// why (and, for a missing source, lists the file's columns and the closest name).
class ColumnMapError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One term of a source: a file column (by name, or by position when `position` > 0) times `factor`.
struct ColumnTerm {
  std::string name;           ///< header name; empty when given by position
  std::size_t position = 0;   ///< 1-based field index for "#K", else 0
  double factor = 1.0;
};

/// One heft column and where it comes from.
struct ColumnSource {
  std::string heft;               ///< heft's column name ("fx", "q3", …)
  std::vector<ColumnTerm> terms;  ///< summed
};

/// A parsed SPEC. Empty (no preset, no items) means heft's own names.
struct ColumnMap {
  std::string preset;                ///< "" or one of ColumnPresetNames()
  std::vector<ColumnSource> items;   ///< explicit items, in SPEC order
  std::string spec;                  ///< SPEC as given, for messages

  bool empty() const noexcept { return preset.empty() && items.empty(); }
  /// True when the file has no header line (the preset `ros2-wrench`): the first line is a row, and
  /// columns are named by position only.
  bool headerless() const noexcept;
};

/// The presets and what each is for (for --help and messages).
struct ColumnPresetInfo {
  const char* name;
  const char* description;
};
const std::vector<ColumnPresetInfo>& ColumnPresets();

/// Parses SPEC. @throws ColumnMapError naming the bad item (unknown preset with the closest one,
/// unknown heft name with the closest one, a malformed factor or position, a heft name given twice,
/// two presets).
ColumnMap ParseColumnMap(std::string_view spec);

/// The map applied to one file's header: for each heft column the map gives, the header fields
/// (0-based) and factors to sum. A preset's rule that matches no column is left out (the reader's
/// missing-column message then names the heft column); a rule that matches several columns, or an
/// explicit source that is not in the header, throws.
struct ResolvedTerm {
  std::size_t field = 0;
  double factor = 1.0;
};
struct ResolvedColumn {
  std::string heft;
  std::vector<ResolvedTerm> terms;
  std::string source;  ///< the source as text, for messages ("sec+nanosec*1e-9")
};
/// @throws ColumnMapError with "FILE:LINE: " in front of the reason.
std::vector<ResolvedColumn> ResolveColumnMap(const ColumnMap& map, const std::vector<std::string>& header,
                                             const std::string& path, std::size_t header_line);

/// "the file's columns are: a, b, c; closest to 'fx': 'Fx'" — the tail of a missing-column message.
/// `wanted` are the heft (or mapped) names that were not found; lists at most 40 columns.
std::string DescribeColumnsFound(const std::vector<std::string>& header, const std::vector<std::string>& wanted);

/// A header field as written, without surrounding blanks and, if quoted ("…", with "" for a quote
/// inside), without its quotes.
std::string UnquoteHeaderField(std::string_view field);

/// Splits a header line at commas outside double quotes and unquotes each field.
std::vector<std::string> SplitHeaderLine(std::string_view line);

}  // namespace heft
