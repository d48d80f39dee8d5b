// `heft report`, run as a user runs it, on a real run: heft simulate (twice, spliced into a payload
// swap) → heft estimate --trace --detect-changes → heft report. The page is opened in headless
// Chromium (Debian's `chromium`): no console errors, no failed resource, every <svg> chart has an x
// and a y axis title with a unit and tick labels on both axes, all rendered with a size and inside
// the chart; a screenshot is kept under the build tree (tests/artifacts/report.png). Without
// chromium the test fails (CI installs it). An older trace without the std_, res_ and
// condition_number columns still gives a report that says what it lacks; on a synthetic trace the
// drawn band, estimate, truth and change marker, mapped back through the charts' own tick labels,
// are m ± 2σ, m, the truth after the change and the change's time; bad input names the file and line.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cli/cli_support.hpp"

namespace {

namespace fs = std::filesystem;

std::string SlurpReport(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

std::size_t CountReport(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + what.size())) ++n;
  return n;
}

struct ShellRun {
  int code;
  std::string out;
};

ShellRun Shell(const std::string& cmd) {
  FILE* pipe = popen(cmd.c_str(), "r");
  ShellRun r{-1, {}};
  if (!pipe) return r;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, pipe)) r.out += buf;
  const int status = pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

/// Debian's chromium (or $HEFT_CHROMIUM); empty if there is none.
std::string FindChromium() {
  if (const char* env = std::getenv("HEFT_CHROMIUM"); env && *env) return env;
  for (const char* name : {"chromium", "chromium-browser", "google-chrome"}) {
    const ShellRun r = Shell(std::string("command -v ") + name + " 2>/dev/null");
    if (r.code == 0 && !r.out.empty()) return r.out.substr(0, r.out.find('\n'));
  }
  return "";
}

std::string Chromium(const std::string& chromium, const std::string& profile, const std::string& flags,
                     const std::string& file, const std::string& log) {
  // timeout: a hung browser fails the test instead of stalling the suite; /dev/shm is small in
  // containers, hence --disable-dev-shm-usage.
  return "timeout 180 " + chromium +
         " --headless --no-sandbox --disable-gpu --disable-dev-shm-usage --hide-scrollbars --no-first-run --mute-audio "
                    "--user-data-dir=" + profile + " " + flags + " file://" + file + " 2>" + log;
}

/// The script injected into a copy of the report (the report itself has none): it collects script
/// errors, failed resources and console errors and warnings, and after load measures every <svg>
/// chart, writing the result as JSON into <pre id="heft-check">.
const char* kCheckScript = R"JS(<script>
window.__errors = [];
window.addEventListener('error', function (e) {
  var t = e.target;
  __errors.push('error: ' + (e.message || (t && (t.src || t.href || t.tagName)) || 'unknown'));
}, true);
['error', 'warn'].forEach(function (k) {
  var original = console[k];
  console[k] = function () { __errors.push(k + ': ' + Array.prototype.join.call(arguments, ' ')); original.apply(console, arguments); };
});
window.addEventListener('load', function () {
  var charts = [];
  document.querySelectorAll('svg').forEach(function (svg) {
    var box = svg.getBoundingClientRect();
    var inside = function (el) {
      if (!el) return false;
      var b = el.getBoundingClientRect();
      return b.width > 0 && b.height > 0 && b.left >= box.left - 0.5 && b.right <= box.right + 0.5 &&
             b.top >= box.top - 0.5 && b.bottom <= box.bottom + 0.5;
    };
    var x = svg.querySelector('.x-title'), y = svg.querySelector('.y-title');
    var xt = svg.querySelectorAll('.tick.x'), yt = svg.querySelectorAll('.tick.y');
    var ticksVisible = 0, overlap = false;
    var yb = y ? y.getBoundingClientRect() : null;
    xt.forEach(function (t) { if (inside(t)) ticksVisible++; });
    yt.forEach(function (t) {
      if (inside(t)) ticksVisible++;
      var b = t.getBoundingClientRect();
      if (yb && b.left < yb.right && b.right > yb.left && b.top < yb.bottom && b.bottom > yb.top) overlap = true;
    });
    charts.push({id: svg.id, width: box.width, height: box.height,
                 x_title: x ? x.textContent : null, y_title: y ? y.textContent : null,
                 x_title_shown: inside(x), y_title_shown: inside(y),
                 x_ticks: xt.length, y_ticks: yt.length, ticks_shown: ticksVisible, y_title_overlaps_ticks: overlap,
                 paths: svg.querySelectorAll('path').length});
  });
  var pre = document.createElement('pre');
  pre.id = 'heft-check';
  pre.textContent = JSON.stringify({errors: __errors, charts: charts, height: document.documentElement.scrollHeight});
  document.body.appendChild(pre);
});
</script>)JS";

std::string Unescape(std::string s) {
  for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{{"&lt;", "<"}, {"&gt;", ">"},
                                                                                  {"&quot;", "\""}, {"&amp;", "&"}}) {
    for (std::size_t p = s.find(from); p != std::string::npos; p = s.find(from, p + to.size())) s.replace(p, from.size(), to);
  }
  return s;
}

/// The unit in an axis title "quantity (unit)", or "" if it has none.
std::string UnitOf(const std::string& title) {
  const std::size_t open = title.rfind('('), close = title.rfind(')');
  if (open == std::string::npos || close == std::string::npos || close < open || close + 1 != title.size()) return "";
  return title.substr(open + 1, close - open - 1);
}

/// A log of a swap: the pliers until 4 s, then the hammer, along the same trajectory (as in
/// cli_test.cpp's change-detection test). Returns the log path; the hammer's truth is `truth`.
std::string SwapLog(const std::string& name, const std::string& truth) {
  const auto simulate = [&](const std::string& tool) {
    const std::string log = Tmp(name + "_" + tool + ".csv");
    const CliRun r = Heft("simulate --robot ur5e --payload " + tool + " --grasp 0,0,0.15 --sensor nadeau-low "
                          "--duration 8 -q -o " + log + " --truth " + Tmp(name + "_" + tool + "_truth.json"));
    EXPECT_EQ(r.code, 0) << r.out;
    return log;
  };
  const std::string pliers = simulate("pliers"), hammer = simulate("hammer");
  fs::copy_file(Tmp(name + "_hammer_truth.json"), truth, fs::copy_options::overwrite_existing);
  const std::string swap = Tmp(name + "_swap.csv");
  std::ifstream a(pliers), b(hammer);
  std::ofstream out(swap);
  std::string la, lb;
  std::getline(a, la);
  std::getline(b, lb);
  EXPECT_EQ(la, lb);
  out << la << "\n";
  while (std::getline(a, la) && std::getline(b, lb)) out << (std::stod(la) < 4.0 - 1e-9 ? la : lb) << "\n";
  return swap;
}

TEST(CliReport, RealRunRendersInChromiumWithoutErrorsAndEveryPlotHasAxesWithUnits) {
  const std::string chromium = FindChromium();
  ASSERT_FALSE(chromium.empty())
      << "heft report's test needs Debian's chromium (apt-get install chromium; scripts/install_deps.sh installs "
         "it) or HEFT_CHROMIUM=/path/to/chrome: the report must be checked in a real browser";

  const std::string truth = Tmp("report_truth.json");
  const std::string log = SwapLog("report", truth);
  const std::string result = Tmp("report_result.json"), trace = Tmp("report_trace.csv");
  const CliRun est = Heft("estimate " + log + " --robot ur5e --method rls --detect-changes --trace " + trace +
                          " -q -o " + result);
  ASSERT_EQ(est.code, 0) << est.out;
  const nlohmann::json r = nlohmann::json::parse(std::ifstream(result));
  ASSERT_TRUE(r["changes"].is_array());
  ASSERT_FALSE(r["changes"].empty()) << "the swap at 4 s was not detected: the report would have no change marker";

  const std::string html_path = Tmp("report.html");
  const CliRun rep = Heft("report " + result + " --trace " + trace + " --truth " + truth + " --log " + log +
                          " -o " + html_path);
  ASSERT_EQ(rep.code, 0) << rep.out;
  const std::string html = SlurpReport(html_path);
  ASSERT_FALSE(html.empty());

  // Self-contained: no script, no external resource of any kind.
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("src="), std::string::npos);
  EXPECT_EQ(html.find("href"), std::string::npos);
  EXPECT_EQ(html.find("@import"), std::string::npos);
  EXPECT_EQ(CountReport(html, "http"), CountReport(html, "xmlns=\"http://www.w3.org/2000/svg\""));
  EXPECT_EQ(CountReport(html, "url("), CountReport(html, "url(#"));
  // 10 parameters + 3 COM, 2 residual, 1 condition number, 2 measured-wrench charts.
  EXPECT_EQ(CountReport(html, "<svg"), 18u);
  EXPECT_NE(rep.out.find("18 charts"), std::string::npos) << rep.out;
  // The change is marked on every chart over time (one dashed line each, its title the event).
  EXPECT_EQ(CountReport(html, "<title>detected change</title>"), 18u * r["changes"].size());
  // The summary table has the estimate and the truth.
  const nlohmann::json t = nlohmann::json::parse(std::ifstream(truth));
  char mass[32], mass_true[32];
  std::snprintf(mass, sizeof mass, "<td>%.6g</td>", r["mass"].get<double>());
  std::snprintf(mass_true, sizeof mass_true, "<td>%.6g</td>", t["mass"].get<double>());
  EXPECT_NE(html.find(mass), std::string::npos) << mass;
  EXPECT_NE(html.find(mass_true), std::string::npos) << mass_true;
  EXPECT_NE(html.find("swap at"), std::string::npos);

  // Chromium, on a copy with the collecting script injected.
  const std::string dir = Tmp("report_chromium");
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::string probe = html;
  probe.insert(probe.find("<head>") + 6, kCheckScript);
  const std::string probe_path = dir + "/probe.html";
  std::ofstream(probe_path) << probe;
  const ShellRun dom = Shell(Chromium(chromium, dir + "/profile1", "--window-size=1280,2000 --virtual-time-budget=10000 --dump-dom", probe_path,
                                 dir + "/dom.log"));
  ASSERT_EQ(dom.code, 0) << SlurpReport(dir + "/dom.log");
  const std::size_t a = dom.out.find("<pre id=\"heft-check\">");
  ASSERT_NE(a, std::string::npos) << "the page's load handler did not run:\n" << dom.out.substr(0, 2000);
  const std::size_t b = dom.out.find("</pre>", a);
  const nlohmann::json check = nlohmann::json::parse(Unescape(dom.out.substr(a + 21, b - a - 21)));
  EXPECT_TRUE(check["errors"].empty()) << check["errors"].dump(2);
  ASSERT_EQ(check["charts"].size(), 18u);
  const std::set<std::string> units{"kg", "m", "kg·m", "kg·m²", "N", "N·m", "dimensionless"};
  for (const auto& c : check["charts"]) {
    SCOPED_TRACE(c.dump());
    ASSERT_TRUE(c["x_title"].is_string());
    ASSERT_TRUE(c["y_title"].is_string());
    EXPECT_EQ(UnitOf(c["x_title"].get<std::string>()), "s");
    EXPECT_TRUE(units.count(UnitOf(c["y_title"].get<std::string>())) == 1) << c["y_title"];
    EXPECT_TRUE(c["x_title_shown"].get<bool>());
    EXPECT_TRUE(c["y_title_shown"].get<bool>());
    EXPECT_GE(c["x_ticks"].get<int>(), 3);
    EXPECT_GE(c["y_ticks"].get<int>(), 3);
    EXPECT_EQ(c["ticks_shown"].get<int>(), c["x_ticks"].get<int>() + c["y_ticks"].get<int>());
    EXPECT_FALSE(c["y_title_overlaps_ticks"].get<bool>());
    EXPECT_GT(c["width"].get<double>(), 300.0);
    EXPECT_GE(c["paths"].get<int>(), 1);
  }

  // The screenshot of the report itself (no injected script), the whole page; Chromium's own log
  // must hold no console message at all (the page has no script, so any is an error).
  const int height = std::min(16000, check["height"].get<int>() + 16);
  const fs::path artifacts = fs::path(HEFT_TEST_TMPDIR).parent_path() / "artifacts";
  fs::create_directories(artifacts);
  const std::string png = (artifacts / "report.png").string();
  fs::remove(png);
  const ShellRun shot = Shell(Chromium(chromium, dir + "/profile2",
                                  "--enable-logging=stderr --v=0 --virtual-time-budget=10000 --window-size=1280," +
                                      std::to_string(height) + " --screenshot=" + png,
                                  html_path, dir + "/shot.log"));
  const std::string shot_log = SlurpReport(dir + "/shot.log");
  ASSERT_EQ(shot.code, 0) << shot_log;
  EXPECT_EQ(shot_log.find("CONSOLE"), std::string::npos) << shot_log;
  EXPECT_EQ(shot_log.find("Uncaught"), std::string::npos) << shot_log;
  const std::string image = SlurpReport(png);
  ASSERT_GT(image.size(), 24u) << png;
  EXPECT_EQ(image.substr(1, 3), "PNG");
  const auto be32 = [&](std::size_t at) {
    return (static_cast<unsigned>(static_cast<unsigned char>(image[at])) << 24) |
           (static_cast<unsigned>(static_cast<unsigned char>(image[at + 1])) << 16) |
           (static_cast<unsigned>(static_cast<unsigned char>(image[at + 2])) << 8) |
           static_cast<unsigned>(static_cast<unsigned char>(image[at + 3]));
  };
  EXPECT_EQ(be32(16), 1280u);                              // IHDR width
  EXPECT_EQ(be32(20), static_cast<unsigned>(height));      // the whole page
  EXPECT_GT(image.size(), 100000u);                        // charts, not a blank page
  std::printf("[ cli report ] %zu charts, page %d px tall, %zu bytes of HTML; screenshot: %s\n",
              check["charts"].size(), height, html.size(), png.c_str());
}

TEST(CliReport, OlderTraceWithoutStdResidualOrConditionColumnsGivesAReportThatSaysSo) {
  const std::string log = Tmp("report_old.csv"), truth = Tmp("report_old_truth.json");
  ASSERT_EQ(Heft("simulate --robot ur5e --payload hammer --grasp 0,0,0.15 --duration 3 -q -o " + log + " --truth " +
                 truth).code, 0);
  const std::string result = Tmp("report_old.json"), trace = Tmp("report_old_trace.csv");
  ASSERT_EQ(Heft("estimate " + log + " --robot ur5e --method rls --bias -q --trace " + trace + " -o " + result).code, 0);
  // The trace as an older heft wrote it: t, the 16 parameters, mass, cx, cy, cz.
  const std::string old_trace = Tmp("report_old_trace_v1.csv");
  {
    std::ifstream in(trace);
    std::ofstream out(old_trace);
    std::string line;
    while (std::getline(in, line)) {
      std::size_t p = 0;
      for (int k = 0; k < 21 && p != std::string::npos; ++k) p = line.find(',', p + (k ? 1 : 0));
      out << line.substr(0, p) << "\n";
    }
  }
  ASSERT_EQ(SlurpReport(old_trace).substr(0, SlurpReport(old_trace).find('\n')),
            "t,m,mcx,mcy,mcz,Ixx,Ixy,Ixz,Iyy,Iyz,Izz,bfx,bfy,bfz,btx,bty,btz,mass,cx,cy,cz");
  const std::string html_path = Tmp("report_old.html");
  const CliRun rep = Heft("report " + result + " --trace " + old_trace + " --truth " + truth + " -o " + html_path);
  ASSERT_EQ(rep.code, 0) << rep.out;
  for (const char* note : {"no std_ columns", "no res_ columns", "no condition_number column"}) {
    EXPECT_NE(rep.out.find(note), std::string::npos) << note << "\n" << rep.out;
  }
  const std::string html = SlurpReport(html_path);
  EXPECT_NE(html.find("no std_ columns"), std::string::npos);
  EXPECT_EQ(CountReport(html, "<svg"), 19u);  // 16 parameters and the COM; no residual or condition charts
  EXPECT_EQ(html.find("force residual"), std::string::npos);
  EXPECT_EQ(html.find("fill-opacity=\"0.18\" stroke=\"none\""), std::string::npos);  // no band drawn
  // The full trace: a band on every estimate chart.
  ASSERT_EQ(Heft("report " + result + " --trace " + trace + " -q -o " + html_path).code, 0);
  EXPECT_EQ(CountReport(SlurpReport(html_path), "fill-opacity=\"0.18\" stroke=\"none\""), 19u);
}

TEST(CliReport, BadInputNamesTheFileLineAndColumn) {
  const std::string result = Tmp("report_bad.json"), trace = Tmp("report_bad_trace.csv"), out = Tmp("report_bad.html");
  std::ofstream(result) << "{\"method\": \"batch\", \"mass\": 1.0, \"com\": [0, 0, 0.1]}\n";
  std::ofstream(trace) << "t,m,mcx\n0.1,1.0,0.1\n0.2,abc,0.1\n";
  CliRun r = Heft("report " + result + " --trace " + trace + " -o " + out);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("heft report: error: " + trace + ":3: column 'm': not a number: 'abc'"), std::string::npos)
      << r.out;
  std::ofstream(trace) << "t,m,mcx\n0.1,1.0,0.1\n0.2,1.0\n";
  r = Heft("report " + result + " --trace " + trace + " -o " + out);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find(trace + ":3: 2 fields, the header has 3"), std::string::npos) << r.out;
  std::ofstream(trace) << "t,mass\n0.1,1.0\n";
  r = Heft("report " + result + " --trace " + trace + " -o " + out);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find(trace + ": the trace has no column 'm'"), std::string::npos) << r.out;
  std::ofstream(result) << "{\"mass\": 1.0,";
  r = Heft("report " + result + " -o " + out);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find(result + ": not a valid JSON result JSON"), std::string::npos) << r.out;
  // A number beyond double range is bad JSON input like any other: the message names the file.
  std::ofstream(result) << "{\"method\": \"batch\", \"mass\": 1e400, \"com\": [0, 0, 0.1]}\n";
  r = Heft("report " + result + " -o " + out);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find(result + ": not a valid JSON result JSON"), std::string::npos) << r.out;
  r = Heft("report " + Tmp("no_such.json") + " -o " + out);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find(Tmp("no_such.json") + ": cannot open the result JSON"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_EQ(Heft("report -o " + out).code, 2);        // RESULT is required
  EXPECT_EQ(Heft("report " + result).code, 2);        // so is -o
}

/// The `<svg>` chart whose title is `title`.
std::string ChartSvg(const std::string& html, const std::string& title) {
  const std::size_t at = html.find(">" + title + "</text>");
  if (at == std::string::npos) return "";
  const std::size_t begin = html.rfind("<svg", at), end = html.find("</svg>", at);
  return html.substr(begin, end - begin);
}

/// The numbers of an SVG path's d attribute as (x, y) pairs.
std::vector<std::pair<double, double>> PathPoints(const std::string& d) {
  std::vector<std::pair<double, double>> out;
  std::string clean;
  for (const char c : d) clean += (c == 'M' || c == 'L' || c == 'Z') ? ' ' : c;
  std::istringstream in(clean);
  double x = 0, y = 0;
  while (in >> x >> y) out.emplace_back(x, y);
  return out;
}

/// The d attribute of the first <path> of `svg` whose tag contains `attr` and whose <title> is `title`.
std::string PathD(const std::string& svg, const std::string& attr, const std::string& title) {
  for (std::size_t p = svg.find("<path"); p != std::string::npos; p = svg.find("<path", p + 1)) {
    const std::size_t close = svg.find('>', p);
    const std::string tag = svg.substr(p, close - p);
    if (tag.find(attr) == std::string::npos) continue;
    if (svg.compare(close + 1, 7 + title.size(), "<title>" + title) != 0) continue;
    const std::size_t d = tag.find(" d=\"");
    return tag.substr(d + 4, tag.find('"', d + 4) - d - 4);
  }
  return "";
}

/// The linear map from pixels to data values of one axis, fitted through its tick labels (the
/// label's text is the value; y labels sit 4 px below their grid line).
struct AxisMap {
  double a = 0, b = 0;  // value = a + b * px
  int ticks = 0;
  double operator()(double px) const { return a + b * px; }
};

AxisMap FitTicks(const std::string& svg, char axis) {
  const std::string key = std::string("<text class=\"tick ") + axis + "\" x=\"";
  std::vector<std::pair<double, double>> pv;
  for (std::size_t p = svg.find(key); p != std::string::npos; p = svg.find(key, p + 1)) {
    const double x = std::stod(svg.substr(p + key.size()));
    const std::size_t yq = svg.find("y=\"", p + key.size());
    const double y = std::stod(svg.substr(yq + 3));
    const std::size_t gt = svg.find('>', p), lt = svg.find('<', gt);
    pv.emplace_back(axis == 'x' ? x : y - 4.0, std::stod(svg.substr(gt + 1, lt - gt - 1)));
  }
  AxisMap m;
  m.ticks = static_cast<int>(pv.size());
  if (pv.size() < 2) return m;
  m.b = (pv.back().second - pv.front().second) / (pv.back().first - pv.front().first);
  m.a = pv.front().second - m.b * pv.front().first;
  return m;
}

TEST(CliReport, BandsAreTwoSigmaTheTruthAndTheChangeMarkersSitWhereTheFilesSay) {
  // A trace of 3001 rows (more than a chart draws, so lines and bands are thinned):
  // m(t) = 2 + 0.1 t kg with std_m = 0.05 kg; a change at 1.2 s after which the truth is 2.15 kg.
  const std::string result = Tmp("report_geom.json"), trace = Tmp("report_geom_trace.csv");
  const std::string truth = Tmp("report_geom_truth.json"), out = Tmp("report_geom.html");
  std::ofstream(result) << "{\"method\": \"rls\", \"mass\": 2.3, \"changes\": [{\"t\": 1.2, \"change\": \"swap\", "
                           "\"t_alarm\": 1.25, \"mass_before\": 2.1, \"mass_after\": 2.3}], "
                           "\"change_detection\": {\"estimate_from_t\": 1.2}}\n";
  std::ofstream(truth) << "{\"mass\": 2.15, \"parameters\": [2.15, 0, 0, 0, 0, 0, 0, 0, 0, 0]}\n";
  {
    std::ofstream f(trace);
    f << "t,m,std_m\n";
    for (int i = 0; i <= 3000; ++i) {
      const double t = 0.001 * i;
      f << t << "," << 2.0 + 0.1 * t << ",0.05\n";
    }
  }
  const CliRun r = Heft("report " + result + " --trace " + trace + " --truth " + truth + " -o " + out);
  ASSERT_EQ(r.code, 0) << r.out;
  const std::string svg = ChartSvg(SlurpReport(out), "mass m");
  ASSERT_FALSE(svg.empty());
  const AxisMap tx = FitTicks(svg, 'x'), my = FitTicks(svg, 'y');
  ASSERT_GE(tx.ticks, 3);
  ASSERT_GE(my.ticks, 3);
  const double value_per_px = std::abs(my.b), time_per_px = std::abs(tx.b);

  // The estimate: every drawn vertex on m(t), and thinned (at most about 1200 of 3001).
  const auto line = PathPoints(PathD(svg, "fill=\"none\"", "estimate"));
  ASSERT_GT(line.size(), 500u);
  EXPECT_LE(line.size(), 1300u);
  for (const auto& [px, py] : line) EXPECT_NEAR(my(py), 2.0 + 0.1 * tx(px), 0.02 * value_per_px) << px << " " << py;
  EXPECT_NEAR(tx(line.front().first), 0.0, 0.02 * time_per_px);
  EXPECT_NEAR(tx(line.back().first), 3.0, 0.02 * time_per_px);

  // The band: forwards along m + 2σ, back along m − 2σ; thinned to its envelope per bucket of
  // rows, so at most a bucket's slope (a few rows of 0.1 kg/s) wider than ±2σ, never narrower.
  const auto band = PathPoints(PathD(svg, "stroke=\"none\"", "±2σ"));
  ASSERT_GT(band.size(), 500u);
  ASSERT_EQ(band.size() % 2, 0u);
  const double slack = 0.1 * 0.001 * 4 + 0.02 * value_per_px;  // <= 3 rows per bucket of 3001 into 1200
  for (std::size_t i = 0; i < band.size(); ++i) {
    const double t = tx(band[i].first), v = my(band[i].second), m = 2.0 + 0.1 * t;
    if (i < band.size() / 2) {
      EXPECT_GE(v, m + 0.1 - 0.02 * value_per_px) << "upper bound at t = " << t;
      EXPECT_LE(v, m + 0.1 + slack) << "upper bound at t = " << t;
    } else {
      EXPECT_LE(v, m - 0.1 + 0.02 * value_per_px) << "lower bound at t = " << t;
      EXPECT_GE(v, m - 0.1 - slack) << "lower bound at t = " << t;
    }
  }

  // The truth: from the last change (estimate_from_t = 1.2 s) to the end, at 2.15 kg.
  const auto truth_line = PathPoints(PathD(svg, "fill=\"none\"", "truth (after the last change)"));
  ASSERT_EQ(truth_line.size(), 2u);
  EXPECT_NEAR(tx(truth_line[0].first), 1.2, 0.02 * time_per_px);
  EXPECT_NEAR(tx(truth_line[1].first), 3.0, 0.02 * time_per_px);
  EXPECT_NEAR(my(truth_line[0].second), 2.15, 0.02 * value_per_px);
  // The change: a vertical line at 1.2 s.
  const std::size_t marker = svg.find("<title>detected change</title></line>");
  ASSERT_NE(marker, std::string::npos);
  const std::size_t tag = svg.rfind("<line x1=\"", marker);
  EXPECT_NEAR(tx(std::stod(svg.substr(tag + 10))), 1.2, 0.02 * time_per_px);
  EXPECT_NE(r.out.find("no res_ columns"), std::string::npos) << r.out;
}

TEST(CliReport, DemoWritesAReport) {
  const std::string dir = Tmp("report_demo");
  fs::remove_all(dir);
  const CliRun r = Heft("demo --out-dir " + dir + " --duration 2 --design-evals 20 -q");
  ASSERT_EQ(r.code, 0) << r.out;
  const std::string html = SlurpReport(dir + "/report.html");
  EXPECT_NE(html.find("<h1>heft demo: ur5e carrying the Hammer"), std::string::npos) << html.substr(0, 800);
  EXPECT_GE(CountReport(html, "<svg"), 18u);
  EXPECT_EQ(html.find("<script"), std::string::npos);
}

}  // namespace
