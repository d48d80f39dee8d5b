#include "report_html.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "convergence_plot.hpp"
#include "heft/io/line_reader.hpp"

namespace heft::cli {

namespace {

using Json = nlohmann::json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Points per drawn line: enough for a 400 px chart, few enough to keep the page small.
constexpr std::size_t kMaxPlotPoints = 1200;

std::string Trim(const std::string& s) {
  const std::size_t a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return "";
  const std::size_t b = s.find_last_not_of(" \t\r\n");
  return s.substr(a, b - a + 1);
}

std::vector<std::string> SplitComma(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    out.push_back(Trim(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start)));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

std::string Html(const std::string& text) { return EscapeXml(text); }

std::string Fmt(double v, const char* format = "%.6g") {
  if (!std::isfinite(v)) return "&#8212;";  // an em dash
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

// ---- JSON access that names the file and the field ----

Json ReadJsonFile(const std::string& path, const char* what) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error(path + ": cannot open the " + what);
  const std::string text = ReadBoundedFile(path, kMaxJsonFileBytes, what);
  try {
    return Json::parse(text);
  } catch (const Json::exception& e) {  // parse_error, or out_of_range 406: a number beyond double
    throw std::runtime_error(path + ": not a valid JSON " + what + " (" + e.what() + ")");
  }
}

/// j[key] as a number: NaN when absent or null. @throws naming file and field for another type.
double Number(const Json& j, const std::string& key, const std::string& path) {
  if (!j.is_object() || !j.contains(key) || j[key].is_null()) return kNaN;
  if (!j[key].is_number()) throw std::runtime_error(path + ": field '" + key + "' is not a number");
  return j[key].get<double>();
}

/// j[key] as n numbers (a vector, or a matrix flattened by rows): NaN when absent or null.
std::vector<double> Numbers(const Json& j, const std::string& key, std::size_t n, const std::string& path) {
  std::vector<double> out(n, kNaN);
  if (!j.is_object() || !j.contains(key) || j[key].is_null()) return out;
  Json flat = Json::array();
  const Json& v = j[key];
  if (v.is_array()) {
    for (const Json& e : v) {
      if (e.is_array()) {
        for (const Json& x : e) flat.push_back(x);
      } else {
        flat.push_back(e);
      }
    }
  }
  if (flat.size() != n) {
    throw std::runtime_error(path + ": field '" + key + "' should hold " + std::to_string(n) + " numbers");
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (flat[i].is_null()) continue;
    if (!flat[i].is_number()) throw std::runtime_error(path + ": field '" + key + "' holds a non-number");
    out[i] = flat[i].get<double>();
  }
  return out;
}

const Json& Child(const Json& j, const std::string& key) {
  static const Json null_json;
  return j.is_object() && j.contains(key) ? j[key] : null_json;
}

// ---- the quantities a report shows ----

struct Quantity {
  const char* name;     // trace column
  const char* title;    // chart title
  const char* unit;
};

// The parameters in heft's order (docs/conventions.md), then the COM derived from them.
const std::vector<Quantity>& Parameters() {
  static const std::vector<Quantity> q{
      {"m", "mass m", "kg"},
      {"mcx", "first moment m·cx", "kg·m"},
      {"mcy", "first moment m·cy", "kg·m"},
      {"mcz", "first moment m·cz", "kg·m"},
      {"Ixx", "inertia Ixx about the sensor origin", "kg·m²"},
      {"Ixy", "inertia Ixy about the sensor origin", "kg·m²"},
      {"Ixz", "inertia Ixz about the sensor origin", "kg·m²"},
      {"Iyy", "inertia Iyy about the sensor origin", "kg·m²"},
      {"Iyz", "inertia Iyz about the sensor origin", "kg·m²"},
      {"Izz", "inertia Izz about the sensor origin", "kg·m²"},
      {"bfx", "force offset bfx", "N"},
      {"bfy", "force offset bfy", "N"},
      {"bfz", "force offset bfz", "N"},
      {"btx", "torque offset btx", "N·m"},
      {"bty", "torque offset bty", "N·m"},
      {"btz", "torque offset btz", "N·m"},
  };
  return q;
}

const std::vector<Quantity>& ComQuantities() {
  static const std::vector<Quantity> q{
      {"cx", "centre of mass cx", "m"}, {"cy", "centre of mass cy", "m"}, {"cz", "centre of mass cz", "m"}};
  return q;
}

const char* kColors[] = {"#1f77b4", "#2ca02c", "#9467bd", "#8c564b"};
const char* kAxisColors[] = {"#d62728", "#2ca02c", "#1f77b4"};  // x red, y green, z blue
const char* kTruthColor = "#d62728";
const char* kChangeColor = "#ff7f0e";

/// Indices of at most about max_points rows that keep a line's shape: per bucket of rows, the
/// rows of its smallest and largest value, in time order.
std::vector<std::size_t> DecimationIndices(const std::vector<double>& y, std::size_t max_points) {
  std::vector<std::size_t> out;
  const std::size_t n = y.size();
  if (n <= max_points) {
    for (std::size_t i = 0; i < n; ++i) out.push_back(i);
    return out;
  }
  const std::size_t bucket = (n + max_points / 2 - 1) / (max_points / 2);
  for (std::size_t b = 0; b < n; b += bucket) {
    const std::size_t e = std::min(n, b + bucket);
    std::size_t lo = b, hi = b;
    for (std::size_t i = b; i < e; ++i) {
      if (!std::isfinite(y[i])) continue;
      if (!std::isfinite(y[lo]) || y[i] < y[lo]) lo = i;
      if (!std::isfinite(y[hi]) || y[i] > y[hi]) hi = i;
    }
    out.push_back(std::min(lo, hi));
    if (hi != lo) out.push_back(std::max(lo, hi));
  }
  return out;
}

PlotSeries Decimated(const std::string& label, const std::vector<double>& t, const std::vector<double>& y,
                     const std::string& color) {
  PlotSeries s;
  s.label = label;
  s.color = color;
  for (const std::size_t i : DecimationIndices(y, kMaxPlotPoints)) {
    s.x.push_back(t[i]);
    s.y.push_back(y[i]);
  }
  return s;
}

/// The band y ± 2σ, through at most about kMaxPlotPoints points: per bucket its envelope.
PlotBand Band(const std::vector<double>& t, const std::vector<double>& y, const std::vector<double>& sd,
              const std::string& color) {
  PlotBand b;
  b.label = "±2σ";
  b.color = color;
  const std::size_t n = t.size();
  const std::size_t bucket = std::max<std::size_t>(1, (n + kMaxPlotPoints - 1) / kMaxPlotPoints);
  for (std::size_t s = 0; s < n; s += bucket) {
    const std::size_t e = std::min(n, s + bucket);
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    bool ok = true;
    for (std::size_t i = s; i < e; ++i) {
      if (!std::isfinite(y[i]) || !std::isfinite(sd[i])) {
        ok = false;
        break;
      }
      lo = std::min(lo, y[i] - 2 * sd[i]);
      hi = std::max(hi, y[i] + 2 * sd[i]);
    }
    b.x.push_back(t[s]);
    b.lo.push_back(ok ? lo : kNaN);
    b.hi.push_back(ok ? hi : kNaN);
    if (e - s > 1) {  // the bucket's end too, so the band spans its time
      b.x.push_back(t[e - 1]);
      b.lo.push_back(ok ? lo : kNaN);
      b.hi.push_back(ok ? hi : kNaN);
    }
  }
  return b;
}

struct Change {
  double t = kNaN, t_alarm = kNaN;
  std::string kind;
  double mass_before = kNaN, mass_after = kNaN;
};

struct Page {
  std::string html;
  int next_id = 0;
  std::size_t charts = 0;
};

void AddChart(Page& page, const LineChart& chart, const ChartExtras& extras, int width, int height) {
  page.html += "<figure class=\"chart\">" +
               RenderChartSvgElement(chart, extras, width, height, "chart" + std::to_string(page.next_id++)) +
               "</figure>\n";
  ++page.charts;
}

std::vector<PlotMarker> ChangeMarkers(const std::vector<Change>& changes) {
  std::vector<PlotMarker> m;
  for (const Change& c : changes) {
    if (std::isfinite(c.t)) m.push_back({c.t, "detected change", kChangeColor});
  }
  return m;
}

/// The y range of an estimate chart: the estimate after the first 5 % of the run (the start of a
/// recursive estimate is dominated by its prior), the truth, and the final ±2σ; padded by 8 %.
void EstimateRange(const std::vector<double>& t, const std::vector<double>& y, const std::vector<double>* sd,
                   double truth, ChartExtras& ex) {
  if (t.empty()) return;
  const double t0 = t.front() + 0.05 * (t.back() - t.front());
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t[i] < t0 || !std::isfinite(y[i])) continue;
    lo = std::min(lo, y[i]);
    hi = std::max(hi, y[i]);
  }
  if (std::isfinite(truth)) {
    lo = std::min(lo, truth);
    hi = std::max(hi, truth);
  }
  if (sd && std::isfinite(y.back()) && std::isfinite(sd->back())) {
    lo = std::min(lo, y.back() - 2 * sd->back());
    hi = std::max(hi, y.back() + 2 * sd->back());
  }
  if (!(lo < hi)) return;  // flat or empty: the chart's own range
  const double pad = 0.08 * (hi - lo);
  ex.y_min = lo - pad;
  ex.y_max = hi + pad;
}

}  // namespace

const std::vector<double>* CsvTable::Column(const std::string& name) const {
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return &columns[i];
  }
  return nullptr;
}

/// The next line of a CSV table: UTF-8, ended by its newline (else the file may be cut mid-number).
bool NextCsvLine(LineReader& in, const std::string& path, std::size_t& number, std::string& line) {
  TextLine l;
  if (!in.Next(l)) return false;
  number = l.number;
  if (const std::size_t bad = FirstInvalidUtf8(l.text); bad != std::string_view::npos) {
    throw std::runtime_error(path + ":" + std::to_string(number) + ": bytes that are not UTF-8 text ('" +
                             PrintableText(l.text.substr(bad), 16) + "')");
  }
  if (!l.terminated && !Trim(std::string(l.text)).empty()) {
    throw std::runtime_error(path + ":" + std::to_string(number) +
                             ": the last line does not end in a newline (the file may be cut off mid-row)");
  }
  line.assign(l.text);
  return true;
}

CsvTable ReadNumericCsv(const std::string& path, const std::vector<std::string>& keep) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error(path + ": cannot open the file");
  LineReader in(path);
  CsvTable table;
  table.path = path;
  std::string line;
  std::size_t number = 0;
  std::vector<std::string> header;
  while (NextCsvLine(in, path, number, line)) {
    const std::string t = Trim(line);
    if (t.empty() || t[0] == '#') continue;
    header = SplitComma(t);
    break;
  }
  if (header.empty()) throw std::runtime_error(path + ": no header line (the file is empty)");
  std::vector<int> slot(header.size(), -1);
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (header[i].empty()) throw std::runtime_error(path + ":" + std::to_string(number) + ": column " +
                                                    std::to_string(i + 1) + " has no name");
    for (std::size_t k = 0; k < i; ++k) {
      if (header[k] == header[i]) {
        throw std::runtime_error(path + ":" + std::to_string(number) + ": column '" + header[i] + "' appears twice");
      }
    }
    if (keep.empty() || std::find(keep.begin(), keep.end(), header[i]) != keep.end()) {
      slot[i] = static_cast<int>(table.names.size());
      table.names.push_back(header[i]);
    }
  }
  table.columns.resize(table.names.size());
  while (NextCsvLine(in, path, number, line)) {
    const std::size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    std::size_t fields = 1;
    for (const char c : line) fields += c == ',';
    if (fields != header.size()) {
      throw std::runtime_error(path + ":" + std::to_string(number) + ": " + std::to_string(fields) +
                               " fields, the header has " + std::to_string(header.size()));
    }
    std::size_t start = 0;
    for (std::size_t i = 0; i < header.size(); ++i) {
      const std::size_t comma = line.find(',', start);
      const std::size_t end = comma == std::string::npos ? line.size() : comma;
      if (slot[i] >= 0) {
        const std::string field = Trim(line.substr(start, end - start));
        double v = kNaN;
        if (!field.empty()) {
          char* stop = nullptr;
          errno = 0;
          v = std::strtod(field.c_str(), &stop);
          if (stop == field.c_str() || *stop != '\0') {
            throw std::runtime_error(path + ":" + std::to_string(number) + ": column '" + header[i] +
                                     "': not a number: '" + PrintableText(field) + "'");
          }
          if (errno == ERANGE && std::isinf(v)) {
            throw std::runtime_error(path + ":" + std::to_string(number) + ": column '" + header[i] + "': '" +
                                     PrintableText(field) + "' is beyond the range of a double");
          }
        }
        table.columns[static_cast<std::size_t>(slot[i])].push_back(v);
      }
      start = end + 1;
    }
  }
  return table;
}

std::string BuildReportHtml(const ReportInputs& in, ReportInfo* info) {
  namespace fs = std::filesystem;
  ReportInfo local;
  ReportInfo& out = info ? *info : local;
  out = ReportInfo{};

  // ---- inputs ----
  const Json result = ReadJsonFile(in.result, "result JSON");
  if (!result.is_object() || !result.contains("mass")) {
    throw std::runtime_error(in.result + ": not a heft result JSON (no field 'mass')");
  }
  Json truth;
  if (!in.truth.empty()) {
    truth = ReadJsonFile(in.truth, "truth JSON");
    if (!truth.is_object() || !truth.contains("mass")) {
      throw std::runtime_error(in.truth + ": not a heft truth JSON (no field 'mass')");
    }
  }
  const bool have_truth = truth.is_object();
  CsvTable trace;
  if (!in.trace.empty()) {
    trace = ReadNumericCsv(in.trace);
    if (!trace.Column("t")) throw std::runtime_error(in.trace + ": the trace has no column 't'");
    if (!trace.Column("m")) throw std::runtime_error(in.trace + ": the trace has no column 'm'");
    out.trace_rows = trace.rows();
    if (trace.rows() == 0) out.notes.push_back("The trace " + in.trace + " has no rows: nothing to plot over time.");
  } else {
    out.notes.push_back("No trace given (--trace): no charts over time, only the summary.");
  }
  CsvTable log;
  if (!in.log.empty()) {
    log = ReadNumericCsv(in.log, {"t", "fx", "fy", "fz", "tx", "ty", "tz"});
    for (const char* c : {"t", "fx", "fy", "fz", "tx", "ty", "tz"}) {
      if (!log.Column(c)) throw std::runtime_error(in.log + ": the log has no column '" + c + "'");
    }
  }

  const std::string& rp = in.result;
  const std::string method = result.contains("method") && result["method"].is_string() ? result["method"].get<std::string>() : "?";
  const double wrench_sign = std::isfinite(Number(result, "wrench_sign", rp)) ? Number(result, "wrench_sign", rp) : 1.0;
  std::vector<Change> changes;
  double estimate_from_t = kNaN;
  if (result.contains("changes") && result["changes"].is_array()) {
    for (const Json& c : result["changes"]) {
      Change ch;
      ch.t = Number(c, "t", rp);
      ch.t_alarm = Number(c, "t_alarm", rp);
      ch.kind = c.contains("change") && c["change"].is_string() ? c["change"].get<std::string>() : "?";
      ch.mass_before = Number(c, "mass_before", rp);
      ch.mass_after = Number(c, "mass_after", rp);
      changes.push_back(ch);
    }
    estimate_from_t = Number(Child(result, "change_detection"), "estimate_from_t", rp);
  }

  // The truth of each trace column (the bias in heft's sign convention: of sign × reading).
  std::vector<double> truth_phi(10, kNaN), truth_com(3, kNaN), truth_bias(6, kNaN), truth_icom(9, kNaN);
  double truth_mass = kNaN;
  if (have_truth) {
    const std::string& tp = in.truth;
    truth_mass = Number(truth, "mass", tp);
    truth_com = Numbers(truth, "com", 3, tp);
    truth_icom = Numbers(truth, "inertia_com", 9, tp);
    truth_phi = Numbers(truth, "parameters", 10, tp);
    const Json& b = Child(truth, "bias");
    const std::vector<double> f = Numbers(b, "force", 3, tp), tq = Numbers(b, "torque", 3, tp);
    for (int i = 0; i < 3; ++i) {
      truth_bias[static_cast<std::size_t>(i)] = wrench_sign * f[static_cast<std::size_t>(i)];
      truth_bias[static_cast<std::size_t>(i) + 3] = wrench_sign * tq[static_cast<std::size_t>(i)];
    }
  }
  const auto truth_of = [&](const std::string& name) {
    const auto& P = Parameters();
    for (std::size_t i = 0; i < P.size(); ++i) {
      if (name == P[i].name) return i < 10 ? truth_phi[i] : truth_bias[i - 10];
    }
    const auto& C = ComQuantities();
    for (std::size_t i = 0; i < C.size(); ++i) {
      if (name == C[i].name) return truth_com[i];
    }
    return kNaN;
  };

  // ---- the page ----
  Page page;
  const std::string title =
      !in.title.empty() ? in.title : "heft report: " + fs::path(in.result).filename().string();
  std::string& h = page.html;
  h += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  h += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  h += "<title>" + Html(title) + "</title>\n";
  h += "<style>\n"
       "body{font-family:sans-serif;margin:0;background:#f4f5f7;color:#1d1d1f}\n"
       "main{max-width:1240px;margin:0 auto;padding:16px 24px 40px}\n"
       "h1{font-size:22px;margin:8px 0 4px}h2{font-size:17px;margin:28px 0 8px;border-bottom:1px solid #ccc;"
       "padding-bottom:4px}\n"
       "p{margin:6px 0;line-height:1.4}.files{color:#555;font-size:13px}\n"
       ".notes{background:#fff8e1;border-left:4px solid #f0b400;padding:8px 12px;margin:12px 0}\n"
       ".warn{background:#fdecea;border-left:4px solid #d62728;padding:8px 12px;margin:12px 0}\n"
       "table{border-collapse:collapse;background:white;font-size:13px;margin:6px 0}\n"
       "th,td{border:1px solid #d8d8d8;padding:4px 10px;text-align:right}\n"
       "th{background:#eceef1}td.l,th.l{text-align:left}\n"
       ".tables{display:flex;flex-wrap:wrap;gap:24px;align-items:flex-start}\n"
       ".grid{display:grid;grid-template-columns:repeat(auto-fill,minmax(392px,1fr));gap:10px}\n"
       ".grid.wide{grid-template-columns:repeat(auto-fill,minmax(600px,1fr))}\n"
       "figure.chart{margin:0;background:white;border:1px solid #dcdcdc;border-radius:4px;padding:4px}\n"
       "figure.chart svg{display:block;width:100%;height:auto}\n"
       "#run-table td{max-width:330px}\ncode{font-size:12px}\n"
       "</style>\n</head>\n<body>\n<main>\n";
  h += "<h1>" + Html(title) + "</h1>\n";
  h += "<p class=\"files\">result <code>" + Html(in.result) + "</code>";
  if (!in.trace.empty()) h += " · trace <code>" + Html(in.trace) + "</code> (" + std::to_string(trace.rows()) + " rows)";
  if (!in.truth.empty()) h += " · truth <code>" + Html(in.truth) + "</code>";
  if (!in.log.empty()) h += " · log <code>" + Html(in.log) + "</code> (" + std::to_string(log.rows()) + " rows)";
  h += "</p>\n<p class=\"files\">Units SI: kg, m, kg·m², N, N·m, s. Parameters and wrench in the sensor frame S, "
       "inertia about the sensor origin unless it says about the COM; the wrench is what the sensor exerts on the "
       "payload. Bands are ±2σ (the estimator's own standard deviation).</p>\n";

  // Trace columns, tolerating the older ones.
  const std::vector<double>* T = trace.Column("t");
  const bool have_rows = T && trace.rows() > 0;
  bool any_std = false, all_res = true;
  if (have_rows) {
    for (const auto& q : Parameters()) any_std = any_std || (trace.Column(q.name) && trace.Column(std::string("std_") + q.name));
    for (const char* c : {"res_fx", "res_fy", "res_fz", "res_tx", "res_ty", "res_tz"}) all_res = all_res && trace.Column(c);
    if (!any_std) {
      out.notes.push_back("The trace has no std_ columns (written by an older heft): the estimates are drawn without "
                          "their ±2σ bands.");
    }
    if (!all_res) {
      out.notes.push_back("The trace has no res_ columns (written by an older heft): no residual charts.");
    }
    if (!trace.Column("condition_number")) {
      out.notes.push_back("The trace has no condition_number column (written by an older heft): no identifiability "
                          "chart over time; the final condition number is in the summary.");
    }
  }
  if (have_rows) {
    // Does the trace end where the result is? Not when the trace follows the estimator through a
    // detected change while the result is the estimate after it, or when the files are of two runs.
    const std::vector<double>& m = *trace.Column("m");
    const std::vector<double>* sm = trace.Column("std_m");
    const double end = m.back(), reported = Number(result, "mass", in.result);
    const double s_end = sm && std::isfinite(sm->back()) ? sm->back() : 0.0;
    const double s_res = Number(Child(result, "std"), "mass", in.result);
    const double tol = 3.0 * std::max(s_end, std::isfinite(s_res) ? s_res : 0.0) + 1e-9 * std::abs(reported);
    if (std::isfinite(end) && std::isfinite(reported) && std::abs(end - reported) > tol) {
      out.notes.push_back("The trace ends at m = " + Fmt(end, "%.6g") + " kg, the result reports " +
                          Fmt(reported, "%.6g") + " kg: " +
                          (changes.empty() ? std::string("are the trace and the result of the same run?")
                                           : std::string("the trace follows the estimator through the detected "
                                                         "changes, the result is the estimate after the last one.")));
    }
  }
  if (!changes.empty()) {
    out.notes.push_back("Detected payload changes are drawn as dashed orange vertical lines; the reported estimate is "
                        "of the payload after the last one" +
                        std::string(have_truth ? ", and the truth is drawn from there on." : "."));
  }

  // ---- summary ----
  const Json& sd = Child(result, "std");
  const double mass = Number(result, "mass", rp), sd_mass = Number(sd, "mass", rp);
  const std::vector<double> com = Numbers(result, "com", 3, rp), sd_com = Numbers(sd, "com", 3, rp);
  const std::vector<double> icom = Numbers(result, "inertia_com", 9, rp), sd_icom = Numbers(sd, "inertia_com", 9, rp);
  std::vector<double> bias(6, kNaN), sd_bias(6, kNaN);
  const bool have_bias = result.contains("bias") && result["bias"].is_object();
  if (have_bias) {
    const std::vector<double> f = Numbers(result["bias"], "force", 3, rp), t = Numbers(result["bias"], "torque", 3, rp);
    const Json& sb = Child(sd, "bias");
    const std::vector<double> sf = Numbers(sb, "force", 3, rp), st = Numbers(sb, "torque", 3, rp);
    for (std::size_t i = 0; i < 3; ++i) {
      bias[i] = f[i];
      bias[i + 3] = t[i];
      sd_bias[i] = sf[i];
      sd_bias[i + 3] = st[i];
    }
  }
  h += "<h2>Summary</h2>\n";
  const bool consistent = result.contains("physically_consistent") && result["physically_consistent"].is_boolean() &&
                          result["physically_consistent"].get<bool>();
  const auto& warnings = Child(result, "warnings");
  if (warnings.is_array() && !warnings.empty()) {
    h += "<div class=\"warn\"><b>Warnings</b><ul>";
    for (const Json& w : warnings) h += "<li>" + Html(w.is_string() ? w.get<std::string>() : w.dump()) + "</li>";
    h += "</ul></div>\n";
  }
  if (!out.notes.empty()) {
    h += "<div class=\"notes\">";
    for (const std::string& n : out.notes) h += "<p>" + Html(n) + "</p>";
    h += "</div>\n";
  }
  h += "<div class=\"tables\">\n<table id=\"estimate-table\">\n<tr><th class=\"l\">quantity</th><th>unit</th>"
       "<th>estimate</th><th>std (1σ)</th>";
  if (have_truth) h += "<th>truth</th><th>estimate − truth</th><th>error / σ</th>";
  h += "</tr>\n";
  const auto row = [&](const std::string& name, const char* unit, double v, double s, double t) {
    h += "<tr><td class=\"l\">" + Html(name) + "</td><td>" + unit + "</td><td>" + Fmt(v) + "</td><td>" + Fmt(s, "%.3g") +
         "</td>";
    if (have_truth) {
      h += "<td>" + Fmt(t) + "</td><td>" + Fmt(v - t, "%.3g") + "</td><td>" +
           Fmt(s > 0 ? (v - t) / s : kNaN, "%.2f") + "</td>";
    }
    h += "</tr>\n";
  };
  row("mass", "kg", mass, sd_mass, truth_mass);
  for (std::size_t i = 0; i < 3; ++i) row(std::string("COM ") + "xyz"[i], "m", com[i], sd_com[i], truth_com[i]);
  const char* inames[] = {"xx", "xy", "xz", "yy", "yz", "zz"};
  const std::size_t iidx[] = {0, 1, 2, 4, 5, 8};
  for (std::size_t k = 0; k < 6; ++k) {
    row(std::string("inertia I") + inames[k] + " about the COM", "kg·m²", icom[iidx[k]], sd_icom[iidx[k]],
        truth_icom[iidx[k]]);
  }
  if (have_bias) {
    const char* bnames[] = {"force offset fx", "force offset fy", "force offset fz",
                            "torque offset tx", "torque offset ty", "torque offset tz"};
    for (std::size_t i = 0; i < 6; ++i) row(bnames[i], i < 3 ? "N" : "N·m", bias[i], sd_bias[i], truth_bias[i]);
  }
  h += "</table>\n<table id=\"run-table\">\n";
  const auto info_row = [&](const std::string& name, const std::string& value_html) {
    h += "<tr><th class=\"l\">" + Html(name) + "</th><td class=\"l\">" + value_html + "</td></tr>\n";
  };
  const auto count = [&](const char* key) {
    const double v = Number(result, key, rp);
    return std::isfinite(v) ? Fmt(v, "%.0f") : std::string("&#8212;");
  };
  info_row("method", Html(method) + (result.contains("forgetting") ? " (forgetting " + Fmt(Number(result, "forgetting", rp)) + ")" : ""));
  info_row("samples used", count("samples_used"));
  info_row("samples rejected", count("samples_rejected"));
  info_row("rows read / skipped", count("rows_read") + " / " + count("rows_skipped"));
  info_row("duration", Fmt(Number(result, "duration_s", rp), "%.3f") + " s at " +
                           Fmt(Number(result, "sample_rate_hz", rp), "%.4g") + " Hz");
  info_row("condition number (final)", Fmt(Number(result, "condition_number", rp), "%.4g"));
  const Json& exc = Child(result, "excitation");
  if (exc.is_object() && exc.contains("summary") && exc["summary"].is_string()) {
    info_row("excitation", Html(exc["summary"].get<std::string>()));
  }
  info_row("physically consistent", consistent ? "yes" : "<b>no</b>");
  if (const Json& rob = Child(result, "robot"); rob.is_object() && rob.contains("name") && rob["name"].is_string()) {
    info_row("robot", Html(rob["name"].get<std::string>()));
  }
  const Json& rr = Child(result, "residual_rms");
  if (rr.is_object()) {
    const std::vector<double> f = Numbers(rr, "force", 3, rp), t = Numbers(rr, "torque", 3, rp);
    info_row("residual RMS force", Fmt(f[0], "%.3g") + ", " + Fmt(f[1], "%.3g") + ", " + Fmt(f[2], "%.3g") + " N");
    info_row("residual RMS torque", Fmt(t[0], "%.3g") + ", " + Fmt(t[1], "%.3g") + ", " + Fmt(t[2], "%.3g") + " N·m");
  }
  if (!result.contains("changes") || result["changes"].is_null()) {
    info_row("payload changes", "detection not run");
  } else if (changes.empty()) {
    info_row("payload changes", "none detected");
  } else {
    std::string list;
    for (const Change& c : changes) {
      list += (list.empty() ? "" : "<br>") + Html(c.kind) + " at " + Fmt(c.t, "%.3f") + " s (alarm " +
              Fmt(c.t_alarm, "%.3f") + " s), mass " + Fmt(c.mass_before, "%.4g") + " → " + Fmt(c.mass_after, "%.4g") +
              " kg";
    }
    info_row("payload changes", list);
  }
  info_row("warnings", warnings.is_array() && !warnings.empty() ? std::to_string(warnings.size()) + " (above)" : "none");
  h += "</table>\n</div>\n";

  // ---- charts over time ----
  const std::vector<PlotMarker> markers = ChangeMarkers(changes);
  const std::string x_label = "time (s)";
  const auto estimate_chart = [&](const Quantity& q, const std::vector<double>& y, const std::vector<double>* s) {
    const std::vector<double>& t = *T;
    LineChart c;
    c.title = q.title;
    c.x_label = x_label;
    c.y_label = std::string(q.name) + " (" + q.unit + ")";
    ChartExtras ex;
    ex.legend_above = true;
    ex.markers = markers;
    if (s) ex.bands.push_back(Band(t, y, *s, kColors[0]));
    c.series.push_back(Decimated("estimate", t, y, kColors[0]));
    const double tv = truth_of(q.name);
    if (std::isfinite(tv)) {
      if (changes.empty() || !std::isfinite(estimate_from_t)) {
        c.references.push_back({tv, "truth", kTruthColor});
      } else {
        c.series.push_back({"truth (after the last change)", {estimate_from_t, t.back()}, {tv, tv}, kTruthColor});
      }
    }
    EstimateRange(t, y, s, tv, ex);
    AddChart(page, c, ex, 400, 250);
  };
  const auto wide_chart = [&](const LineChart& c) {  // legend above, the changes marked
    ChartExtras ex;
    ex.legend_above = true;
    ex.markers = markers;
    AddChart(page, c, ex, 600, 280);
  };
  // The force chart and the torque chart, three axes each: series fx … tz from the columns
  // <prefix>fx … <prefix>tz of `table` over the times `t`.
  const auto wrench_charts = [&](const std::array<const char*, 2>& titles, const std::array<const char*, 2>& y_labels,
                                 bool log_y, const std::string& prefix, const std::vector<double>& t,
                                 const auto& table) {
    for (int group = 0; group < 2; ++group) {
      LineChart c;
      c.title = titles[group];
      c.x_label = x_label;
      c.y_label = y_labels[group];
      c.log_y = log_y;
      for (int a = 0; a < 3; ++a) {
        const std::string name = std::string(group == 0 ? "f" : "t") + "xyz"[a];
        c.series.push_back(Decimated(name, t, *table.Column(prefix + name), kAxisColors[a]));
      }
      wide_chart(c);
    }
  };
  if (have_rows) {
    h += "<h2>Estimates over time</h2>\n<p>Each parameter of the trace with its ±2σ band";
    h += have_truth ? " and the truth (dashed red)." : " (no truth given: --truth).";
    h += " The y axis covers the estimate after the first 5 % of the run; the early estimate and band may run off it."
         "</p>\n<div class=\"grid\">\n";
    std::vector<Quantity> shown;
    for (const auto& q : Parameters()) {
      if (trace.Column(q.name)) shown.push_back(q);
    }
    // The mass first, then the COM (the first moments over the mass), then the rest.
    std::vector<Quantity> order{shown.front()};
    for (const auto& q : ComQuantities()) {
      if (trace.Column(q.name)) order.push_back(q);
    }
    order.insert(order.end(), shown.begin() + 1, shown.end());
    for (const Quantity& q : order) {
      estimate_chart(q, *trace.Column(q.name), trace.Column(std::string("std_") + q.name));
    }
    h += "</div>\n";

    if (all_res) {
      h += "<h2>Residuals</h2>\n<p>RMS of the a-priori residual (measured minus predicted wrench, before each "
           "update) between trace rows, per axis.</p>\n<div class=\"grid wide\">\n";
      wrench_charts({"force residual RMS", "torque residual RMS"}, {"force residual (N)", "torque residual (N·m)"},
                    true, "res_", *T, trace);
      h += "</div>\n";
    }
    if (const std::vector<double>* cond = trace.Column("condition_number")) {
      h += "<h2>Identifiability</h2>\n<p>Condition number of the equilibrated information matrix over time: how "
           "well the motion so far determines every parameter (lower is better; infinite while a direction is "
           "unexcited, which leaves a gap).</p>\n<div class=\"grid wide\">\n";
      LineChart c;
      c.title = "condition number of the excitation";
      c.x_label = x_label;
      c.y_label = "condition number (dimensionless)";
      c.log_y = true;
      c.series.push_back(Decimated("condition number", *T, *cond, kColors[2]));
      wide_chart(c);
      h += "</div>\n";
    }
  }
  if (log.rows() > 0) {
    h += "<h2>Measured wrench</h2>\n<p>The log's wrench as read (before the wrench sign and any offset), per axis.</p>\n"
         "<div class=\"grid wide\">\n";
    wrench_charts({"measured force", "measured torque"}, {"force (N)", "torque (N·m)"}, false, "", *log.Column("t"),
                  log);
    h += "</div>\n";
  }
  h += "<p class=\"files\">Written by heft report. Self-contained: no scripts, no external resources.</p>\n";
  h += "</main>\n</body>\n</html>\n";
  out.charts = page.charts;
  return page.html;
}

}  // namespace heft::cli
