// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraPlotDrawing.h"
#include "obscuraError.h"
#include <cmath>
#include <iomanip>
#include <sstream>

namespace obscura::plot
{
double
Plotted(double v, bool log, const std::string & path, const std::string & what)
{
  if (!std::isfinite(v) || (log && !(v > 0.0)))
    throw Error(path, what + " has a value a " + std::string(log ? "log " : "") + "axis cannot show");
  return log ? std::log10(v) : v;
}

std::string
PlotText(const std::string & text)
{
  std::string out;
  for (char c : text)
    out += c == '#' ? std::string("##") : std::string(1, c);
  return out;
}

void
BeginPage(const std::string & file)
{
  plsdev("svg");
  plsfnam(file.c_str());
  plspage(0.0, 0.0, PlotStyle::kWidth, PlotStyle::kHeight, 0, 0);
  plscmap0n(kFirstData + static_cast<PLINT>(PlotStyle::Palette().size()));
  plscol0(kPaper, 255, 255, 255);
  plscol0(kInk, 0x22, 0x22, 0x22);
  plscol0(kGrid, 0xDD, 0xDD, 0xDD);
  for (std::size_t i = 0; i < PlotStyle::Palette().size(); ++i)
  {
    const unsigned c = PlotStyle::Palette()[i];
    plscol0(DataColour(i), (c >> 16) & 255, (c >> 8) & 255, c & 255);
  }
  plinit();
  plsfont(PL_FCI_SANS, PL_FCI_UPRIGHT, PL_FCI_MEDIUM);
}

std::vector<double>
LogTicks(double lo, double hi)
{
  const std::vector<std::vector<int>> steps{ { 1 }, { 1, 2, 5 }, { 1, 2, 3, 4, 5, 6, 7, 8, 9 } };
  std::vector<double>                 ticks;
  for (const std::vector<int> & mantissas : steps)
  {
    ticks.clear();
    for (int e = int(std::floor(lo)) - 1; e <= int(std::ceil(hi)); ++e)
      for (int m : mantissas)
        if (const double v = std::log10(double(m)) + e; v >= lo && v <= hi)
          ticks.push_back(v);
    if (ticks.size() >= (mantissas.size() == 1 ? 3u : 2u))
      break;
  }
  // Every digit crowds the low end of a decade: keep labels 7% of the axis apart.
  std::vector<double> kept;
  for (double v : ticks)
    if (kept.empty() || v - kept.back() > 0.07 * (hi - lo))
      kept.push_back(v);
  return kept;
}

void
LogAxis(bool isX, double lo, double hi, double otherLo, double otherHi)
{
  for (double v : LogTicks(lo, hi))
  {
    plcol0(kGrid);
    plwidth(1.0);
    if (isX)
      pljoin(v, otherLo, v, otherHi);
    else
      pljoin(otherLo, v, otherHi, v);
    std::ostringstream text;
    text << std::setprecision(3) << std::pow(10.0, v);
    plcol0(kInk);
    const double at = (v - lo) / (hi - lo);
    if (isX)
      plmtex("b", 1.5, at, 0.5, text.str().c_str());
    else
      plmtex("lv", 0.8, at, 1.0, text.str().c_str());
  }
}

void
DrawAxes(const Range & x, const Range & y, bool logX, bool logY, const std::string & xLabel, const std::string & yLabel,
         const std::string & title)
{
  pladv(0);
  plvpor(0.135, 0.66, 0.13, 0.90);
  plwind(x.lo, x.hi, y.lo, y.hi);
  plschr(0.0, 1.05);
  plwidth(1.0);
  plcol0(kGrid);
  plbox(logX ? "" : "g", 0.0, 0, logY ? "" : "g", 0.0, 0);
  if (logX)
    LogAxis(true, x.lo, x.hi, y.lo, y.hi);
  if (logY)
    LogAxis(false, y.lo, y.hi, x.lo, x.hi);
  plcol0(kInk);
  plwidth(1.5);
  plbox(logX ? "bcstl" : "bcnst", 0.0, 0, logY ? "bcstl" : "bcnstv", 0.0, 0);
  plschr(0.0, 1.15);
  plmtex("b", 3.0, 0.5, 0.5, PlotText(xLabel).c_str());
  plmtex("l", 5.2, 0.5, 0.5, PlotText(yLabel).c_str());
  plschr(0.0, 1.2);
  plmtex("t", 1.5, 0.5, 0.5, PlotText(title).c_str());
  plschr(0.0, 1.0);
}

std::pair<double, double>
MillimetresPerUnit()
{
  PLFLT sx0, sx1, sy0, sy1, dx0, dx1, dy0, dy1, wx0, wx1, wy0, wy1;
  plgspa(&sx0, &sx1, &sy0, &sy1);
  plgvpd(&dx0, &dx1, &dy0, &dy1);
  plgvpw(&wx0, &wx1, &wy0, &wy1);
  return { (dx1 - dx0) * (sx1 - sx0) / (wx1 - wx0), (dy1 - dy0) * (sy1 - sy0) / (wy1 - wy0) };
}

void
Marker(double x, double y, double mm, bool filled)
{
  const auto [perX, perY] = MillimetresPerUnit();
  constexpr int kVertices = 24;
  PLFLT         xs[kVertices + 1], ys[kVertices + 1];
  for (int i = 0; i <= kVertices; ++i)
  {
    const double a = 2.0 * M_PI * i / kVertices;
    xs[i] = x + mm * std::cos(a) / perX;
    ys[i] = y + mm * std::sin(a) / perY;
  }
  if (filled)
    plfill(kVertices, xs, ys);
  else
    plline(kVertices + 1, xs, ys);
}

void
DrawLegend(const std::vector<std::string> & names, const std::vector<PLINT> & colours,
           const std::vector<PLINT> & styles, const std::vector<std::string> & notes)
{
  const PLINT              n = static_cast<PLINT>(names.size() + notes.size());
  std::vector<std::string> escaped;
  for (const std::string & t : names)
    escaped.push_back(PlotText(t));
  for (const std::string & t : notes)
    escaped.push_back(PlotText(t));
  std::vector<const char *> text;
  std::vector<PLINT>        opts, lineColours, lineStyles;
  for (std::size_t i = 0; i < names.size(); ++i)
  {
    text.push_back(escaped[i].c_str());
    opts.push_back(PL_LEGEND_LINE);
    lineColours.push_back(colours[i]);
    lineStyles.push_back(styles[i]);
  }
  for (std::size_t i = 0; i < notes.size(); ++i)
  {
    text.push_back(escaped[names.size() + i].c_str());
    opts.push_back(PL_LEGEND_NONE);
    lineColours.push_back(kInk);
    lineStyles.push_back(1);
  }
  std::vector<PLINT>        textColours(n, kInk), boxColours(n, 0), boxPatterns(n, 0), symbolNumbers(n, 0);
  std::vector<PLINT>        symbolColours(n, kInk);
  std::vector<PLFLT>        boxScales(n, 0.0), lineWidths(n, 2.5), boxLineWidths(n, 0.0), symbolScales(n, 1.0);
  std::vector<const char *> symbols(n, "");
  PLFLT                     width = 0, height = 0;
  plschr(0.0, 0.85);
  pllegend(&width,
           &height,
           PL_LEGEND_BACKGROUND,
           PL_POSITION_RIGHT | PL_POSITION_OUTSIDE,
           0.02,
           0.0,
           0.06,
           kPaper,
           kInk,
           1,
           0,
           0,
           n,
           opts.data(),
           0.8,
           1.0,
           2.2,
           0.0,
           textColours.data(),
           text.data(),
           boxColours.data(),
           boxPatterns.data(),
           boxScales.data(),
           boxLineWidths.data(),
           lineColours.data(),
           lineStyles.data(),
           lineWidths.data(),
           symbolColours.data(),
           symbolScales.data(),
           symbolNumbers.data(),
           symbols.data());
  plschr(0.0, 1.0);
}

std::mutex &
PlplotLock()
{
  static std::mutex m; // PLplot keeps global state
  return m;
}
} // namespace obscura::plot
