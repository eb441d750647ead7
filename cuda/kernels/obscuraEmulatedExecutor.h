// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraEmulatedExecutor_h
#define obscuraEmulatedExecutor_h
/** \file
 * \brief The CPU-emulated launch: a kernel's per-thread code over the grid a GPU launch would use, with memory that
 * behaves as the device's, and the faults a device can have, on demand.
 *
 * Device-like memory: Input() copies the caller's data (a kernel never sees a host buffer, so an output that
 * aliases an input cannot go unnoticed: it is an error here), Output() and Scratch() are zeroed, OutputFor() starts
 * poisoned (every byte 0xFF: NaN in a float or double), so an element a kernel forgets to write shows in every
 * comparison, and Download() copies back.
 *
 * Faults (EmulatedDeviceFaults(), process-wide, or OBSCURA_CUDA_FAULT in the environment for module tests): a
 * failing launch, a failing allocation, a device with little memory, or a kernel family whose self-check result is
 * wrong (obscuraKernelSelfCheck.h; the self-check runs with the other faults held aside). Each fault throws what the
 * device executor throws, a std::runtime_error "CUDA: ...", so the callers' fallback is tested as a GPU would drive it.
 * EmulatedDeviceCounters() counts launches, allocations and host-to-device copies.
 *
 * With a device context (obscuraDeviceContext.h), an input the context keeps is uploaded once and shared by every
 * later executor of that context; its memory counts as the device's until the context frees it. */
#include "obscuraDeviceContext.h"
#include "obscuraKernelLaunch.h"

#include <atomic>
#include <chrono>
#include <cstring>
#include <memory>
#include <thread>
#include <vector>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <string>

namespace obscura::kernels
{
/** Faults the emulated device injects: the n-th launch or allocation from now fails (0: the next one; -1: none),
 * its memory is `memoryBytes` (0: unlimited), and the self-check's n-th kernel family gives a wrong result. */
struct EmulatedFaults
{
  long        failLaunch = -1;
  long        failAllocation = -1;
  std::size_t memoryBytes = 0;
  long        failCheck = -1;

  /** "launch=N,allocation=N,memory=BYTES,check=N" (any subset); throws std::invalid_argument naming a bad entry. */
  static EmulatedFaults
  Parse(const std::string & text)
  {
    EmulatedFaults f;
    std::size_t    begin = 0;
    while (begin < text.size())
    {
      std::size_t end = text.find(',', begin);
      if (end == std::string::npos)
        end = text.size();
      const std::string entry = text.substr(begin, end - begin);
      begin = end + 1;
      const std::size_t eq = entry.find('=');
      const std::string key = entry.substr(0, eq);
      char *            last = nullptr;
      const long long   value = eq == std::string::npos ? -1 : std::strtoll(entry.c_str() + eq + 1, &last, 10);
      if (eq == std::string::npos || *last != '\0' || value < 0 ||
          !(key == "launch" || key == "allocation" || key == "memory" || key == "check"))
        throw std::invalid_argument("OBSCURA_CUDA_FAULT: '" + entry +
                                    "' is not a fault (launch=N, allocation=N, memory=BYTES or check=N)");
      if (key == "check")
        f.failCheck = static_cast<long>(value);
      else if (key == "launch")
        f.failLaunch = static_cast<long>(value);
      else if (key == "allocation")
        f.failAllocation = static_cast<long>(value);
      else
        f.memoryBytes = static_cast<std::size_t>(value);
    }
    return f;
  }
};

/** What the emulated device did, process-wide, since the last Reset(). */
struct EmulatedCounters
{
  std::atomic<std::size_t> launches{ 0 }, allocations{ 0 }, uploads{ 0 }, uploadedBytes{ 0 };
  std::atomic<std::size_t> bytesInUse{ 0 }, peakBytes{ 0 };
  void
  Reset()
  {
    launches = allocations = uploads = uploadedBytes = peakBytes = 0;
  }
};

/** The faults the next launches and allocations see; starts from OBSCURA_CUDA_FAULT. */
inline EmulatedFaults &
EmulatedDeviceFaults()
{
  static EmulatedFaults faults = [] {
    const char * text = std::getenv("OBSCURA_CUDA_FAULT");
    return text ? EmulatedFaults::Parse(text) : EmulatedFaults{};
  }();
  return faults;
}

inline EmulatedCounters &
EmulatedDeviceCounters()
{
  static EmulatedCounters counters;
  return counters;
}

/** \brief Runs kernels on the CPU over the grid a GPU launch would use, on `threads` std::threads, with device-like
 * memory and the injected faults (see the file comment): the launch of the tests and of the device check,
 * independent of ITK.
 *
 * Blocks are spread over the threads in a fixed interleaving; kernels only write their own outputs or integer
 * atomics, so the result does not depend on it. \sa obscura::ThreaderExecutor, the production CPU executor. */
class EmulatedExecutor
{
public:
  explicit EmulatedExecutor(unsigned int threads = 0, DeviceContext * context = nullptr)
    : m_Threads(threads ? threads : std::max(1u, std::thread::hardware_concurrency()))
    , m_Context(context)
  {}
  ~EmulatedExecutor() { EmulatedDeviceCounters().bytesInUse -= m_Bytes; }
  EmulatedExecutor(const EmulatedExecutor &) = delete;
  EmulatedExecutor &
  operator=(const EmulatedExecutor &) = delete;

  static constexpr const char *
  Name()
  {
    return "emulated";
  }
  /** Progress is the caller's: a launch here reports none. */
  void
  ShareProgress(float, float)
  {}

  template <class T>
  const T *
  Input(const T * host, std::size_t count)
  {
    m_Inputs.push_back({ reinterpret_cast<const unsigned char *>(host), count * sizeof(T) });
    DeviceContext::Resident * kept = m_Context ? m_Context->Find(host, count * sizeof(T)) : nullptr;
    if (kept && kept->device)
      return static_cast<const T *>(kept->device);
    T * device = kept ? AllocateResident<T>(count) : Allocate<T>(count, 0);
    Upload(device, host, count);
    if (kept)
      m_Context->Uploaded(*kept, device, &FreeResident);
    return device;
  }
  template <class T>
  T *
  Output(std::size_t count)
  {
    return Allocate<T>(count, 0);
  }
  /** A buffer for an output the caller will Download() into `host`; poisoned, so every element must be written. */
  template <class T>
  T *
  OutputFor(T * host, std::size_t count)
  {
    const auto * h = reinterpret_cast<const unsigned char *>(host);
    for (const HostRange & in : m_Inputs)
      if (h < in.begin + in.bytes && in.begin < h + count * sizeof(T))
        throw std::logic_error("emulated device: an output's host buffer overlaps an input's");
    return Allocate<T>(count, 0xFF);
  }
  template <class T>
  T *
  Scratch(std::size_t count)
  {
    return Output<T>(count);
  }
  template <class T>
  void
  Upload(T * target, const T * host, std::size_t count)
  {
    std::memcpy(target, host, count * sizeof(T));
    EmulatedDeviceCounters().uploads += 1;
    EmulatedDeviceCounters().uploadedBytes += count * sizeof(T);
  }
  template <class T>
  void
  Download(T * host, const T * source, std::size_t count)
  {
    std::memcpy(host, source, count * sizeof(T));
  }
  template <class T>
  void
  Fill(T * target, const T & value, std::size_t count)
  {
    std::fill(target, target + count, value);
  }
  /** Frees a buffer of this executor before its end (a pass's scratch): the memory counts as free again. */
  void
  Release(const void * buffer)
  {
    for (std::size_t i = 0; i < m_Buffers.size(); ++i)
      if (m_Buffers[i].get() == buffer)
      {
        EmulatedDeviceCounters().bytesInUse -= m_Sizes[i];
        m_Bytes -= m_Sizes[i];
        m_Buffers.erase(m_Buffers.begin() + static_cast<std::ptrdiff_t>(i));
        m_Sizes.erase(m_Sizes.begin() + static_cast<std::ptrdiff_t>(i));
        return;
      }
  }
  void
  Synchronize()
  {}
  /** The device memory left: the injected size less what is allocated, or unlimited. */
  std::size_t
  FreeBytes() const
  {
    const std::size_t cap = EmulatedDeviceFaults().memoryBytes, used = EmulatedDeviceCounters().bytesInUse;
    return cap == 0 ? std::numeric_limits<std::size_t>::max() : (cap > used ? cap - used : 0);
  }
  /** Wall time of the launches so far (the CPU's counterpart of the device's CUDA-event time). */
  double
  KernelMilliseconds() const
  {
    return m_KernelMs;
  }

  template <class Kernel>
  void
  Launch(const LaunchShape & shape, const Kernel & kernel)
  {
    EmulatedDeviceCounters().launches += 1;
    if (Due(EmulatedDeviceFaults().failLaunch))
      throw std::runtime_error("CUDA: kernel launch: an injected launch failure (emulated device)");
    const Extent3     blocks = shape.Blocks();
    const std::size_t blockCount = blocks.Count();
    auto              runBlocks = [&](std::size_t first) {
      for (std::size_t b = first; b < blockCount; b += m_Threads)
        RunBlock(shape, blocks, b, kernel);
    };
    const auto               start = std::chrono::steady_clock::now();
    const unsigned int       workers = static_cast<unsigned int>(std::min<std::size_t>(m_Threads, blockCount));
    std::vector<std::thread> pool;
    for (unsigned int w = 1; w < workers; ++w)
      pool.emplace_back(runBlocks, w);
    runBlocks(0);
    for (std::thread & t : pool)
      t.join();
    m_KernelMs += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  }

private:
  struct HostRange
  {
    const unsigned char * begin;
    std::size_t           bytes;
  };

  /** Counts a fault down: true when it is due now. */
  static bool
  Due(long & countdown)
  {
    if (countdown < 0)
      return false;
    return countdown-- == 0;
  }

  /** Counts an allocation of `bytes` against the device's memory (an injected failure or too little throws). */
  std::size_t
  Reserve(std::size_t bytes)
  {
    EmulatedCounters & c = EmulatedDeviceCounters();
    if (Due(EmulatedDeviceFaults().failAllocation) || bytes > FreeBytes())
      throw std::runtime_error("CUDA: cudaMalloc: out of memory (emulated device, " + std::to_string(bytes) +
                               " bytes asked)");
    c.allocations += 1;
    const std::size_t inUse = (c.bytesInUse += bytes);
    for (std::size_t peak = c.peakBytes; inUse > peak && !c.peakBytes.compare_exchange_weak(peak, inUse);)
    {}
    return bytes;
  }
  // Aligned as cudaMalloc's buffers are (at least max_align_t).
  static std::max_align_t *
  NewBuffer(std::size_t bytes)
  {
    return new std::max_align_t[(bytes + sizeof(std::max_align_t) - 1) / sizeof(std::max_align_t)];
  }

  template <class T>
  T *
  Allocate(std::size_t count, unsigned char fill)
  {
    const std::size_t bytes = Reserve(std::max<std::size_t>(1, count * sizeof(T)));
    m_Bytes += bytes;
    m_Buffers.emplace_back(NewBuffer(bytes));
    m_Sizes.push_back(bytes);
    unsigned char * b = reinterpret_cast<unsigned char *>(m_Buffers.back().get());
    std::memset(b, fill, bytes);
    return reinterpret_cast<T *>(b);
  }
  /** A device copy the context owns (freed by FreeResident), counted as the device's memory meanwhile. */
  template <class T>
  T *
  AllocateResident(std::size_t count)
  {
    return reinterpret_cast<T *>(NewBuffer(Reserve(std::max<std::size_t>(1, count * sizeof(T)))));
  }
  static void
  FreeResident(void * device, std::size_t bytes)
  {
    delete[] static_cast<std::max_align_t *>(device);
    EmulatedDeviceCounters().bytesInUse -= std::max<std::size_t>(1, bytes);
  }

  unsigned int                                     m_Threads;
  DeviceContext *                                  m_Context = nullptr;
  std::vector<std::unique_ptr<std::max_align_t[]>> m_Buffers;
  std::vector<std::size_t>                         m_Sizes; // of m_Buffers
  std::vector<HostRange>                           m_Inputs;
  std::size_t                                      m_Bytes = 0;
  double                                           m_KernelMs = 0.0;
};
} // namespace obscura::kernels
#endif
