// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraError.h"
#include "obscuraTestErrors.h"
#include "obscuraPlot.h"
#include "obscuraTestData.h"
#include <gtest/gtest.h>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

namespace
{
/** The SVG at `path` with PLplot's character references (&#x63;) decoded, so its text can be searched. */
std::string
DecodedSvg(const std::string & path)
{
  std::ifstream     in(path);
  std::stringstream text;
  text << in.rdbuf();
  std::string       svg;
  const std::string raw = text.str();
  for (std::size_t i = 0; i < raw.size(); ++i)
  {
    if (raw.compare(i, 3, "&#x") == 0)
    {
      const std::size_t end = raw.find(';', i);
      svg += static_cast<char>(std::stoi(raw.substr(i + 3, end - i - 3), nullptr, 16));
      i = end;
    }
    else
      svg += raw[i];
  }
  return svg;
}
} // namespace

TEST(Plot, WritesAnSvgWithItsLabelsAndLegend)
{
  const std::string path = obscura_test::TempDir() + "/plot.svg";
  std::filesystem::remove(path);
  obscura::WriteLinePlot(
    path,
    "AO error against run time",
    "seconds",
    "mean |AO - reference|",
    { { "CT_AVM", { 0.5, 1.5, 5.4 }, { 0.28, 0.18, 0.10 } }, { "ch2", { 0.3, 0.9, 3.5 }, { 0.36, 0.23, 0.13 } } },
    true,
    true);
  const std::string svg = DecodedSvg(path);
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  for (const char * label : { "AO error against run time", "seconds", "CT_AVM", "ch2" })
    EXPECT_NE(svg.find(label), std::string::npos) << label;
}

TEST(Plot, RefusesValuesALogAxisCannotShowAndLeavesNothing)
{
  const std::string path = obscura_test::TempDir() + "/bad-plot.svg";
  std::filesystem::remove(path);
  EXPECT_ONE_LINE_ERROR(obscura::WriteLinePlot(path, "t", "x", "y", { { "s", { 1, 2 }, { 0.0, 1.0 } } }, false, true));
  EXPECT_ONE_LINE_ERROR(obscura::WriteLinePlot(path, "t", "x", "y", { { "s", { 1, 2 }, { 1.0 } } }));
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(Plot, LinePlotsUseTheStyleNotPLplotsDefaultColours)
{
  const std::string path = obscura_test::TempDir() + "/styled-plot.svg";
  obscura::WriteLinePlot(
    path, "t", "time (s)", "error (bits)", { { "a", { 1, 2 }, { 1, 3 } }, { "b", { 1, 2 }, { 2, 1 } } });
  std::ifstream     in(path);
  std::stringstream text;
  text << in.rdbuf();
  const std::string svg = text.str();
  // PLplot's defaults draw axes and text red (#FF0000) and the second colour yellow (#FFFF00).
  EXPECT_EQ(svg.find("#FF0000"), std::string::npos);
  EXPECT_EQ(svg.find("#FFFF00"), std::string::npos);
  EXPECT_NE(svg.find("#222222"), std::string::npos); // ink
  EXPECT_NE(svg.find("#0072B2"), std::string::npos); // Okabe-Ito blue, the first series
  EXPECT_NE(svg.find("#D55E00"), std::string::npos); // vermillion, the second
}

TEST(Plot, ParetoFrontIsTheSetOfUndominatedPoints)
{
  // Brute force against the definition on random points with ties: i is on the front iff no j is at most as slow
  // and at most as wrong and strictly better in one.
  std::mt19937                       rng(5);
  std::uniform_int_distribution<int> coarse(1, 6); // few values, so ties and duplicates occur
  std::vector<obscura::ParetoPoint>  points(60);
  for (auto & p : points)
  {
    p.seconds = coarse(rng);
    p.error = coarse(rng);
  }
  const std::vector<std::size_t> front = obscura::ParetoFront(points);
  for (std::size_t i = 0; i < points.size(); ++i)
  {
    bool dominated = false;
    for (const auto & q : points)
      dominated |= q.seconds <= points[i].seconds && q.error <= points[i].error &&
                   (q.seconds < points[i].seconds || q.error < points[i].error);
    EXPECT_EQ(std::count(front.begin(), front.end(), i), dominated ? 0 : 1) << i;
  }
  for (std::size_t k = 1; k < front.size(); ++k) // by time, and then the error falls
  {
    EXPECT_LE(points[front[k - 1]].seconds, points[front[k]].seconds);
    if (points[front[k - 1]].seconds < points[front[k]].seconds)
    {
      EXPECT_GT(points[front[k - 1]].error, points[front[k]].error);
    }
  }
  // A closed case: (1, 4) (2, 2) (3, 3) (4, 1): (3, 3) is beaten by (2, 2).
  const std::vector<obscura::ParetoPoint> four{ { "a", 1, 4 }, { "b", 2, 2 }, { "c", 3, 3 }, { "d", 4, 1 } };
  EXPECT_EQ(obscura::ParetoFront(four), (std::vector<std::size_t>{ 0, 1, 3 }));
  EXPECT_TRUE(obscura::ParetoFront({}).empty());
}

TEST(Plot, ParetoPlotRefusesWhatItCannotDrawAndLeavesNothing)
{
  const std::string path = obscura_test::TempDir() + "/bad-pareto.svg";
  std::filesystem::remove(path);
  EXPECT_ONE_LINE_ERROR(obscura::WriteParetoPlot(path, "t", "e", {}, {}));
  EXPECT_ONE_LINE_ERROR(obscura::WriteParetoPlot(path, "t", "e", {}, { { "zero error", 1.0, 0.0 } }));
  EXPECT_ONE_LINE_ERROR(obscura::WriteParetoPlot(path, "t", "e", {}, { { "no time", 0.0, 1.0 } }));
  EXPECT_ONE_LINE_ERROR(obscura::WriteParetoPlot(path, "t", "e", { "s" }, { { "bad series", 1.0, 1.0, 1 } }));
  EXPECT_FALSE(std::filesystem::exists(path));
  // A good one: its labels are in the SVG (PLplot writes text as character references).
  obscura::WriteParetoPlot(path,
                           "AO estimators",
                           "mean error (AO, 0 to 1)",
                           { "by viewpoints" },
                           { { "12", 0.5, 0.04, 0 }, { "42", 1.5, 0.01, 0, true }, { "gauss", 0.7, 0.02 } });
  EXPECT_TRUE(std::filesystem::exists(path));
}

TEST(Plot, TextIsDrawnLiterallyWithPlplotsEscapeCharacter)
{
  // '#' is PLplot's escape character: "(before #15)" came out as "(before 5)" until labels were escaped.
  const std::string path = obscura_test::TempDir() + "/escaped-plot.svg";
  std::filesystem::remove(path);
  std::vector<obscura::ParetoPoint> points(3);
  points[0] = { "a_cdf_reconstruction+tie_mass_box_ends (before #15)", 0.66, 0.0104, -1, false };
  points[1] = { "b_gaussian_std_erf+tie_mass", 0.56, 0.0091, -1, false };
  points[2] = { "c #2", 0.45, 0.0090, -1, true };
  obscura::WriteParetoPlot(path, "issue #17 chart", "error #1", {}, points);
  const std::string svg = DecodedSvg(path);
  for (const char * text : { "(before #15)", "c #2", "issue #17 chart", "error #1" })
    EXPECT_NE(svg.find(text), std::string::npos) << text;
}

TEST(Plot, AReferenceCurveIsDashedInInkAndDrawnOverTheCurveItCoincidesWith)
{
  // The design report's target q and final p nearly coincide; q, first in the legend, was drawn first and hidden.
  const std::vector<double> x{ 0, 1, 2, 3, 4, 5, 6, 7 }, y{ 0.05, 0.1, 0.2, 0.3, 0.15, 0.1, 0.06, 0.04 };
  const auto                svgOf = [&](bool reference) {
    const std::string path = obscura_test::TempDir() + "/reference-plot.svg";
    obscura::WriteLinePlot(path, "t", "bin", "probability", { { "target q", x, y, reference }, { "final p", x, y } });
    std::ifstream     in(path);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
  };
  // Occurrences of `colour` after the first stroke of the solid curve (the second series: vermillion).
  const auto inkAfterSolid = [](const std::string & svg) {
    std::size_t n = 0;
    for (std::size_t at = svg.find("#222222", svg.find("#D55E00")); at != std::string::npos;
         at = svg.find("#222222", at + 1))
      ++n;
    return n;
  };
  const std::string plain = svgOf(false), reference = svgOf(true);
  ASSERT_NE(plain.find("#0072B2"), std::string::npos); // a plain first series takes the palette's first colour
  EXPECT_EQ(reference.find("#0072B2"), std::string::npos) << "the reference is drawn in ink";
  // Same points, same legend: only the reference's dashes add ink strokes, and all of them after the solid curve.
  EXPECT_GT(inkAfterSolid(reference), inkAfterSolid(plain) + 8);
}
