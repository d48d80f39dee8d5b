// The heft robot YAML format (docs/robot_models.md): reader with located errors, and writer.

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <initializer_list>
#include <limits>
#include <map>
#include <regex>
#include <set>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "heft/inertia/inertial_parameters.hpp"
#include "heft/io/line_reader.hpp"
#include "heft/robot/robot_loader.hpp"
#include "heft/spatial/so3.hpp"

namespace heft {

RobotModelError::RobotModelError(std::string file, std::size_t line, std::size_t column, std::string field,
                                 const std::string& what)
    : std::invalid_argument(what), file_(std::move(file)), line_(line), column_(column), field_(std::move(field)) {}

namespace {


const std::vector<std::string> kTopKeys{"name", "dh", "gravity", "links", "sensor"};
const std::vector<std::string> kLinkKeys{"a",       "alpha", "d",     "theta_offset", "type",    "mass",   "com",
                                         "inertia", "q_min", "q_max", "dq_max",       "ddq_max", "tau_max"};
const std::vector<std::string> kSensorKeys{"xyz", "rpy"};

std::string Join(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

/// Reads one file, remembering where each field was so that RobotModel::Validate's complaints can be
/// pointed back at the line.
class YamlReader {
 public:
  explicit YamlReader(std::string path) : path_(std::move(path)) {}

  RobotModel Read() {
    YAML::Node root;
    std::string text;
    try {
      text = ReadBoundedFile(path_, kMaxRobotYamlBytes, "file");
    } catch (const LogFormatError& e) {
      throw RobotModelError(path_, 0, 0, "", e.what());
    }
    try {
      root = YAML::Load(text);
    } catch (const YAML::ParserException& e) {
      Fail(e.mark, "", "YAML syntax error: " + e.msg);
    } catch (const YAML::Exception& e) {
      Fail(e.mark, "", e.msg);
    }
    try {
      return Parse(root);
    } catch (const YAML::Exception& e) {  // not expected: every access is checked first
      Fail(e.mark, "", e.msg);
    }
  }

 private:
  [[noreturn]] void Fail(const YAML::Mark& mark, const std::string& field, const std::string& problem) const {
    std::size_t line = 0, column = 0;
    std::string where = path_;
    if (!mark.is_null() && mark.line >= 0) {
      line = static_cast<std::size_t>(mark.line) + 1;
      column = static_cast<std::size_t>(mark.column) + 1;
      where += ":" + std::to_string(line) + ":" + std::to_string(column);
    }
    std::string msg = where + ": ";
    if (!field.empty()) msg += "field '" + field + "': ";
    throw RobotModelError(path_, line, column, field, msg + problem);
  }

  static std::string Describe(const YAML::Node& node) {
    switch (node.Type()) {
      case YAML::NodeType::Scalar: return "'" + node.Scalar() + "'";
      case YAML::NodeType::Sequence: return "a list";
      case YAML::NodeType::Map: return "a map";
      case YAML::NodeType::Null: return "nothing (null)";
      case YAML::NodeType::Undefined: break;
    }
    return "nothing";
  }

  /// Checks that `node` is a map whose keys are all in `allowed`, each once.
  void ExpectMap(const YAML::Node& node, const std::string& field, const std::vector<std::string>& allowed) {
    if (!node.IsMap()) {
      if (field.empty() && (node.IsNull() || !node.IsDefined())) {
        Fail(node.Mark(), field, "the document is empty; expected a map with keys " + Join(allowed));
      }
      Fail(node.Mark(), field, "expected a map with keys " + Join(allowed) + ", got " + Describe(node));
    }
    std::set<std::string> seen;
    std::vector<std::string> unknown;
    YAML::Mark first_unknown;
    for (auto it = node.begin(); it != node.end(); ++it) {
      const YAML::Node key = it->first;
      const std::string prefix = field.empty() ? "" : field + ".";
      if (!key.IsScalar()) Fail(key.Mark(), field, "keys must be names, got " + Describe(key));
      const std::string& k = key.Scalar();
      if (!seen.insert(k).second) Fail(key.Mark(), prefix + k, "duplicate key");
      if (std::find(allowed.begin(), allowed.end(), k) == allowed.end()) {
        if (unknown.empty()) first_unknown = key.Mark();
        unknown.push_back("'" + k + "'");
      }
    }
    if (!unknown.empty()) {
      const std::string prefix = field.empty() ? "" : field + ".";
      const std::string first = unknown.front().substr(1, unknown.front().size() - 2);
      Fail(first_unknown, prefix + first,
           std::string(unknown.size() == 1 ? "unknown key " : "unknown keys ") + Join(unknown) + " (allowed: " +
               Join(allowed) + ")");
    }
  }

  double Number(const YAML::Node& node, const std::string& field) {
    marks_[field] = node.Mark();
    if (!node.IsScalar()) Fail(node.Mark(), field, "expected a number, got " + Describe(node));
    std::string text = node.Scalar();
    // YAML 1.2 core schema spellings of infinity and NaN.
    constexpr double inf = JointLimits::kInf;
    static const std::map<std::string, double> kSpecial{
        {".inf", inf},   {".Inf", inf},   {".INF", inf},   {"+.inf", inf},
        {"+.Inf", inf},  {"+.INF", inf},  {"-.inf", -inf}, {"-.Inf", -inf},
        {"-.INF", -inf}, {".nan", std::numeric_limits<double>::quiet_NaN()},
        {".NaN", std::numeric_limits<double>::quiet_NaN()}, {".NAN", std::numeric_limits<double>::quiet_NaN()}};
    if (const auto s = kSpecial.find(text); s != kSpecial.end()) return s->second;
    const char* begin = text.data();
    const char* end = begin + text.size();
    if (begin != end && *begin == '+') ++begin;
    double value = 0.0;
    const auto [next, ec] = std::from_chars(begin, end, value);
    if (text.empty() || ec == std::errc::invalid_argument || next != end) {
      Fail(node.Mark(), field, "expected a number, got " + Describe(node));
    }
    if (ec == std::errc::result_out_of_range) Fail(node.Mark(), field, "number out of range: " + Describe(node));
    return value;
  }

  template <int N>
  Eigen::Matrix<double, N, 1> Numbers(const YAML::Node& node, const std::string& field) {
    marks_[field] = node.Mark();
    const std::string expected = "expected a list of " + std::to_string(N) + " numbers";
    if (!node.IsSequence()) Fail(node.Mark(), field, expected + ", got " + Describe(node));
    if (node.size() != static_cast<std::size_t>(N)) {
      Fail(node.Mark(), field, expected + ", got " + std::to_string(node.size()));
    }
    Eigen::Matrix<double, N, 1> v;
    for (int i = 0; i < N; ++i) v[i] = Number(node[static_cast<std::size_t>(i)], field + "[" + std::to_string(i) + "]");
    marks_[field] = node.Mark();
    return v;
  }

  std::string Text(const YAML::Node& node, const std::string& field) {
    marks_[field] = node.Mark();
    if (!node.IsScalar()) Fail(node.Mark(), field, "expected a name, got " + Describe(node));
    return node.Scalar();
  }

  /// Sets `out` from node[key] when the key is present (the default stays otherwise).
  void OptionalNumber(const YAML::Node& map, const std::string& key, const std::string& prefix, double& out) {
    const YAML::Node v = map[key];
    if (v) out = Number(v, prefix + key);
  }

  double RequiredNumber(const YAML::Node& map, const std::string& key, const std::string& prefix,
                        const char* required_list) {
    const YAML::Node v = map[key];
    if (!v) {
      Fail(map.Mark(), prefix + key, "missing required key '" + key + "' (" + required_list + ")");
    }
    return Number(v, prefix + key);
  }

  LinkParameters ParseLink(const YAML::Node& node, const std::string& field) {
    ExpectMap(node, field, kLinkKeys);
    marks_[field] = node.Mark();
    const std::string p = field + ".";
    constexpr const char* kRequired = "every link needs a, alpha and d";
    LinkParameters l;
    l.a = RequiredNumber(node, "a", p, kRequired);
    l.alpha = RequiredNumber(node, "alpha", p, kRequired);
    l.d = RequiredNumber(node, "d", p, kRequired);
    OptionalNumber(node, "theta_offset", p, l.theta_offset);
    if (const YAML::Node t = node["type"]) {
      const std::string type = Text(t, p + "type");
      if (type == "revolute") {
        l.type = JointType::kRevolute;
      } else if (type == "prismatic") {
        l.type = JointType::kPrismatic;
      } else {
        Fail(t.Mark(), p + "type", "unknown joint type '" + type + "' (expected revolute or prismatic)");
      }
    }
    OptionalNumber(node, "mass", p, l.mass);
    if (const YAML::Node c = node["com"]) l.com = Numbers<3>(c, p + "com");
    if (const YAML::Node i = node["inertia"]) l.inertia_com = InertiaFromElements(Numbers<6>(i, p + "inertia"));
    OptionalNumber(node, "q_min", p, l.limits.q_min);
    OptionalNumber(node, "q_max", p, l.limits.q_max);
    OptionalNumber(node, "dq_max", p, l.limits.dq_max);
    OptionalNumber(node, "ddq_max", p, l.limits.ddq_max);
    OptionalNumber(node, "tau_max", p, l.limits.tau_max);
    return l;
  }

  RobotModel Parse(const YAML::Node& root) {
    ExpectMap(root, "", kTopKeys);
    root_mark_ = root.Mark();
    RobotModel m;
    m.source = path_;
    if (const YAML::Node n = root["name"]) {
      m.name = Text(n, "name");
    } else {
      m.name = std::filesystem::path(path_).stem().string();
    }
    const YAML::Node dh = root["dh"];
    if (!dh) Fail(root.Mark(), "dh", "missing required key 'dh' (standard or modified)");
    const std::string convention = Text(dh, "dh");
    if (convention == "standard") {
      m.convention = DhConvention::kStandard;
    } else if (convention == "modified") {
      m.convention = DhConvention::kModified;
    } else {
      Fail(dh.Mark(), "dh", "unknown DH convention '" + convention + "' (expected standard or modified)");
    }
    if (const YAML::Node g = root["gravity"]) m.gravity_B = Numbers<3>(g, "gravity");
    const YAML::Node links = root["links"];
    if (!links) Fail(root.Mark(), "links", "missing required key 'links' (a list with one map per joint)");
    marks_["links"] = links.Mark();
    if (!links.IsSequence()) Fail(links.Mark(), "links", "expected a list of links, got " + Describe(links));
    if (links.size() == 0) Fail(links.Mark(), "links", "the list is empty; a robot needs at least one joint");
    for (std::size_t i = 0; i < links.size(); ++i) {
      m.links.push_back(ParseLink(links[i], "links[" + std::to_string(i) + "]"));
    }
    if (const YAML::Node s = root["sensor"]) {
      ExpectMap(s, "sensor", kSensorKeys);
      marks_["sensor"] = s.Mark();
      if (const YAML::Node xyz = s["xyz"]) m.X_NS.translation() = Numbers<3>(xyz, "sensor.xyz");
      if (const YAML::Node rpy = s["rpy"]) m.X_NS.linear() = RotationFromRpy(Numbers<3>(rpy, "sensor.rpy"));
    }
    Validate(m);
    return m;
  }

  /// RobotModel::Validate, with its complaint located: its message names "link N" (1-based) and
  /// "field 'F'", which map back to links[N−1].F (or to the link, or the top-level key).
  void Validate(const RobotModel& m) {
    try {
      m.Validate();
    } catch (const std::invalid_argument& e) {
      const std::string msg = e.what();
      static const std::regex kLink(R"(, link (\d+))");
      static const std::regex kField(R"(, field '([^']+)': )");
      std::smatch link_match, field_match;
      const bool has_link = std::regex_search(msg, link_match, kLink);
      const bool has_field = std::regex_search(msg, field_match, kField);
      std::string field;
      if (has_link) {
        field = "links[" + std::to_string(std::stoul(link_match[1].str()) - 1) + "]";
        if (has_field) field += "." + field_match[1].str();
      } else if (has_field) {
        field = field_match[1].str();
      }
      if (field.empty()) throw RobotModelError(path_, 0, 0, "", path_ + ": " + msg);
      YAML::Mark mark = root_mark_;
      for (std::string f = field; !f.empty();) {  // the field, else the enclosing link, else the document
        if (const auto it = marks_.find(f); it != marks_.end()) {
          mark = it->second;
          break;
        }
        const auto dot = f.rfind('.');
        f = dot == std::string::npos ? std::string() : f.substr(0, dot);
      }
      const std::string problem = has_field ? msg.substr(static_cast<std::size_t>(field_match.position(0)) +
                                                         static_cast<std::size_t>(field_match.length(0)))
                                            : msg;
      Fail(mark, field, problem);
    }
  }

  std::string path_;
  std::map<std::string, YAML::Mark> marks_;
  YAML::Mark root_mark_;
};

std::string Num(double v) {
  if (std::isnan(v)) return ".nan";
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  char buf[64];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);  // shortest text that reads back exactly
  return ec == std::errc() ? std::string(buf, end) : std::to_string(v);
}

template <typename Vector>
std::string List(const Vector& v) {
  std::string out = "[";
  for (int i = 0; i < static_cast<int>(v.size()); ++i) out += (i ? ", " : "") + Num(v[i]);
  return out + "]";
}

std::string Quoted(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

}  // namespace

RobotModel LoadRobotYaml(const std::string& path) { return YamlReader(path).Read(); }

std::string RobotModelToYaml(const RobotModel& model) {
  if (model.convention == DhConvention::kJointOrigins) {
    throw std::invalid_argument("RobotModelToYaml: robot model '" + model.name +
                                "' uses joint origins (URDF style); the YAML schema holds DH tables only");
  }
  std::string out = "# heft robot model (docs/robot_models.md). SI units, angles in radians.\n";
  out += "name: " + Quoted(model.name) + "\n";
  out += std::string("dh: ") + ToString(model.convention) + "\n";
  out += "gravity: " + List(model.gravity_B) + "\n";
  out += "links:\n";
  for (const LinkParameters& l : model.links) {
    out += "  - a: " + Num(l.a) + "\n";
    out += "    alpha: " + Num(l.alpha) + "\n";
    out += "    d: " + Num(l.d) + "\n";
    out += "    theta_offset: " + Num(l.theta_offset) + "\n";
    out += std::string("    type: ") + ToString(l.type) + "\n";
    out += "    mass: " + Num(l.mass) + "\n";
    out += "    com: " + List(l.com) + "\n";
    out += "    inertia: " + List(ElementsFromInertia(l.inertia_com)) + "\n";
    out += "    q_min: " + Num(l.limits.q_min) + "\n";
    out += "    q_max: " + Num(l.limits.q_max) + "\n";
    out += "    dq_max: " + Num(l.limits.dq_max) + "\n";
    out += "    ddq_max: " + Num(l.limits.ddq_max) + "\n";
    out += "    tau_max: " + Num(l.limits.tau_max) + "\n";
  }
  out += "sensor:\n";
  out += "  xyz: " + List(model.X_NS.translation()) + "\n";
  out += "  rpy: " + List(RpyFromRotation(model.X_NS.linear())) + "\n";
  return out;
}

}  // namespace heft
