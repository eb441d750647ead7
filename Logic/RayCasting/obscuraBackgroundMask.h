// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraBackgroundMask_h
#define obscuraBackgroundMask_h
/** \file
 * \brief The mask operations of background detection (obscuraBackground.h): the flood from the border through an
 * intensity range (step 5) and the closing of the object (step 6), on one byte per voxel, in parallel and with the
 * same result for any thread count. */
#include "obscuraBackground.h"
#include "obscuraError.h"
#include "obscuraFilterThreading.h"
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace obscura::background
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

/** A volume's voxel grid: its size and count (a volume of no voxels is an error), and its border. */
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

/** Step 5 of the rule: the voxels in `range` 6-connected to the border through voxels in `range` (and not already
 * cleared in `object`); clears `object` there and returns their number. */
std::size_t
Flood(const Grid & grid, const float * v, const IntensityRange & range, std::vector<std::uint8_t> & object);

/** Step 6 of the rule: the object closed with a box of half widths `radius` mm (whole voxels per axis), united
 * with itself, then dilated by `margin` mm. Returns the number of background voxels left. */
std::size_t
CloseObject(std::vector<std::uint8_t> & object, const VolumeType * volume, const int n[3], double radius,
            double margin);
} // namespace obscura::background
#endif
