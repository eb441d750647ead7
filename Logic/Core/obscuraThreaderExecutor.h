// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraThreaderExecutor_h
#define obscuraThreaderExecutor_h
/** \file
 * \brief The production CPU executor of the kernels: a kernel's per-thread functor (cuda/kernels) runs on ITK's
 * threader, so that one source is the GPU path, the emulated launch and the CPU path. */
#include "obscuraFilterThreading.h"
#include "obscuraHugePageAllocator.h"
#include "obscuraKernelLaunch.h"

#include <chrono>

namespace obscura
{
/** \class ThreaderExecutor
 * \brief Runs a kernel's launches on a filter's multi-threader, with the filter's work units, progress and abort.
 *
 * Its interface is kernels::EmulatedExecutor's, so a kernel runner templated on its executor runs here unchanged.
 * A launch is ParallelizeArray over its blocks; the threads of a block run one after the other in one work unit.
 * Kernels write only their own outputs or integer atomics, so the result is bit-identical for any number of work
 * units. Each launch reports to the share of the filter's progress set by ShareProgress() (default [0, 1]) and stops
 * with itk::ProcessAborted when the filter's AbortGenerateData is set. Buffers are host memory; large ones are
 * 2 MiB-aligned and advised for huge pages (HugePageAllocator).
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

  /** The next launches report to [start, end] of the filter's progress. */
  void
  ShareProgress(float start, float end)
  {
    m_Start = start;
    m_End = end;
  }

  template <class Kernel>
  void
  Launch(const kernels::LaunchShape & shape, const Kernel & kernel)
  {
    const kernels::Extent3 blocks = shape.Blocks();
    const auto             start = std::chrono::steady_clock::now();
    ProgressShare::Pointer share = ProgressShare::New(m_Filter, m_Start, m_End);
    ParallelizeArray(share.GetPointer(), 0, blocks.Count(), [&](itk::SizeValueType b) {
      kernels::RunBlock(shape, blocks, b, kernel);
    });
    m_KernelMs += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  }

private:
  itk::ProcessObject * m_Filter;
  float                m_Start = 0.0f, m_End = 1.0f;
};
} // namespace obscura
#endif
