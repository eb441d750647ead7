// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraPlanningExecutor_h
#define obscuraPlanningExecutor_h
/** \file
 * \brief A stage's device memory plan as a dry run: the executor's interface, with the allocations counted against
 * a memory size and nothing launched, copied or written. A kernel family's runner (Run<Family>) on it makes the
 * same allocations in the same order as on the device, whose sizes depend on the extent and the options only, so
 * the plan is the run's and stays so when a runner changes. */
#include "obscuraDeviceContext.h"
#include "obscuraDeviceMemory.h"
#include "obscuraKernelLaunch.h"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace obscura::kernels
{
/** \brief Counts the buffers a runner allocates (bytes held, their peak) within `memoryBytes`; an allocation past it
 * throws DeviceMemoryShortfall. With `least`, line passes take one row of lines at a time (LineScratchMemory), the
 * smallest peak the runner can have. Inputs a device context already holds cost nothing. The buffers are
 * addresses that no one reads: a dry run launches nothing and its downloads leave the host untouched. */
class PlanningExecutor
{
public:
  explicit PlanningExecutor(std::size_t memoryBytes = std::numeric_limits<std::size_t>::max(), bool least = false,
                            DeviceContext * context = nullptr)
    : m_Memory(memoryBytes)
    , m_Least(least)
    , m_Context(context)
  {}
  static constexpr const char *
  Name()
  {
    return "plan";
  }
  void
  ShareProgress(float, float)
  {}

  template <class T>
  const T *
  Input(const T * host, std::size_t count)
  {
    DeviceContext::Resident * kept = m_Context ? m_Context->Find(host, count * sizeof(T)) : nullptr;
    if (kept && kept->device)
      return static_cast<const T *>(kept->device);
    return Allocate<T>(count);
  }
  template <class T>
  T *
  Output(std::size_t count)
  {
    return Allocate<T>(count);
  }
  template <class T>
  T *
  OutputFor(T *, std::size_t count)
  {
    return Allocate<T>(count);
  }
  template <class T>
  T *
  Scratch(std::size_t count)
  {
    return Allocate<T>(count);
  }
  template <class T>
  void
  Upload(T *, const T *, std::size_t)
  {}
  template <class T>
  void
  Download(T *, const T *, std::size_t)
  {}
  template <class T>
  void
  Fill(T *, const T &, std::size_t)
  {}
  template <class Kernel>
  void
  Launch(const LaunchShape &, const Kernel &)
  {}
  void
  Synchronize()
  {}
  double
  KernelMilliseconds() const
  {
    return 0.0;
  }
  void
  Release(const void * buffer)
  {
    const auto at = std::find(m_Addresses.begin(), m_Addresses.end(), reinterpret_cast<std::uintptr_t>(buffer));
    if (at == m_Addresses.end())
      return;
    const std::size_t i = static_cast<std::size_t>(at - m_Addresses.begin());
    m_Held -= m_Sizes[i];
    m_Addresses.erase(at);
    m_Sizes.erase(m_Sizes.begin() + static_cast<std::ptrdiff_t>(i));
  }
  std::size_t
  FreeBytes() const
  {
    return m_Memory > m_Held ? m_Memory - m_Held : 0;
  }
  /** Line passes take one row of lines at a time (the least memory), not as many as fit. */
  bool
  LeastLineBatches() const
  {
    return m_Least;
  }
  /** A line pass runs in `batches` batches of rows (LaunchLines). */
  void
  NoteLineBatches(int batches)
  {
    m_Batches = std::max(m_Batches, batches);
  }
  std::size_t
  PeakBytes() const
  {
    return m_Peak;
  }
  int
  Batches() const
  {
    return m_Batches;
  }

private:
  template <class T>
  T *
  Allocate(std::size_t count)
  {
    const std::size_t bytes = std::max<std::size_t>(1, count * sizeof(T));
    if (bytes > FreeBytes())
      throw DeviceMemoryShortfall("an allocation", m_Held + bytes, m_Held + bytes, FreeBytes());
    m_Held += bytes;
    m_Peak = std::max(m_Peak, m_Held);
    // A distinct, aligned address per buffer, never read.
    m_Next += alignof(std::max_align_t);
    m_Addresses.push_back(m_Next);
    m_Sizes.push_back(bytes);
    return reinterpret_cast<T *>(m_Next);
  }

  std::size_t                 m_Memory;
  bool                        m_Least;
  DeviceContext *             m_Context;
  std::size_t                 m_Held = 0, m_Peak = 0;
  int                         m_Batches = 1;
  std::uintptr_t              m_Next = 0;
  std::vector<std::uintptr_t> m_Addresses;
  std::vector<std::size_t>    m_Sizes;
};
} // namespace obscura::kernels
#endif
