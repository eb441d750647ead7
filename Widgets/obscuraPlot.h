// SPDX-License-Identifier: BSD-3-Clause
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
  /** A reference curve (a target the others approach): dashed, in the text's ink, and drawn over the solid curves,
   * so it stays visible where a result coincides with it. */
  bool reference = false;
};

/** \brief The one look of every Obscura chart (PLplot's SVG device): dark text and axes on white, light grid
 * lines, the Okabe-Ito colour-blind-safe palette for data, lines 2 px wide and text sized for a chart shown about
 * 40em (640 px) wide. */
struct PlotStyle
{
  static constexpr int kWidth = 800, kHeight = 560; ///< SVG page, px
  /** The data colours in order, as 0xRRGGBB: Okabe-Ito without its yellow, which is unreadable on white. */
  static const std::vector<unsigned> &
  Palette();
};

/** \brief Writes a line plot with optional log10 axes, one palette colour per series and a legend. Written
 * atomically; throws obscura::Error naming the path. Values that a log axis cannot show (<= 0) are an error rather
 * than a silently broken plot. Axis labels should carry their unit, e.g. "run time (s)". */
void
WriteLinePlot(const std::string & path, const std::string & title, const std::string & xLabel,
              const std::string & yLabel, const std::vector<PlotSeries> & series, bool logX = false, bool logY = false);

/** \brief One setting of an error-against-time chart. */
struct ParetoPoint
{
  std::string label;         ///< drawn beside the marker
  double      seconds = 0.0; ///< run time, > 0
  double      error = 0.0;   ///< > 0
  int         series = -1;   ///< index of the ordered series it belongs to; -1: a categorical setting (no line)
  bool        isDefault = false;
};

/** The points on the Pareto front: those that no other point dominates (at most as slow and at most as wrong, and
 * strictly better in one), ordered by time, then error, then index. Equal points are all kept. O(n^2). */
std::vector<std::size_t>
ParetoFront(const std::vector<ParetoPoint> & points);

/** \brief Writes a Pareto chart of error (log) against run time in seconds (log): every setting a labelled
 * marker coloured by its series (a lone setting by its own colour), the points of a series joined in the order given
 * (only series of an ordered parameter should be formed; categorical settings stay unjoined), the Pareto front as a
 * dashed dark line, the default setting ringed. `seriesNames[i]` names series i in the legend. Written atomically;
 * throws obscura::Error naming the path for no points, a value a log axis cannot show or a series index out of range.
 */
void
WriteParetoPlot(const std::string & path, const std::string & title, const std::string & errorLabel,
                const std::vector<std::string> & seriesNames, const std::vector<ParetoPoint> & points);
} // namespace obscura
#endif
