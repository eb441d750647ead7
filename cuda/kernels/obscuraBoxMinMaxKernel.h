// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraBoxMinMaxKernel_h
#define obscuraBoxMinMaxKernel_h
/** \file
 * \brief The van Herk / Gil-Werman box minimum and maximum (BoxMinimumMaximumImageFilter, the CDF reconstruction
 * of VolumetricAmbientOcclusionImageFilter), the one source of the CPU and the GPU: one thread per line of each
 * axis, the window's running reductions g and h in its thread scratch. min and max pick an operand (std::min's and
 * std::max's picks), so the results are exact. \sa obscuraSeparableLines.h */
#include "obscuraSeparableLines.h"

#include <cmath>

namespace obscura::kernels
{
/** A lane step of one known at compile time, so the lanes' loads are contiguous and vectorise; a device function
 * (std::integral_constant's conversion is host-only for nvcc). */
struct UnitStep
{
  OBSCURA_HD constexpr operator int() const { return 1; }
};

/** A box minimum and maximum pass along lines.axis, one thread per line: from \p input (the volume, the x pass: an
 * excluded voxel is each reduction's identity) or in place in \p minimum and \p maximum (the y and z passes). A
 * chunk of lanes past the last line repeats it (computed, not written). */
template <class TIn = float>
struct BoxMinMaxLineKernel : LineKernel<BoxMinMaxLineKernel<TIn>>
{
  static constexpr int kLanes = 16;
  const TIn *          input = nullptr; ///< null: in place
  float *              minimum = nullptr;
  float *              maximum = nullptr;
  ThreadScratch<float> scratch; ///< g and h, 2 (length + 2R) values per line
  LineThreads          lines;
  int                  radius = 0;
  bool                 exclude = false;
  double               excluded = 0.0;

  static std::size_t
  ScratchValues(const LineThreads & lines, int radius)
  {
    return 2 * (static_cast<std::size_t>(lines.Length()) + 2 * radius);
  }
  template <int W>
  OBSCURA_HD void
  Chunk(const Index3 & first, int lanes) const
  {
    if (lanes < W)
      Reduce<W, false>(first, lanes, lines.LaneStep());
    else if (lines.axis == 0)
      Reduce<W, true>(first, lanes, lines.LaneStep());
    else
      Reduce<W, true>(first, lanes, UnitStep{}); // lanes side by side: vectorised
  }

private:
  template <int W, bool Full, class Step>
  OBSCURA_HD void
  Reduce(const Index3 & first, int lanes, Step step) const
  {
    const std::size_t start = lines.Start(first.x, first.y), stride = lines.Stride();
    const int         n = lines.Length();
    float *           g = scratch.For(first.y * lines.RowThreads() + first.x);
    float *           h = g + (static_cast<std::size_t>(n) + 2 * radius) * scratch.threads;
    const int         last = lanes - 1;
    for (int pass = 0; pass < 2; ++pass)
    {
      float *     out = pass == 0 ? minimum : maximum;
      const float identity = pass == 0 ? INFINITY : -INFINITY;
      auto        at = [&](int j, int l) { return start + (Full || l < last ? l : last) * step + j * stride; };
      auto        write = [&](int j, int l, float value) {
        if (Full || l <= last)
          out[at(j, l)] = value;
      };
      auto reduce = [&](const auto & read) {
        if (pass == 0)
          WindowReduceLanes<W, MinOf>(n, radius, identity, read, write, g, h, scratch.threads);
        else
          WindowReduceLanes<W, MaxOf>(n, radius, identity, read, write, g, h, scratch.threads);
      };
      if (input)
        reduce([&](int j, int l) {
          const TIn value = input[at(j, l)];
          return exclude && static_cast<double>(value) == excluded ? identity : static_cast<float>(value);
        });
      else
        reduce([&](int j, int l) { return out[at(j, l)]; });
    }
  }
};

/** The launches of BoxMinimumMaximumOn for \p radius (a share of progress each). */
inline int
BoxMinimumMaximumLaunches(const int radius[3])
{
  return radius[2] == 0 ? 2 : 3;
}

/** The box minimum and maximum of \p volume (device buffers throughout); voxels equal to \p excluded left out
 * when \p exclude: a box of them only gives +inf and -inf (the ends of the rest of a box beside a tie mass). */
template <class Executor, class TIn>
void
BoxMinimumMaximumOn(Executor & ex, const Extent3 & extent, const TIn * volume, const int radius[3], float * minimum,
                    float * maximum, bool exclude, double excluded)
{
  const LineThreads        passes[3] = { { extent, 0 }, { extent, 1 }, { extent, 2 } };
  const int                count = radius[2] != 0 ? 3 : 2;
  float *                  memory = LineScratchMemory<float>(ex, passes, count, [&](const LineThreads & lines) {
    return BoxMinMaxLineKernel<TIn>::ScratchValues(lines, radius[lines.axis]);
  });
  BoxMinMaxLineKernel<TIn> k;
  k.minimum = minimum;
  k.maximum = maximum;
  k.exclude = exclude;
  k.excluded = excluded;
  for (int axis = 0; axis < count; ++axis)
  {
    k.lines = passes[axis];
    k.radius = radius[axis];
    k.input = axis == 0 ? volume : nullptr;
    k.scratch = { memory, k.lines.Threads(), BoxMinMaxLineKernel<TIn>::ScratchValues(k.lines, radius[axis]) };
    ex.Launch(k.lines.Shape(), k);
  }
}

template <class Executor, class TIn>
void
RunBoxMinimumMaximum(Executor & ex, const Extent3 & extent, const TIn * volume, const int radius[3], float * minimum,
                     float * maximum)
{
  const std::size_t n = extent.Count();
  const TIn *       in = ex.Input(volume, n);
  float *           lo = ex.OutputFor(minimum, n);
  float *           hi = ex.OutputFor(maximum, n);
  BoxMinimumMaximumOn(ex, extent, in, radius, lo, hi, false, 0.0);
  ex.Download(minimum, lo, n);
  ex.Download(maximum, hi, n);
}
} // namespace obscura::kernels
#endif
