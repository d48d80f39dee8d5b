#include "convergence_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace heft::cli {

namespace {

std::string Format(const char* format, double a) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, a);
  return buf;
}

std::string Num(double v) { return Format("%.2f", v); }

/// A tick label: plain for ordinary magnitudes, 1e-5 style beyond them.
std::string TickLabel(double v) {
  if (v == 0.0) return "0";
  const double a = std::abs(v);
  if (a >= 1e-3 && a < 1e5) return Format("%.6g", v);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  std::string s(buf);  // e.g. 1e-05 -> 1e-5, 1e+06 -> 1e6
  const std::size_t e = s.find('e');
  if (e != std::string::npos) {
    std::string mantissa = s.substr(0, e), exponent = s.substr(e + 1);
    const bool negative = !exponent.empty() && exponent[0] == '-';
    if (!exponent.empty() && (exponent[0] == '-' || exponent[0] == '+')) exponent.erase(0, 1);
    while (exponent.size() > 1 && exponent[0] == '0') exponent.erase(0, 1);
    s = mantissa + "e" + (negative ? "-" : "") + exponent;
  }
  return s;
}

bool Drawable(double v, bool log) { return std::isfinite(v) && (!log || v > 0.0); }

/// An axis: the drawn range in the transformed coordinate (log10 on a logarithmic axis) and the ticks.
struct Axis {
  bool log = false;
  double lo = 0.0, hi = 1.0;          // transformed
  std::vector<double> ticks;          // data values
  std::vector<double> minor;          // data values (log axes: 2..9 times each decade)
  double Transform(double v) const { return log ? std::log10(v) : v; }
  double Fraction(double v) const { return (Transform(v) - lo) / (hi - lo); }
};

/// `pad` (>= 1) widens a logarithmic range by that factor at both ends before it is rounded.
Axis MakeAxis(double min, double max, bool log, double pad) {
  Axis a;
  a.log = log;
  if (!(min <= max)) {  // nothing to draw
    min = log ? 1.0 : 0.0;
    max = log ? 10.0 : 1.0;
  }
  if (log) {
    // The range: the data's, padded and widened to the nearest 1-2-5 values outside it.
    const auto snap_down = [](double v) {
      const double p = std::pow(10.0, std::floor(std::log10(v) + 1e-9));
      for (const double m : {5.0, 2.0, 1.0}) {
        if (m * p <= v * (1 + 1e-9)) return m * p;
      }
      return p;
    };
    const auto snap_up = [](double v) {
      const double p = std::pow(10.0, std::floor(std::log10(v) - 1e-9));
      for (const double m : {1.0, 2.0, 5.0, 10.0}) {
        if (m * p >= v * (1 - 1e-9)) return m * p;
      }
      return 10.0 * p;
    };
    double lo = snap_down(min / pad), hi = snap_up(max * pad);
    if (hi <= lo * 1.0001) hi = 10.0 * lo;
    a.lo = std::log10(lo);
    a.hi = std::log10(hi);
    const int d0 = static_cast<int>(std::floor(a.lo + 1e-9)), d1 = static_cast<int>(std::ceil(a.hi - 1e-9));
    const bool fine = d1 - d0 <= 4;               // few decades: label 1, 2 and 5 of each
    const int step = (d1 - d0) > 10 ? 2 : 1;      // many: every other decade
    const auto inside = [&](double v) { return std::log10(v) >= a.lo - 1e-9 && std::log10(v) <= a.hi + 1e-9; };
    for (int d = d0; d <= d1; ++d) {
      const double p = std::pow(10.0, d);
      for (int k = 1; k <= 9; ++k) {
        const double v = k * p;
        if (!inside(v)) continue;
        if (k == 1 && (d - d0) % step == 0) {
          a.ticks.push_back(v);
        } else if (fine && (k == 2 || k == 5)) {
          a.ticks.push_back(v);
        } else if (d1 - d0 <= 8) {
          a.minor.push_back(v);
        }
      }
    }
    return a;
  }
  if (max - min <= 0.0) {
    const double pad = min == 0.0 ? 1.0 : 0.1 * std::abs(min);
    min -= pad;
    max += pad;
  }
  const double raw = (max - min) / 5.0;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  double step = 10.0 * p;
  for (const double m : {1.0, 2.0, 5.0}) {
    if (m * p >= raw) {
      step = m * p;
      break;
    }
  }
  a.lo = std::floor(min / step + 1e-9) * step;
  a.hi = std::ceil(max / step - 1e-9) * step;
  for (double v = a.lo; v <= a.hi + 0.5 * step; v += step) a.ticks.push_back(std::abs(v) < 1e-12 * step ? 0.0 : v);
  return a;
}

void Range(const std::vector<double>& values, bool log, double& min, double& max) {
  for (const double v : values) {
    if (!Drawable(v, log)) continue;
    min = std::min(min, v);
    max = std::max(max, v);
  }
}


/// Where a panel goes inside its SVG.
struct PanelGeometry {
  double left = 86;     // plot area
  double y0 = 0;
  double plot_w = 0;
  double plot_h = 0;
  double title_y = 0;   // baseline of the panel title
  double legend_y = 0;  // baseline of the first legend row (legend_above)
  double y_title_x = 22;
  double width = 0;     // of the whole SVG
};

struct LegendEntry {
  enum Kind { kLine, kDashed, kBand } kind;
  std::string label, color;
};

std::vector<LegendEntry> LegendEntries(const LineChart& c, const ChartExtras& ex) {
  std::vector<LegendEntry> out;
  for (const PlotSeries& s : c.series) out.push_back({LegendEntry::kLine, s.label, s.color});
  for (const PlotBand& b : ex.bands) {
    if (!b.label.empty()) out.push_back({LegendEntry::kBand, b.label, b.color});
  }
  for (const PlotReference& r : c.references) out.push_back({LegendEntry::kDashed, r.label, r.color});
  for (const PlotMarker& m : ex.markers) {
    bool seen = m.label.empty();
    for (const LegendEntry& e : out) seen = seen || (e.kind == LegendEntry::kDashed && e.label == m.label);
    if (!seen) out.push_back({LegendEntry::kDashed, m.label, m.color});
  }
  return out;
}

double LegendTextWidth(const std::string& label) {
  // Counts UTF-8 code points (a multi-byte character is one glyph), about 6.6 px each at 11-12 px.
  std::size_t glyphs = 0;
  for (const char ch : label) glyphs += (static_cast<unsigned char>(ch) & 0xC0) != 0x80;
  return 6.6 * static_cast<double>(glyphs);
}

/// The legend laid out in rows of at most `available` px: the row of each entry and its x offset.
std::vector<std::pair<int, double>> LegendRows(const std::vector<LegendEntry>& entries, double available) {
  std::vector<std::pair<int, double>> at;
  int row = 0;
  double x = 0;
  for (const LegendEntry& e : entries) {
    const double w = 30 + LegendTextWidth(e.label) + 14;
    if (x > 0 && x + w > available) {
      ++row;
      x = 0;
    }
    at.emplace_back(row, x);
    x += w;
  }
  return at;
}

std::string LegendSwatch(const LegendEntry& e, double x, double y) {
  if (e.kind == LegendEntry::kBand) {
    return "<rect x=\"" + Num(x) + "\" y=\"" + Num(y - 9) + "\" width=\"26\" height=\"10\" fill=\"" + EscapeXml(e.color) +
           "\" fill-opacity=\"0.18\" stroke=\"" + EscapeXml(e.color) + "\" stroke-opacity=\"0.4\"/>\n";
  }
  return "<line x1=\"" + Num(x) + "\" y1=\"" + Num(y - 4) + "\" x2=\"" + Num(x + 26) + "\" y2=\"" + Num(y - 4) +
         "\" stroke=\"" + EscapeXml(e.color) + (e.kind == LegendEntry::kDashed
                                                 ? "\" stroke-width=\"1.2\" stroke-dasharray=\"6 4\"/>\n"
                                                 : "\" stroke-width=\"1.6\"/>\n");
}

void AppendPanel(std::string& svg, const LineChart& c, const ChartExtras& ex, const PanelGeometry& g,
                 const std::string& clip) {
  const double left = g.left, y0 = g.y0, plot_w = g.plot_w, plot_h = g.plot_h;
  double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin;
  double ymin = xmin, ymax = -xmin;
  for (const PlotSeries& s : c.series) {
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!Drawable(s.x[i], c.log_x) || !Drawable(s.y[i], c.log_y)) continue;
      xmin = std::min(xmin, s.x[i]);
      xmax = std::max(xmax, s.x[i]);
    }
    std::vector<double> ys;
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (Drawable(s.x[i], c.log_x)) ys.push_back(s.y[i]);
    }
    Range(ys, c.log_y, ymin, ymax);
  }
  for (const PlotReference& r : c.references) Range({r.y}, c.log_y, ymin, ymax);
  const bool fixed_y = std::isfinite(ex.y_min) && std::isfinite(ex.y_max) && ex.y_min < ex.y_max &&
                       Drawable(ex.y_min, c.log_y);
  if (fixed_y) {
    ymin = ex.y_min;
    ymax = ex.y_max;
  }
  const Axis ax = MakeAxis(xmin, xmax, c.log_x, 1.0);
  const Axis ay = MakeAxis(ymin, ymax, c.log_y, fixed_y ? 1.0 : 1.15);  // room above a threshold at the top
  const auto px = [&](double x) { return left + plot_w * ax.Fraction(x); };
  const auto py = [&](double y) { return y0 + plot_h * (1.0 - ay.Fraction(y)); };

  svg += "<g>\n";
  svg += "<text x=\"" + Num(left + plot_w / 2) + "\" y=\"" + Num(g.title_y) +
         "\" text-anchor=\"middle\" font-size=\"13\" font-weight=\"bold\">" + EscapeXml(c.title) + "</text>\n";
  // Grid and ticks.
  for (const double t : ay.minor) {
    if (ay.Fraction(t) < 0 || ay.Fraction(t) > 1) continue;
    svg += "<line x1=\"" + Num(left) + "\" y1=\"" + Num(py(t)) + "\" x2=\"" + Num(left + plot_w) + "\" y2=\"" +
           Num(py(t)) + "\" stroke=\"#f0f0f0\"/>\n";
  }
  for (const double t : ax.minor) {
    if (ax.Fraction(t) < 0 || ax.Fraction(t) > 1) continue;
    svg += "<line x1=\"" + Num(px(t)) + "\" y1=\"" + Num(y0) + "\" x2=\"" + Num(px(t)) + "\" y2=\"" +
           Num(y0 + plot_h) + "\" stroke=\"#f0f0f0\"/>\n";
  }
  for (const double t : ay.ticks) {
    svg += "<line x1=\"" + Num(left) + "\" y1=\"" + Num(py(t)) + "\" x2=\"" + Num(left + plot_w) + "\" y2=\"" +
           Num(py(t)) + "\" stroke=\"#d8d8d8\"/>\n";
    svg += "<text class=\"tick y\" x=\"" + Num(left - 6) + "\" y=\"" + Num(py(t) + 4) + "\" text-anchor=\"end\">" +
           EscapeXml(TickLabel(t)) + "</text>\n";
  }
  for (const double t : ax.ticks) {
    svg += "<line x1=\"" + Num(px(t)) + "\" y1=\"" + Num(y0) + "\" x2=\"" + Num(px(t)) + "\" y2=\"" +
           Num(y0 + plot_h) + "\" stroke=\"#d8d8d8\"/>\n";
    svg += "<text class=\"tick x\" x=\"" + Num(px(t)) + "\" y=\"" + Num(y0 + plot_h + 16) +
           "\" text-anchor=\"middle\">" + EscapeXml(TickLabel(t)) + "</text>\n";
  }
  svg += "<rect x=\"" + Num(left) + "\" y=\"" + Num(y0) + "\" width=\"" + Num(plot_w) + "\" height=\"" + Num(plot_h) +
         "\" fill=\"none\" stroke=\"black\"/>\n";
  // Axis titles.
  svg += "<text class=\"x-title\" x=\"" + Num(left + plot_w / 2) + "\" y=\"" + Num(y0 + plot_h + 36) +
         "\" text-anchor=\"middle\">" + EscapeXml(c.x_label) + "</text>\n";
  const double ly = y0 + plot_h / 2;
  svg += "<text class=\"y-title\" x=\"" + Num(g.y_title_x) + "\" y=\"" + Num(ly) +
         "\" text-anchor=\"middle\" transform=\"rotate(-90 " + Num(g.y_title_x) + " " + Num(ly) + ")\">" +
         EscapeXml(c.y_label) + "</text>\n";
  // Data, clipped to the plot area.
  svg += "<clipPath id=\"" + clip + "\"><rect x=\"" + Num(left) + "\" y=\"" + Num(y0) + "\" width=\"" + Num(plot_w) +
         "\" height=\"" + Num(plot_h) + "\"/></clipPath>\n";
  for (const PlotBand& b : ex.bands) {
    // One closed polygon per run of drawable points: along hi forwards, back along lo.
    std::string d;
    std::size_t i = 0;
    const auto ok = [&](std::size_t k) {
      return Drawable(b.x[k], c.log_x) && Drawable(b.lo[k], c.log_y) && Drawable(b.hi[k], c.log_y);
    };
    while (i < b.x.size()) {
      if (!ok(i)) {
        ++i;
        continue;
      }
      std::size_t j = i;
      while (j < b.x.size() && ok(j)) ++j;
      d += (d.empty() ? "M" : " M") + Num(px(b.x[i])) + " " + Num(py(b.hi[i]));
      for (std::size_t k = i + 1; k < j; ++k) d += " L" + Num(px(b.x[k])) + " " + Num(py(b.hi[k]));
      for (std::size_t k = j; k-- > i;) d += " L" + Num(px(b.x[k])) + " " + Num(py(b.lo[k]));
      d += " Z";
      i = j;
    }
    if (d.empty()) continue;
    svg += "<path clip-path=\"url(#" + clip + ")\" fill=\"" + EscapeXml(b.color) +
           "\" fill-opacity=\"0.18\" stroke=\"none\" d=\"" + d + "\"><title>" + EscapeXml(b.label) + "</title></path>\n";
  }
  for (const PlotReference& r : c.references) {
    if (!Drawable(r.y, c.log_y)) continue;
    svg += "<line x1=\"" + Num(left) + "\" y1=\"" + Num(py(r.y)) + "\" x2=\"" + Num(left + plot_w) + "\" y2=\"" +
           Num(py(r.y)) + "\" stroke=\"" + EscapeXml(r.color) + "\" stroke-width=\"1.2\" stroke-dasharray=\"6 4\"/>\n";
  }
  for (const PlotMarker& m : ex.markers) {
    if (!Drawable(m.x, c.log_x) || ax.Fraction(m.x) < 0 || ax.Fraction(m.x) > 1) continue;
    svg += "<line x1=\"" + Num(px(m.x)) + "\" y1=\"" + Num(y0) + "\" x2=\"" + Num(px(m.x)) + "\" y2=\"" +
           Num(y0 + plot_h) + "\" stroke=\"" + EscapeXml(m.color) +
           "\" stroke-width=\"1.4\" stroke-dasharray=\"6 4\"><title>" + EscapeXml(m.label) + "</title></line>\n";
  }
  for (const PlotSeries& s : c.series) {
    std::string d;
    bool pen_down = false;
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!Drawable(s.x[i], c.log_x) || !Drawable(s.y[i], c.log_y)) {
        pen_down = false;
        continue;
      }
      d += (pen_down ? " L" : (d.empty() ? "M" : " M")) + Num(px(s.x[i])) + " " + Num(py(s.y[i]));
      pen_down = true;
    }
    svg += "<path clip-path=\"url(#" + clip + ")\" fill=\"none\" stroke=\"" + EscapeXml(s.color) +
           "\" stroke-width=\"1.6\" stroke-linejoin=\"round\" d=\"" + d + "\"><title>" + EscapeXml(s.label) +
           "</title></path>\n";
  }
  const std::vector<LegendEntry> entries = LegendEntries(c, ex);
  if (!entries.empty() && ex.legend_above) {
    const auto at = LegendRows(entries, g.width - 16);
    for (std::size_t i = 0; i < entries.size(); ++i) {
      const double x = 8 + at[i].second, y = g.legend_y + 15.0 * at[i].first;
      svg += LegendSwatch(entries[i], x, y);
      svg += "<text x=\"" + Num(x + 30) + "\" y=\"" + Num(y) + "\">" + EscapeXml(entries[i].label) + "</text>\n";
    }
  } else if (!entries.empty()) {
    // Top right inside the plot area.
    double longest = 0;
    for (const LegendEntry& e : entries) longest = std::max(longest, static_cast<double>(e.label.size()));
    const double lw = 44 + 7.0 * longest, lh = 8 + 17.0 * static_cast<double>(entries.size());
    const double lx = left + plot_w - lw - 8, lyy = y0 + 8;
    svg += "<rect x=\"" + Num(lx) + "\" y=\"" + Num(lyy) + "\" width=\"" + Num(lw) + "\" height=\"" + Num(lh) +
           "\" fill=\"white\" fill-opacity=\"0.85\" stroke=\"#999999\"/>\n";
    double ey = lyy + 16;
    for (const LegendEntry& e : entries) {
      svg += LegendSwatch(e, lx + 8, ey);
      svg += "<text x=\"" + Num(lx + 40) + "\" y=\"" + Num(ey) + "\">" + EscapeXml(e.label) + "</text>\n";
      ey += 17;
    }
  }
  svg += "</g>\n";
}

void CheckLengths(const LineChart& c, const ChartExtras& ex) {
  for (const PlotSeries& s : c.series) {
    if (s.x.size() != s.y.size()) {
      throw std::invalid_argument("RenderLineChartsSvg: series '" + s.label + "' has " + std::to_string(s.x.size()) +
                                  " x values and " + std::to_string(s.y.size()) + " y values");
    }
  }
  for (const PlotBand& b : ex.bands) {
    if (b.x.size() != b.lo.size() || b.x.size() != b.hi.size()) {
      throw std::invalid_argument("RenderChartSvgElement: band '" + b.label + "' has " + std::to_string(b.x.size()) +
                                  " x values, " + std::to_string(b.lo.size()) + " lower and " +
                                  std::to_string(b.hi.size()) + " upper bounds");
    }
  }
}

}  // namespace

std::string RenderLineChartsSvg(const std::string& title, const std::vector<LineChart>& charts, int width,
                                int panel_height) {
  if (charts.empty()) throw std::invalid_argument("RenderLineChartsSvg: no charts");
  const ChartExtras none;
  for (const LineChart& c : charts) CheckLengths(c, none);
  const double left = 86, right = 24, top = 48;
  const double plot_w = width - left - right;
  const double plot_h = panel_height - 78.0;  // panel title above, ticks and x label below
  const double height = top + panel_height * static_cast<double>(charts.size()) + 8;

  std::string svg;
  svg += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  svg += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + std::to_string(width) + "\" height=\"" +
         Num(height) + "\" viewBox=\"0 0 " + std::to_string(width) + " " + Num(height) +
         "\" font-family=\"sans-serif\" font-size=\"12\">\n";
  svg += "<rect x=\"0\" y=\"0\" width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  svg += "<text x=\"" + Num(width / 2.0) + "\" y=\"26\" text-anchor=\"middle\" font-size=\"16\" font-weight=\"bold\">" +
         EscapeXml(title) + "</text>\n";
  for (std::size_t p = 0; p < charts.size(); ++p) {
    PanelGeometry g;
    g.left = left;
    g.y0 = top + panel_height * static_cast<double>(p) + 22;  // top of the plot area
    g.plot_w = plot_w;
    g.plot_h = plot_h;
    g.title_y = g.y0 - 8;
    g.width = width;
    AppendPanel(svg, charts[p], none, g, "plot" + std::to_string(p));
  }
  svg += "</svg>\n";
  return svg;
}

std::string RenderChartSvgElement(const LineChart& chart, const ChartExtras& extras, int width, int height,
                                  const std::string& id) {
  CheckLengths(chart, extras);
  PanelGeometry g;
  g.width = width;
  g.left = 74;
  g.y_title_x = 14;
  g.plot_w = width - g.left - 14;
  g.title_y = 16;
  double top = 28;
  if (extras.legend_above) {
    const std::vector<LegendEntry> entries = LegendEntries(chart, extras);
    const auto at = LegendRows(entries, width - 16);
    const int rows = at.empty() ? 0 : at.back().first + 1;
    g.legend_y = 34;
    top = 30 + 15.0 * rows;
  }
  g.y0 = top;
  g.plot_h = height - top - 44;  // ticks and the x title below
  if (g.plot_h < 40 || g.plot_w < 40) throw std::invalid_argument("RenderChartSvgElement: the chart is too small");
  std::string svg = "<svg xmlns=\"http://www.w3.org/2000/svg\" id=\"" + EscapeXml(id) + "\" width=\"" +
                    std::to_string(width) + "\" height=\"" + std::to_string(height) + "\" viewBox=\"0 0 " +
                    std::to_string(width) + " " + std::to_string(height) +
                    "\" font-family=\"sans-serif\" font-size=\"11\" role=\"img\">\n";
  svg += "<rect x=\"0\" y=\"0\" width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  AppendPanel(svg, chart, extras, g, id + "-clip");
  svg += "</svg>\n";
  return svg;
}

std::string EscapeXml(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

}  // namespace heft::cli
