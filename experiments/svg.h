// A small SVG writer for the report's figures: line plots with filled bands (learning curves,
// performance profiles) and interval plots (aggregate IQM with confidence intervals), with axes,
// "nice" ticks (1, 2, 5 × 10^k steps), labels and a legend. Text is XML-escaped. The output is a
// pure function of the input (fixed-precision coordinates), so the same data give the same bytes.
//
// Structure a test can count: each series with at least one finite point is one
// <path class="curve">, each band one <path class="band">, each interval row one
// <line class="interval"> and one <circle class="estimate">.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace mnemo::experiments {

struct PlotSeries {
  std::string label;                     // legend text
  std::string color = "#1f77b4";         // any SVG colour
  std::vector<double> x, y;              // same size; non-finite points break the line
  std::vector<double> band_lo, band_hi;  // empty, or the size of x: a filled band under the line
  bool dashed = false;
};

struct LinePlot {
  std::string title, x_label, y_label;
  std::vector<PlotSeries> series;
  double width = 720.0;   // pixels, legend included
  double height = 420.0;  // pixels
  // Throws InvalidArgument naming the series and the field when sizes disagree or the size is bad.
  void Validate() const;
};

struct IntervalRow {
  std::string label;
  std::string color = "#1f77b4";
  double estimate = 0.0, lo = 0.0, hi = 0.0;  // lo <= hi, all finite
};

struct IntervalPlot {
  std::string title, x_label;
  std::vector<IntervalRow> rows;
  double width = 720.0;
  void Validate() const;
};

std::string RenderLinePlot(const LinePlot& plot);
std::string RenderIntervalPlot(const IntervalPlot& plot);

// &, <, >, " and ' as entities; other control characters than \t \n \r dropped (not valid XML).
std::string EscapeXml(std::string_view text);

// Ticks covering [lo, hi] with a step of 1, 2 or 5 × 10^k giving about `target` ticks (Heckbert,
// "Nice numbers for graph labels", Graphics Gems 1990). Every tick lies in [lo, hi]; lo == hi gives
// that one value.
std::vector<double> NiceTicks(double lo, double hi, int target);

// The colours of the figures, one per series index (a colour-blind-safe palette, Okabe & Ito).
const std::string& PaletteColor(std::size_t index);

}  // namespace mnemo::experiments
