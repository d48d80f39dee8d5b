#pragma once
// A small, dependency-free SVG line-chart writer for the command line (heft demo's convergence
// plot, heft report's charts). The output is self-contained SVG: no scripts, no external
// resources, no fonts beyond the generic families; a browser shows it as it is.
#include <limits>
#include <string>
#include <vector>

namespace heft::cli {

/// One line of a chart: the points (x[i], y[i]). A point that cannot be drawn (NaN or infinite, or
/// not positive on a logarithmic axis) breaks the line there. Drawn as one SVG <path>.
struct PlotSeries {
  std::string label;               ///< shown in the legend
  std::vector<double> x, y;        ///< same length
  std::string color = "#1f77b4";   ///< any SVG colour
};

/// A horizontal reference line across the panel (a threshold), drawn dashed with its label.
struct PlotReference {
  double y = 0.0;
  std::string label;
  std::string color = "#d62728";
};

/// One panel: a line chart with labelled axes (put the unit in the label), tick labels and a
/// legend. The axis ranges cover every drawable point and reference line; a logarithmic axis gets a
/// tick at every power of ten, a linear one 1-2-5 steps.
struct LineChart {
  std::string title;
  std::string x_label;             ///< e.g. "time (s)"
  std::string y_label;             ///< e.g. "mass error (%)"
  bool log_x = false;
  bool log_y = false;
  std::vector<PlotSeries> series;
  std::vector<PlotReference> references;
};

/// A shaded band from lo[i] to hi[i] at x[i] (e.g. an estimate's ±2σ), drawn under the lines. A
/// point with a bound that cannot be drawn breaks the band there.
struct PlotBand {
  std::string label;               ///< shown in the legend
  std::vector<double> x, lo, hi;   ///< same length
  std::string color = "#1f77b4";   ///< filled with opacity 0.18
};

/// A vertical line at `x` across the panel (an event such as a detected payload change), dashed.
struct PlotMarker {
  double x = 0.0;
  std::string label;               ///< shown in the legend (markers of one label share an entry)
  std::string color = "#ff7f0e";
};

/// What a chart may have beyond LineChart's lines: bands, event markers, a fixed y range, and where
/// the legend goes.
struct ChartExtras {
  std::vector<PlotBand> bands;
  std::vector<PlotMarker> markers;
  /// The y range when both are finite (data outside it is clipped); else it covers the data.
  double y_min = std::numeric_limits<double>::quiet_NaN();
  double y_max = std::numeric_limits<double>::quiet_NaN();
  bool legend_above = false;       ///< one row between the title and the plot instead of inside it
};

/// One chart as a standalone `<svg>` element (no XML declaration), for inlining in an HTML page,
/// `width` by `height` px. Element ids start with `id` (must be unique within the page). Axis
/// titles carry class "x-title" / "y-title", tick labels class "tick x" / "tick y".
/// @throws std::invalid_argument for a series or band whose vectors differ in length.
std::string RenderChartSvgElement(const LineChart& chart, const ChartExtras& extras, int width, int height,
                                  const std::string& id);

/// The charts stacked top to bottom under `title`, as SVG text (`width` by about
/// `panel_height` per chart, in px). Text is XML-escaped.
/// @throws std::invalid_argument for a series whose x and y differ in length, or no charts.
std::string RenderLineChartsSvg(const std::string& title, const std::vector<LineChart>& charts, int width = 820,
                                int panel_height = 270);

/// `text` with the five XML special characters (& < > " ') replaced by entities: safe inside SVG
/// and HTML text and attribute values.
std::string EscapeXml(const std::string& text);

}  // namespace heft::cli
