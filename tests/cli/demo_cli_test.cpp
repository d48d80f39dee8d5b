// heft demo, run as a user runs it: a short run writes every file; the plot is a well-formed,
// self-contained SVG with a line per panel and labelled axes; the estimate agrees with the truth the
// demo wrote; the convergence table's final row is what the result JSON and the truth JSON give
// when compared here, independently of the demo's own arithmetic; bad input exits 1 or 2.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli/cli_support.hpp"

namespace {

std::string DemoText(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream f(path);
  return nlohmann::json::parse(f);
}

std::size_t Count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + what.size())) ++n;
  return n;
}

/// Checks that every element is closed in order (a stack of tag names), that attribute quotes
/// balance inside each tag and that text holds no bare '<' or '&' outside an entity: an XML
/// well-formedness check for the subset the plot uses (no CDATA, comments or doctype).
std::string XmlProblem(const std::string& s) {
  std::vector<std::string> open;
  std::size_t i = 0;
  while (i < s.size()) {
    if (s[i] == '&') {
      const std::size_t semi = s.find(';', i);
      const std::string entity = semi == std::string::npos ? "" : s.substr(i, semi - i + 1);
      if (entity != "&amp;" && entity != "&lt;" && entity != "&gt;" && entity != "&quot;" && entity != "&apos;") {
        return "bare '&' at " + std::to_string(i);
      }
      i = semi + 1;
      continue;
    }
    if (s[i] != '<') {
      ++i;
      continue;
    }
    const std::size_t end = s.find('>', i);
    if (end == std::string::npos) return "unterminated tag at " + std::to_string(i);
    const std::string tag = s.substr(i + 1, end - i - 1);
    if (Count(tag, "\"") % 2 != 0) return "unbalanced quotes in <" + tag + ">";
    if (tag.find('<') != std::string::npos) return "'<' inside a tag at " + std::to_string(i);
    i = end + 1;
    if (tag.empty()) return "empty tag";
    if (tag[0] == '?') continue;  // the XML declaration
    if (tag[0] == '/') {
      const std::string name = tag.substr(1);
      if (open.empty() || open.back() != name) {
        return "</" + name + "> closes <" + (open.empty() ? std::string("nothing") : open.back()) + ">";
      }
      open.pop_back();
      continue;
    }
    if (tag.back() == '/') continue;  // self-closing
    open.push_back(tag.substr(0, tag.find_first_of(" \t\n")));
  }
  if (!open.empty()) return "<" + open.back() + "> never closed";
  return "";
}

struct Errors {
  double mass_pct, com_mm, inertia_pct;
};

/// The errors of result JSON `r` against truth JSON `t`, from their mass, com and inertia_com keys.
Errors Compare(const nlohmann::json& r, const nlohmann::json& t) {
  Errors e{};
  const double m = r["mass"].get<double>(), m_true = t["mass"].get<double>();
  e.mass_pct = 100.0 * std::abs(m - m_true) / m_true;
  double d2 = 0.0;
  for (int i = 0; i < 3; ++i) d2 += std::pow(r["com"][i].get<double>() - t["com"][i].get<double>(), 2);
  e.com_mm = 1000.0 * std::sqrt(d2);
  double num = 0.0, den = 0.0;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const double truth = t["inertia_com"][i][j].get<double>();
      num += std::pow(r["inertia_com"][i][j].get<double>() - truth, 2);
      den += truth * truth;
    }
  }
  e.inertia_pct = 100.0 * std::sqrt(num / den);
  return e;
}

TEST(CliDemo, TheXmlCheckFindsBrokenDocuments) {
  EXPECT_EQ(XmlProblem("<?xml version=\"1.0\"?>\n<svg a=\"1\"><g><path d=\"M0 0\"/><text>a &amp; b</text></g></svg>\n"), "");
  EXPECT_NE(XmlProblem("<svg><g></svg>"), "");
  EXPECT_NE(XmlProblem("<svg><g>"), "");
  EXPECT_NE(XmlProblem("<svg><text>a & b</text></svg>"), "");
  EXPECT_NE(XmlProblem("<svg><line x=\"1/></svg>"), "");
}

TEST(CliDemo, ShortRunWritesEveryFileAWellFormedPlotAndAnEstimateWithinOnePercent) {
  const std::string dir = Tmp("demo_short");
  std::filesystem::remove_all(dir);
  const CliRun r = Heft("demo --out-dir " + dir + " --duration 6 -q");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(r.out, "");  // -q: nothing but errors
  for (const char* name : {"log.csv", "truth.json", "result.json", "result_batch.json", "trace.csv",
                           "convergence.json", "convergence.svg", "trajectory.csv", "excitation.json"}) {
    EXPECT_TRUE(std::filesystem::exists(dir + "/" + name)) << name;
    if (std::filesystem::exists(dir + "/" + name)) {
      EXPECT_GT(std::filesystem::file_size(dir + "/" + name), 100u) << name;
    }
  }

  // The plot: one self-contained SVG document, three panels, one path per series, axis labels.
  const std::string svg = DemoText(dir + "/convergence.svg");
  EXPECT_EQ(Count(svg, "<svg"), 1u);
  EXPECT_EQ(Count(svg, "</svg>"), 1u);
  EXPECT_EQ(svg.find("</svg>"), svg.rfind("</svg>"));
  EXPECT_EQ(svg.substr(svg.size() - 7), "</svg>\n");
  EXPECT_EQ(XmlProblem(svg), "");
  EXPECT_EQ(svg.find("<script"), std::string::npos);
  EXPECT_EQ(svg.find("href"), std::string::npos);     // no external resources
  EXPECT_EQ(svg.find("http://", svg.find("xmlns") + 40), std::string::npos);
  for (const char* label : {"time (s", "mass error (%)", "COM error (mm)", "inertia error (%)", "1 % threshold",
                            "1 mm threshold", "5 % threshold", "heft demo"}) {
    EXPECT_NE(svg.find(label), std::string::npos) << label;
  }
  EXPECT_EQ(Count(svg, "<path"), 3u);  // mass, COM, inertia: one series each
  EXPECT_EQ(Count(svg, "stroke-dasharray"), 6u);  // the three thresholds and their legend entries
  // Every path carries a line through (nearly) every trace row with t > 0 (log time axis): the
  // trace has a row every 10 ms over 6 s.
  for (std::size_t p = svg.find("<path"); p != std::string::npos; p = svg.find("<path", p + 1)) {
    const std::size_t d = svg.find(" d=\"", p);
    const std::string path = svg.substr(d + 4, svg.find('"', d + 4) - d - 4);
    EXPECT_EQ(path[0], 'M');
    EXPECT_GT(Count(path, "L"), 500u);
  }

  // The estimate against the truth the demo wrote.
  const auto truth = ReadJson(dir + "/truth.json");
  const auto result = ReadJson(dir + "/result.json");
  const auto batch = ReadJson(dir + "/result_batch.json");
  EXPECT_EQ(result["method"], "rls");
  EXPECT_EQ(batch["method"], "batch");
  const double m_true = truth["mass"].get<double>();
  EXPECT_NEAR(m_true, 0.6897, 1e-9);  // the Hammer of the Workshop Tools Dataset
  EXPECT_NEAR(result["mass"].get<double>(), m_true, 0.01 * m_true);
  EXPECT_NEAR(batch["mass"].get<double>(), m_true, 0.01 * m_true);
  const Errors e = Compare(result, truth);
  std::printf("[ cli demo 6 s ] RLS: mass %.4f %%, COM %.4f mm, inertia %.3f %%\n", e.mass_pct, e.com_mm,
              e.inertia_pct);

  // The table's final row is the result JSON compared with the truth JSON.
  const auto conv = ReadJson(dir + "/convergence.json");
  const auto& fin = conv["final_rls"];
  EXPECT_NEAR(fin["mass_error_pct"].get<double>(), e.mass_pct, 1e-6 * e.mass_pct + 1e-12);
  EXPECT_NEAR(fin["com_error_mm"].get<double>(), e.com_mm, 1e-6 * e.com_mm + 1e-12);
  EXPECT_NEAR(fin["inertia_error_pct"].get<double>(), e.inertia_pct, 1e-6 * e.inertia_pct + 1e-12);
  // Rows at 0.5, 1, 2, 5 s (10 and 20 s are beyond a 6 s run).
  ASSERT_EQ(conv["table"].size(), 4u);
  EXPECT_DOUBLE_EQ(conv["table"][0]["t"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(conv["table"][3]["t"].get<double>(), 5.0);

  // The trace covers the run.
  const std::string trace = DemoText(dir + "/trace.csv");
  EXPECT_EQ(trace.rfind("t,m,mcx,mcy,mcz,Ixx", 0), 0u);
  const std::string last = trace.substr(trace.rfind('\n', trace.size() - 2) + 1);
  EXPECT_NEAR(std::stod(last), 6.0, 0.02);
}

TEST(CliDemo, PrintedTableEndsWithTheResultAgainstTheTruth) {
  const std::string dir = Tmp("demo_print");
  const CliRun r = Heft("demo --out-dir " + dir + " --duration 4 --seed 3");
  ASSERT_EQ(r.code, 0) << r.out;
  for (const char* text : {"Hammer", "ur5e", "nadeau-low", "condition number", "random start", "mass (%)", "COM (mm)",
                           "inertia (%)", "within for good", "convergence.svg"}) {
    EXPECT_NE(r.out.find(text), std::string::npos) << text << "\n" << r.out;
  }
  // The table's rows: 0.5, 1, 2 s and "end"; no 5 s row in a 4 s run.
  const std::size_t head = r.out.find("t (s)");
  ASSERT_NE(head, std::string::npos) << r.out;
  std::istringstream lines(r.out.substr(head));
  std::string line;
  std::getline(lines, line);
  std::vector<std::string> rows;
  while (std::getline(lines, line) && line.find("within") == std::string::npos) rows.push_back(line);
  ASSERT_EQ(rows.size(), 4u) << r.out;
  double t = 0.0;
  EXPECT_EQ(std::sscanf(rows[2].c_str(), "%lf", &t), 1);
  EXPECT_DOUBLE_EQ(t, 2.0);
  double end_t = 0, mass = 0, com = 0, inertia = 0;
  ASSERT_EQ(std::sscanf(rows[3].c_str(), " end %lf %lf %lf %lf", &end_t, &mass, &com, &inertia), 4) << rows[3];
  EXPECT_NEAR(end_t, 4.0, 0.5);
  const Errors e = Compare(ReadJson(dir + "/result.json"), ReadJson(dir + "/truth.json"));
  // Printed with 4, 4 and 3 decimals.
  EXPECT_NEAR(mass, e.mass_pct, 6e-5);
  EXPECT_NEAR(com, e.com_mm, 6e-5);
  EXPECT_NEAR(inertia, e.inertia_pct, 6e-4);
  std::printf("[ cli demo 4 s ] printed end row: mass %.4f %%, COM %.4f mm, inertia %.3f %%\n", mass, com, inertia);
}

TEST(CliDemo, BadInputExitsWithAMessage) {
  const std::string dir = Tmp("demo_bad");
  CliRun r = Heft("demo --tool sledgehammer --out-dir " + dir);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("heft demo: error: unknown workshop tool 'sledgehammer'"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("Hammer"), std::string::npos) << r.out;  // the message lists the tools
  r = Heft("demo --sensor no-such-sensor --out-dir " + dir);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("no-such-sensor"), std::string::npos) << r.out;
  r = Heft("demo --robot no-such-robot --out-dir " + dir);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("no-such-robot"), std::string::npos) << r.out;
  r = Heft("demo --duration 1 --out-dir " + dir);  // below the 2 s minimum: a usage error
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--duration"), std::string::npos) << r.out;
}

}  // namespace
