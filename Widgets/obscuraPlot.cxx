// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraPlot.h"
#include "obscuraError.h"
#include "obscuraVolumeIO.h"
#include <plplot/plplot.h>
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <mutex>
#include <numeric>
#include <sstream>
#include <tuple>

namespace obscura
{
const std::vector<unsigned> &
PlotStyle::Palette()
{
  // Okabe & Ito (2008): blue, vermillion, bluish green, orange, reddish purple, sky blue, black.
  static const std::vector<unsigned> palette{ 0x0072B2, 0xD55E00, 0x009E73, 0xE69F00, 0xCC79A7, 0x56B4E9, 0x000000 };
  return palette;
}

namespace
{
// PLplot's colour map 0 as every chart sets it.
enum : PLINT
{
  kPaper = 0,
  kInk = 1,  // text, axes, the Pareto front
  kGrid = 2, // grid lines
  kFirstData = 3
};

constexpr PLINT kDashed = 3; // PLplot's line style 3 (long dashes): the Pareto front and reference curves

PLINT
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

double
Plotted(double v, bool log, const std::string & path, const std::string & what)
{
  if (!std::isfinite(v) || (log && !(v > 0.0)))
    throw Error(path, what + " has a value a " + std::string(log ? "log " : "") + "axis cannot show");
  return log ? std::log10(v) : v;
}

/** `text` as PLplot draws it literally: '#' starts PLplot's escape sequences ("#1" would eat "#15"), "##" is one. */
std::string
PlotText(const std::string & text)
{
  std::string out;
  for (char c : text)
    out += c == '#' ? std::string("##") : std::string(1, c);
  return out;
}

/** Opens PLplot's SVG device on `file` with the style's page, colours and font. */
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

/** The values to label on a log axis spanning [lo, hi] (log10): the decades, else 1-2-5 steps, else every digit,
 * whichever first gives three (PLplot labels only decades, so a narrow range would show no number at all). */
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

/** A log axis' grid lines and numbers, drawn by hand at LogTicks. */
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

/** The frame: grid, dark axes with ticks and numbers, the labels and the title. The viewport leaves the right
 * third of the page to the legend. */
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

/** Millimetres per world unit along x and y in the current viewport, so markers are round on any axes. */
std::pair<double, double>
MillimetresPerUnit()
{
  PLFLT sx0, sx1, sy0, sy1, dx0, dx1, dy0, dy1, wx0, wx1, wy0, wy1;
  plgspa(&sx0, &sx1, &sy0, &sy1);
  plgvpd(&dx0, &dx1, &dy0, &dy1);
  plgvpw(&wx0, &wx1, &wy0, &wy1);
  return { (dx1 - dx0) * (sx1 - sx0) / (wx1 - wx0), (dy1 - dy0) * (sy1 - sy0) / (wy1 - wy0) };
}

/** A disc (filled) or a ring of radius `mm` at world (x, y). */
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

/** A legend outside the plot's right edge: one line entry per name (colour and line style), then text entries. */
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
} // namespace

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

std::vector<std::size_t>
ParetoFront(const std::vector<ParetoPoint> & p)
{
  std::vector<std::size_t> front;
  for (std::size_t i = 0; i < p.size(); ++i)
  {
    bool dominated = false;
    for (std::size_t j = 0; j < p.size() && !dominated; ++j)
      dominated = p[j].seconds <= p[i].seconds && p[j].error <= p[i].error &&
                  (p[j].seconds < p[i].seconds || p[j].error < p[i].error);
    if (!dominated)
      front.push_back(i);
  }
  std::sort(front.begin(), front.end(), [&](std::size_t a, std::size_t b) {
    return std::tie(p[a].seconds, p[a].error, a) < std::tie(p[b].seconds, p[b].error, b);
  });
  return front;
}

namespace
{
/** The settings of a Pareto chart in plotted coordinates (log10 of run time and error) and their ranges; whether
 * the legend must explain lone settings and the default's ring. */
struct ParetoCoordinates
{
  Range               x, y;
  std::vector<double> px, py;
  bool                categorical = false, anyDefault = false;
};

ParetoCoordinates
PlottedSettings(const std::string & path, const std::vector<std::string> & seriesNames,
                const std::vector<ParetoPoint> & points)
{
  ParetoCoordinates c;
  for (const ParetoPoint & p : points)
  {
    if (p.series < -1 || p.series >= int(seriesNames.size()))
      throw Error(path,
                  "setting '" + p.label + "' names series " + std::to_string(p.series) + " of " +
                    std::to_string(seriesNames.size()));
    c.px.push_back(Plotted(p.seconds, true, path, "setting '" + p.label + "'"));
    c.py.push_back(Plotted(p.error, true, path, "setting '" + p.label + "'"));
    c.x.Add(c.px.back());
    c.y.Add(c.py.back());
    c.categorical |= p.series < 0;
    c.anyDefault |= p.isDefault;
  }
  return c;
}

/** The line entries of a legend: name, colour and line style of each. */
struct LegendLines
{
  std::vector<std::string> names;
  std::vector<PLINT>       colours, styles;

  void
  Add(const std::string & name, PLINT colour, PLINT style)
  {
    names.push_back(name);
    colours.push_back(colour);
    styles.push_back(style);
  }
};

/** Each series' settings joined in the order given, in the series' colour. */
void
DrawSeriesLines(const std::vector<std::string> & seriesNames, const std::vector<ParetoPoint> & points,
                const ParetoCoordinates & c, LegendLines & legend)
{
  for (std::size_t s = 0; s < seriesNames.size(); ++s)
  {
    std::vector<PLFLT> lx, ly;
    for (std::size_t i = 0; i < points.size(); ++i)
      if (points[i].series == int(s))
      {
        lx.push_back(c.px[i]);
        ly.push_back(c.py[i]);
      }
    plcol0(DataColour(s));
    plwidth(2.0);
    if (lx.size() > 1)
      plline(static_cast<PLINT>(lx.size()), lx.data(), ly.data());
    legend.Add(seriesNames[s], DataColour(s), 1);
  }
}

/** The front: the settings worth their time, joined from the fastest to the most accurate, dashed in ink. */
void
DrawFront(const std::vector<std::size_t> & front, const ParetoCoordinates & c, LegendLines & legend)
{
  std::vector<PLFLT> fx, fy;
  for (std::size_t i : front)
  {
    fx.push_back(c.px[i]);
    fy.push_back(c.py[i]);
  }
  plcol0(kInk);
  plwidth(1.5);
  pllsty(kDashed);
  if (fx.size() > 1)
    plline(static_cast<PLINT>(fx.size()), fx.data(), fy.data());
  pllsty(1);
  legend.Add("Pareto front", kInk, kDashed);
}

/** A box on the page, in mm. */
struct PageBox
{
  double x0, x1, y0, y1;
  bool
  Overlaps(const PageBox & o) const
  {
    return x0 < o.x1 && o.x0 < x1 && y0 < o.y1 && o.y0 < y1;
  }
};

constexpr double kLabelGap = 1.8; // mm: the space between a marker and its label
/** A character's width per height in the browser's sans-serif, measured on rendered charts; PLplot 5.15 cannot
 * measure SVG text (no plstrl). */
constexpr double kCharWidth = 0.76;

/** The places a label of `width` may take beside a marker at (mx, my) mm, nearest first, as (left edge, vertical
 * shift of the text's centre): beside it on level (the side with more room first), then centred just above or
 * below, then each a line further away. */
std::vector<std::pair<double, double>>
LabelCandidates(double mx, double halfWidth, double width, double lineHeight, const PageBox & frame)
{
  const bool rightFirst = frame.x1 - mx >= mx - frame.x0;
  // Candidate left edges: beside the marker on either side, or centred over it (clamped into the frame).
  const double beside[2] = { mx + halfWidth + kLabelGap, mx - halfWidth - kLabelGap - width };
  const double centred = std::clamp(mx - 0.5 * width, frame.x0, std::max(frame.x0, frame.x1 - width));
  std::vector<std::pair<double, double>> candidates;
  for (int step = 0; step <= 3; ++step)
  {
    for (double sign : { 1.0, -1.0 })
    {
      if (step == 0 && sign < 0.0)
        continue;
      candidates.emplace_back(beside[rightFirst ? 0 : 1], sign * step * lineHeight);
      candidates.emplace_back(beside[rightFirst ? 1 : 0], sign * step * lineHeight);
    }
    for (double sign : { 1.0, -1.0 })
      candidates.emplace_back(centred, sign * (halfWidth + (step + 0.5) * lineHeight));
  }
  return candidates;
}

/** A thin leader from the edge of the marker at (mx, my) mm to the label's nearest point, for a label moved off
 * its marker's level, so that it cannot be read as a neighbour's. */
void
DrawLeader(double mx, double my, double halfWidth, const PageBox & label, double perX, double perY)
{
  const double tx = std::clamp(mx, label.x0, label.x1), ty = std::clamp(my, label.y0, label.y1);
  const double dx = tx - mx, dy = ty - my, length = std::hypot(dx, dy);
  if (length > halfWidth + 0.5)
  {
    PLFLT lx[2] = { (mx + dx * halfWidth / length) / perX, tx / perX };
    PLFLT ly[2] = { (my + dy * halfWidth / length) / perY, ty / perY };
    plwidth(0.6);
    plline(2, lx, ly);
  }
}

/** Every setting's marker (ringed on the front and as the default) and its label beside it, inside the plot box
 * and off the other labels and markers where there is room: the first free candidate place inside the frame, else
 * the first inside it, else the preferred side. */
void
DrawSettings(const std::vector<ParetoPoint> & points, std::size_t seriesCount, const std::vector<std::size_t> & front,
             const ParetoCoordinates & at, const Range & xr, const Range & yr)
{
  const std::vector<double> &px = at.px, &py = at.py;
  const auto [perX, perY] = MillimetresPerUnit();
  const PageBox frame{ xr.lo * perX, xr.hi * perX, yr.lo * perY, yr.hi * perY };
  // A marker's half width in mm: the disc and its edge, or the default's ring.
  auto                 halfWidth = [&](std::size_t i) { return points[i].isDefault ? 3.4 : 1.8; };
  std::vector<PageBox> placed;
  for (std::size_t i = 0; i < points.size(); ++i)
    placed.push_back({ px[i] * perX - halfWidth(i),
                       px[i] * perX + halfWidth(i),
                       py[i] * perY - halfWidth(i),
                       py[i] * perY + halfWidth(i) });
  std::size_t unordered = 0; // lone settings take the palette's colours after the series'
  for (std::size_t i = 0; i < points.size(); ++i)
  {
    plcol0(DataColour(points[i].series < 0 ? seriesCount + unordered++ : std::size_t(points[i].series)));
    Marker(px[i], py[i], 1.4, true);
    plcol0(kInk);
    if (std::find(front.begin(), front.end(), i) != front.end())
    {
      plwidth(1.0);
      Marker(px[i], py[i], 1.4, false);
    }
    if (points[i].isDefault)
    {
      plwidth(2.0);
      Marker(px[i], py[i], 3.0, false);
    }
    plschr(0.0, 0.8);
    const std::string text = PlotText(points[i].label);
    PLFLT             defaultHeight = 0, height = 0;
    plgchr(&defaultHeight, &height);
    const double width = kCharWidth * height * double(points[i].label.size()), lineHeight = 1.6 * height;
    const double mx = px[i] * perX, my = py[i] * perY;
    const std::vector<std::pair<double, double>> candidates =
      LabelCandidates(mx, halfWidth(i), width, lineHeight, frame);
    auto boxAt = [&](const std::pair<double, double> & c) {
      return PageBox{ c.first, c.first + width, my + c.second - 0.5 * lineHeight, my + c.second + 0.5 * lineHeight };
    };
    // Inside the frame; a label wider than the frame may run past its right edge from its left one.
    auto inside = [&](const PageBox & b) {
      return b.y0 >= frame.y0 && b.y1 <= frame.y1 && b.x0 >= frame.x0 && (b.x1 <= frame.x1 || b.x0 <= frame.x0);
    };
    auto freeOf = [&](const PageBox & b) {
      for (std::size_t k = 0; k < placed.size(); ++k)
        if (k != i && b.Overlaps(placed[k]))
          return false;
      return true;
    };
    std::pair<double, double> chosen = candidates.front();
    auto                      found = std::find_if(
      candidates.begin(), candidates.end(), [&](const auto & c) { return inside(boxAt(c)) && freeOf(boxAt(c)); });
    if (found == candidates.end())
      found = std::find_if(candidates.begin(), candidates.end(), [&](const auto & c) { return inside(boxAt(c)); });
    if (found != candidates.end())
      chosen = *found;
    const PageBox label = boxAt(chosen);
    placed.push_back(label);
    plptex(chosen.first / perX, py[i] + chosen.second / perY, 1.0, 0.0, 0.0, text.c_str());
    if (chosen.second != 0.0)
      DrawLeader(mx, my, halfWidth(i), label, perX, perY);
    plschr(0.0, 1.0);
  }
}
} // namespace

void
WriteParetoPlot(const std::string & path, const std::string & title, const std::string & errorLabel,
                const std::vector<std::string> & seriesNames, const std::vector<ParetoPoint> & points)
{
  if (points.empty())
    throw Error(path, "nothing to plot");
  const ParetoCoordinates        c = PlottedSettings(path, seriesNames, points);
  const std::vector<std::size_t> front = ParetoFront(points);
  std::lock_guard<std::mutex>    lock(PlplotLock());
  WriteFileAtomically(path, [&](const std::string & tmp) {
    BeginPage(tmp);
    // Room on the right for the labels of the slowest settings.
    const Range xr = c.x.Padded(0.08, 0.25), yr = c.y.Padded(0.10, 0.10);
    DrawAxes(xr, yr, true, true, "run time (s)", errorLabel, title);
    LegendLines legend;
    DrawSeriesLines(seriesNames, points, c, legend);
    DrawFront(front, c, legend);
    DrawSettings(points, seriesNames.size(), front, c, xr, yr);
    std::vector<std::string> notes;
    if (c.categorical)
      notes.push_back("lone dot: unordered");
    notes.push_back("edged dot: on the front");
    if (c.anyDefault)
      notes.push_back("ring: the default");
    DrawLegend(legend.names, legend.colours, legend.styles, notes);
    plend();
    return true;
  });
}
} // namespace obscura
