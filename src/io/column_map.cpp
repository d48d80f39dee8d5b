#include "heft/io/column_map.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <string>
#include <system_error>
#include <utility>

#include "heft/core/closest_name.hpp"
#include "heft/core/types.hpp"

namespace heft {
namespace {

std::string_view TrimBlanks(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

const std::vector<std::string>& FixedHeftNames() {
  static const std::vector<std::string> names{"t",  "fx", "fy", "fz", "tx", "ty", "tz", "wx",  "wy",  "wz",
                                              "ax", "ay", "az", "gx", "gy", "gz", "sx", "sy",  "sz",  "dwx",
                                              "dwy", "dwz"};
  return names;
}

/// Every heft column name (for "did you mean"): the fixed ones and q1…, dq1…, ddq1… up to kMaxJoints.
std::vector<std::string> AllHeftNames() {
  std::vector<std::string> names = FixedHeftNames();
  for (const char* prefix : {"q", "dq", "ddq"}) {
    for (int j = 1; j <= kMaxJoints; ++j) names.push_back(std::string(prefix) + std::to_string(j));
  }
  return names;
}

bool IsHeftName(std::string_view name) {
  for (const std::string& n : FixedHeftNames()) {
    if (n == name) return true;
  }
  for (std::string_view prefix : {std::string_view("ddq"), std::string_view("dq"), std::string_view("q")}) {
    if (name.substr(0, prefix.size()) != prefix) continue;
    const std::string_view digits = name.substr(prefix.size());
    int j = 0;
    const auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), j);
    return !digits.empty() && digits.front() != '0' && ec == std::errc() && ptr == digits.data() + digits.size() &&
           j >= 1 && j <= kMaxJoints;
  }
  return false;
}

/// How a preset finds one heft column: the header name equal to `name` (`suffix` false) or ending in
/// it (`suffix` true), or, for a headerless preset, the fields at `positions`; each term times its factor.
struct PresetRule {
  std::string heft;
  std::string name;
  bool suffix;
  double factor;
  std::size_t position = 0;   ///< headerless: 1-based field
  std::size_t position2 = 0;  ///< headerless: a second field added (times factor2), or 0
  double factor2 = 0.0;
};

struct Preset {
  const char* name;
  const char* description;
  bool headerless;
  std::vector<PresetRule> rules;
};

const std::vector<Preset>& Presets() {
  static const std::vector<Preset> presets = [] {
    std::vector<Preset> p;
    // PlotJuggler's CSV export: `__time` in seconds, each field named by its topic and message path
    // joined with '/': geometry_msgs/WrenchStamped as /TOPIC/wrench/force/x, sensor_msgs/Imu as
    // /TOPIC/angular_velocity/x and /TOPIC/linear_acceleration/x (the accelerometer: a − g).
    Preset pj{"plotjuggler",
              "PlotJuggler's CSV export: __time (s), /TOPIC/wrench/force/x … /TOPIC/wrench/torque/z, "
              "/TOPIC/angular_velocity/x …, /TOPIC/linear_acceleration/x … (an IMU at the sensor origin, "
              "in the sensor frame: read as the specific force)",
              false,
              {}};
    pj.rules.push_back({"t", "__time", false, 1.0});
    // ROS 1 `rostopic echo -p`: `%time` and `field.header.stamp` in nanoseconds, fields as field.PATH.
    Preset ros1{"rostopic",
                "ROS 1 `rostopic echo -p` (or rqt_bag's export): field.header.stamp (ns), "
                "field.wrench.force.x …, field.angular_velocity.x …, field.linear_acceleration.x …",
                false,
                {}};
    ros1.rules.push_back({"t", "field.header.stamp", false, 1e-9});
    const char* axes[] = {"x", "y", "z"};
    const char* force_names[] = {"fx", "fy", "fz"};
    const char* torque_names[] = {"tx", "ty", "tz"};
    const char* gyro_names[] = {"wx", "wy", "wz"};
    const char* accel_names[] = {"sx", "sy", "sz"};
    for (int i = 0; i < 3; ++i) {
      pj.rules.push_back({force_names[i], std::string("/wrench/force/") + axes[i], true, 1.0});
      pj.rules.push_back({torque_names[i], std::string("/wrench/torque/") + axes[i], true, 1.0});
      pj.rules.push_back({gyro_names[i], std::string("/angular_velocity/") + axes[i], true, 1.0});
      pj.rules.push_back({accel_names[i], std::string("/linear_acceleration/") + axes[i], true, 1.0});
      ros1.rules.push_back({force_names[i], std::string("field.wrench.force.") + axes[i], false, 1.0});
      ros1.rules.push_back({torque_names[i], std::string("field.wrench.torque.") + axes[i], false, 1.0});
      ros1.rules.push_back({gyro_names[i], std::string("field.angular_velocity.") + axes[i], false, 1.0});
      ros1.rules.push_back({accel_names[i], std::string("field.linear_acceleration.") + axes[i], false, 1.0});
    }
    // ROS 2 `ros2 topic echo --csv TOPIC` of geometry_msgs/msg/WrenchStamped: no header line; each row
    // the message's fields in .msg order (rosidl_runtime_py's message_to_csv): header.stamp.sec,
    // header.stamp.nanosec, header.frame_id, wrench.force.x … wrench.torque.z.
    Preset ros2{"ros2-wrench",
                "ROS 2 `ros2 topic echo --csv` of a geometry_msgs/msg/WrenchStamped topic: no header; "
                "sec, nanosec, frame_id, force x y z, torque x y z (a wrench file for heft join)",
                true,
                {}};
    ros2.rules.push_back({"t", "", false, 1.0, 1, 2, 1e-9});
    const char* wrench_names[] = {"fx", "fy", "fz", "tx", "ty", "tz"};
    for (std::size_t i = 0; i < 6; ++i) ros2.rules.push_back({wrench_names[i], "", false, 1.0, 4 + i});
    p.push_back(std::move(pj));
    p.push_back(std::move(ros1));
    p.push_back(std::move(ros2));
    return p;
  }();
  return presets;
}

const Preset* FindPreset(std::string_view name) {
  for (const Preset& p : Presets()) {
    if (name == p.name) return &p;
  }
  return nullptr;
}

double ParseFactor(std::string_view text, std::string_view item) {
  double v = 0.0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || ptr != text.data() + text.size() || !std::isfinite(v) || v == 0.0) {
    throw ColumnMapError("'" + std::string(item) + "': the factor '" + std::string(text) +
                         "' is not a finite non-zero number");
  }
  return v;
}

ColumnTerm ParseTerm(std::string_view text, std::string_view item) {
  ColumnTerm term;
  // The factor follows the last '*' outside quotes.
  std::string_view source = text;
  bool quoted = false;
  std::size_t star = std::string_view::npos;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '"') quoted = !quoted;
    if (text[i] == '*' && !quoted) star = i;
  }
  if (star != std::string_view::npos) {
    term.factor = ParseFactor(TrimBlanks(text.substr(star + 1)), item);
    source = TrimBlanks(text.substr(0, star));
  }
  if (source.size() >= 2 && source.front() == '#') {
    std::size_t k = 0;
    const std::string_view digits = source.substr(1);
    const auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), k);
    if (ec != std::errc() || ptr != digits.data() + digits.size() || k == 0) {
      throw ColumnMapError("'" + std::string(item) + "': '" + std::string(source) +
                           "' is not a field position (#1, #2, …)");
    }
    term.position = k;
    return term;
  }
  term.name = UnquoteHeaderField(source);
  if (term.name.empty()) {
    throw ColumnMapError("'" + std::string(item) + "': an empty column name");
  }
  return term;
}

/// The pieces of `text` between the commas that stand outside double quotes (a quoted header name
/// may hold commas), quotes and blanks kept: "a,\"b,c\"" gives a and "b,c".
std::vector<std::string_view> SplitOutsideQuotes(std::string_view text) {
  std::vector<std::string_view> pieces;
  bool quoted = false;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= text.size(); ++i) {
    if (i < text.size() && text[i] == '"') quoted = !quoted;
    if (i == text.size() || (text[i] == ',' && !quoted)) {
      pieces.push_back(text.substr(start, i - start));
      start = i + 1;
    }
  }
  return pieces;
}

std::string TermText(const ColumnTerm& t) {
  std::string s;
  if (t.position > 0) {
    s.assign("#").append(std::to_string(t.position));  // append: g++ 12 warns (-Wrestrict) falsely on operator+
  } else {
    s = t.name;
  }
  if (t.factor != 1.0) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, t.factor);
    s.append("*").append(buf, r.ptr);
  }
  return s;
}

}  // namespace

bool ColumnMap::headerless() const noexcept {
  const Preset* p = FindPreset(preset);
  return p != nullptr && p->headerless;
}

const std::vector<ColumnPresetInfo>& ColumnPresets() {
  static const std::vector<ColumnPresetInfo> info = [] {
    std::vector<ColumnPresetInfo> v;
    for (const Preset& p : Presets()) v.push_back({p.name, p.description});
    return v;
  }();
  return info;
}

std::string UnquoteHeaderField(std::string_view field) {
  field = TrimBlanks(field);
  if (field.size() < 2 || field.front() != '"' || field.back() != '"') return std::string(field);
  std::string out;
  for (std::size_t i = 1; i + 1 < field.size(); ++i) {
    out += field[i];
    if (field[i] == '"' && i + 2 < field.size() && field[i + 1] == '"') ++i;
  }
  return out;
}

std::vector<std::string> SplitHeaderLine(std::string_view line) {
  std::vector<std::string> fields;
  for (const std::string_view field : SplitOutsideQuotes(line)) fields.push_back(UnquoteHeaderField(field));
  return fields;
}

ColumnMap ParseColumnMap(std::string_view spec) {
  ColumnMap map;
  map.spec = std::string(spec);
  if (TrimBlanks(spec).empty()) return map;
  std::vector<std::string_view> items = SplitOutsideQuotes(spec);
  for (std::string_view& item : items) item = TrimBlanks(item);
  std::vector<std::string> preset_names;
  for (const Preset& p : Presets()) preset_names.emplace_back(p.name);
  for (const std::string_view item : items) {
    if (item.empty()) throw ColumnMapError("'" + map.spec + "': an empty item (two commas in a row?)");
    const std::size_t eq = item.find('=');
    if (eq == std::string_view::npos) {
      if (FindPreset(item) == nullptr) {
        const std::string hint = ClosestName(item, preset_names);
        std::string known;
        for (const std::string& n : preset_names) known += (known.empty() ? "" : ", ") + n;
        throw ColumnMapError("'" + std::string(item) + "' is neither HEFT=SOURCE nor a preset (" + known +
                             ")" + (hint.empty() ? "" : "; did you mean '" + hint + "'?"));
      }
      if (!map.preset.empty()) {
        throw ColumnMapError("two presets ('" + map.preset + "', '" + std::string(item) + "'); give one");
      }
      map.preset = std::string(item);
      continue;
    }
    ColumnSource source;
    source.heft = std::string(TrimBlanks(item.substr(0, eq)));
    if (!IsHeftName(source.heft)) {
      const std::string hint = ClosestName(source.heft, AllHeftNames());
      throw ColumnMapError("'" + std::string(item) + "': '" + source.heft +
                           "' is not one of heft's columns (t, fx…tz, wx…wz, ax…az, gx…gz, sx…sz, dwx…dwz, q1…, dq1…, "
                           "ddq1…; docs/log_format.md)" +
                           (hint.empty() ? "" : "; did you mean '" + hint + "'?"));
    }
    for (const ColumnSource& other : map.items) {
      if (other.heft == source.heft) {
        throw ColumnMapError("'" + source.heft + "' is given twice");
      }
    }
    std::string_view rest = item.substr(eq + 1);
    bool quoted = false;
    std::size_t start = 0;
    for (std::size_t i = 0; i <= rest.size(); ++i) {
      if (i < rest.size() && rest[i] == '"') quoted = !quoted;
      // '+' separates terms, but not the sign of a factor's exponent (1e+3) or of a factor.
      const bool plus = i < rest.size() && rest[i] == '+' && !quoted && i > 0 && rest[i - 1] != 'e' &&
                        rest[i - 1] != 'E' && rest[i - 1] != '*';
      if (i == rest.size() || plus) {
        const std::string_view term = TrimBlanks(rest.substr(start, i - start));
        if (term.empty()) throw ColumnMapError("'" + std::string(item) + "': an empty source");
        source.terms.push_back(ParseTerm(term, item));
        start = i + 1;
      }
    }
    map.items.push_back(std::move(source));
  }
  return map;
}

std::string DescribeColumnsFound(const std::vector<std::string>& header, const std::vector<std::string>& wanted) {
  std::string s = "the file's columns are: ";
  const std::size_t shown = std::min<std::size_t>(header.size(), 40);
  for (std::size_t i = 0; i < shown; ++i) s += (i ? ", " : "") + (header[i].empty() ? std::string("''") : header[i]);
  if (shown < header.size()) s += ", … (" + std::to_string(header.size()) + " in all)";
  // Near misses among the columns heft does not read already (a column named `fx` is not a typo of `fz`).
  std::vector<std::string> candidates;
  for (const std::string& h : header) {
    if (!IsHeftName(h)) candidates.push_back(h);
  }
  // Long path-like names (a topic's field) differ in their prefix: the one column sharing most of
  // the name's end is the likely one.
  const auto by_suffix = [&](const std::string& w) -> std::string {
    if (w.size() < 6) return {};
    std::size_t best = 0, count = 0;
    std::string found;
    for (const std::string& c : candidates) {
      std::size_t k = 0;
      while (k < w.size() && k < c.size() && w[w.size() - 1 - k] == c[c.size() - 1 - k]) ++k;
      if (k > best) {
        best = k;
        count = 1;
        found = c;
      } else if (k == best) {
        ++count;
      }
    }
    return count == 1 && 10 * best >= 6 * w.size() ? found : std::string();
  };
  std::string hints;
  for (const std::string& w : wanted) {
    std::string c = ClosestName(w, candidates);
    if (c.empty()) c = by_suffix(w);
    if (!c.empty() && c != w) hints += (hints.empty() ? "" : ", ") + ("'" + w + "' ~ '" + c + "'");
  }
  if (!hints.empty()) s += "; closest: " + hints;
  // One column holding another separator: a file written with ';' (and often decimal commas, as
  // spreadsheets in many locales write CSV) or tabs. No mapping reads that; the file needs converting.
  if (header.size() == 1) {
    for (const auto& [sep, name] : {std::pair{';', "';'"}, std::pair{'\t', "tab"}, std::pair{'|', "'|'"}}) {
      const auto n = std::count(header[0].begin(), header[0].end(), sep);
      if (n < 2) continue;
      s += "; the header has no comma but " + std::to_string(n) + " " + name +
           " separators: heft reads comma-separated values with '.' as the decimal point, so convert the file";
      if (sep == ';') s += " (decimal commas too: sed -e 's/,/./g' -e 's/;/,/g' IN > OUT)";
      if (sep == '\t') s += " (tr '\\t' ',' < IN > OUT)";
      break;
    }
  }
  s += ". Map other names with --columns HEFT=NAME,… or a preset (";
  for (std::size_t i = 0; i < Presets().size(); ++i) s += (i ? ", " : "") + std::string(Presets()[i].name);
  s += "; docs/log_format.md)";
  return s;
}

std::vector<ResolvedColumn> ResolveColumnMap(const ColumnMap& map, const std::vector<std::string>& header,
                                             const std::string& path, std::size_t header_line) {
  const std::string where = path + ":" + std::to_string(header_line) + ": ";
  std::vector<ResolvedColumn> out;
  const auto find_name = [&](const std::string& name) -> std::ptrdiff_t {
    for (std::size_t i = 0; i < header.size(); ++i) {
      if (header[i] == name) return static_cast<std::ptrdiff_t>(i);
    }
    return -1;
  };
  const auto check_position = [&](std::size_t position, const std::string& heft) {
    if (position > header.size()) {
      throw ColumnMapError(where + "column map: " + heft + " from field #" + std::to_string(position) + ", but the " +
                           (map.headerless() ? "first row" : "header") + " has " + std::to_string(header.size()) +
                           " field(s)");
    }
  };
  for (const ColumnSource& item : map.items) {
    ResolvedColumn r;
    r.heft = item.heft;
    for (const ColumnTerm& term : item.terms) {
      r.source += (r.source.empty() ? "" : "+") + TermText(term);
      if (term.position > 0) {
        check_position(term.position, item.heft);
        r.terms.push_back({term.position - 1, term.factor});
        continue;
      }
      const std::ptrdiff_t f = find_name(term.name);
      if (f < 0) {
        throw ColumnMapError(where + "column map: " + item.heft + " from '" + term.name + "', which is not a column; " +
                             DescribeColumnsFound(header, {term.name}));
      }
      r.terms.push_back({static_cast<std::size_t>(f), term.factor});
    }
    out.push_back(std::move(r));
  }
  if (const Preset* preset = FindPreset(map.preset)) {
    for (const PresetRule& rule : preset->rules) {
      bool given = false;
      for (const ResolvedColumn& r : out) given = given || r.heft == rule.heft;
      if (given) continue;  // an explicit item overrides the preset
      ResolvedColumn r;
      r.heft = rule.heft;
      if (rule.position > 0) {
        check_position(rule.position, rule.heft);
        r.terms.push_back({rule.position - 1, rule.factor});
        r.source = "#" + std::to_string(rule.position);
        if (rule.position2 > 0) {
          check_position(rule.position2, rule.heft);
          r.terms.push_back({rule.position2 - 1, rule.factor2});
          r.source += "+#" + std::to_string(rule.position2) + "*" + TermText({"", 0, rule.factor2}).substr(1);
        }
        out.push_back(std::move(r));
        continue;
      }
      const std::string& pattern = rule.name;
      std::vector<std::size_t> matches;
      for (std::size_t i = 0; i < header.size(); ++i) {
        const std::string& h = header[i];
        const bool hit = rule.suffix ? h.size() >= pattern.size() && h.compare(h.size() - pattern.size(), pattern.size(),
                                                                                  pattern) == 0
                                     : h == pattern;
        if (hit) matches.push_back(i);
      }
      if (matches.empty()) continue;
      if (matches.size() > 1) {
        std::string list;
        for (std::size_t m : matches) list += (list.empty() ? "'" : ", '") + header[m] + "'";
        throw ColumnMapError(where + "column map " + map.preset + ": " + rule.heft + " matches " + list +
                             "; choose one with --columns (or --wrench-columns, --joint-columns) " + map.preset + "," + rule.heft + "=NAME");
      }
      r.terms.push_back({matches.front(), rule.factor});
      r.source = header[matches.front()];
      if (rule.factor != 1.0) r.source += TermText({"", 0, rule.factor});
      out.push_back(std::move(r));
    }
  }
  // One file field feeds at most one heft column.
  for (std::size_t a = 0; a < out.size(); ++a) {
    for (std::size_t b = a + 1; b < out.size(); ++b) {
      for (const ResolvedTerm& ta : out[a].terms) {
        for (const ResolvedTerm& tb : out[b].terms) {
          if (ta.field == tb.field) {
            throw ColumnMapError(where + "column map: field " + std::to_string(ta.field + 1) + " ('" + header[ta.field] +
                                 "') feeds both " + out[a].heft + " and " + out[b].heft);
          }
        }
      }
    }
  }
  return out;
}

}  // namespace heft
