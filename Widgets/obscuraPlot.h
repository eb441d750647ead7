#ifndef obscuraPlot_h
#define obscuraPlot_h
#include <string>
#include <vector>

namespace obscura
{
/** \brief One curve of a line plot. */
struct PlotSeries
{
  std::string         name;
  std::vector<double> x, y;
};

/** \brief Writes a line plot (PLplot's SVG device, no extra packages) with optional log10 axes, one colour per
 * series and a legend. Written atomically; throws obscura::Error naming the path. Values that a log axis cannot
 * show (<= 0) are an error rather than a silently broken plot. */
void
WriteLinePlot(const std::string & path, const std::string & title, const std::string & xLabel,
              const std::string & yLabel, const std::vector<PlotSeries> & series, bool logX = false, bool logY = false);
} // namespace obscura
#endif
