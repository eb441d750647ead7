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
  const int len = n[axis], full = 2 * r + 1;
  if (axis == 0)
  {
    // Rows are independent: a slice of rows per work item.
    const std::size_t rowsPerSlice = std::size_t(n[1]);
    FilterThreader(nullptr)->ParallelizeArray(
      0,
      n[2],
      [&](itk::SizeValueType z) {
        std::vector<std::uint8_t> line(len);
        for (std::size_t row = z * rowsPerSlice; row < (z + 1) * rowsPerSlice; ++row)
        {
          const std::size_t base = row * len;
          std::copy(m.begin() + base, m.begin() + base + len, line.begin());
          int count = 0;
          for (int k = 0; k <= std::min(r, len - 1); ++k)
            count += line[k] != 0;
          for (int i = 0; i < len; ++i)
          {
            m[base + i] = dilate ? count > 0 : count == full;
            if (i + r + 1 < len)
              count += line[i + r + 1] != 0;
            if (i - r >= 0)
              count -= line[i - r] != 0;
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
      std::vector<int>  count(x1 - x0, 0);
      auto              add = [&](int row, int sign) {
        const std::uint8_t * src = in.data() + base + std::size_t(row) * stride;
        for (std::size_t x = x0; x < x1; ++x)
          count[x - x0] += sign * (src[x] != 0);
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

/** Step 5 of the rule: a 6-connected flood fill from the border through voxels in `range`; clears `object` there.
 * Returns the number of background voxels. A scanline fill: each seed fills its whole run along x and seeds the
 * runs beside it in the four neighbouring rows, so coordinates are divided out once per run, not per voxel. The
 * fill reads one byte per voxel (`open`: in the range and not filled yet), made in parallel first; the fill itself
 * is sequential, so its result is the same for any thread count. TIndex is 32-bit when the volume allows (half the
 * stack's memory). */
template <class TIndex>
std::size_t
FloodFromBorder(const Grid & grid, const float * v, const IntensityRange & range, std::vector<std::uint8_t> & object)
{
  const int                 nx = grid.n[0], ny = grid.n[1], nz = grid.n[2];
  std::vector<std::uint8_t> fillable(grid.count);
  InRuns(grid.count, [&](std::size_t first, std::size_t last) {
    for (std::size_t i = first; i < last; ++i)
      fillable[i] = object[i] && range.Contains(v[i]);
  });
  auto                open = [&](std::size_t i) { return fillable[i] != 0; };
  std::vector<TIndex> stack;
  grid.ForEachBorderVoxel([&](std::size_t i) {
    if (open(i))
      stack.push_back(static_cast<TIndex>(i));
  });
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
  std::size_t filled = 0;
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
    std::fill(fillable.begin() + base + l, fillable.begin() + base + r + 1, std::uint8_t(0));
    std::fill(object.begin() + base + l, object.begin() + base + r + 1, std::uint8_t(0));
    filled += std::size_t(r - l + 1);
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
  return filled;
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
  for (const Extremes & e : PerSlice(grid.n[2], unset, [&](int z, Extremes &e) {
         for (const float *p = v + z * slice, *end = p + slice; p != end; ++p)
           if (std::isfinite(*p))
           {
             e.first = std::min(e.first, double(*p));
             e.second = std::max(e.second, double(*p));
           }
       }))
  {
    lo = std::min(lo, e.first);
    hi = std::max(hi, e.second);
  }
  if (!(lo < hi))
  {
    none.rule = "no background: the volume is constant";
    return none;
  }
  const int           bins = o.bins;
  const double        scale = bins / (hi - lo);
  auto                binOf = [&](double x) { return std::min(bins - 1, static_cast<int>((x - lo) * scale)); };
  std::vector<double> histogram(bins, 0.0), border(bins, 0.0);
  for (const std::vector<double> &h : PerSlice(grid.n[2], histogram, [&](int z, std::vector<double> &h) {
         for (const float *p = v + z * slice, *end = p + slice; p != end; ++p)
           if (std::isfinite(*p))
             h[binOf(*p)] += 1.0;
       }))
    for (int b = 0; b < bins; ++b)
      histogram[b] += h[b];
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
  for (const Extremes & e : PerSlice(grid.n[2], unset, [&](int z, Extremes &e) {
         for (const float *p = v + z * slice, *end = p + slice; p != end; ++p)
           if (std::isfinite(*p))
           {
             const int b = binOf(*p);
             if (b >= first && b <= last)
             {
               e.first = std::min(e.first, double(*p));
               e.second = std::max(e.second, double(*p));
             }
           }
       }))
  {
    range.lo = std::min(range.lo, e.first);
    range.hi = std::max(range.hi, e.second);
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
