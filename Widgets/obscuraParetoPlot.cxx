// SPDX-License-Identifier: BSD-3-Clause
// The Pareto chart of obscuraPlot.h: error against run time, each setting labelled, the front dashed.
#include "obscuraPlot.h"
#include "obscuraError.h"
#include "obscuraPlotDrawing.h"
#include "obscuraVolumeIO.h"
#include <cmath>
#include <numeric>
#include <tuple>

namespace obscura
{
using namespace plot;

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
