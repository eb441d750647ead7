// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraKernelLaunch_h
#define obscuraKernelLaunch_h
/** \file
 * \brief What every kernel shares, on both sides of the compiler: the per-thread index, the launch shape, the
 * integer atomics, and what the CPU executors share (running a block's threads, host buffers).
 *
 * A kernel is a functor whose `OBSCURA_HD void operator()(const Index3 &) const` does one thread's work. The same
 * functor runs under `EmulatedExecutor::Launch` (plain C++, obscuraEmulatedExecutor.h; the tests) and under the thin
 * `__global__` wrapper of obscuraKernelDevice.cuh (nvcc, a GPU). No kernel logic lives anywhere else.
 *
 * Kernels in this folder use no shared memory and no __syncthreads(): each thread is independent, so running the
 * threads of a block one after the other is the same computation. Reductions across threads go through integer
 * atomics (fixed point), whose sums do not depend on the order the threads ran in. */
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <vector>

#if defined(__CUDACC__)
#  define OBSCURA_HD __host__ __device__
#else
#  define OBSCURA_HD
#endif
/** Before a host loop over a kernel's lanes (kernels::ForLanes): GCC keeps it a loop (and vectorises it). */
#if defined(__CUDACC__) || !defined(__GNUC__)
#  define OBSCURA_LANE_LOOP
#else
#  define OBSCURA_LANE_LOOP _Pragma("GCC unroll 1")
#endif

namespace obscura::kernels
{
/** A thread's global position in a launch (x fastest), like blockIdx * blockDim + threadIdx. */
struct Index3
{
  int x = 0, y = 0, z = 0;
};

/** A 3D extent (voxels, pixels, lines). */
struct Extent3
{
  int        x = 1, y = 1, z = 1;
  OBSCURA_HD std::size_t
             Count() const
  {
    return static_cast<std::size_t>(x) * static_cast<std::size_t>(y) * static_cast<std::size_t>(z);
  }
  OBSCURA_HD bool
  Contains(const Index3 & i) const
  {
    return i.x < x && i.y < y && i.z < z;
  }
  OBSCURA_HD std::size_t
             Offset(int i, int j, int k) const
  {
    return static_cast<std::size_t>(i) +
           static_cast<std::size_t>(x) * (static_cast<std::size_t>(j) + static_cast<std::size_t>(y) * k);
  }
};

/** Blocks of `block` threads covering `threads` (rounded up; a kernel ignores the indices outside `threads`). */
struct LaunchShape
{
  Extent3 threads, block;
  static LaunchShape
  Cover(const Extent3 & threads, const Extent3 & block = { 128, 1, 1 })
  {
    return { threads, block };
  }
  Extent3
  Blocks() const
  {
    return { (threads.x + block.x - 1) / block.x,
             (threads.y + block.y - 1) / block.y,
             (threads.z + block.z - 1) / block.z };
  }
};

/** Adds to a 64-bit counter from many threads; fixed-point sums through it are exact, hence order-independent. */
OBSCURA_HD inline void
AtomicAdd(unsigned long long * target, unsigned long long value)
{
#if defined(__CUDA_ARCH__)
  atomicAdd(target, value);
#else
  __atomic_fetch_add(target, value, __ATOMIC_RELAXED);
#endif
}

/** Signed fixed-point addition through the unsigned counter (two's complement wraps the same either way). */
OBSCURA_HD inline void
AtomicAdd(long long * target, long long value)
{
  AtomicAdd(reinterpret_cast<unsigned long long *>(target), static_cast<unsigned long long>(value));
}

/** Runs the threads of block `b` (a linear block index, x fastest) of a launch one after the other: what one CPU
 * worker does with a block, in the emulated launch and on ITK's threader alike. */
template <class Kernel>
void
RunBlock(const LaunchShape & shape, const Extent3 & blocks, std::size_t b, const Kernel & kernel)
{
  const int bx = static_cast<int>(b % blocks.x), by = static_cast<int>((b / blocks.x) % blocks.y),
            bz = static_cast<int>(b / (static_cast<std::size_t>(blocks.x) * blocks.y));
  for (int tz = 0; tz < shape.block.z; ++tz)
    for (int ty = 0; ty < shape.block.y; ++ty)
      for (int tx = 0; tx < shape.block.x; ++tx)
        kernel(Index3{ bx * shape.block.x + tx, by * shape.block.y + ty, bz * shape.block.z + tz });
}

/** \brief The buffers of a CPU executor: host memory. Input() hands the caller's pointer through, Output()/Scratch()
 * allocate zeroed memory the executor owns (through `Allocator`), OutputFor() is the caller's own buffer, Download()
 * copies. */
template <class Allocator = std::allocator<unsigned char>>
class HostBuffers
{
public:
  template <class T>
  const T *
  Input(const T * host, std::size_t)
  {
    return host;
  }
  template <class T>
  T *
  Output(std::size_t count)
  {
    m_Buffers.emplace_back(count * sizeof(T) + alignof(std::max_align_t), 0);
    unsigned char * b = m_Buffers.back().data();
    const auto      address = reinterpret_cast<std::uintptr_t>(b);
    const auto      align = static_cast<std::uintptr_t>(alignof(std::max_align_t));
    return reinterpret_cast<T *>(b + ((align - address % align) % align));
  }
  /** Where a kernel writes an output the caller will Download() into `host`: `host` itself (no copy). */
  template <class T>
  T *
  OutputFor(T * host, std::size_t)
  {
    return host;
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
  }
  template <class T>
  void
  Download(T * host, const T * source, std::size_t count)
  {
    if (host != source)
      std::memmove(host, source, count * sizeof(T));
  }
  template <class T>
  void
  Fill(T * target, const T & value, std::size_t count)
  {
    std::fill(target, target + count, value);
  }
  void
  Synchronize()
  {}
  /** Wall time of the launches so far (the CPU's counterpart of the device's CUDA-event time). */
  double
  KernelMilliseconds() const
  {
    return m_KernelMs;
  }

protected:
  double m_KernelMs = 0.0;

private:
  std::vector<std::vector<unsigned char, Allocator>> m_Buffers;
};

} // namespace obscura::kernels
#endif
