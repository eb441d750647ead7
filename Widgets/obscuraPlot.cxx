#include "obscuraPlot.h"
#include "obscuraError.h"
#include "obscuraVolumeIO.h"
#include <plplot/plplot.h>
#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>

namespace obscura
{
void
WriteLinePlot(const std::string & path, const std::string & title, const std::string & xLabel,
              const std::string & yLabel, const std::vector<PlotSeries> & series, bool logX, bool logY)
{
  double                           x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  std::vector<std::vector<double>> xs, ys;
  for (const PlotSeries & s : series)
  {
    if (s.x.size() != s.y.size() || s.x.empty())
      throw Error(path, "plot series '" + s.name + "' has mismatched or no points");
    xs.emplace_back();
    ys.emplace_back();
    for (std::size_t i = 0; i < s.x.size(); ++i)
    {
      if ((logX && !(s.x[i] > 0.0)) || (logY && !(s.y[i] > 0.0)))
        throw Error(path, "plot series '" + s.name + "' has a value a log axis cannot show");
      xs.back().push_back(logX ? std::log10(s.x[i]) : s.x[i]);
      ys.back().push_back(logY ? std::log10(s.y[i]) : s.y[i]);
      x0 = std::min(x0, xs.back().back());
      x1 = std::max(x1, xs.back().back());
      y0 = std::min(y0, ys.back().back());
      y1 = std::max(y1, ys.back().back());
    }
  }
  if (series.empty())
    throw Error(path, "nothing to plot");
  const double                padX = x1 > x0 ? 0.05 * (x1 - x0) : 0.5, padY = y1 > y0 ? 0.05 * (y1 - y0) : 0.5;
  static std::mutex           plplot; // PLplot keeps global state
  std::lock_guard<std::mutex> lock(plplot);
  WriteFileAtomically(path, [&](const std::string & tmp) {
    plsdev("svg");
    plsfnam(tmp.c_str());
    plscolbg(255, 255, 255);
    plinit();
    plcol0(1);
    plenv(x0 - padX, x1 + padX, y0 - padY, y1 + padY, 0, (logX ? 10 : 0) + (logY ? 20 : 0));
    pllab(xLabel.c_str(), yLabel.c_str(), title.c_str());
    std::vector<PLINT>        colours, styles;
    std::vector<const char *> names;
    for (std::size_t s = 0; s < series.size(); ++s)
    {
      const PLINT colour = static_cast<PLINT>(2 + s % 13);
      plcol0(colour);
      plline(static_cast<PLINT>(xs[s].size()), xs[s].data(), ys[s].data());
      plpoin(static_cast<PLINT>(xs[s].size()), xs[s].data(), ys[s].data(), 17);
      colours.push_back(colour);
      styles.push_back(1);
      names.push_back(series[s].name.c_str());
    }
    const PLINT               n = static_cast<PLINT>(series.size());
    std::vector<PLINT>        opts(n, PL_LEGEND_LINE), boxColours(n, 0), boxPatterns(n, 0), symbolColours(colours);
    std::vector<PLFLT>        boxScales(n, 0.0), lineWidths(n, 1.0), boxLineWidths(n, 0.0), symbolScales(n, 1.0);
    std::vector<PLINT>        symbolNumbers(n, 0);
    std::vector<const char *> symbols(n, "");
    PLFLT                     width = 0, height = 0;
    pllegend(&width,
             &height,
             PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX,
             0,
             0.0,
             0.0,
             0.1,
             15,
             1,
             1,
             0,
             0,
             n,
             opts.data(),
             1.0,
             1.0,
             2.0,
             1.0,
             colours.data(),
             names.data(),
             boxColours.data(),
             boxPatterns.data(),
             boxScales.data(),
             lineWidths.data(),
             colours.data(),
             styles.data(),
             lineWidths.data(),
             symbolColours.data(),
             symbolScales.data(),
             symbolNumbers.data(),
             symbols.data());
    plend();
    return true;
  });
}
} // namespace obscura
