// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraBackground.h"
#include "obscuraError.h"
#include "obscuraFilterThreading.h"
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>

namespace obscura
{
namespace
{
/** fn(z, partial[z]) for every slice z in parallel, then the partials in slice order: a reduction that gives the
 * same result for any thread count. */
template <class T, class F>
std::vector<T>
PerSlice(int slices, const T & initial, F && fn)
{
  std::vector<T> partial(std::size_t(slices), initial);
  FilterThreader(nullptr)->ParallelizeArray(
    0, slices, [&](itk::SizeValueType z) { fn(int(z), partial[z]); }, nullptr);
  return partial;
}

/** fn(first, last) over [0, count) split into runs processed in parallel (disjoint writes). */
template <class F>
void
InRuns(std::size_t count, F && fn)
{
  constexpr std::size_t kRun = 1 << 16;
  FilterThreader(nullptr)->ParallelizeArray(
    0,
    (count + kRun - 1) / kRun,
    [&](itk::SizeValueType r) { fn(std::size_t(r) * kRun, std::min(count, std::size_t(r + 1) * kRun)); },
    nullptr);
}

struct Grid
{
  int         n[3];
  std::size_t count;
  explicit Grid(const VolumeType * volume)
  {
    if (!volume)
      throw Error("background", "no volume");
    const auto size = volume->GetBufferedRegion().GetSize();
    for (int a = 0; a < 3; ++a)
      n[a] = static_cast<int>(size[a]);
    count = std::size_t(n[0]) * n[1] * n[2];
    if (count == 0)
      throw Error("background", "the volume is empty");
  }
  /** Whether the faces across axis a are border: not when the volume is a slab along a (fewer voxels than a
   * quarter of its longest axis), whose faces across a are its own slices. */
  bool
  FacesAcross(int a) const
  {
    return 4 * n[a] >= std::max(n[0], std::max(n[1], n[2]));
  }
  /** Calls f(index) for every border voxel, each once, in buffer order. */
  template <class F>
  void
  ForEachBorderVoxel(F && f) const
  {
    const bool fx = FacesAcross(0), fy = FacesAcross(1), fz = FacesAcross(2);
    for (int z = 0; z < n[2]; ++z)
      for (int y = 0; y < n[1]; ++y)
      {
        const std::size_t row = (std::size_t(z) * n[1] + y) * n[0];
        if ((fz && (z == 0 || z == n[2] - 1)) || (fy && (y == 0 || y == n[1] - 1)))
          for (int x = 0; x < n[0]; ++x)
            f(row + x);
        else if (fx)
        {
          f(row);
          if (n[0] > 1)
            f(row + n[0] - 1);
        }
      }
  }
};

/** out[i] |= in[i] (dilate) or &= (erode) for i < count; the buffers do not overlap, so the loop vectorises. */
void
Combine(std::uint8_t * __restrict out, const std::uint8_t * __restrict in, int count, bool dilate)
{
  if (dilate)
    for (int i = 0; i < count; ++i)
      out[i] |= in[i];
  else
    for (int i = 0; i < count; ++i)
      out[i] &= in[i];
}

/** Binary dilation (any voxel of the window set) or erosion (all set) of `m` along one axis with the window
 * [i - r, i + r]: a count slid along each line, O(voxels) whatever r. Across x the lines are the buffer's rows;
 * across y and z a whole row (or slice) of lines slides at once, so every read and write is sequential. Outside
 * the volume counts as unset, so an erosion never keeps a voxel nearer the border than r and a closing never
 * bridges the gap between the object and the border. */
void
BoxPass(std::vector<std::uint8_t> & m, const int n[3], int axis, int r, bool dilate, std::vector<std::uint8_t> & in)
{
  if (r <= 0)
    return;
  if (r > 32767)
    throw Error("background", "a closing box wider than 65535 voxels");
  const int len = n[axis], full = 2 * r + 1;
  if (axis == 0)
  {
    // Rows are independent: a slice of rows per work item. Within a row the window is the OR (AND) of the row
    // shifted by -r..r, each shift one contiguous byte loop the compiler vectorises (O(r n / lanes) against the
    // sliding count's serial O(n)); an erosion's window reaching past the row's ends is unset.
    const std::size_t rowsPerSlice = std::size_t(n[1]);
    FilterThreader(nullptr)->ParallelizeArray(
      0,
      n[2],
      [&](itk::SizeValueType z) {
        std::vector<std::uint8_t> line(len);
        for (std::size_t row = z * rowsPerSlice; row < (z + 1) * rowsPerSlice; ++row)
        {
          std::uint8_t * out = m.data() + row * len;
          std::copy(out, out + len, line.begin());
          const int reach = std::min(r, len - 1);
          for (int k = 1; k <= reach; ++k)
          {
            const std::uint8_t * in = line.data();
            Combine(out, in + k, len - k, dilate);
            Combine(out + k, in, len - k, dilate);
          }
          if (!dilate) // windows past either end hold an unset voxel outside the volume
          {
            std::fill(out, out + std::min(r, len), std::uint8_t(0));
            std::fill(out + std::max(0, len - r), out + len, std::uint8_t(0));
          }
        }
      },
      nullptr);
    return;
  }
  const std::size_t stride = axis == 1 ? std::size_t(n[0]) : std::size_t(n[0]) * n[1];
  const std::size_t block = stride * len;
  in.assign(m.begin(), m.end()); // the window behind reads rows already written; `in` is reused across passes
  // Each block (a slice across y; the whole volume across z) slides its lines together; a work item takes a run of
  // the lines (x positions within the stride) of one block, so every write is disjoint.
  constexpr std::size_t kLines = 4096;
  const std::size_t     runs = (stride + kLines - 1) / kLines, blocks = m.size() / block;
  FilterThreader(nullptr)->ParallelizeArray(
    0,
    blocks * runs,
    [&](itk::SizeValueType item) {
      const std::size_t base = (item / runs) * block, x0 = (item % runs) * kLines, x1 = std::min(stride, x0 + kLines);
      std::vector<std::uint16_t> count(x1 - x0, 0); // 16-bit counts vectorise twice as wide as int
      auto                       add = [&](int row, int sign) {
        const std::uint8_t * src = in.data() + base + std::size_t(row) * stride;
        if (sign > 0)
          for (std::size_t x = x0; x < x1; ++x)
            count[x - x0] = std::uint16_t(count[x - x0] + (src[x] != 0));
        else
          for (std::size_t x = x0; x < x1; ++x)
            count[x - x0] = std::uint16_t(count[x - x0] - (src[x] != 0));
      };
      for (int k = 0; k <= std::min(r, len - 1); ++k)
        add(k, 1);
      for (int i = 0; i < len; ++i)
      {
        std::uint8_t * dst = m.data() + base + std::size_t(i) * stride;
        if (dilate)
          for (std::size_t x = x0; x < x1; ++x)
            dst[x] = count[x - x0] > 0;
        else
          for (std::size_t x = x0; x < x1; ++x)
            dst[x] = count[x - x0] == full;
        if (i + r + 1 < len)
          add(i + r + 1, 1);
        if (i - r >= 0)
          add(i - r, -1);
      }
    },
    nullptr);
}

/** Step 6 of the rule: the object closed with a box of half widths `radius` mm (whole voxels per axis), united
 * with itself, then dilated by `margin` mm. Returns the number of background voxels left. */
std::size_t
CloseObject(std::vector<std::uint8_t> & object, const VolumeType * volume, const int n[3], double radius, double margin)
{
  int r[3], m[3];
  for (int a = 0; a < 3; ++a)
  {
    r[a] = static_cast<int>(radius / volume->GetSpacing()[a] + 0.5);
    m[a] = static_cast<int>(margin / volume->GetSpacing()[a] + 0.5);
  }
  std::vector<std::uint8_t> closed = object, scratch;
  for (int a = 0; a < 3; ++a)
    BoxPass(closed, n, a, r[a], true, scratch);
  for (int a = 0; a < 3; ++a)
    BoxPass(closed, n, a, r[a], false, scratch);
  InRuns(object.size(), [&](std::size_t first, std::size_t last) {
    for (std::size_t i = first; i < last; ++i)
      object[i] |= closed[i];
  });
  for (int a = 0; a < 3; ++a)
    BoxPass(object, n, a, m[a], true, scratch);
  std::size_t background = 0;
  for (std::size_t i = 0; i < object.size(); ++i)
    background += !object[i];
  return background;
}

/** Step 5 of the rule: the voxels in `range` 6-connected to the border through voxels in `range` (and not already
 * cleared in `object`); clears `object` there and returns their number. The set is defined by connectivity alone,
 * so the order it is found in cannot change it. First, parallel sweeps: a filled voxel fills its open neighbour
 * one way along each axis (along z a slice after the other, along y a row after the other, both over whole rows;
 * along x a run of open voxels at a time), once forward and once back, which reaches most of a volume's air in
 * six passes that every thread shares. Then the exact completion: a sequential scanline fill from every open voxel
 * beside a filled one, through what the sweeps could not reach (a cavity entered from below, a winding tunnel).
 * TIndex is 32-bit when the volume allows (half the stack's memory). */
template <class TIndex>
std::size_t
FloodFromBorder(const Grid & grid, const float * v, const IntensityRange & range, std::vector<std::uint8_t> & object)
{
  const int         nx = grid.n[0], ny = grid.n[1], nz = grid.n[2];
  const std::size_t slice = std::size_t(nx) * ny;
  // state: 0 closed (object, or outside the range), 1 open (in range, not reached yet), 2 filled.
  std::vector<std::uint8_t> state(grid.count);
  InRuns(grid.count, [&](std::size_t first, std::size_t last) {
    for (std::size_t i = first; i < last; ++i)
      state[i] = object[i] && range.Contains(v[i]) ? 1 : 0;
  });
  grid.ForEachBorderVoxel([&](std::size_t i) {
    if (state[i] == 1)
      state[i] = 2;
  });
  std::uint8_t * st = state.data();
  // Row `to` takes the fill of row `from`: an open voxel (1) beside a filled one (2) is filled; written
  // branch-free so the byte loop vectorises.
  auto take = [](std::uint8_t * to, const std::uint8_t * from, std::size_t count) {
    for (std::size_t x = 0; x < count; ++x)
      to[x] = std::uint8_t(to[x] + ((to[x] == 1) & (from[x] == 2)));
  };
  constexpr std::size_t kColumns = 8192; // a work item's share of a slice along z
  for (int direction : { +1, -1 })
  {
    // Along z: each run of columns walks the slices in order.
    FilterThreader(nullptr)->ParallelizeArray(
      0,
      (slice + kColumns - 1) / kColumns,
      [&](itk::SizeValueType item) {
        const std::size_t c0 = std::size_t(item) * kColumns, c1 = std::min(slice, c0 + kColumns);
        for (int k = 1; k < nz; ++k)
        {
          const int z = direction > 0 ? k : nz - 1 - k, from = z - direction;
          take(st + z * slice + c0, st + from * slice + c0, c1 - c0);
        }
      },
      nullptr);
    // Along y: each slice walks its rows in order.
    FilterThreader(nullptr)->ParallelizeArray(
      0,
      nz,
      [&](itk::SizeValueType z) {
        for (int k = 1; k < ny; ++k)
        {
          const int y = direction > 0 ? k : ny - 1 - k, from = y - direction;
          take(st + z * slice + std::size_t(y) * nx, st + z * slice + std::size_t(from) * nx, nx);
        }
      },
      nullptr);
    // Along x: a run of open voxels with a filled one in it fills whole.
    FilterThreader(nullptr)->ParallelizeArray(
      0,
      nz,
      [&](itk::SizeValueType z) {
        for (std::size_t row = z * std::size_t(ny); row < (z + 1) * std::size_t(ny); ++row)
        {
          std::uint8_t * r = st + row * nx;
          for (int x = 0; x < nx;)
          {
            if (r[x] == 0)
            {
              ++x;
              continue;
            }
            int  end = x;
            bool reached = false;
            for (; end < nx && r[end] != 0; ++end)
              reached = reached || r[end] == 2;
            if (reached)
              std::fill(r + x, r + end, std::uint8_t(2));
            x = end;
          }
        }
      },
      nullptr);
  }
  // The completion, from every open voxel beside a filled one (found in parallel, slice by slice, in buffer order).
  std::vector<std::vector<TIndex>> frontier(static_cast<std::size_t>(nz));
  FilterThreader(nullptr)->ParallelizeArray(
    0,
    nz,
    [&](itk::SizeValueType zz) {
      const int z = int(zz);
      for (int y = 0; y < ny; ++y)
      {
        const std::size_t row = (std::size_t(z) * ny + y) * nx;
        for (int x = 0; x < nx; ++x)
        {
          const std::size_t i = row + x;
          if (st[i] != 1)
            continue;
          const bool beside = (x > 0 && st[i - 1] == 2) || (x + 1 < nx && st[i + 1] == 2) ||
                              (y > 0 && st[i - nx] == 2) || (y + 1 < ny && st[i + nx] == 2) ||
                              (z > 0 && st[i - slice] == 2) || (z + 1 < nz && st[i + slice] == 2);
          if (beside)
            frontier[z].push_back(static_cast<TIndex>(i));
        }
      }
    },
    nullptr);
  std::vector<TIndex> stack;
  for (const std::vector<TIndex> & f : frontier)
    stack.insert(stack.end(), f.begin(), f.end());
  auto open = [&](std::size_t i) { return st[i] == 1; };
  // One seed per run of open voxels of `row` within [l, r].
  auto seedRuns = [&](std::size_t row, int l, int r) {
    const std::size_t base = row * nx;
    for (int x = l; x <= r; ++x)
      if (open(base + x))
      {
        stack.push_back(static_cast<TIndex>(base + x));
        while (x + 1 <= r && open(base + x + 1))
          ++x;
      }
  };
  // A scanline fill: each seed fills its whole run along x and seeds the runs beside it in the four neighbouring
  // rows, so coordinates are divided out once per run, not per voxel.
  while (!stack.empty())
  {
    const std::size_t i = stack.back();
    stack.pop_back();
    if (!open(i))
      continue; // filled since it was seeded
    const std::size_t row = i / nx, base = row * nx;
    int               l = int(i - base), r = l;
    while (l > 0 && open(base + l - 1))
      --l;
    while (r + 1 < nx && open(base + r + 1))
      ++r;
    std::fill(st + base + l, st + base + r + 1, std::uint8_t(2));
    const int y = int(row % ny), z = int(row / ny);
    if (y > 0)
      seedRuns(row - 1, l, r);
    if (y + 1 < ny)
      seedRuns(row + 1, l, r);
    if (z > 0)
      seedRuns(row - ny, l, r);
    if (z + 1 < nz)
      seedRuns(row + ny, l, r);
  }
  // The filled voxels leave the object; their count per slice, summed in slice order.
  std::vector<std::size_t> filled(std::size_t(nz), 0);
  FilterThreader(nullptr)->ParallelizeArray(
    0,
    nz,
    [&](itk::SizeValueType z) {
      std::size_t n = 0;
      for (std::size_t i = z * slice; i < (z + 1) * slice; ++i)
      {
        const bool background = st[i] == 2;
        object[i] = std::uint8_t(object[i] & !background);
        n += background;
      }
      filled[z] = n;
    },
    nullptr);
  std::size_t total = 0;
  for (std::size_t n : filled)
    total += n;
  return total;
}

std::size_t
Flood(const Grid & grid, const float * v, const IntensityRange & range, std::vector<std::uint8_t> & object)
{
  if (range.Empty())
    return 0;
  if (grid.count <= std::numeric_limits<std::uint32_t>::max())
    return FloodFromBorder<std::uint32_t>(grid, v, range, object);
  return FloodFromBorder<std::size_t>(grid, v, range, object);
}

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
  // Each pass over the voxels runs by slices with per-slice partials reduced in slice order (extremes and counts
  // are exact, so any thread count gives the same detection).
  const std::size_t slice = std::size_t(grid.n[0]) * grid.n[1];
  using Extremes = std::pair<double, double>;
  const Extremes unset = { std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity() };
  double         lo = unset.first, hi = unset.second;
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
  if (!(lo < hi))
  {
    none.rule = "no background: the volume is constant";
    return none;
  }
  const int    bins = o.bins;
  const double scale = bins / (hi - lo);
  auto         binOf = [&](double x) { return std::min(bins - 1, static_cast<int>((x - lo) * scale)); };
  // One pass: each bin's count and its lowest and highest value (step 3's range is then read from the bins).
  struct Bins
  {
    std::vector<std::uint32_t> count;
    std::vector<float>         low, high;
  };
  const Bins          emptyBins{ std::vector<std::uint32_t>(bins, 0u),
                        std::vector<float>(bins, unsetFloat.first),
                        std::vector<float>(bins, unsetFloat.second) };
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

  // 2. The border's mode (ties to the lower bin).
  const int mode = int(std::max_element(border.begin(), border.end()) - border.begin());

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
  const int first = walk(-1), last = walk(+1);
  // The range is the voxel values the bins hold, so "in range" and "in those bins" are the same test.
  IntensityRange range;
  range.lo = unset.first;
  range.hi = unset.second;
  for (int bin = first; bin <= last; ++bin)
  {
    range.lo = std::min(range.lo, double(binLow[bin]));
    range.hi = std::max(range.hi, double(binHigh[bin]));
  }

  // 4. An extreme of the intensities, and most of the border.
  if (first != 0 && last != bins - 1)
  {
    none.rule = "no background: the border's mode " + RangeText(range) +
                " is neither the lowest nor the highest intensity (tissue cut by the field of view)";
    return none;
  }
  double inRange = 0.0;
  for (int b = first; b <= last; ++b)
    inRange += border[b];
  if (inRange < o.borderFraction * borderVoxels)
  {
    none.rule = "no background: the border's mode " + RangeText(range) + " holds only " +
                Percent(inRange / borderVoxels) + " of the border";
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
