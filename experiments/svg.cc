#include "experiments/svg.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "core/errors.h"

namespace mnemo::experiments {

namespace {

// Fixed precision keeps the bytes stable and the files small.
std::string Num(double v) {
  if (std::fabs(v) < 0.005) v = 0.0;  // no "-0.00"
  return fmt::format("{:.2f}", v);
}

// A tick label: the shortest of {:g} with 6 significant digits.
std::string TickLabel(double v) {
  if (std::fabs(v) < 1e-12) v = 0.0;
  return fmt::format("{:.6g}", v);
}

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void Add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  // An empty or degenerate range grows to a unit-wide one around its value.
  void Settle() {
    if (lo > hi) lo = 0.0, hi = 1.0;
    if (lo == hi) {
      const double pad = lo == 0.0 ? 1.0 : std::fabs(lo) * 0.1;
      lo -= pad;
      hi += pad;
    }
  }
};

// Maps data coordinates to the pixel box [left, right] × [top, bottom] (y upwards).
struct Frame {
  double left, right, top, bottom;
  Range x, y;
  double Px(double v) const { return left + (v - x.lo) / (x.hi - x.lo) * (right - left); }
  double Py(double v) const { return bottom - (v - y.lo) / (y.hi - y.lo) * (bottom - top); }
};

const char* kFont = "font-family=\"sans-serif\"";

void Header(std::string& out, double width, double height) {
  out += fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" "
      "viewBox=\"0 0 {0} {1}\">\n",
      Num(width), Num(height));
  out +=
      fmt::format("<rect width=\"{}\" height=\"{}\" fill=\"white\"/>\n", Num(width), Num(height));
}

void Title(std::string& out, const std::string& title, double x) {
  if (title.empty()) return;
  out += fmt::format(
      "<text class=\"title\" x=\"{}\" y=\"20\" {} font-size=\"15\" "
      "text-anchor=\"middle\">{}</text>\n",
      Num(x), kFont, EscapeXml(title));
}

// Axes box, ticks with labels and grid lines, axis labels.
void Axes(std::string& out,
          const Frame& f,
          const std::string& x_label,
          const std::string& y_label,
          bool y_ticks) {
  out += fmt::format(
      "<rect class=\"axes\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" "
      "stroke=\"black\"/>\n",
      Num(f.left), Num(f.top), Num(f.right - f.left), Num(f.bottom - f.top));
  for (double t : NiceTicks(f.x.lo, f.x.hi, 6)) {
    const double px = f.Px(t);
    out += fmt::format(
        "<line class=\"tick\" x1=\"{0}\" y1=\"{1}\" x2=\"{0}\" y2=\"{2}\" "
        "stroke=\"black\"/>\n",
        Num(px), Num(f.bottom), Num(f.bottom + 5));
    out += fmt::format(
        "<line class=\"grid\" x1=\"{0}\" y1=\"{1}\" x2=\"{0}\" y2=\"{2}\" "
        "stroke=\"#dddddd\"/>\n",
        Num(px), Num(f.top), Num(f.bottom));
    out += fmt::format(
        "<text x=\"{}\" y=\"{}\" {} font-size=\"11\" text-anchor=\"middle\">{}</text>\n", Num(px),
        Num(f.bottom + 18), kFont, EscapeXml(TickLabel(t)));
  }
  if (y_ticks) {
    for (double t : NiceTicks(f.y.lo, f.y.hi, 6)) {
      const double py = f.Py(t);
      out += fmt::format(
          "<line class=\"tick\" x1=\"{0}\" y1=\"{1}\" x2=\"{2}\" y2=\"{1}\" "
          "stroke=\"black\"/>\n",
          Num(f.left - 5), Num(py), Num(f.left));
      out += fmt::format(
          "<line class=\"grid\" x1=\"{0}\" y1=\"{1}\" x2=\"{2}\" y2=\"{1}\" "
          "stroke=\"#dddddd\"/>\n",
          Num(f.left), Num(py), Num(f.right));
      out +=
          fmt::format("<text x=\"{}\" y=\"{}\" {} font-size=\"11\" text-anchor=\"end\">{}</text>\n",
                      Num(f.left - 8), Num(py + 4), kFont, EscapeXml(TickLabel(t)));
    }
  }
  if (!x_label.empty())
    out += fmt::format(
        "<text x=\"{}\" y=\"{}\" {} font-size=\"12\" text-anchor=\"middle\">{}</text>\n",
        Num((f.left + f.right) / 2), Num(f.bottom + 38), kFont, EscapeXml(x_label));
  if (!y_label.empty()) {
    const double cy = (f.top + f.bottom) / 2;
    out += fmt::format(
        "<text x=\"16\" y=\"{0}\" {1} font-size=\"12\" text-anchor=\"middle\" "
        "transform=\"rotate(-90 16 {0})\">{2}</text>\n",
        Num(cy), kFont, EscapeXml(y_label));
  }
}

void LegendEntry(std::string& out,
                 double x,
                 double y,
                 const std::string& color,
                 bool dashed,
                 const std::string& label) {
  out += fmt::format(
      "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{}\" stroke-width=\"2\"{}/>\n",
      Num(x), Num(y), Num(x + 22), Num(y), EscapeXml(color),
      dashed ? " stroke-dasharray=\"6 3\"" : "");
  out += fmt::format("<text x=\"{}\" y=\"{}\" {} font-size=\"11\">{}</text>\n", Num(x + 28),
                     Num(y + 4), kFont, EscapeXml(label));
}

}  // namespace

std::string EscapeXml(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\n' && c != '\r') break;
        out += c;
    }
  }
  return out;
}

std::vector<double> NiceTicks(double lo, double hi, int target) {
  if (!std::isfinite(lo) || !std::isfinite(hi) || lo > hi)
    ThrowInvalid("ticks", "bad range [" + FormatNumber(lo) + ", " + FormatNumber(hi) + "]");
  if (target < 1) ThrowInvalid("ticks.target", "must be >= 1, got " + std::to_string(target));
  if (lo == hi) return {lo};
  const double raw = (hi - lo) / target;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / magnitude;  // in [1, 10)
  const double step = (f < 1.5 ? 1.0 : f < 3.0 ? 2.0 : f < 7.0 ? 5.0 : 10.0) * magnitude;
  std::vector<double> ticks;
  const double first = std::ceil(lo / step - 1e-9);
  for (double k = first;; k += 1.0) {
    const double t = k * step;
    if (t > hi + step * 1e-9) break;
    ticks.push_back(t);
  }
  return ticks;
}

const std::string& PaletteColor(std::size_t index) {
  static const std::array<std::string, 8> kPalette = {"#0072B2", "#D55E00", "#009E73", "#CC79A7",
                                                      "#E69F00", "#56B4E9", "#000000", "#F0E442"};
  return kPalette[index % kPalette.size()];
}

void LinePlot::Validate() const {
  if (!(width >= 200.0 && height >= 150.0 && std::isfinite(width) && std::isfinite(height)))
    ThrowInvalid("plot.size", "must be at least 200 × 150, got " + FormatNumber(width) + " × " +
                                  FormatNumber(height));
  for (std::size_t i = 0; i < series.size(); ++i) {
    const PlotSeries& s = series[i];
    const std::string field = "series[" + std::to_string(i) + "] (" + s.label + ")";
    if (s.y.size() != s.x.size())
      ThrowInvalid(field + ".y", "has " + std::to_string(s.y.size()) + " values, x has " +
                                     std::to_string(s.x.size()));
    if (!s.band_lo.empty() || !s.band_hi.empty()) {
      if (s.band_lo.size() != s.x.size() || s.band_hi.size() != s.x.size())
        ThrowInvalid(field + ".band", "band_lo/band_hi must have the size of x (" +
                                          std::to_string(s.x.size()) + ")");
    }
  }
}

void IntervalPlot::Validate() const {
  if (!(width >= 200.0 && std::isfinite(width)))
    ThrowInvalid("plot.width", "must be at least 200, got " + FormatNumber(width));
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const IntervalRow& r = rows[i];
    const std::string field = "rows[" + std::to_string(i) + "] (" + r.label + ")";
    if (!std::isfinite(r.estimate) || !std::isfinite(r.lo) || !std::isfinite(r.hi) || r.lo > r.hi)
      ThrowInvalid(field, "needs finite lo <= hi, got estimate " + FormatNumber(r.estimate) +
                              " in [" + FormatNumber(r.lo) + ", " + FormatNumber(r.hi) + "]");
  }
}

std::string RenderLinePlot(const LinePlot& plot) {
  plot.Validate();
  constexpr double kLegendWidth = 190.0;
  Frame f{70.0, plot.width - kLegendWidth, 34.0, plot.height - 52.0, {}, {}};
  for (const PlotSeries& s : plot.series) {
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      f.x.Add(s.x[i]);
      f.y.Add(s.y[i]);
      if (!s.band_lo.empty()) {
        f.y.Add(s.band_lo[i]);
        f.y.Add(s.band_hi[i]);
      }
    }
  }
  f.x.Settle();
  f.y.Settle();
  const double pad = 0.04 * (f.y.hi - f.y.lo);  // a little air above and below the data
  f.y.lo -= pad;
  f.y.hi += pad;

  std::string out;
  Header(out, plot.width, plot.height);
  Title(out, plot.title, (f.left + f.right) / 2);
  Axes(out, f, plot.x_label, plot.y_label, true);
  // Bands first, under every line.
  for (const PlotSeries& s : plot.series) {
    if (s.band_lo.empty()) continue;
    std::string upper, lower;
    std::size_t points = 0;
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.band_lo[i]) || !std::isfinite(s.band_hi[i]))
        continue;
      upper += fmt::format("{}{},{} ", points == 0 ? "M" : "L", Num(f.Px(s.x[i])),
                           Num(f.Py(s.band_hi[i])));
      ++points;
    }
    if (points == 0) continue;
    for (std::size_t j = s.x.size(); j-- > 0;) {
      if (!std::isfinite(s.x[j]) || !std::isfinite(s.band_lo[j]) || !std::isfinite(s.band_hi[j]))
        continue;
      lower += fmt::format("L{},{} ", Num(f.Px(s.x[j])), Num(f.Py(s.band_lo[j])));
    }
    out += fmt::format(
        "<path class=\"band\" d=\"{}{}Z\" fill=\"{}\" fill-opacity=\"0.2\" "
        "stroke=\"none\"/>\n",
        upper, lower, EscapeXml(s.color));
  }
  std::size_t legend_row = 0;
  for (const PlotSeries& s : plot.series) {
    std::string d;
    bool pen_down = false;
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
        pen_down = false;
        continue;
      }
      d += fmt::format("{}{},{} ", pen_down ? "L" : "M", Num(f.Px(s.x[i])), Num(f.Py(s.y[i])));
      pen_down = true;
    }
    if (d.empty()) continue;
    d.pop_back();
    out += fmt::format(
        "<path class=\"curve\" d=\"{}\" fill=\"none\" stroke=\"{}\" "
        "stroke-width=\"2\"{}><title>{}</title></path>\n",
        d, EscapeXml(s.color), s.dashed ? " stroke-dasharray=\"6 3\"" : "", EscapeXml(s.label));
    LegendEntry(out, f.right + 14, f.top + 10 + 18.0 * static_cast<double>(legend_row++), s.color,
                s.dashed, s.label);
  }
  out += "</svg>\n";
  return out;
}

std::string RenderIntervalPlot(const IntervalPlot& plot) {
  plot.Validate();
  constexpr double kRowHeight = 34.0;
  constexpr double kLabelWidth = 190.0;
  const double height =
      34.0 + kRowHeight * static_cast<double>(std::max<std::size_t>(plot.rows.size(), 1)) + 56.0;
  Frame f{kLabelWidth, plot.width - 24.0, 34.0, height - 56.0, {}, {}};
  for (const IntervalRow& r : plot.rows) {
    f.x.Add(r.lo);
    f.x.Add(r.hi);
    f.x.Add(r.estimate);
  }
  f.x.Settle();
  const double pad = 0.05 * (f.x.hi - f.x.lo);
  f.x.lo -= pad;
  f.x.hi += pad;
  f.y.lo = 0.0;
  f.y.hi = 1.0;

  std::string out;
  Header(out, plot.width, height);
  Title(out, plot.title, (f.left + f.right) / 2);
  Axes(out, f, plot.x_label, "", false);
  for (std::size_t i = 0; i < plot.rows.size(); ++i) {
    const IntervalRow& r = plot.rows[i];
    const double py = f.top + kRowHeight * (static_cast<double>(i) + 0.5);
    out +=
        fmt::format("<text x=\"{}\" y=\"{}\" {} font-size=\"12\" text-anchor=\"end\">{}</text>\n",
                    Num(f.left - 8), Num(py + 4), kFont, EscapeXml(r.label));
    out += fmt::format(
        "<line class=\"interval\" x1=\"{0}\" y1=\"{2}\" x2=\"{1}\" y2=\"{2}\" "
        "stroke=\"{3}\" stroke-width=\"6\" stroke-opacity=\"0.5\"/>\n",
        Num(f.Px(r.lo)), Num(f.Px(r.hi)), Num(py), EscapeXml(r.color));
    out += fmt::format("<circle class=\"estimate\" cx=\"{}\" cy=\"{}\" r=\"4\" fill=\"{}\"/>\n",
                       Num(f.Px(r.estimate)), Num(py), EscapeXml(r.color));
  }
  out += "</svg>\n";
  return out;
}

}  // namespace mnemo::experiments
