// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraSeparableLines_h
#define obscuraSeparableLines_h
/** \file
 * \brief What the separable kernels share (obscuraGaussianKernel.h, obscuraBoxMinMaxKernel.h,
 * obscuraBoxMomentsKernel.h): the reductions, the threads' own scratch, the van Herk / Gil-Werman window reduction
 * and the numbering of a pass's lines as threads.
 *
 * A kernel's thread is a line (or a column) of the volume. Kernels with kLanes also compute W = kLanes neighbouring
 * threads at once (Lanes<W>, the same operations per thread, in loops over the lanes that a CPU vectorises); a
 * thread is Lanes<1>, what a GPU runs. Every output value is computed by the same operations in the same order
 * whatever the lanes, blocks and work units, so every executor gives the same bits (nvcc builds with --fmad=false).
 * Borders: the Gaussian clamps (replicates the edge voxel, thesis sec. 7.3.2); windowed reductions truncate the
 * window to the volume (a box statistic is over the voxels of the box that exist). */
#include "obscuraDeviceMemory.h"
#include "obscuraKernelLaunch.h"

#include <cstddef>
#include <type_traits>
#include <utility>

namespace obscura::kernels
{
/** std::min's, std::max's and the sum's results, operands in the CPU's order (min and max pick an operand, so the
 * sign of a zero depends on it). */
struct MinOf
{
  template <class T>
  OBSCURA_HD static T
  Apply(T a, T b)
  {
    return b < a ? b : a;
  }
};
struct MaxOf
{
  template <class T>
  OBSCURA_HD static T
  Apply(T a, T b)
  {
    return a < b ? b : a;
  }
};
struct SumOf
{
  template <class T>
  OBSCURA_HD static T
  Apply(T a, T b)
  {
    return a + b;
  }
};

/** Values that each thread of a launch keeps only while it runs (a line's running reductions, a column's values):
 * `values` per thread, threads interleaved, value k of thread t at base[k * threads + t % threads], so that
 * neighbouring threads touch neighbouring addresses. A GPU launch has one for all its threads (threads = their
 * count); obscura::ThreaderExecutor binds each CPU worker its own, kLanes threads wide, which stays in cache. Kernels
 * that hold one name it `scratch`, and number their threads so that a chunk of lanes starts at a multiple of
 * kLanes (LineThreads). */
template <class T>
struct ThreadScratch
{
  using ValueType = T;
  T *         base = nullptr;
  std::size_t threads = 0;
  std::size_t values = 0;
  OBSCURA_HD T *
  For(std::size_t t) const
  {
    return base + t % threads;
  }
};

/** Whether \p Executor binds its workers' own thread scratch (it declares kBindsWorkerScratch). */
template <class Executor, class = void>
struct BindsWorkerScratch : std::false_type
{};
template <class Executor>
struct BindsWorkerScratch<Executor, std::void_t<decltype(Executor::kBindsWorkerScratch)>>
  : std::integral_constant<bool, Executor::kBindsWorkerScratch>
{};

/** Memory for the thread scratch of passes that run one after the other, \p most values in all for the largest:
 * none where the executor binds its workers' own. */
template <class T, class Executor>
T *
ThreadScratchMemory(Executor & ex, std::size_t most)
{
  if constexpr (BindsWorkerScratch<Executor>::value)
    return nullptr;
  else
    return ex.template Scratch<T>(most);
}

/** Whether \p Executor offers Workspace<T>(count): memory the kernels overwrite before they read it, not zeroed. */
template <class Executor, class = void>
struct HasWorkspace : std::false_type
{};
template <class Executor>
struct HasWorkspace<Executor,
                    std::void_t<decltype(std::declval<Executor &>().template Workspace<float>(std::size_t(1)))>>
  : std::true_type
{};

/** \p count values that the kernels overwrite before they read them: the executor's Workspace where it has one
 * (no pass to zero them), else its Scratch. */
template <class T, class Executor>
T *
WorkspaceOf(Executor & ex, std::size_t count)
{
  if constexpr (HasWorkspace<Executor>::value)
    return ex.template Workspace<T>(count);
  else
    return ex.template Scratch<T>(count);
}

/** f(l) for each lane l < W, in a loop that GCC vectorises: completely unrolled, as it would be, its basic-block
 * vectoriser leaves the selects of min and max (MinOf, MaxOf) scalar. */
template <int W, class F>
OBSCURA_HD void
ForLanes(const F & f)
{
  OBSCURA_LANE_LOOP for (int l = 0; l < W; ++l) f(l);
}

/** W lines of a window reduction side by side (lane l's value j at g[j * stride + l]): out(i, l) = Op over
 * read(j, l), j in [i - R, i + R] truncated to [0, n), by the van Herk / Gil-Werman recurrence, in O(1) per value
 * whatever R. The padded line (R identity values on each side) is cut into blocks of w = 2R + 1; g holds running
 * reductions from each block's start, h from each block's end, and the window starting at padded j is
 * h[j] (+) g[j + 2R] (h alone when j starts a block, which keeps sums exact for a non-idempotent Op). A sum thus
 * adds at most 2w terms, each partial sum over one block. Every read happens before the first write, so write may
 * overwrite what read reads (in place). Each lane sees the same operations whatever W. */
template <int W, class Op, class T, class Read, class Write>
OBSCURA_HD void
WindowReduceLanes(int n, int radius, T identity, const Read & read, const Write & write, T * g, T * h,
                  std::size_t stride)
{
  if (radius == 0)
  {
    for (int i = 0; i < n; ++i)
      ForLanes<W>([&](int l) { write(i, l, read(i, l)); });
    return;
  }
  const int w = 2 * radius + 1, m = n + 2 * radius;
  for (int j = 0, phase = 0; j < m; ++j, phase = phase + 1 == w ? 0 : phase + 1)
  {
    T *        gj = g + j * stride;
    const T *  gp = gj - stride;
    const bool padding = j < radius || j >= radius + n;
    if (phase == 0 && padding)
      ForLanes<W>([&](int l) { gj[l] = identity; });
    else if (phase == 0)
      ForLanes<W>([&](int l) { gj[l] = read(j - radius, l); });
    else if (padding)
      ForLanes<W>([&](int l) { gj[l] = gp[l]; });
    else
      ForLanes<W>([&](int l) { gj[l] = Op::Apply(gp[l], read(j - radius, l)); });
  }
  for (int j = m - 1, phase = (m - 1) % w; j >= 0; --j, phase = phase == 0 ? w - 1 : phase - 1)
  {
    T *        hj = h + j * stride;
    const T *  hn = hj + stride;
    const bool padding = j < radius || j >= radius + n, first = phase == w - 1 || j == m - 1;
    if (first && padding)
      ForLanes<W>([&](int l) { hj[l] = identity; });
    else if (first)
      ForLanes<W>([&](int l) { hj[l] = read(j - radius, l); });
    else if (padding)
      ForLanes<W>([&](int l) { hj[l] = hn[l]; });
    else
      ForLanes<W>([&](int l) { hj[l] = Op::Apply(read(j - radius, l), hn[l]); });
  }
  for (int i = 0, phase = 0; i < n; ++i, phase = phase + 1 == w ? 0 : phase + 1)
  {
    const T * hi = h + i * stride;
    const T * gi = g + (i + 2 * radius) * stride;
    if (phase == 0)
      ForLanes<W>([&](int l) { write(i, l, hi[l]); });
    else
      ForLanes<W>([&](int l) { write(i, l, Op::Apply(hi[l], gi[l])); });
  }
}

/** The number of indices of [i - R, i + R] inside [0, n). */
OBSCURA_HD inline int
WindowCount(int i, int n, int radius)
{
  const int lo = i > radius ? i - radius : 0;
  const int hi = i + radius < n - 1 ? i + radius : n - 1;
  return hi - lo + 1;
}

/** A box radius along a line of \p n voxels, at most n: beyond n - 1 every window is the whole line already, and
 * the passes' scratch grows with the radius (a radius in mm on a 1e-6 mm grid is a million voxels). */
OBSCURA_HD inline int
BoxRadiusOn(int radius, int n)
{
  return radius < n ? radius : n;
}

/** The lines of a pass along \p axis as threads (u, v): u the lower remaining axis (x for the y and z passes, y for
 * the x pass), v the other, so that neighbouring threads of the y and z passes read neighbouring voxels. The
 * launch covers u in blocks of kBlock (threads past the end do nothing) and v one by one, so a chunk of lanes
 * never spans two values of v; thread (u, v) has the scratch index v * RowThreads() + u. */
struct LineThreads
{
  static constexpr int kBlock = 128;
  Extent3              extent;
  int                  axis = 0;
  OBSCURA_HD int
  Length() const
  {
    return axis == 0 ? extent.x : axis == 1 ? extent.y : extent.z;
  }
  OBSCURA_HD int
  U() const
  {
    return axis == 0 ? extent.y : extent.x;
  }
  OBSCURA_HD int
  V() const
  {
    return axis == 2 ? extent.y : extent.z;
  }
  OBSCURA_HD std::size_t
             RowThreads() const
  {
    return static_cast<std::size_t>((U() + kBlock - 1) / kBlock) * kBlock;
  }
  /** Threads of the launch, those past the end of a row of u included (the scratch's thread count). */
  OBSCURA_HD std::size_t
             Threads() const
  {
    return RowThreads() * static_cast<std::size_t>(V());
  }
  LaunchShape
  Shape() const
  {
    return LaunchShape::Cover({ U(), V(), 1 }, { kBlock, 1, 1 });
  }
  /** How far apart a line's values are, and the lines of neighbouring u. */
  OBSCURA_HD std::size_t
             Stride() const
  {
    return axis == 0   ? 1
           : axis == 1 ? static_cast<std::size_t>(extent.x)
                       : static_cast<std::size_t>(extent.x) * extent.y;
  }
  OBSCURA_HD std::size_t
             LaneStep() const
  {
    return axis == 0 ? static_cast<std::size_t>(extent.x) : 1;
  }
  /** Offset of the first voxel of line (u, v). */
  OBSCURA_HD std::size_t
             Start(int u, int v) const
  {
    return axis == 0 ? extent.Offset(0, u, v) : axis == 1 ? extent.Offset(u, 0, v) : extent.Offset(u, v, 0);
  }
  /** The lines of lanes first.x ... first.x + W - 1 that exist (0: none). */
  template <int W>
  OBSCURA_HD int
  LanesIn(const Index3 & first) const
  {
    if (first.y >= V() || first.x >= U())
      return 0;
    return U() - first.x < W ? U() - first.x : W;
  }
};

/** visit(j, l, offset) for value j of each lane l of a chunk of W lanes (LineThreads \p lines, lanes first.x ...
 * first.x + W - 1, of which \p lanes are lines; those past the last repeat it), offset the voxel's, in the order of
 * the buffer: a row at a time for the x pass, where lanes are rows. A chunk gathers its lines into thread scratch
 * with it: each voxel read once, the loads independent of one another. */
template <int W, class Visit>
OBSCURA_HD void
ForLaneVoxels(const LineThreads & lines, const Index3 & first, int lanes, const Visit & visit)
{
  const std::size_t start = lines.Start(first.x, first.y), stride = lines.Stride(), step = lines.LaneStep();
  const int         n = lines.Length();
  if (lines.axis == 0)
    for (int l = 0; l < W; ++l)
    {
      const std::size_t row = start + (l < lanes ? l : lanes - 1) * step;
      for (int j = 0; j < n; ++j)
        visit(j, l, row + j);
    }
  else if (lanes == W)
    for (int j = 0; j < n; ++j)
      for (int l = 0; l < W; ++l)
        visit(j, l, start + j * stride + l);
  else
    for (int j = 0; j < n; ++j)
      for (int l = 0; l < W; ++l)
        visit(j, l, start + j * stride + (l < lanes ? l : lanes - 1));
}

/** What the kernels over LineThreads share (CRTP): a GPU thread is Lanes<1>; Lanes<W> runs
 * Derived::Chunk<W>(first, lanes) on the lanes that are lines (those past the end only repeat one), and declines
 * where the thread scratch is not W threads wide (the CPU worker's is). Derived holds `lines` and `scratch`. */
template <class Derived>
struct LineKernel
{
  OBSCURA_HD void
  operator()(const Index3 & t) const
  {
    Lanes<1>(t);
  }
  template <int W>
  OBSCURA_HD bool
  Lanes(const Index3 & first) const
  {
    const Derived & kernel = static_cast<const Derived &>(*this);
    const int       lanes = kernel.lines.template LanesIn<W>(first);
    if (lanes == 0)
      return true;
    if (W > 1 && kernel.scratch.threads != static_cast<std::size_t>(W))
      return false;
    kernel.template Chunk<W>(first, lanes);
    return true;
  }
};

/** Whether \p Executor tells its free device memory (FreeBytes()), frees a buffer early (Release()), plans
 * (LeastLineBatches(), NoteLineBatches(), obscuraPlanningExecutor.h). */
template <class Executor, class = void>
struct HasFreeBytes : std::false_type
{};
template <class Executor>
struct HasFreeBytes<Executor, std::void_t<decltype(std::declval<const Executor &>().FreeBytes())>> : std::true_type
{};
template <class Executor, class = void>
struct HasRelease : std::false_type
{};
template <class Executor>
struct HasRelease<Executor, std::void_t<decltype(std::declval<Executor &>().Release(nullptr))>> : std::true_type
{};
template <class Executor, class = void>
struct PlansLines : std::false_type
{};
template <class Executor>
struct PlansLines<Executor, std::void_t<decltype(std::declval<Executor &>().NoteLineBatches(1))>> : std::true_type
{};

/** \brief The thread scratch memory of line passes that run one after the other (none where the executor binds its
 * workers' own): enough for every thread of the largest, or, where the device's free memory holds less, as many
 * whole rows of lines (LineThreads' v) as it holds; a pass then runs in batches of rows (LaunchLines), each line
 * the same computation, so the result is the same bits. */
template <class T>
struct LineScratch
{
  T *         memory = nullptr;
  std::size_t capacity = 0; ///< values

  /** The scratch of pass \p lines with \p values per thread: every thread's, or whole rows' within capacity. */
  ThreadScratch<T>
  For(const LineThreads & lines, std::size_t values) const
  {
    const std::size_t row = values * lines.RowThreads();
    if (!memory || capacity >= row * static_cast<std::size_t>(lines.V()))
      return { memory, lines.Threads(), values };
    return { memory, (capacity / row) * lines.RowThreads(), values };
  }
};

/** The thread scratch of passes \p passes (\p count of them, run one after the other) with \p values(pass) values
 * per thread: one memory for the largest, within the executor's free memory (at least a row of lines of each
 * pass, else DeviceMemoryShortfall; a planning executor's `least` plan takes just that). */
template <class T, class Executor, class Values>
LineScratch<T>
LineScratchMemory(Executor & ex, const LineThreads * passes, int count, const Values & values)
{
  std::size_t most = 1, least = 1;
  for (int i = 0; i < count; ++i)
  {
    const std::size_t all = values(passes[i]) * passes[i].Threads(), row = values(passes[i]) * passes[i].RowThreads();
    most = all > most ? all : most;
    least = row > least ? row : least;
  }
  if constexpr (BindsWorkerScratch<Executor>::value)
    return {};
  else
  {
    std::size_t capacity = most;
    if constexpr (PlansLines<Executor>::value)
      capacity = ex.LeastLineBatches() ? least : capacity;
    if constexpr (HasFreeBytes<Executor>::value)
    {
      const std::size_t free = ex.FreeBytes() / sizeof(T);
      capacity = capacity < free ? capacity : free;
      if (capacity < least)
        throw DeviceMemoryShortfall("a line pass", least * sizeof(T), least * sizeof(T), ex.FreeBytes());
    }
    return { ex.template Scratch<T>(capacity), capacity };
  }
}

/** Frees a line scratch once its passes ran (the device's executors free it early; a CPU's has none). */
template <class T, class Executor>
void
ReleaseLineScratch(Executor & ex, const LineScratch<T> & scratch)
{
  if constexpr (HasRelease<Executor>::value)
    if (scratch.memory)
      ex.Release(scratch.memory);
}

/** A line kernel on the rows of lines from \p v0 on (a batch of LaunchLines). */
template <class Kernel>
struct RowsFrom
{
  Kernel kernel;
  int    v0 = 0;
  OBSCURA_HD void
  operator()(const Index3 & t) const
  {
    kernel(Index3{ t.x, t.y + v0, t.z });
  }
};

/** Launches a line kernel (its `lines` and `scratch`) over all its lines: at once when its scratch holds every
 * thread's (or the executor binds its workers' own), else in batches of the rows it holds, one after the other. */
template <class Executor, class Kernel>
void
LaunchLines(Executor & ex, const Kernel & kernel)
{
  const LineThreads & lines = kernel.lines;
  if (!kernel.scratch.base || kernel.scratch.threads >= lines.Threads())
  {
    ex.Launch(lines.Shape(), kernel);
    return;
  }
  const int rows = static_cast<int>(kernel.scratch.threads / lines.RowThreads());
  if constexpr (PlansLines<Executor>::value)
    ex.NoteLineBatches((lines.V() + rows - 1) / rows);
  for (int v0 = 0; v0 < lines.V(); v0 += rows)
    ex.Launch(LaunchShape::Cover({ lines.U(), rows < lines.V() - v0 ? rows : lines.V() - v0, 1 },
                                 { LineThreads::kBlock, 1, 1 }),
              RowsFrom<Kernel>{ kernel, v0 });
}
} // namespace obscura::kernels
#endif
