#include "obscuraError.h"
#include "obscuraPlot.h"
#include "obscuraTestData.h"
#include <gtest/gtest.h>
#include <filesystem>
#include <fstream>
#include <sstream>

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
  std::ifstream     in(path);
  std::stringstream text;
  text << in.rdbuf();
  // PLplot writes text as character references (&#x63;): decode them before looking for the labels.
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
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  for (const char * label : { "AO error against run time", "seconds", "CT_AVM", "ch2" })
    EXPECT_NE(svg.find(label), std::string::npos) << label;
}

TEST(Plot, RefusesValuesALogAxisCannotShowAndLeavesNothing)
{
  const std::string path = obscura_test::TempDir() + "/bad-plot.svg";
  std::filesystem::remove(path);
  EXPECT_THROW(obscura::WriteLinePlot(path, "t", "x", "y", { { "s", { 1, 2 }, { 0.0, 1.0 } } }, false, true),
               obscura::Error);
  EXPECT_THROW(obscura::WriteLinePlot(path, "t", "x", "y", { { "s", { 1, 2 }, { 1.0 } } }), obscura::Error);
  EXPECT_FALSE(std::filesystem::exists(path));
}
