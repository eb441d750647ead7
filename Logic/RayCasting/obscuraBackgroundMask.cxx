// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraBackgroundMask.h"

#include <algorithm>

namespace obscura::background
{
namespace
{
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

} // namespace

std::size_t
CloseObject(std::vector<std::uint8_t> & object, const VolumeType * volume, const int n[3], double radius, double margin)
{
  // In voxels, at most the axis' length: a window that long already spans the whole line (a dilation sets it, an
  // erosion clears it), so a longer one changes nothing, and a micrometre spacing cannot overflow the count.
  int r[3], m[3];
  for (int a = 0; a < 3; ++a)
  {
    r[a] = static_cast<int>(std::min(radius / volume->GetSpacing()[a] + 0.5, double(n[a])));
    m[a] = static_cast<int>(std::min(margin / volume->GetSpacing()[a] + 0.5, double(n[a])));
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

namespace
{
/** The flood's parallel sweeps over `st` (0 closed, 1 open, 2 filled): a filled voxel fills its open neighbour one way
 * along each axis (along z a slice after the other, along y a row after the other, both over whole rows; along x a
 * run of open voxels at a time), once forward and once back. Six passes that every thread shares reach most of a
 * volume's air; the scanline fill completes what they leave. */
void
SweepFill(const Grid & grid, std::uint8_t * st)
{
  const int         nx = grid.n[0], ny = grid.n[1], nz = grid.n[2];
  const std::size_t slice = std::size_t(nx) * ny;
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
}

/** The open voxels beside a filled one, in buffer order (found in parallel, slice by slice): the seeds of the
 * scanline fill. */
template <class TIndex>
std::vector<TIndex>
FillSeeds(const Grid & grid, const std::uint8_t * st)
{
  const int                        nx = grid.n[0], ny = grid.n[1], nz = grid.n[2];
  const std::size_t                slice = std::size_t(nx) * ny;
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
  return stack;
}

/** The exact completion of the flood: a sequential scanline fill from `stack`, through what the sweeps could not
 * reach (a cavity entered from below, a winding tunnel). */
template <class TIndex>
void
ScanlineFill(const Grid & grid, std::uint8_t * st, std::vector<TIndex> stack)
{
  const int nx = grid.n[0], ny = grid.n[1], nz = grid.n[2];
  auto      open = [&](std::size_t i) { return st[i] == 1; };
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
}

/** Clears `object` where the flood filled `st`; returns the number cleared (per slice, summed in slice order). */
std::size_t
ClearFilled(const Grid & grid, const std::uint8_t * st, std::vector<std::uint8_t> & object)
{
  const std::size_t        slice = std::size_t(grid.n[0]) * grid.n[1];
  const int                nz = grid.n[2];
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


/** The flood of Flood(). The set is defined by connectivity alone, so the order it is found in cannot change it.
 * TIndex is 32-bit when the volume allows (half the stack's memory). */
template <class TIndex>
std::size_t
FloodFromBorder(const Grid & grid, const float * v, const IntensityRange & range, std::vector<std::uint8_t> & object)
{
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
  SweepFill(grid, state.data());
  ScanlineFill(grid, state.data(), FillSeeds<TIndex>(grid, state.data()));
  return ClearFilled(grid, state.data(), object);
}
} // namespace

std::size_t
Flood(const Grid & grid, const float * v, const IntensityRange & range, std::vector<std::uint8_t> & object)
{
  if (range.Empty())
    return 0;
  if (grid.count <= std::numeric_limits<std::uint32_t>::max())
    return FloodFromBorder<std::uint32_t>(grid, v, range, object);
  return FloodFromBorder<std::size_t>(grid, v, range, object);
}
} // namespace obscura::background
