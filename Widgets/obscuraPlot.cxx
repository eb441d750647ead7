// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraPlot.h"
#include "obscuraError.h"
#include "obscuraPlotDrawing.h"
#include "obscuraVolumeIO.h"
#include <cmath>

namespace obscura
{
const std::vector<unsigned> &
PlotStyle::Palette()
{
  // Okabe & Ito (2008): blue, vermillion, bluish green, orange, reddish purple, sky blue, black.
  static const std::vector<unsigned> palette{ 0x0072B2, 0xD55E00, 0x009E73, 0xE69F00, 0xCC79A7, 0x56B4E9, 0x000000 };
  return palette;
}

using namespace plot;

void
WriteLinePlot(const std::string & path, const std::string & title, const std::string & xLabel,
              const std::string & yLabel, const std::vector<PlotSeries> & series, bool logX, bool logY)
{
  if (series.empty())
    throw Error(path, "nothing to plot");
  Range                            x, y;
  std::vector<std::vector<double>> xs, ys;
  for (const PlotSeries & s : series)
  {
    if (s.x.size() != s.y.size() || s.x.empty())
      throw Error(path, "plot series '" + s.name + "' has mismatched or no points");
    xs.emplace_back();
    ys.emplace_back();
    for (std::size_t i = 0; i < s.x.size(); ++i)
    {
      xs.back().push_back(Plotted(s.x[i], logX, path, "plot series '" + s.name + "'"));
      ys.back().push_back(Plotted(s.y[i], logY, path, "plot series '" + s.name + "'"));
      x.Add(xs.back().back());
      y.Add(ys.back().back());
    }
  }
  std::lock_guard<std::mutex> lock(PlplotLock());
  WriteFileAtomically(path, [&](const std::string & tmp) {
    BeginPage(tmp);
    DrawAxes(x.Padded(0.04, 0.04), y.Padded(0.06, 0.06), logX, logY, xLabel, yLabel, title);
    std::vector<std::string> names;
    std::vector<PLINT>       colours, styles;
    // The solid curves first, then the references over them in dashed ink (a palette colour over a neighbouring
    // palette colour reads as one line at page size); the legend keeps the given order.
    const auto colour = [&](std::size_t s) { return series[s].reference ? PLINT(kInk) : DataColour(s); };
    for (bool references : { false, true })
      for (std::size_t s = 0; s < series.size(); ++s)
        if (series[s].reference == references)
        {
          plcol0(colour(s));
          plwidth(2.0);
          pllsty(references ? kDashed : 1);
          plline(static_cast<PLINT>(xs[s].size()), xs[s].data(), ys[s].data());
          pllsty(1);
          // Dots only where they can be told apart; a long curve is its line.
          if (xs[s].size() <= 40)
            for (std::size_t i = 0; i < xs[s].size(); ++i)
              Marker(xs[s][i], ys[s][i], 1.0, true);
        }
    for (std::size_t s = 0; s < series.size(); ++s)
    {
      names.push_back(series[s].name);
      colours.push_back(colour(s));
      styles.push_back(series[s].reference ? kDashed : 1);
    }
    DrawLegend(names, colours, styles, {});
    plend();
    return true;
  });
}
} // namespace obscura
