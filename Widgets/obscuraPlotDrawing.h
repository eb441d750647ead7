// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraPlotDrawing_h
#define obscuraPlotDrawing_h
/** \file
 * \brief What the line and Pareto charts of obscuraPlot.h draw with: PLplot's page, colours, axes, markers and legend
 * in the style every chart shares. Internal to the Widgets library. */
#include "obscuraPlot.h"
#include <plplot/plplot.h>
#include <algorithm>
#include <limits>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

namespace obscura::plot
{
// PLplot's colour map 0 as every chart sets it.
enum : PLINT
{
  kPaper = 0,
  kInk = 1,  // text, axes, the Pareto front
  kGrid = 2, // grid lines
  kFirstData = 3
};

inline constexpr PLINT kDashed = 3; // PLplot's line style 3 (long dashes): the Pareto front and reference curves

inline PLINT
DataColour(std::size_t i)
{
  return kFirstData + static_cast<PLINT>(i % PlotStyle::Palette().size());
}

/** A range in plotted coordinates (log10 where the axis is logarithmic). */
struct Range
{
  double lo = std::numeric_limits<double>::infinity(), hi = -std::numeric_limits<double>::infinity();
  void
  Add(double v)
  {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  /** Widened by `before` and `after` of its span (half a decade, or 0.5, when it has none). */
  Range
  Padded(double before, double after) const
  {
    const double span = hi > lo ? hi - lo : 1.0;
    return { lo - before * span, hi + after * span };
  }
};

/** `v` in plotted coordinates (log10 on a log axis); an obscura::Error naming `path` and `what` for a value the
 * axis cannot show. */
double
Plotted(double v, bool log, const std::string & path, const std::string & what);

/** `text` as PLplot draws it literally: '#' starts PLplot's escape sequences ("#1" would eat "#15"), "##" is one. */
std::string
PlotText(const std::string & text);

/** Opens PLplot's SVG device on `file` with the style's page, colours and font. */
void
BeginPage(const std::string & file);

/** The values to label on a log axis spanning [lo, hi] (log10): the decades, else 1-2-5 steps, else every digit,
 * whichever first gives three (PLplot labels only decades, so a narrow range would show no number at all). */
std::vector<double>
LogTicks(double lo, double hi);

/** A log axis' grid lines and numbers, drawn by hand at LogTicks. */
void
LogAxis(bool isX, double lo, double hi, double otherLo, double otherHi);

/** The frame: grid, dark axes with ticks and numbers, the labels and the title. The viewport leaves the right
 * third of the page to the legend. */
void
DrawAxes(const Range & x, const Range & y, bool logX, bool logY, const std::string & xLabel, const std::string & yLabel,
         const std::string & title);

/** Millimetres per world unit along x and y in the current viewport, so markers are round on any axes. */
std::pair<double, double>
MillimetresPerUnit();

/** A disc (filled) or a ring of radius `mm` at world (x, y). */
void
Marker(double x, double y, double mm, bool filled);

/** A legend outside the plot's right edge: one line entry per name (colour and line style), then text entries. */
void
DrawLegend(const std::vector<std::string> & names, const std::vector<PLINT> & colours,
           const std::vector<PLINT> & styles, const std::vector<std::string> & notes);

/** Held while a chart is drawn: PLplot keeps global state. */
std::mutex &
PlplotLock();
} // namespace obscura::plot
#endif
