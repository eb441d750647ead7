// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraObscuranceKernel_h
#define obscuraObscuranceKernel_h
/** \file
 * \brief The obscurance sweep (thesis sec. 5.3.1, eqs. 5.1, 5.3): itk::VolumetricObscuranceImageFilter's whole
 * computation, the one source of its CPU path (obscura::ThreaderExecutor), the emulated launch and the GPU (nvcc
 * builds with --fmad=false; the only libm calls, sqrt and lround, are correctly rounded on both sides; rho's tables
 * are made on the host), so every executor gives the same bits.
 *
 * Five launches: the density (intensity or the classification's opacity) and the unit normal per voxel, the
 * initial fixed-point sums per voxel, then per direction one thread per parallel line (VoxelLineSet: no two lines
 * of a direction share a voxel, so each thread owns the sums of its voxels and a direction needs no atomics;
 * directions run one launch after the other), and the per-voxel normalisation. A sweep thread's stack of
 * still-unoccluded voxels is its `Stack`: a fixed ring in a GPU thread's local memory (ObscuranceDeviceStack),
 * per-worker arrays as long as a line on the CPU (ObscuranceLineStack). */
#include "obscuraKernelLaunch.h"
#include "obscuraTableIndex.h"
#include "obscuraVoxelLineSet.h"
// The lines before the stack, as declared before the split: GCC's code for the CPU path follows declaration order.
#include "obscuraObscuranceStack.h"

#include <cmath>
#include <cstdint>
#include <vector>

namespace obscura::kernels
{
/** The distance function rho(d) of the obscurance integral (thesis sec. 5.3.2, fig. 5.3), d in (0, d_max]: the
 * one definition of the option (itk::ObscuranceEnums::Rho, the logic's and vtkObscuraLogic's are this one). */
enum class ObscuranceRho : int
{
  AllOrNothing = 0,
  Linear = 1,
  Exponential = 2,
  SquareRoot = 3
};

/** rho at x = d / d_max in (0, 1] (host: expm1 is glibc's, so the tables are the filter's). */
inline double
ObscuranceRhoValue(ObscuranceRho rho, double x)
{
  switch (rho)
  {
    case ObscuranceRho::AllOrNothing:
      return 0.0;
    case ObscuranceRho::Linear:
      return x;
    case ObscuranceRho::Exponential:
      return -std::expm1(-x);
    default:
      return std::sqrt(x);
  }
}

/** The fixed-point term of a value in [0, 1]: value * scale rounded half up. */
OBSCURA_HD inline std::uint32_t
ObscuranceQuantize(double value, std::uint32_t scale)
{
  return std::uint32_t(value * scale + 0.5);
}

/** The cosine weight max(0, n . w) of a stored int16 normal (1 for the zero normal). */
OBSCURA_HD inline double
ObscuranceNormalWeight(const std::int16_t * n, const double * w)
{
  if (n[0] == 0 && n[1] == 0 && n[2] == 0)
    return 1.0;
  const double c = (n[0] * w[0] + n[1] * w[1] + n[2] * w[2]) / 32767.0;
  return c > 0.0 ? c : 0.0;
}

/** The classification's intensity -> table index (obscura::Classification::ScalarIndexer). */
using ObscuranceIndexer = ScalarIndexer;

/** The volume's grid as the sweep needs it. */
struct ObscuranceGrid
{
  Extent3 extent;
  double  spacing[3] = { 1, 1, 1 };
  /** Index-space gradient -> physical gradient, row-major: the transpose of the physical-to-index matrix. */
  double toPhysical[9] = { 1, 0, 0, 0, 1, 0, 0, 0, 1 };
  /** Physical -> index, row-major (maps each physical direction to the lines' index-space direction). */
  double physicalToIndex[9] = { 1, 0, 0, 0, 1, 0, 0, 0, 1 };
};

/** The filter's parameters, as plain values. */
struct ObscuranceParameters
{
  int               directions = 0;
  const double *    omega = nullptr; ///< 3 per direction: the unit physical directions, in the filter's order
  double            dmax = 64.0;     ///< mm
  ObscuranceRho     rho = ObscuranceRho::SquareRoot;
  bool              hemisphere = true;
  bool              opacityDensity = false;
  bool              color = false;
  double            ambient[3] = { 1, 1, 1 }; ///< clamped to [0, 1]
  ObscuranceIndexer indexer;                  ///< {0, 0, 0} without a classification
  const float *     opacity = nullptr;        ///< the classification's tables (host), `tableSize` entries
  const float *     rgb = nullptr;            ///< 3 per entry
  std::size_t       tableSize = 0;
};

/** floor((2^32 - 1) / n): n terms of at most 1 cannot overflow. */
inline std::uint32_t
ObscuranceScale(int directions)
{
  return std::uint32_t(0xffffffffu / unsigned(directions));
}

struct ObscuranceDensityKernel
{
  const float *     intensity = nullptr;
  const float *     opacity = nullptr;
  ObscuranceCell *  cells = nullptr;
  Extent3           extent;
  ObscuranceIndexer indexer;
  bool              opacityDensity = false;
  OBSCURA_HD void
  operator()(const Index3 & i) const
  {
    if (!extent.Contains(i))
      return;
    const std::size_t v = extent.Offset(i.x, i.y, i.z);
    cells[v].density = opacityDensity ? opacity[indexer(intensity[v])] : intensity[v];
  }
};

/** n = -grad D / |grad D| rounded to int16 (0 where grad D = 0): central differences, one-sided at the border. */
struct ObscuranceNormalKernel
{
  ObscuranceCell * cells = nullptr; ///< reads the densities, writes the normals
  Extent3          extent;
  double           toPhysical[9] = {};
  OBSCURA_HD void
  operator()(const Index3 & i) const
  {
    if (!extent.Contains(i))
      return;
    const int            at[3] = { i.x, i.y, i.z };
    const int            size[3] = { extent.x, extent.y, extent.z };
    const std::ptrdiff_t stride[3] = { 1, std::ptrdiff_t(extent.x), std::ptrdiff_t(extent.x) * extent.y };
    const std::ptrdiff_t centre = std::ptrdiff_t(extent.Offset(i.x, i.y, i.z));
    double               g[3] = { 0.0, 0.0, 0.0 };
    for (int a = 0; a < 3; ++a)
    {
      const bool lo = at[a] > 0, hi = at[a] + 1 < size[a];
      if (lo || hi)
        g[a] = (double(cells[centre + (hi ? stride[a] : 0)].density) -
                double(cells[centre - (lo ? stride[a] : 0)].density)) /
               double(int(lo) + int(hi));
    }
    double p[3];
    for (int r = 0; r < 3; ++r)
      p[r] = toPhysical[3 * r] * g[0] + toPhysical[3 * r + 1] * g[1] + toPhysical[3 * r + 2] * g[2];
    const double   length = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    std::int16_t * n = cells[centre].normal;
    for (int a = 0; a < 3; ++a)
      n[a] = length > 0.0 ? std::int16_t(lround(-p[a] / length * 32767.0)) : std::int16_t(0);
  }
};

/** The sums as if no direction were occluded (the sum of the rounded weights, also the denominator). */
struct ObscuranceInitialKernel
{
  ObscuranceCell * cells = nullptr; ///< reads the normals, writes the sums
  const double *   omega = nullptr;
  std::uint32_t *  denominator = nullptr;
  std::uint32_t *  colorSum = nullptr; ///< 3 per voxel, or null
  Extent3          extent;
  int              directions = 0;
  std::uint32_t    scale = 0;
  std::uint32_t    ambientQ[3] = {};
  double           ambient[3] = {};
  OBSCURA_HD void
  operator()(const Index3 & i) const
  {
    if (!extent.Contains(i))
      return;
    const std::size_t    v = extent.Offset(i.x, i.y, i.z);
    const std::int16_t * n = cells[v].normal;
    std::uint32_t        d = 0, cs[3] = { 0, 0, 0 };
    if (n[0] == 0 && n[1] == 0 && n[2] == 0)
    {
      d = scale * unsigned(directions);
      for (int c = 0; c < 3; ++c)
        cs[c] = ambientQ[c] * unsigned(directions);
    }
    else
      for (int dir = 0; dir < directions; ++dir)
      {
        const double w = ObscuranceNormalWeight(n, omega + 3 * dir);
        d += ObscuranceQuantize(w, scale);
        if (colorSum)
          for (int c = 0; c < 3; ++c)
            cs[c] += ObscuranceQuantize(w * ambient[c], scale);
      }
    cells[v].sum = d;
    denominator[v] = d;
    if (colorSum)
      for (int c = 0; c < 3; ++c)
        colorSum[3 * v + c] = cs[c];
  }
};

/** One direction's sweep, one thread per line (threads.x = the line count); `Stack` is the thread's memory,
 * ObscuranceDeviceStack on the GPU, ObscuranceLineStack on the CPU. */
template <class Stack>
struct ObscuranceSweepKernel
{
  ObscuranceCell *      cells = nullptr;
  std::size_t           voxels = 0;
  const float *         intensity = nullptr;
  const float *         rgb = nullptr;
  std::uint32_t *       colorSum = nullptr; ///< null without colour bleeding
  VoxelLineView         lines;
  const double *        rho = nullptr;  ///< per step count k = 0 ... steps: rho(k step / d_max), 1 beyond
  const std::uint32_t * rhoQ = nullptr; ///< Quantize(rho)
  double                omega[3] = {};
  int                   reach = 0; ///< farthest occluder that counts, in steps
  std::uint32_t         scale = 0;
  std::uint32_t         ambientQ[3] = {};
  double                ambient[3] = {};
  ObscuranceIndexer     indexer;

  OBSCURA_HD void
  operator()(const Index3 & t) const
  {
    if (std::size_t(t.x) >= lines.LineCount())
      return;
    std::ptrdiff_t base;
    int            begin, end;
    lines.GetLine(std::size_t(t.x), base, begin, end);
    const int length = end - begin;
    // The next line (the next thread of the block, which a CPU worker runs next) is this one moved by one voxel
    // along the minor axis A, but for their clipping at the border and the end of a row of lines: its cells are
    // prefetched while this line's stack runs, so that its gather finds them in the cache (a hint only: a wrong
    // guess costs a fetch).
    const std::ptrdiff_t nextBase = base + lines.strideA;
    Stack                stack(lines.steps);
    // Live stack entries [bottom, top) (positions along the line, densities): entries more than `reach` behind the
    // current voxel stay unoccluded, which the initial sums already count.
    int bottom = 0, top = 0;
    for (int first = 0; first < length; first += stack.Gather(length))
    {
      // The densities first, then the stack on these copies; the sums it updates are in the cells just loaded.
      const int count = length - first < stack.Gather(length) ? length - first : stack.Gather(length);
      for (int j = 0; j < count; ++j)
      {
        stack.lineVoxel[j] = base + lines.stepOffset[begin + first + j];
        stack.lineDensity[j] = cells[stack.lineVoxel[j]].density;
      }
      for (int j = 0; j < count; ++j)
      {
        const int i = first + j;
        if (Stack::kPrefetchNextLine)
        {
          const std::ptrdiff_t next = nextBase + lines.stepOffset[begin + i];
          if (std::size_t(next) < voxels)
            Stack::Prefetch(cells + next);
        }
        const float dv = stack.lineDensity[j];
        while (bottom < top && stack.Step(bottom) < i - reach)
          ++bottom;
        if (top > bottom && dv > stack.Density(top - 1))
        {
          // This voxel is the nearest occluder of every stacked voxel of lower density.
          const float * occluderColor = colorSum ? rgb + 3 * indexer(intensity[stack.lineVoxel[j]]) : nullptr;
          do
          {
            --top;
            Occlude(stack.Voxel(stack.Step(top), base, lines.stepOffset + begin), i - stack.Step(top), occluderColor);
          } while (top > bottom && dv > stack.Density(top - 1));
        }
        stack.Step(top) = i;
        stack.Density(top) = dv;
        ++top;
      }
    }
  }

  /** Voxel p's nearest occluder is k steps away (of colour `occluderColor`, null without colour bleeding): its
   * term of this direction drops from the unoccluded one the initial sums hold to rho(k). */
  OBSCURA_HD void
  Occlude(std::ptrdiff_t p, int k, const float * occluderColor) const
  {
    ObscuranceCell &     cell = cells[p];
    const std::int16_t * n = cell.normal;
    if (n[0] == 0 && n[1] == 0 && n[2] == 0)
    {
      cell.sum -= scale - rhoQ[k];
      if (colorSum) // modular uint32 arithmetic: the final sums are exact whatever the sign of each change
        for (int c = 0; c < 3; ++c)
          colorSum[3 * p + c] += ObscuranceQuantize(double(occluderColor[c]) * rho[k], scale) - ambientQ[c];
      return;
    }
    const double w = ObscuranceNormalWeight(n, omega);
    if (!(w > 0.0)) // the closed hemisphere contributes nothing, occluded or not
      return;
    cell.sum -= ObscuranceQuantize(w, scale) - ObscuranceQuantize(w * rho[k], scale);
    if (colorSum)
      for (int c = 0; c < 3; ++c)
        colorSum[3 * p + c] +=
          ObscuranceQuantize(w * double(occluderColor[c]) * rho[k], scale) - ObscuranceQuantize(w * ambient[c], scale);
  }
};

/** O = sum / denominator (1 where the denominator is 0), W likewise (the ambient colour there). */
struct ObscuranceNormaliseKernel
{
  const ObscuranceCell * cells = nullptr;
  const std::uint32_t *  denominator = nullptr;
  const std::uint32_t *  colorSum = nullptr;
  float *                obscurance = nullptr;
  float *                color = nullptr; ///< 3 per voxel, or null
  Extent3                extent;
  double                 ambient[3] = {};
  OBSCURA_HD void
  operator()(const Index3 & i) const
  {
    if (!extent.Contains(i))
      return;
    const std::size_t v = extent.Offset(i.x, i.y, i.z);
    obscurance[v] = float(denominator[v] ? double(cells[v].sum) / double(denominator[v]) : 1.0);
    if (color)
      for (int c = 0; c < 3; ++c)
        color[3 * v + c] = float(denominator[v] ? double(colorSum[3 * v + c]) / double(denominator[v]) : ambient[c]);
  }
};

/** What a direction's term is for an occluder k line steps away (k = 1 ... steps): rho(k stepLength / d_max) and
 * its fixed point, 1 beyond d_max (host code). */
struct ObscuranceDistances
{
  double                     stepLength = 0.0; ///< mm per line step
  std::vector<double>        rho;
  std::vector<std::uint32_t> rhoQ;
  int                        reach = 0; ///< the farthest k within d_max (0: none)
  ObscuranceDistances(const VoxelLineSet & lines, const double spacing[3], double dmax, ObscuranceRho rhoFunction,
                      std::uint32_t scale)
  {
    const int    steps = int(lines.stepOffset.size());
    const double mm[3] = { lines.step[0] * spacing[0], lines.step[1] * spacing[1], lines.step[2] * spacing[2] };
    stepLength = std::sqrt(mm[0] * mm[0] + mm[1] * mm[1] + mm[2] * mm[2]);
    rho.assign(steps + 1, 1.0);
    rhoQ.assign(steps + 1, scale);
    for (int k = 1; k <= steps; ++k)
    {
      const double d = k * stepLength;
      if (d <= dmax)
      {
        reach = k; // d grows with k: the steps within d_max are 1 ... reach
        rho[k] = ObscuranceRhoValue(rhoFunction, d / dmax);
        rhoQ[k] = ObscuranceQuantize(rho[k], scale);
      }
    }
  }
};

/** One direction's host-made tables: its lines and its distances. */
struct ObscuranceDirectionTables
{
  VoxelLineSet        lines;
  ObscuranceDistances distances;
  ObscuranceDirectionTables(const ObscuranceGrid & grid, const double omega[3], const ObscuranceParameters & p,
                            std::uint32_t scale)
    : lines(MakeLines(grid, omega))
    , distances(lines, grid.spacing, p.dmax, p.rho, scale)
  {}
  /** The index-space direction of a physical one: physicalToIndex * omega, as glm evaluates it. */
  static VoxelLineSet
  MakeLines(const ObscuranceGrid & grid, const double omega[3])
  {
    const int size[3] = { grid.extent.x, grid.extent.y, grid.extent.z };
    double    d[3];
    for (int r = 0; r < 3; ++r)
      d[r] = grid.physicalToIndex[3 * r] * omega[0] + grid.physicalToIndex[3 * r + 1] * omega[1] +
             grid.physicalToIndex[3 * r + 2] * omega[2];
    return VoxelLineSet(size, d);
  }
};

/** Whether every direction's reach fits the thread's ring (d_max below kObscuranceStack line steps). */
inline bool
ObscuranceFitsStack(const ObscuranceGrid & grid, const ObscuranceParameters & p)
{
  const double minSpacing = std::fmin(grid.spacing[0], std::fmin(grid.spacing[1], grid.spacing[2]));
  // A line step is at least the smallest spacing long, so reach <= d_max / min spacing.
  return p.dmax / minSpacing + 1.0 < double(kObscuranceStack);
}

/** The sweeps of every direction, in the filter's order, one launch each (the lines of one direction are disjoint,
 * the lines of two directions are not); each direction is an equal share of the progress. `sk` holds all but the
 * direction's own fields. */
template <class Stack, class Executor>
void
RunObscuranceSweeps(Executor & ex, const ObscuranceGrid & grid, const ObscuranceParameters & p,
                    ObscuranceSweepKernel<Stack> sk)
{
  // Every direction's tables, uploaded once.
  std::vector<ObscuranceDirectionTables> tables;
  std::vector<int>                       a, b;
  std::vector<std::ptrdiff_t>            offsets;
  std::vector<double>                    rho;
  std::vector<std::uint32_t>             rhoQ;
  std::vector<std::size_t>               at, rhoAt;
  for (int dir = 0; dir < p.directions; ++dir)
  {
    tables.emplace_back(grid, p.omega + 3 * dir, p, sk.scale);
    const ObscuranceDirectionTables & t = tables.back();
    at.push_back(a.size());
    rhoAt.push_back(rho.size());
    a.insert(a.end(), t.lines.a.begin(), t.lines.a.end());
    b.insert(b.end(), t.lines.b.begin(), t.lines.b.end());
    offsets.insert(offsets.end(), t.lines.stepOffset.begin(), t.lines.stepOffset.end());
    rho.insert(rho.end(), t.distances.rho.begin(), t.distances.rho.end());
    rhoQ.insert(rhoQ.end(), t.distances.rhoQ.begin(), t.distances.rhoQ.end());
  }
  const int *            aD = ex.Input(a.data(), a.size());
  const int *            bD = ex.Input(b.data(), b.size());
  const std::ptrdiff_t * offsetsD = ex.Input(offsets.data(), offsets.size());
  const double *         rhoD = ex.Input(rho.data(), rho.size());
  const std::uint32_t *  rhoQD = ex.Input(rhoQ.data(), rhoQ.size());
  for (int dir = 0; dir < p.directions; ++dir)
  {
    const ObscuranceDirectionTables & t = tables[dir];
    sk.lines = t.lines.View(aD + at[dir], bD + at[dir], offsetsD + at[dir]);
    sk.rho = rhoD + rhoAt[dir];
    sk.rhoQ = rhoQD + rhoAt[dir];
    sk.reach = t.distances.reach;
    for (int c = 0; c < 3; ++c)
      sk.omega[c] = p.omega[3 * dir + c];
    const Extent3 threads{ int(sk.lines.LineCount()), 1, 1 };
    ex.ShareProgress(float(dir) / float(p.directions), float(dir + 1) / float(p.directions));
    ex.Launch(LaunchShape::Cover(threads, { 128, 1, 1 }), sk);
  }
}

/** The whole filter on one executor: `obscurance` (1 float per voxel) and, with p.color, `color` (3 per voxel).
 * `Stack` is a sweep thread's memory: ObscuranceDeviceStack (the default, needs ObscuranceFitsStack) or, on the CPU,
 * ObscuranceLineStack (any d_max). */
template <class Stack = ObscuranceDeviceStack, class Executor>
void
RunObscurance(Executor & ex, const ObscuranceGrid & grid, const ObscuranceParameters & p, const float * volume,
              float * obscurance, float * color)
{
  const std::size_t   n = grid.extent.Count();
  const std::uint32_t scale = ObscuranceScale(p.directions);
  const LaunchShape   perVoxel = LaunchShape::Cover(grid.extent, { 128, 1, 1 });
  const float *       intensity = ex.Input(volume, n);
  ex.ShareProgress(0.0f, 0.0f); // the per-voxel passes are short beside the sweeps

  ObscuranceDensityKernel dk;
  dk.intensity = intensity;
  dk.opacity = p.tableSize ? ex.Input(p.opacity, p.tableSize) : nullptr;
  dk.cells = ex.template Scratch<ObscuranceCell>(n);
  dk.extent = grid.extent;
  dk.indexer = p.indexer;
  dk.opacityDensity = p.opacityDensity;
  ex.Launch(perVoxel, dk);

  // Normals stay 0 (no normal: the whole sphere, weight 1) with the Sphere domain.
  if (p.hemisphere)
  {
    ObscuranceNormalKernel nk;
    nk.cells = dk.cells;
    nk.extent = grid.extent;
    for (int j = 0; j < 9; ++j)
      nk.toPhysical[j] = grid.toPhysical[j];
    ex.Launch(perVoxel, nk);
  }

  ObscuranceInitialKernel ik;
  ik.cells = dk.cells;
  ik.omega = ex.Input(p.omega, 3 * std::size_t(p.directions));
  ik.denominator = ex.template Scratch<std::uint32_t>(n);
  ik.colorSum = p.color ? ex.template Scratch<std::uint32_t>(3 * n) : nullptr;
  ik.extent = grid.extent;
  ik.directions = p.directions;
  ik.scale = scale;
  for (int c = 0; c < 3; ++c)
  {
    ik.ambient[c] = p.ambient[c];
    ik.ambientQ[c] = ObscuranceQuantize(p.ambient[c], scale);
  }
  ex.Launch(perVoxel, ik);

  ObscuranceSweepKernel<Stack> sk;
  sk.cells = dk.cells;
  sk.voxels = n;
  sk.intensity = intensity;
  sk.rgb = p.color ? ex.Input(p.rgb, 3 * p.tableSize) : nullptr;
  sk.colorSum = ik.colorSum;
  sk.scale = scale;
  sk.indexer = p.indexer;
  for (int c = 0; c < 3; ++c)
  {
    sk.ambient[c] = ik.ambient[c];
    sk.ambientQ[c] = ik.ambientQ[c];
  }
  RunObscuranceSweeps(ex, grid, p, sk);

  ObscuranceNormaliseKernel ok;
  ok.cells = dk.cells;
  ok.denominator = ik.denominator;
  ok.colorSum = ik.colorSum;
  ok.obscurance = ex.OutputFor(obscurance, n);
  ok.color = p.color ? ex.OutputFor(color, 3 * n) : nullptr;
  ok.extent = grid.extent;
  for (int c = 0; c < 3; ++c)
    ok.ambient[c] = p.ambient[c];
  ex.ShareProgress(1.0f, 1.0f);
  ex.Launch(perVoxel, ok);
  ex.Download(obscurance, ok.obscurance, n);
  if (p.color)
    ex.Download(color, ok.color, 3 * n);
}
} // namespace obscura::kernels
#endif
