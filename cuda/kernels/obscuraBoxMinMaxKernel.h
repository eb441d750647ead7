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
/** A lane step of one known at compile time, so the lanes' stores are contiguous and vectorise; a device function
 * (std::integral_constant's conversion is host-only for nvcc). */
struct UnitStep
{
  OBSCURA_HD constexpr operator int() const { return 1; }
};

/** MinOf and MaxOf that keep a NaN: a box holding one is NaN wherever the NaN falls in the window's blocks (the
 * ordered picks alone keep it only as the first operand). The same picks on ordered values. */
struct MinimumOrNaN
{
  template <class T>
  OBSCURA_HD static T
  Apply(T a, T b)
  {
    return b < a || b != b ? b : a;
  }
};
struct MaximumOrNaN
{
  template <class T>
  OBSCURA_HD static T
  Apply(T a, T b)
  {
    return a < b || b != b ? b : a;
  }
};

/** A box minimum and maximum pass along lines.axis, one thread per line: from \p input (the volume, the x pass: an
 * excluded voxel is each reduction's identity) or in place in \p minimum and \p maximum (the y and z passes). A GPU
 * thread reads its line in the volume (neighbouring threads, neighbouring voxels); a chunk of lanes (Lanes<W>, a CPU
 * worker) first copies its lines into its thread scratch (ForLaneVoxels), so that the volume is read once, a row at
 * a time, rather than in each running reduction. A chunk past the last line repeats it (computed, not written). */
template <class TIn = float>
struct BoxMinMaxLineKernel : LineKernel<BoxMinMaxLineKernel<TIn>>
{
  static constexpr int kLanes = 16;
  const TIn *          input = nullptr; ///< null: in place
  float *              minimum = nullptr;
  float *              maximum = nullptr;
  ThreadScratch<float> scratch; ///< g and h, 2 (length + 2R) values per line; a chunk's lines after (ScratchValues)
  LineThreads          lines;
  int                  radius = 0;
  bool                 exclude = false;
  double               excluded = 0.0;

  /** The thread scratch of a line; \p gathered: with room for two copies of it (where the executor runs chunks). */
  static std::size_t
  ScratchValues(const LineThreads & lines, int radius, bool gathered)
  {
    return (gathered ? 4 : 2) * static_cast<std::size_t>(lines.Length()) + 4 * radius;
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
  /** The value the reduction with \p identity reads at voxel \p i of the input. */
  OBSCURA_HD float
  InputValue(std::size_t i, float identity) const
  {
    const TIn value = input[i];
    return exclude && static_cast<double>(value) == excluded ? identity : static_cast<float>(value);
  }
  template <int W, bool Full, class Step>
  OBSCURA_HD void
  Reduce(const Index3 & first, int lanes, Step step) const
  {
    // A GPU thread's values interleaved with the other threads', a chunk's side by side (its scratch is W wide).
    const std::size_t stride = W == 1 ? scratch.threads : W, start = lines.Start(first.x, first.y);
    const std::size_t along = lines.Stride(), padded = static_cast<std::size_t>(lines.Length()) + 2 * radius;
    const int         n = lines.Length(), last = lanes - 1;
    float *           g = scratch.For(first.y * lines.RowThreads() + first.x);
    float *           h = g + padded * stride;
    for (int pass = 0; pass < 2; ++pass)
    {
      float *     out = pass == 0 ? minimum : maximum;
      const float identity = pass == 0 ? INFINITY : -INFINITY;
      auto        at = [&](int j, int l) { return start + (Full || l < last ? l : last) * step + j * along; };
      auto        write = [&](int j, int l, float value) {
        if (Full || l <= last)
          out[at(j, l)] = value;
      };
      auto reduce = [&](const auto & read) {
        if (pass == 0)
          WindowReduceLanes<W, MinimumOrNaN>(n, radius, identity, read, write, g, h, stride);
        else
          WindowReduceLanes<W, MaximumOrNaN>(n, radius, identity, read, write, g, h, stride);
      };
      if constexpr (W == 1)
        reduce([&](int j, int l) { return input ? InputValue(at(j, l), identity) : out[at(j, l)]; });
      else
      {
        // The chunk's lines after g and h: the input's once for both reductions (they differ only where a voxel
        // is excluded, the maximum's then after the minimum's), the line of each in-place pass in turn.
        float * const line = h + padded * W + (pass == 1 && input && exclude ? n * W : 0);
        if (input && pass == 0)
          ForLaneVoxels<W>(lines, first, lanes, [&](int j, int l, std::size_t i) {
            line[j * W + l] = InputValue(i, INFINITY);
            if (exclude)
              line[(n + j) * W + l] = InputValue(i, -INFINITY);
          });
        else if (!input)
          ForLaneVoxels<W>(lines, first, lanes, [&](int j, int l, std::size_t i) { line[j * W + l] = out[i]; });
        reduce([line](int j, int l) { return line[static_cast<std::size_t>(j) * W + l]; });
      }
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
BoxMinimumMaximumOn(Executor & ex, const Extent3 & extent, const TIn * volume, const int boxRadius[3], float * minimum,
                    float * maximum, bool exclude, double excluded)
{
  const int                radius[3] = { BoxRadiusOn(boxRadius[0], extent.x),
                                         BoxRadiusOn(boxRadius[1], extent.y),
                                         BoxRadiusOn(boxRadius[2], extent.z) };
  const LineThreads        passes[3] = { { extent, 0 }, { extent, 1 }, { extent, 2 } };
  const int                count = radius[2] != 0 ? 3 : 2;
  constexpr bool           gathered = BindsWorkerScratch<Executor>::value; // its workers run chunks of lanes
  const LineScratch<float> memory = LineScratchMemory<float>(ex, passes, count, [&](const LineThreads & lines) {
    return BoxMinMaxLineKernel<TIn>::ScratchValues(lines, radius[lines.axis], gathered);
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
    k.scratch = memory.For(k.lines, BoxMinMaxLineKernel<TIn>::ScratchValues(k.lines, radius[axis], gathered));
    LaunchLines(ex, k);
  }
  ReleaseLineScratch(ex, memory);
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
