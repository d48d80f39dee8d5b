// heft.EstimationOptions: the library's EstimationSettings, the struct `heft estimate` and `heft live`
// register their estimation flags on, bound field by field under the CLI's names ('-' as '_').
#include <algorithm>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "common.hpp"
#include "heft/core/closest_name.hpp"
#include "heft/io/column_map.hpp"
#include "heft/pipeline/estimation_settings.hpp"

namespace heft::python {
namespace {

using Settings = EstimationSettings;

/// How a Python value becomes a field's value.
enum class Kind {
  kBool,       ///< True or False (numpy.bool_ too)
  kNumber,     ///< an int or float (numpy scalars too), not a bool
  kText,       ///< a str; None: "" (not given)
  kPath,       ///< a str or os.PathLike; None: ""
  kFrequency,  ///< a number (Hz) or a str ("auto", "none"); None: ""
  kNumbers,    ///< a sequence of numbers; None: empty
  kTexts,      ///< a sequence of str (or one str of comma-separated items, as the CLI's); None: empty
};

struct Field {
  const char* name;  ///< the Python name: the CLI option's long name, '-' as '_'
  Kind kind;
  const char* doc;
  std::function<py::object(const Settings&)> get;
  std::function<void(Settings&, py::handle)> set;
};

std::string TypeName(py::handle value) { return py::str(py::type::of(value).attr("__name__")).cast<std::string>(); }

[[noreturn]] void WrongType(const char* name, const char* expected, py::handle value) {
  throw py::type_error(std::string("EstimationOptions.") + name + ": expected " + expected + ", got " +
                       TypeName(value));
}

bool IsBool(py::handle value) { return py::isinstance<py::bool_>(value) || TypeName(value) == "bool_"; }

double ToNumber(const char* name, py::handle value) {
  if (IsBool(value) || py::isinstance<py::str>(value) || !PyNumber_Check(value.ptr())) {
    WrongType(name, "a number", value);
  }
  return py::float_(py::reinterpret_borrow<py::object>(value)).cast<double>();
}

std::string ToText(const char* name, Kind kind, py::handle value) {
  if (value.is_none()) return {};
  if (py::isinstance<py::str>(value)) return value.cast<std::string>();
  if (kind == Kind::kPath && py::hasattr(value, "__fspath__")) {
    return py::module_::import("os").attr("fspath")(value).cast<std::string>();
  }
  if (kind == Kind::kFrequency && !IsBool(value) && PyNumber_Check(value.ptr())) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.17g", ToNumber(name, value));  // round-trips the double exactly
    return buf;
  }
  WrongType(name,
            kind == Kind::kPath        ? "a path (str or os.PathLike) or None"
            : kind == Kind::kFrequency ? "a frequency in Hz, 'auto', 'none' or None"
                                       : "a str or None",
            value);
}

/// A field bound to the `T&` that `ref` returns.
template <class T, class Ref>
Field Bind(const char* name, Kind kind, const char* doc, Ref ref) {
  Field f{name, kind, doc, {}, {}};
  f.get = [ref](const Settings& s) { return py::cast(ref(const_cast<Settings&>(s))); };
  f.set = [ref, name, kind](Settings& s, py::handle value) {
    T& target = ref(s);
    if constexpr (std::is_same_v<T, bool>) {
      if (!IsBool(value)) WrongType(name, "True or False", value);
      target = value.cast<bool>();
    } else if constexpr (std::is_same_v<T, double>) {
      target = ToNumber(name, value);
    } else if constexpr (std::is_same_v<T, std::string>) {
      target = ToText(name, kind, value);
    } else if constexpr (std::is_same_v<T, std::vector<std::string>>) {
      target.clear();
      if (value.is_none()) return;
      if (py::isinstance<py::str>(value)) {  // "a,b": the CLI's --ignore-joints a,b
        const std::string text = value.cast<std::string>();
        for (std::size_t begin = 0; begin <= text.size();) {
          const std::size_t end = std::min(text.find(',', begin), text.size());
          if (end > begin) target.push_back(text.substr(begin, end - begin));
          begin = end + 1;
        }
        return;
      }
      if (!py::isinstance<py::iterable>(value)) WrongType(name, "a sequence of str or None", value);
      for (py::handle item : py::reinterpret_borrow<py::iterable>(value)) {
        if (!py::isinstance<py::str>(item)) WrongType(name, "a sequence of str", item);
        target.push_back(item.cast<std::string>());
      }
    } else {
      static_assert(std::is_same_v<T, std::vector<double>>);
      if (value.is_none()) {
        target.clear();
        return;
      }
      if (py::isinstance<py::str>(value) || !py::isinstance<py::iterable>(value)) {
        WrongType(name, "a sequence of numbers or None", value);
      }
      std::vector<double> numbers;
      for (py::handle item : py::reinterpret_borrow<py::iterable>(value)) numbers.push_back(ToNumber(name, item));
      target = std::move(numbers);
    }
  };
  return f;
}

#define HEFT_FIELD(T, name, kind, doc, member) \
  Bind<T>(name, kind, doc, [](Settings& s) -> T& { return s.member; })

/// Every field, in the CLI's order (cli/estimation_options.cpp, then heft estimate's bag and trace options).
const std::vector<Field>& Fields() {
  static const std::vector<Field> fields = {
      HEFT_FIELD(std::string, "method", Kind::kText, "--method: 'batch', 'rls', 'rtls' or 'kf'", method),
      HEFT_FIELD(bool, "bias", Kind::kBool, "--bias: also the six sensor offsets (16 parameters)", bias),
      HEFT_FIELD(bool, "bias_drift", Kind::kBool, "--bias-drift: offsets linear in time (implies bias; batch)",
                 bias_drift),
      HEFT_FIELD(double, "forgetting", Kind::kNumber, "--forgetting: RLS/RTLS forgetting factor in (0, 1]",
                 forgetting),
      HEFT_FIELD(std::string, "forgetting_mode", Kind::kText, "--forgetting-mode: 'exponential' or 'directional' (rls)",
                 forgetting_mode),
      HEFT_FIELD(double, "huber", Kind::kNumber, "--huber: rls Huber threshold in predicted std; 0: off", huber),
      HEFT_FIELD(double, "wrench_sign", Kind::kNumber, "--wrench-sign: +1 (heft's convention) or -1", wrench_sign),
      HEFT_FIELD(bool, "strict", Kind::kBool, "--strict: a malformed row is fatal instead of skipped", strict),
      HEFT_FIELD(std::string, "cutoff", Kind::kFrequency,
                 "--cutoff: low-pass cutoff in Hz, 'auto' or 'none'; '' (None): heft estimate's default", cutoff),
      HEFT_FIELD(double, "noise_force", Kind::kNumber, "--noise-force: prior force noise std (N)", noise_force),
      HEFT_FIELD(double, "noise_torque", Kind::kNumber, "--noise-torque: prior torque noise std (N m)", noise_torque),
      HEFT_FIELD(double, "noise_accel", Kind::kNumber, "--noise-accel: rtls specific-force noise std (m/s^2)",
                 noise_accel),
      HEFT_FIELD(double, "noise_gyro", Kind::kNumber, "--noise-gyro: rtls angular-velocity noise std (rad/s)",
                 noise_gyro),
      HEFT_FIELD(double, "noise_angular_accel", Kind::kNumber,
                 "--noise-angular-accel: rtls angular-acceleration noise std (rad/s^2)", noise_angular_accel),
      HEFT_FIELD(std::vector<double>, "process_noise", Kind::kNumbers,
                 "--process-noise: kf random-walk rates: mass, first moment, inertia[, force offset, torque offset]; "
                 "[]: all 0",
                 process_noise),
      HEFT_FIELD(bool, "static", Kind::kBool, "--static: every row is a pose at rest", static_poses),
      HEFT_FIELD(bool, "detect_changes", Kind::kBool, "--detect-changes: detect payload changes (CUSUM)",
                 detect_changes),
      HEFT_FIELD(double, "false_alarm_interval", Kind::kNumber,
                 "--false-alarm-interval: mean time between false alarms (s) of the change detector",
                 false_alarm_interval),
      HEFT_FIELD(std::string, "detector_cutoff", Kind::kFrequency,
                 "--detector-cutoff: cutoff (Hz) in front of the detector's own estimate, or 'none'; '': the default",
                 detector_cutoff),
      HEFT_FIELD(std::string, "columns", Kind::kText, "--columns: a column map or preset for a foreign CSV", columns),
      HEFT_FIELD(std::string, "bounds", Kind::kText, "--bounds: 'box:...' or 'ellipsoid:...' (sensor frame, m)",
                 bounds),
      HEFT_FIELD(std::string, "shape", Kind::kPath, "--shape: the payload's mesh (PLY, STL or OBJ)", shape),
      HEFT_FIELD(std::string, "prior", Kind::kPath, "--prior: a payload JSON with its confidence", prior),
      HEFT_FIELD(std::string, "robot", Kind::kPath, "--robot: a preset name, a .yaml/.yml or a .urdf path", robot.robot),
      HEFT_FIELD(std::string, "base_link", Kind::kText, "--base-link: URDF: the chain's base link", robot.base_link),
      HEFT_FIELD(std::string, "tip", Kind::kText, "--tip: URDF: the link or joint where the sensor is", robot.tip),
      HEFT_FIELD(std::string, "wrench_topic", Kind::kText,
                 "--wrench-topic: the log is a ROS bag (MCAP or ROS 1): its WrenchStamped topic", bag.wrench_topic),
      HEFT_FIELD(std::string, "joint_topic", Kind::kText,
                 "--joint-topic: the bag's JointState topic, joints matched to the robot's by name", bag.joint_topic),
      HEFT_FIELD(std::string, "imu_topic", Kind::kText,
                 "--imu-topic: the bag's Imu topic at the sensor origin, sensor frame", bag.imu_topic),
      HEFT_FIELD(std::vector<std::string>, "ignore_joints", Kind::kTexts,
                 "--ignore-joints: joint-state names that are not the robot's, left out", bag.ignore_joints),
      HEFT_FIELD(std::string, "trace", Kind::kPath, "--trace: write the estimate over time (CSV) here", trace),
      HEFT_FIELD(double, "trace_interval", Kind::kNumber, "--trace-interval: seconds between trace rows",
                 trace_interval),
  };
  return fields;
}

#undef HEFT_FIELD

std::vector<std::string> FieldNames() {
  std::vector<std::string> names;
  for (const Field& f : Fields()) names.emplace_back(f.name);
  return names;
}

const Field* Find(const std::string& name) {
  for (const Field& f : Fields()) {
    if (name == f.name) return &f;
  }
  return nullptr;
}

/// `what`'s TypeError for an unknown keyword: its name and the closest valid one.
[[noreturn]] void UnknownKeyword(const std::string& what, const std::string& name,
                                 const std::vector<std::string>& candidates) {
  const std::string hint = ClosestName(name, candidates);
  throw py::type_error(what + " got an unexpected keyword argument '" + name + "'" +
                       (hint.empty() ? std::string() : "; did you mean '" + hint + "'?"));
}

void SetAll(Settings& s, const py::kwargs& keywords) {
  for (const auto& item : keywords) {
    const std::string name = item.first.cast<std::string>();
    const Field* f = Find(name);
    if (!f) UnknownKeyword("EstimationOptions()", name, FieldNames());
    f->set(s, item.second);
  }
}

}  // namespace

LogEstimationOptions ResolveForPython(const EstimationSettings& settings, std::optional<RobotModel> robot) {
  try {
    return ResolveEstimationSettings(settings, std::move(robot));
  } catch (const ColumnMapError& error) {
    throw py::value_error(error.what());
  }
}

void InitEstimationOptions(py::module_& m) {
  py::class_<Settings> cls(
      m, "EstimationOptions",
      "The options of heft estimate (and heft live's estimation options), as the command line has them: "
      "one attribute per CLI option, named as the option without its dashes, '-' as '_' (--noise-force: "
      "noise_force, --static: static), with the CLI's default. EstimationOptions(**keywords) sets them by name; an "
      "unknown name is a TypeError naming it and the closest valid one. heft.estimate(log, options=..., "
      "**keywords) runs with them (docs/python.md).");
  cls.def(py::init([](const py::kwargs& keywords) {
            Settings s;
            SetAll(s, keywords);
            return s;
          }),
          "Every option at the CLI's default, then the keywords set by name.");
  for (const Field& f : Fields()) {
    cls.def_property(
        f.name, [&f](const Settings& s) { return f.get(s); }, [&f](Settings& s, py::handle v) { f.set(s, v); }, f.doc);
  }
  cls.def_static("names", &FieldNames, "The option names, in the CLI's order.");
  cls.def(
      "to_dict",
      [](const Settings& s) {
        py::dict d;
        for (const Field& f : Fields()) d[f.name] = f.get(s);
        return d;
      },
      "Every option by name.");
  cls.def(
      "replace",
      [](const Settings& s, const py::kwargs& keywords) {
        Settings copy = s;
        SetAll(copy, keywords);
        return copy;
      },
      "A copy with the keywords set by name.");
  cls.def("__eq__", [](const Settings& a, const Settings& b) {
    for (const Field& f : Fields()) {
      if (!f.get(a).equal(f.get(b))) return false;
    }
    return true;
  });
  cls.def("__repr__", [](const Settings& s) {
    const Settings defaults;
    std::string out = "EstimationOptions(";
    bool first = true;
    for (const Field& f : Fields()) {
      const py::object v = f.get(s);
      if (v.equal(f.get(defaults))) continue;
      out += (first ? "" : ", ") + std::string(f.name) + "=" + py::repr(v).cast<std::string>();
      first = false;
    }
    return out + ")";
  });
  m.def(
      "_closest_name",
      [](const std::string& word, const std::vector<std::string>& candidates) { return ClosestName(word, candidates); },
      py::arg("word"), py::arg("candidates"));
}

}  // namespace heft::python
