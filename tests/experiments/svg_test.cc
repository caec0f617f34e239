// experiments/svg.h: escaping, nice ticks, the structure of the line and interval plots, and a
// render of each to PNG by rsvg-convert (Debian librsvg2-bin), which rejects malformed SVG.
#include "experiments/svg.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include "tests/support/testing.h"

namespace {

namespace ex = mnemo::experiments;
namespace fs = std::filesystem;

int SvgCount(const std::string& text, const std::string& needle) {
  int n = 0;
  for (std::size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1))
    ++n;
  return n;
}

bool SvgHaveRsvg() {
  return std::system("rsvg-convert --version > /dev/null 2>&1") == 0;
}

// Renders `svg` to PNG with rsvg-convert; returns the PNG's bytes ("" when it failed).
std::string SvgRender(const std::string& svg, const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / "mnemo_svg_test";
  fs::create_directories(dir);
  const fs::path in = dir / (name + ".svg"), out = dir / (name + ".png");
  fs::remove(out);
  {
    std::ofstream f(in, std::ios::binary);
    f << svg;
  }
  const std::string cmd =
      "rsvg-convert -f png -o '" + out.string() + "' '" + in.string() + "' 2>/dev/null";
  if (std::system(cmd.c_str()) != 0) return "";
  std::ifstream f(out, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

// Width and height from a PNG's IHDR chunk (big-endian at bytes 16..23).
std::pair<unsigned, unsigned> SvgPngSize(const std::string& png) {
  auto be = [&png](std::size_t at) {
    unsigned v = 0;
    for (std::size_t i = 0; i < 4; ++i) v = (v << 8) | static_cast<unsigned char>(png[at + i]);
    return v;
  };
  return {be(16), be(20)};
}

ex::LinePlot SvgThreeCurves() {
  ex::LinePlot plot;
  plot.title = "Returns <TD3 & \"Mnemo\">";
  plot.x_label = "steps";
  plot.y_label = "return";
  for (int k = 0; k < 3; ++k) {
    ex::PlotSeries s;
    s.label = "series " + std::to_string(k) + (k == 1 ? " <b>&" : "");
    s.color = ex::PaletteColor(static_cast<std::size_t>(k));
    for (int i = 0; i < 6; ++i) {
      s.x.push_back(1000.0 * i);
      s.y.push_back(-1500.0 + 100.0 * i * (k + 1));
    }
    if (k < 2) {
      for (double y : s.y) {
        s.band_lo.push_back(y - 50);
        s.band_hi.push_back(y + 50);
      }
    }
    s.dashed = k == 2;
    plot.series.push_back(s);
  }
  return plot;
}

TEST(ExperimentSvg, EscapesMarkupCharacters) {
  EXPECT_EQ(ex::EscapeXml("a<b & 'c'> \"d\""), "a&lt;b &amp; &apos;c&apos;&gt; &quot;d&quot;");
  EXPECT_EQ(ex::EscapeXml(std::string("x\x01y\tz")), "xy\tz");  // a control character dropped
  EXPECT_EQ(ex::EscapeXml("β_t ‖ W₂"), "β_t ‖ W₂");             // UTF-8 passes through
}

TEST(ExperimentSvg, NiceTicksAreRoundAndInsideTheRange) {
  EXPECT_EQ(ex::NiceTicks(0, 10, 5), (std::vector<double>{0, 2, 4, 6, 8, 10}));
  EXPECT_EQ(ex::NiceTicks(-1, 1, 4), (std::vector<double>{-1, -0.5, 0, 0.5, 1}));
  for (auto [lo, hi] :
       {std::pair{-1530.0, -1320.0}, std::pair{0.003, 0.0071}, std::pair{-2.0, 7e5}}) {
    const std::vector<double> t = ex::NiceTicks(lo, hi, 6);
    ASSERT_GE(t.size(), 3u) << lo << " " << hi;
    EXPECT_LE(t.size(), 13u);
    const double step = t[1] - t[0];
    const double mantissa = step / std::pow(10.0, std::floor(std::log10(step)));
    EXPECT_TRUE(std::fabs(mantissa - 1) < 1e-9 || std::fabs(mantissa - 2) < 1e-9 ||
                std::fabs(mantissa - 5) < 1e-9)
        << step;
    for (double v : t) {
      EXPECT_GE(v, lo - 1e-9 * std::fabs(hi - lo));
      EXPECT_LE(v, hi + 1e-9 * std::fabs(hi - lo));
      EXPECT_NEAR(v / step, std::round(v / step), 1e-6);  // a multiple of the step
    }
  }
  EXPECT_EQ(ex::NiceTicks(3, 3, 5), (std::vector<double>{3}));
  mnemo::testing::ExpectThrowsNaming([] { ex::NiceTicks(1, 0, 5); }, "ticks", "bad range");
}

TEST(ExperimentSvg, LinePlotHasOnePathPerCurveAndBand) {
  const std::string svg = ex::RenderLinePlot(SvgThreeCurves());
  EXPECT_EQ(SvgCount(svg, "<path class=\"curve\""), 3);
  EXPECT_EQ(SvgCount(svg, "<path class=\"band\""), 2);
  EXPECT_EQ(SvgCount(svg, "stroke-dasharray"), 2);  // the dashed curve and its legend entry
  EXPECT_NE(svg.find("Returns &lt;TD3 &amp; &quot;Mnemo&quot;&gt;"), std::string::npos);
  EXPECT_NE(svg.find("series 1 &lt;b&gt;&amp;"), std::string::npos);
  EXPECT_EQ(svg.find("<b>"), std::string::npos);
  EXPECT_EQ(svg.rfind("</svg>\n"), svg.size() - 7);
  EXPECT_EQ(svg, ex::RenderLinePlot(SvgThreeCurves()));  // deterministic bytes
}

TEST(ExperimentSvg, NonFinitePointsBreakTheLine) {
  ex::LinePlot plot;
  ex::PlotSeries s;
  s.x = {0, 1, 2, 3, 4};
  s.y = {0, 1, std::numeric_limits<double>::quiet_NaN(), 3, 4};
  plot.series.push_back(s);
  ex::PlotSeries empty;
  empty.x = {0};
  empty.y = {std::numeric_limits<double>::infinity()};
  plot.series.push_back(empty);
  const std::string svg = ex::RenderLinePlot(plot);
  ASSERT_EQ(SvgCount(svg, "<path class=\"curve\""), 1);  // a series without a finite point: none
  const std::size_t at = svg.find("<path class=\"curve\" d=\"");
  const std::string d = svg.substr(at, svg.find('"', at + 23) - at);
  EXPECT_EQ(SvgCount(d, "M"), 2);
  EXPECT_EQ(SvgCount(d, "L"), 2);
}

TEST(ExperimentSvg, RejectsMismatchedSeries) {
  ex::LinePlot plot;
  ex::PlotSeries s;
  s.label = "td3";
  s.x = {0, 1};
  s.y = {0};
  plot.series.push_back(s);
  mnemo::testing::ExpectThrowsNaming([&] { ex::RenderLinePlot(plot); }, "series[0] (td3).y",
                                     "1 values");
  plot.series[0].y = {0, 1};
  plot.series[0].band_lo = {0};
  plot.series[0].band_hi = {0, 1};
  mnemo::testing::ExpectThrowsNaming([&] { ex::RenderLinePlot(plot); }, "series[0] (td3).band");
  ex::IntervalPlot bad;
  bad.rows.push_back({"x", "red", 0.5, 0.6, 0.4});
  mnemo::testing::ExpectThrowsNaming([&] { ex::RenderIntervalPlot(bad); }, "rows[0] (x)",
                                     "lo <= hi");
}

TEST(ExperimentSvg, IntervalPlotHasOneIntervalPerRow) {
  ex::IntervalPlot plot;
  plot.title = "IQM";
  for (int i = 0; i < 4; ++i)
    plot.rows.push_back(
        {"row " + std::to_string(i), ex::PaletteColor(i), 0.5, 0.4 - 0.05 * i, 0.6});
  const std::string svg = ex::RenderIntervalPlot(plot);
  EXPECT_EQ(SvgCount(svg, "<line class=\"interval\""), 4);
  EXPECT_EQ(SvgCount(svg, "<circle class=\"estimate\""), 4);
}

TEST(ExperimentSvg, FiguresRenderToPngWithRsvgConvert) {
  if (!SvgHaveRsvg()) MNEMO_SKIP_OR_FAIL("rsvg-convert not installed (Debian librsvg2-bin)");
  // The check can fail: a hand-broken SVG (an unescaped '&') does not render.
  EXPECT_EQ(SvgRender("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"10\" "
                      "height=\"10\"><text>a & b</text></svg>",
                      "broken"),
            "");
  const ex::LinePlot line = SvgThreeCurves();
  const std::string png = SvgRender(ex::RenderLinePlot(line), "line");
  ASSERT_GT(png.size(), 24u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
  EXPECT_EQ(SvgPngSize(png), (std::pair<unsigned, unsigned>{720, 420}));
  ex::IntervalPlot intervals;
  intervals.rows.push_back({"TD3 & <Mnemo>", "#0072B2", 0.6, 0.5, 0.7});
  intervals.rows.push_back({"TD3", "#0072B2", 0.4, 0.3, 0.5});
  const std::string png2 = SvgRender(ex::RenderIntervalPlot(intervals), "intervals");
  ASSERT_GT(png2.size(), 24u);
  EXPECT_EQ(SvgPngSize(png2).first, 720u);
}

}  // namespace
