// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraVoxelLineSet_h
#define obscuraVoxelLineSet_h
/** \file
 * \brief The obscurance sweep's lines (thesis sec. 5.3.1): parallel 3D Bresenham lines along one direction that cover
 * every voxel once, as the host builds them and as a device thread reads them.
 * \sa obscuraObscuranceKernel.h, obscura::VoxelLines */
#include "obscuraKernelLaunch.h"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace obscura::kernels
{
/** What a device thread needs of a VoxelLineSet: the template and the line numbering (see VoxelLineSet). */
struct VoxelLineView
{
  const int *            a = nullptr; ///< template minor coordinates per step (monotone)
  const int *            b = nullptr;
  const std::ptrdiff_t * stepOffset = nullptr;
  int                    steps = 0;
  bool                   increasingA = true, increasingB = true;
  int                    sizeA = 1, sizeB = 1;
  std::ptrdiff_t         strideA = 1, strideB = 1;
  int                    minU = 0, minV = 0, countU = 0, countV = 0;

  /** The first s in [0, n) where `values[s] < bound` (mode 0), `<= bound` (1), `> bound` (2) or `>= bound` (3)
   * fails, the predicate holding on a prefix: what std::partition_point finds, by the same bisection. */
  OBSCURA_HD static int
  FirstFailing(const int * values, int n, int mode, int bound)
  {
    int first = 0, count = n;
    while (count > 0)
    {
      const int  half = count / 2, x = values[first + half];
      const bool holds = mode == 0 ? x < bound : mode == 1 ? x <= bound : mode == 2 ? x > bound : x >= bound;
      if (holds)
      {
        first += half + 1;
        count -= half + 1;
      }
      else
        count = half;
    }
    return first;
  }
  /** Steps s where lo <= values[s] <= hi (values monotone): an interval [begin, end). */
  OBSCURA_HD static void
  Interval(const int * values, int n, bool increasing, int lo, int hi, int & begin, int & end)
  {
    begin = increasing ? FirstFailing(values, n, 0, lo) : FirstFailing(values, n, 2, hi);
    end = increasing ? FirstFailing(values, n, 1, hi) : FirstFailing(values, n, 3, lo);
  }
  /** Line l: the voxel at step s (begin <= s < end) has linear index base + stepOffset[s]. */
  OBSCURA_HD void
  GetLine(std::size_t l, std::ptrdiff_t & base, int & begin, int & end) const
  {
    const int u = minU + int(l % std::size_t(countU));
    const int v = minV + int(l / std::size_t(countU));
    int       b0, e0, b1, e1;
    Interval(a, steps, increasingA, -u, sizeA - 1 - u, b0, e0);
    Interval(b, steps, increasingB, -v, sizeB - 1 - v, b1, e1);
    begin = b0 > b1 ? b0 : b1;
    const int e = e0 < e1 ? e0 : e1;
    end = begin > e ? begin : e;
    base = u * strideA + v * strideB;
  }
  OBSCURA_HD std::size_t
             LineCount() const
  {
    return std::size_t(countU) * std::size_t(countV);
  }
};

/** \brief Parallel 3D Bresenham lines along one direction, every voxel on exactly one line: the construction
 * obscura::VoxelLines documents and uses (host code; the view above is what a thread reads). */
struct VoxelLineSet
{
  int                         major = 0, minorA = 1, minorB = 2;
  double                      step[3] = { 0, 0, 0 }; ///< the direction scaled to |step[major]| = 1
  int                         size[3] = { 1, 1, 1 };
  std::ptrdiff_t              stride[3] = { 1, 1, 1 };
  std::vector<int>            a, b;
  std::vector<std::ptrdiff_t> stepOffset;
  int                         minU = 0, minV = 0, countU = 0, countV = 0;

  /** `size` >= 1 per axis, `d` finite and non-zero (the caller checks). */
  VoxelLineSet(const int gridSize[3], const double d[3])
  {
    for (int i = 0; i < 3; ++i)
      size[i] = gridSize[i];
    for (int i = 1; i < 3; ++i)
      if (std::abs(d[i]) > std::abs(d[major]))
        major = i;
    // Minor axes in axis order, so that u runs along the smaller stride.
    minorA = major == 0 ? 1 : 0;
    minorB = major == 2 ? 1 : 2;
    const double m = std::abs(d[major]);
    for (int i = 0; i < 3; ++i)
      step[i] = d[i] / m;
    stride[0] = 1;
    stride[1] = std::ptrdiff_t(size[0]);
    stride[2] = std::ptrdiff_t(size[0]) * size[1];
    const int n = size[major];
    a.resize(n);
    b.resize(n);
    stepOffset.resize(n);
    for (int s = 0; s < n; ++s)
    {
      a[s] = int(std::floor(s * step[minorA] + 0.5));
      b[s] = int(std::floor(s * step[minorB] + 0.5));
      const int along = step[major] > 0 ? s : n - 1 - s;
      stepOffset[s] = along * stride[major] + a[s] * stride[minorA] + b[s] * stride[minorB];
    }
    int minA = a[0], maxA = a[0], minB = b[0], maxB = b[0];
    for (int s = 1; s < n; ++s)
    {
      minA = a[s] < minA ? a[s] : minA;
      maxA = a[s] > maxA ? a[s] : maxA;
      minB = b[s] < minB ? b[s] : minB;
      maxB = b[s] > maxB ? b[s] : maxB;
    }
    // u = a - A[s] over all grid a and template steps s.
    minU = -maxA;
    countU = size[minorA] + maxA - minA;
    minV = -maxB;
    countV = size[minorB] + maxB - minB;
  }
  /** The view on these host arrays (or on device copies of them, given as the pointers). */
  VoxelLineView
  View(const int * aData, const int * bData, const std::ptrdiff_t * offsets) const
  {
    VoxelLineView v;
    v.a = aData;
    v.b = bData;
    v.stepOffset = offsets;
    v.steps = int(stepOffset.size());
    v.increasingA = step[minorA] >= 0;
    v.increasingB = step[minorB] >= 0;
    v.sizeA = size[minorA];
    v.sizeB = size[minorB];
    v.strideA = stride[minorA];
    v.strideB = stride[minorB];
    v.minU = minU;
    v.minV = minV;
    v.countU = countU;
    v.countV = countV;
    return v;
  }
  VoxelLineView
  View() const
  {
    return View(a.data(), b.data(), stepOffset.data());
  }
};
} // namespace obscura::kernels
#endif
