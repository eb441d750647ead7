// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraThreaderExecutor_h
#define obscuraThreaderExecutor_h
/** \file
 * \brief The production CPU executor of the kernels: a kernel's per-thread functor (cuda/kernels) runs on ITK's
 * threader, so that one source is the GPU path, the emulated launch and the CPU path. */
#include "obscuraFilterThreading.h"
#include "obscuraHugePageAllocator.h"
#include "obscuraKernelLaunch.h"

#include <algorithm>
#include <chrono>
#include <type_traits>
#include <utility>
#include <vector>

namespace obscura
{
/** \class ThreaderExecutor
 * \brief Runs a kernel's launches on a filter's multi-threader, with the filter's work units, progress and abort.
 *
 * Its interface is kernels::EmulatedExecutor's, so a kernel runner templated on its executor runs here unchanged.
 * A launch is ParallelizeArray over its blocks; the threads of a block run one after the other in one work unit,
 * kLanes at a time where the kernel computes neighbouring threads together (its Lanes<W>, loops the compiler
 * vectorises), and a kernel's thread scratch (kernels::ThreadScratch) is the worker's own, reused block after block
 * in cache. Kernels write only their own outputs or integer atomics, so the result is bit-identical for any number
 * of work units. Each launch reports to its part of the filter's progress set by ShareProgress() (default [0, 1])
 * and stops with itk::ProcessAborted when the filter's AbortGenerateData is set. Buffers are host memory; large
 * ones are 2 MiB-aligned and advised for huge pages (HugePageAllocator).
 * \sa kernels::EmulatedExecutor, ParallelizeArray, ProgressShare */
class ThreaderExecutor : public kernels::HostBuffers<HugePageAllocator<unsigned char>>
{
public:
  /** \param filter whose threader, work units, progress and abort the launches use; nullptr: ITK's default threader,
   * no progress. */
  explicit ThreaderExecutor(itk::ProcessObject * filter = nullptr)
    : m_Filter(filter)
  {}

  static constexpr const char *
  Name()
  {
    return "CPU";
  }

  /** The next \p launches launches report to equal parts of [start, end] of the filter's progress, one after the
   * other (any beyond them to the last part), so that it only grows. */
  void
  ShareProgress(float start, float end, int launches = 1)
  {
    m_Start = start;
    m_End = end;
    m_Launches = launches > 0 ? launches : 1;
    m_Launched = 0;
  }

  /** \p count values the kernels overwrite before they read them (kernels::WorkspaceOf): not zeroed, so that a
   * volume of them costs no pass before the kernels' own (HugePageAllocator: few first-touch faults). */
  template <class T>
  T *
  Workspace(std::size_t count)
  {
    m_Workspaces.emplace_back(count * sizeof(T));
    return reinterpret_cast<T *>(m_Workspaces.back().bytes);
  }

  /** With \p on, each block of a launch is a work unit of its own, so the pool's threads take the next block as they
   * finish one: for launches of a few blocks of uneven cost (the threader's default cuts them into a few ranges of
   * blocks, and the last range runs alone). The results do not change: they never depend on the partition. */
  void
  SetWorkUnitPerBlock(bool on)
  {
    m_WorkUnitPerBlock = on;
  }

  /** Thread scratch (kernels::ThreadScratch) is each worker's own: the runners allocate none. */
  static constexpr bool kBindsWorkerScratch = true;

  template <class Kernel>
  void
  Launch(const kernels::LaunchShape & shape, const Kernel & kernel)
  {
    const kernels::Extent3 blocks = shape.Blocks();
    const auto             start = std::chrono::steady_clock::now();
    const float            part = (m_End - m_Start) / static_cast<float>(m_Launches);
    const int              i = std::min(m_Launched++, m_Launches - 1);
    ProgressShare::Pointer share = ProgressShare::New(m_Filter, m_Start + part * i, m_Start + part * (i + 1));
    const auto             workUnits =
      m_WorkUnitPerBlock ? static_cast<itk::ThreadIdType>(std::min<std::size_t>(blocks.Count(), 1u << 16)) : 0;
    ParallelizeArray(
      share.GetPointer(),
      0,
      blocks.Count(),
      [&](itk::SizeValueType b) {
        if constexpr (HasThreadScratch<Kernel>::value)
        {
          Kernel bound = kernel;
          bound.scratch = WorkerScratch(kernel.scratch, LanesOf<Kernel>());
          RunBlockInLanes(shape, blocks, b, bound);
        }
        else
          RunBlockInLanes(shape, blocks, b, kernel);
      },
      workUnits);
    m_KernelMs += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  }

private:
  template <class K, class = void>
  struct HasLanes : std::false_type
  {};
  template <class K>
  struct HasLanes<K, std::void_t<decltype(K::kLanes)>> : std::true_type
  {};
  template <class K, class = void>
  struct HasThreadScratch : std::false_type
  {};
  template <class K>
  struct HasThreadScratch<K, std::void_t<decltype(std::declval<K &>().scratch.base)>> : std::true_type
  {};

  /** The threads a kernel runs at once: its kLanes, or 1. */
  template <class Kernel>
  static constexpr std::size_t
  LanesOf()
  {
    if constexpr (HasLanes<Kernel>::value)
      return Kernel::kLanes;
    else
      return 1;
  }
  /** \p scratch's values for \p threads threads in this worker's own memory, which only grows: a block's threads
   * run one after the other, so only the threads that run at once (a chunk of lanes) need their own values, side by
   * side (a chunk starts at a multiple of kLanes). */
  template <class Scratch>
  static Scratch
  WorkerScratch(Scratch scratch, std::size_t threads)
  {
    thread_local std::vector<typename Scratch::ValueType> memory;
    if (memory.size() < threads * scratch.values)
      memory.resize(threads * scratch.values);
    scratch.base = memory.data();
    scratch.threads = threads;
    return scratch;
  }

  /** The threads of block \p b, kLanes at a time where the kernel computes lanes (Lanes<W>; the threads it
   * declines, one by one), else one by one (kernels::RunBlock). */
  template <class Kernel>
  static void
  RunBlockInLanes(const kernels::LaunchShape & shape, const kernels::Extent3 & blocks, std::size_t b,
                  const Kernel & kernel)
  {
    if constexpr (HasLanes<Kernel>::value)
    {
      constexpr int         W = Kernel::kLanes;
      const kernels::Index3 o{ static_cast<int>(b % blocks.x) * shape.block.x,
                               static_cast<int>((b / blocks.x) % blocks.y) * shape.block.y,
                               static_cast<int>(b / (static_cast<std::size_t>(blocks.x) * blocks.y)) * shape.block.z };
      for (int tz = 0; tz < shape.block.z; ++tz)
        for (int ty = 0; ty < shape.block.y; ++ty)
          for (int tx = 0; tx < shape.block.x; tx += W)
          {
            const kernels::Index3 first{ o.x + tx, o.y + ty, o.z + tz };
            if (tx + W <= shape.block.x && kernel.template Lanes<W>(first))
              continue;
            for (int l = 0; l < W && tx + l < shape.block.x; ++l)
              kernel(kernels::Index3{ first.x + l, first.y, first.z });
          }
    }
    else
      kernels::RunBlock(shape, blocks, b, kernel);
  }

  /** Memory of Workspace(), freed with the executor. */
  struct WorkspaceBuffer
  {
    explicit WorkspaceBuffer(std::size_t n)
      : size(n)
      , bytes(HugePageAllocator<unsigned char>().allocate(n))
    {}
    WorkspaceBuffer(WorkspaceBuffer && other) noexcept
      : size(other.size)
      , bytes(std::exchange(other.bytes, nullptr))
    {}
    WorkspaceBuffer(const WorkspaceBuffer &) = delete;
    WorkspaceBuffer &
    operator=(const WorkspaceBuffer &) = delete;
    WorkspaceBuffer &
    operator=(WorkspaceBuffer &&) = delete;
    ~WorkspaceBuffer()
    {
      if (bytes)
        HugePageAllocator<unsigned char>().deallocate(bytes, size);
    }
    std::size_t     size;
    unsigned char * bytes;
  };

  std::vector<WorkspaceBuffer> m_Workspaces;
  itk::ProcessObject *         m_Filter;
  float                        m_Start = 0.0f, m_End = 1.0f;
  int                          m_Launches = 1, m_Launched = 0;
  bool                         m_WorkUnitPerBlock = false;
};
} // namespace obscura
#endif
