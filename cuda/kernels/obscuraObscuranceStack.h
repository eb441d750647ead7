// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraObscuranceStack_h
#define obscuraObscuranceStack_h
/** \file
 * \brief A sweep thread's memory (thesis sec. 5.3.1): the voxel cells and the stack of still-unoccluded voxels, a fixed
 * ring in a GPU thread's local memory or per-worker arrays as long as a line on the CPU.
 * \sa ObscuranceSweepKernel */
#include "obscuraKernelLaunch.h"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace obscura::kernels
{
/** Live stack entries a GPU thread holds: the device sweep needs reach + 1 <= kObscuranceStack (a power of two). */
constexpr int kObscuranceStack = 256;

/** A voxel's sweep state side by side: the density the occlusion test compares, the fixed-point obscurance sum and
 * the int16 unit normal (0 without one). A line step along the major axis jumps a row or a plane, so the sweep is
 * bound by cache misses: one cell per step instead of three arrays. */
struct alignas(16) ObscuranceCell
{
  float         density;
  std::uint32_t sum;
  std::int16_t  normal[3];
};

/** \brief A GPU thread's sweep memory: the stack of still-unoccluded voxels as a ring of N entries in local memory
 * (live entries lie within `reach` steps of the current voxel, so it holds any line with reach + 1 <= N), and the
 * line gathered G steps at a time. \sa ObscuranceLineStack, the CPU's. */
template <int N, int G>
struct ObscuranceRingStack
{
  static_assert(N > 0 && (N & (N - 1)) == 0, "the ring's size is a power of two");
  static constexpr bool kPrefetchNextLine = false;
  int                   step[N];
  float                 density[N];
  std::ptrdiff_t        lineVoxel[G];
  float                 lineDensity[G];
  OBSCURA_HD explicit ObscuranceRingStack(int) {}
  /** Steps gathered before their stack runs. */
  OBSCURA_HD int
  Gather(int) const
  {
    return G;
  }
  OBSCURA_HD int &
  Step(int entry)
  {
    return step[entry & (N - 1)];
  }
  OBSCURA_HD float &
  Density(int entry)
  {
    return density[entry & (N - 1)];
  }
  /** The linear index of the line's voxel at `step`, recomputed from the line (stepOffset from its first step): the
   * ring holds only the last G gathered steps. */
  OBSCURA_HD static std::ptrdiff_t
  Voxel(int step, std::ptrdiff_t base, const std::ptrdiff_t * stepOffset)
  {
    return base + stepOffset[step];
  }
  OBSCURA_HD static void
  Prefetch(const void *)
  {}
};

/** The device sweep's memory (kObscuranceStack entries, ObscuranceFitsStack). */
using ObscuranceDeviceStack = ObscuranceRingStack<kObscuranceStack, 16>;

/** \brief A CPU thread's sweep memory (host code): arrays as long as the direction's lines, reused by every line a
 * worker thread sweeps, so any d_max fits. The whole line is gathered at once (a loop without data-dependent
 * branches keeps many cache misses in flight, where the stack loop would wait for each behind its mispredicted
 * pops), and the next line's cells are prefetched while this line's stack runs, so that its gather finds them in
 * the cache. \sa ObscuranceRingStack, the GPU's. */
class ObscuranceLineStack
{
public:
  static constexpr bool kPrefetchNextLine = true;
  std::ptrdiff_t *      lineVoxel;
  float *               lineDensity;
  explicit ObscuranceLineStack(int steps)
  {
    Arrays & a = ThreadArrays();
    if (a.step.size() < std::size_t(steps))
    {
      a.step.resize(steps);
      a.density.resize(steps);
      a.lineVoxel.resize(steps);
      a.lineDensity.resize(steps);
    }
    m_Step = a.step.data();
    m_Density = a.density.data();
    lineVoxel = a.lineVoxel.data();
    lineDensity = a.lineDensity.data();
  }
  int
  Gather(int length) const
  {
    return length;
  }
  int &
  Step(int entry)
  {
    return m_Step[entry];
  }
  float &
  Density(int entry)
  {
    return m_Density[entry];
  }
  /** The linear index of the line's voxel at `step`: the gathered copy (the whole line is gathered at once), which
   * keeps the line's base and offsets out of the registers of the stack loop. */
  std::ptrdiff_t
  Voxel(int step, std::ptrdiff_t, const std::ptrdiff_t *) const
  {
    return lineVoxel[step];
  }
  static void
  Prefetch(const void * p)
  {
    __builtin_prefetch(p, 1);
  }

private:
  struct Arrays
  {
    std::vector<int>            step;
    std::vector<float>          density, lineDensity;
    std::vector<std::ptrdiff_t> lineVoxel;
  };
  static Arrays &
  ThreadArrays()
  {
    thread_local Arrays arrays;
    return arrays;
  }
  int *   m_Step;
  float * m_Density;
};
} // namespace obscura::kernels
#endif
