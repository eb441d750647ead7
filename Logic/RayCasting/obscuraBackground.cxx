// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraBackground.h"
#include "obscuraBackgroundMask.h"
#include "obscuraError.h"
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <utility>

namespace obscura
{
using background::CloseObject;
using background::Flood;
using background::Grid;
using background::PerSlice;

namespace
{
std::string
Percent(double f)
{
  std::ostringstream s;
  s.precision(3);
  s << 100.0 * f << "%";
  return s.str();
}

std::string
RangeText(const IntensityRange & r)
{
  std::ostringstream s;
  s.precision(9);
  s << "[" << r.lo << ", " << r.hi << "]";
  return s.str();
}

/** Step 1's extremes: the finite voxels' [min, max] (lo > hi when there is none). Per-slice partials reduced in slice
 * order: extremes are exact, so any thread count gives the same detection. */
std::pair<double, double>
FiniteExtremes(const Grid & grid, const float * v)
{
  const std::size_t slice = std::size_t(grid.n[0]) * grid.n[1];
  double            lo = std::numeric_limits<double>::infinity(), hi = -std::numeric_limits<double>::infinity();
  // In float (a float's min is the same number in double) and branch-free, so the loop vectorises; x - x is 0
  // exactly for the finite values only (NaN and infinities give NaN).
  using FloatExtremes = std::pair<float, float>;
  const FloatExtremes unsetFloat = { std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity() };
  for (const FloatExtremes & e : PerSlice(grid.n[2], unsetFloat, [&](int z, FloatExtremes &e) {
         float low = e.first, high = e.second;
         for (const float *p = v + z * slice, *end = p + slice; p != end; ++p)
         {
           const float x = *p;
           const bool  finite = x - x == 0.0f;
           low = finite && x < low ? x : low;
           high = finite && x > high ? x : high;
         }
         e = { low, high };
       }))
  {
    lo = std::min(lo, double(e.first));
    hi = std::max(hi, double(e.second));
  }
  return { lo, hi };
}

/** Step 1's histogram over [lo, hi] in `bins` bins: each bin's count, its lowest and highest value, and the same
 * count over the border voxels. */
struct BinnedIntensities
{
  std::vector<double> histogram, border;
  std::vector<float>  low, high;
  double              borderVoxels = 0.0;
};

BinnedIntensities
BinIntensities(const Grid & grid, const float * v, double lo, double hi, int bins)
{
  const std::size_t slice = std::size_t(grid.n[0]) * grid.n[1];
  const float       unsetLow = std::numeric_limits<float>::infinity(), unsetHigh = -unsetLow;
  const double      scale = bins / (hi - lo);
  auto              binOf = [&](double x) { return std::min(bins - 1, static_cast<int>((x - lo) * scale)); };
  // One pass: each bin's count and its lowest and highest value (step 3's range is then read from the bins).
  struct Bins
  {
    std::vector<std::uint32_t> count;
    std::vector<float>         low, high;
  };
  const Bins          emptyBins{ std::vector<std::uint32_t>(bins, 0u),
                        std::vector<float>(bins, unsetLow),
                        std::vector<float>(bins, unsetHigh) };
  std::vector<double> histogram(bins, 0.0), border(bins, 0.0);
  std::vector<float>  binLow = emptyBins.low, binHigh = emptyBins.high;
  for (const Bins & h : PerSlice(grid.n[2], emptyBins, [&](int z, Bins &h) {
         // A run of equal values (a padded border, air) is counted once at its end: the bin's counter is then not
         // a store-to-load chain through memory for every voxel. A non-finite value starts a run that counts
         // nowhere (NaN never equals itself; an infinity's run is dropped the same way).
         int           runBin = -1;
         std::uint32_t run = 0;
         float         previous = std::numeric_limits<float>::quiet_NaN();
         for (const float *p = v + z * slice, *end = p + slice; p != end; ++p)
         {
           const float x = *p;
           if (x == previous)
           {
             ++run;
             continue;
           }
           if (runBin >= 0)
             h.count[runBin] += run;
           previous = x;
           run = 1;
           runBin = std::isfinite(x) ? binOf(x) : -1;
           if (runBin >= 0)
           {
             h.low[runBin] = std::min(h.low[runBin], x);
             h.high[runBin] = std::max(h.high[runBin], x);
           }
         }
         if (runBin >= 0)
           h.count[runBin] += run;
       }))
    for (int b = 0; b < bins; ++b)
    {
      histogram[b] += double(h.count[b]);
      binLow[b] = std::min(binLow[b], h.low[b]);
      binHigh[b] = std::max(binHigh[b], h.high[b]);
    }
  double borderVoxels = 0.0;
  grid.ForEachBorderVoxel([&](std::size_t i) {
    if (std::isfinite(v[i]))
    {
      border[binOf(v[i])] += 1.0;
      borderVoxels += 1.0;
    }
  });
  return BinnedIntensities{
    std::move(histogram), std::move(border), std::move(binLow), std::move(binHigh), borderVoxels
  };
}

/** Steps 2 and 3: the bins [first, last] out from the border's mode while they stay above the tail and the smoothed
 * histogram keeps falling. */
std::pair<int, int>
ModeBins(const BinnedIntensities & h, const BackgroundDetectionOptions & o)
{
  const int                   bins = int(h.histogram.size());
  const std::vector<double> & histogram = h.histogram;
  // 2. The border's mode (ties to the lower bin).
  const int mode = int(std::max_element(h.border.begin(), h.border.end()) - h.border.begin());

  // 3. Out from the mode while the bins stay above the tail and the smoothed histogram keeps falling.
  std::vector<double> smooth(bins, 0.0);
  for (int i = 0; i < bins; ++i)
  {
    const int a = std::max(0, i - o.smoothing), b = std::min(bins - 1, i + o.smoothing);
    for (int j = a; j <= b; ++j)
      smooth[i] += histogram[j];
    smooth[i] /= double(b - a + 1);
  }
  const double tail = o.tailFraction * histogram[mode];
  // A rise of the smoothed histogram by valleyRise over its lowest value since the mode is the next mode's flank:
  // the range then ends at that lowest bin (the valley). Noise on a plateau rises far less.
  auto walk = [&](int step) {
    int    end = mode, valley = mode;
    double lowest = smooth[mode];
    for (int next = mode + step; next >= 0 && next < bins && histogram[next] >= tail; next += step)
    {
      if (smooth[next] > (1.0 + o.valleyRise) * lowest)
        return valley;
      if (smooth[next] <= lowest)
      {
        lowest = smooth[next];
        valley = next;
      }
      end = next;
    }
    return end;
  };
  return { walk(-1), walk(+1) };
}
} // namespace

IntensityRange
ParseIntensityRange(const std::string & text, const std::string & what)
{
  if (text == "none")
    return IntensityRange{};
  const std::size_t colon = text.find(':');
  auto              number = [&](const std::string & part) {
    const char * begin = part.c_str();
    char *       end = nullptr;
    const double x = std::strtod(begin, &end);
    if (part.empty() || end != begin + part.size() || !std::isfinite(x))
      throw Error(what, "'" + text + "' is not lo:hi with two finite numbers (or none)");
    return x;
  };
  if (colon == std::string::npos || text.find(':', colon + 1) != std::string::npos)
    throw Error(what, "'" + text + "' is not lo:hi with two finite numbers (or none)");
  IntensityRange r;
  r.lo = number(text.substr(0, colon));
  r.hi = number(text.substr(colon + 1));
  if (r.lo > r.hi)
    throw Error(what, "'" + text + "' has lo above hi");
  return r;
}

Background
BackgroundFromRange(const VolumeType * volume, const IntensityRange & range, double closingRadius, double margin)
{
  const Grid grid(volume);
  if (!(closingRadius >= 0.0) || !(margin >= 0.0))
    throw Error("background", "the closing radius and the margin must not be negative");
  Background b;
  b.object.assign(grid.count, 1);
  b.range = range;
  b.backgroundVoxels = Flood(grid, volume->GetBufferPointer(), range, b.object);
  if (b.backgroundVoxels && b.backgroundVoxels < grid.count)
    b.backgroundVoxels = CloseObject(b.object, volume, grid.n, closingRadius, margin);
  b.rule = range.Empty() ? "no background (none given)"
                         : "given range " + RangeText(range) +
                             " grown from the border: " + Percent(b.BackgroundFraction()) + " of the voxels";
  return b;
}

Background
DetectBackground(const VolumeType * volume, const BackgroundDetectionOptions & o)
{
  const Grid grid(volume);
  if (o.bins < 2 || !(o.tailFraction >= 0.0 && o.tailFraction <= 1.0) ||
      !(o.borderFraction >= 0.0 && o.borderFraction <= 1.0) || o.smoothing < 0 || !(o.valleyRise >= 0.0) ||
      !(o.closingRadius >= 0.0) || !(o.margin >= 0.0))
    throw Error("background", "detection options out of range");
  const float * v = volume->GetBufferPointer();
  Background    none;
  none.object.assign(grid.count, 1);

  // 1. The histogram over the finite voxels' [min, max], in double.
  const auto [lo, hi] = FiniteExtremes(grid, v);
  if (!(lo < hi))
  {
    none.rule = "no background: the volume is constant";
    return none;
  }
  const BinnedIntensities h = BinIntensities(grid, v, lo, hi, o.bins);
  // 2 and 3.
  const auto [first, last] = ModeBins(h, o);
  // The range is the voxel values the bins hold, so "in range" and "in those bins" are the same test.
  IntensityRange range;
  range.lo = std::numeric_limits<double>::infinity();
  range.hi = -std::numeric_limits<double>::infinity();
  for (int bin = first; bin <= last; ++bin)
  {
    range.lo = std::min(range.lo, double(h.low[bin]));
    range.hi = std::max(range.hi, double(h.high[bin]));
  }

  // 4. An extreme of the intensities, and most of the border.
  if (first != 0 && last != o.bins - 1)
  {
    none.rule = "no background: the border's mode " + RangeText(range) +
                " is neither the lowest nor the highest intensity (tissue cut by the field of view)";
    return none;
  }
  double inRange = 0.0;
  for (int b = first; b <= last; ++b)
    inRange += h.border[b];
  if (inRange < o.borderFraction * h.borderVoxels)
  {
    none.rule = "no background: the border's mode " + RangeText(range) + " holds only " +
                Percent(inRange / h.borderVoxels) + " of the border";
    return none;
  }

  // 5. Grown from the border.
  Background b;
  b.object.assign(grid.count, 1);
  b.range = range;
  b.backgroundVoxels = Flood(grid, v, range, b.object);
  // 7. Everything background means nothing to tell apart.
  if (b.backgroundVoxels == grid.count)
  {
    none.rule = "no background: the border's mode " + RangeText(range) + " fills the whole volume";
    return none;
  }
  // 6. Narrow clefts into the object are the object's.
  if (b.backgroundVoxels)
    b.backgroundVoxels = CloseObject(b.object, volume, grid.n, o.closingRadius, o.margin);
  b.rule = std::string(first == 0 ? "lowest" : "highest") + "-intensity border mode " + RangeText(range) +
           " grown from the border: " + Percent(b.BackgroundFraction()) + " of the voxels";
  return b;
}

std::vector<std::uint8_t>
MaskFromIntensityRanges(const VolumeType * volume, const std::vector<IntensityRange> & ranges)
{
  const Grid                grid(volume);
  const float *             v = volume->GetBufferPointer();
  std::vector<std::uint8_t> mask(grid.count, 0);
  for (std::size_t i = 0; i < grid.count; ++i)
    for (const IntensityRange & r : ranges)
      if (r.Contains(v[i]))
      {
        mask[i] = 1;
        break;
      }
  return mask;
}
} // namespace obscura
