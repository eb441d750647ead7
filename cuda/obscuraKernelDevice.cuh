// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraKernelDevice_cuh
#define obscuraKernelDevice_cuh
/** \file
 * \brief The GPU side of obscuraKernelLaunch.h: the `__global__` wrapper that runs a kernel functor per thread,
 * and the executor that owns device memory, copies, launches and times. This and each kernel file's explicit
 * instantiation are the only GPU-only code; the kernels themselves are the functors both executors run.
 *
 * A kernel family's .cu file is compiled by nvcc in a CUDA build and as C++ otherwise (then this header is empty
 * and its device entry throws NoCudaBuild), so every family is one file either way. */
#include "obscuraKernelBackend.h"
#include "obscuraEmulatedExecutor.h"
#include "obscuraKernelLaunch.h"
#if defined(__CUDACC__)
#  include <cuda_runtime.h>
#  include <stdexcept>
#  include <string>
#  include <vector>

namespace obscura::kernels
{
/** Throws std::runtime_error("CUDA: <what>: <error>") on a failed runtime call. */
inline void
CheckCuda(cudaError_t error, const char * what)
{
  if (error != cudaSuccess)
    throw std::runtime_error(std::string("CUDA: ") + what + ": " + cudaGetErrorString(error));
}

template <class Kernel>
__global__ void
RunKernelPerThread(Kernel kernel)
{
  kernel(Index3{ static_cast<int>(blockIdx.x * blockDim.x + threadIdx.x),
                 static_cast<int>(blockIdx.y * blockDim.y + threadIdx.y),
                 static_cast<int>(blockIdx.z * blockDim.z + threadIdx.z) });
}

/** \brief Runs kernels on the current CUDA device. Input() copies host data to a device buffer; Output() and
 * Scratch() are zeroed device buffers; all are freed with the executor. KernelMilliseconds() sums the launches'
 * times (CUDA events), transfers excluded. */
class DeviceExecutor
{
public:
  DeviceExecutor()
  {
    CheckCuda(cudaEventCreate(&m_Start), "cudaEventCreate");
    CheckCuda(cudaEventCreate(&m_Stop), "cudaEventCreate");
  }
  ~DeviceExecutor()
  {
    for (void * p : m_Buffers)
      cudaFree(p);
    cudaEventDestroy(m_Start);
    cudaEventDestroy(m_Stop);
  }
  DeviceExecutor(const DeviceExecutor &) = delete;
  DeviceExecutor &
  operator=(const DeviceExecutor &) = delete;

  static constexpr const char *
  Name()
  {
    return "cuda";
  }
  /** Progress is the caller's: a launch here reports none. */
  void
  ShareProgress(float, float)
  {}

  template <class T>
  const T *
  Input(const T * host, std::size_t count)
  {
    T * device = Output<T>(count);
    CheckCuda(cudaMemcpy(device, host, count * sizeof(T), cudaMemcpyHostToDevice), "copy to the device");
    return device;
  }
  template <class T>
  T *
  Output(std::size_t count)
  {
    void * p = nullptr;
    CheckCuda(cudaMalloc(&p, std::max<std::size_t>(1, count * sizeof(T))), "cudaMalloc");
    m_Buffers.push_back(p);
    CheckCuda(cudaMemset(p, 0, count * sizeof(T)), "cudaMemset");
    return static_cast<T *>(p);
  }
  /** A device buffer for an output the caller will Download() into `host`. */
  template <class T>
  T *
  OutputFor(T *, std::size_t count)
  {
    return Output<T>(count);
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
    CheckCuda(cudaMemcpy(target, host, count * sizeof(T), cudaMemcpyHostToDevice), "copy to the device");
  }
  template <class T>
  void
  Download(T * host, const T * source, std::size_t count)
  {
    CheckCuda(cudaMemcpy(host, source, count * sizeof(T), cudaMemcpyDeviceToHost), "copy from the device");
  }
  template <class T>
  void
  Fill(T * target, const T & value, std::size_t count)
  {
    std::vector<T> host(count, value);
    Upload(target, host.data(), count);
  }

  template <class Kernel>
  void
  Launch(const LaunchShape & shape, const Kernel & kernel)
  {
    const Extent3 b = shape.Blocks();
    if (b.Count() == 0)
      return;
    CheckCuda(cudaEventRecord(m_Start), "cudaEventRecord");
    RunKernelPerThread<<<dim3(b.x, b.y, b.z), dim3(shape.block.x, shape.block.y, shape.block.z)>>>(kernel);
    CheckCuda(cudaGetLastError(), "kernel launch");
    CheckCuda(cudaEventRecord(m_Stop), "cudaEventRecord");
    CheckCuda(cudaEventSynchronize(m_Stop), "kernel");
    float ms = 0.0f;
    CheckCuda(cudaEventElapsedTime(&ms, m_Start, m_Stop), "cudaEventElapsedTime");
    m_KernelMs += ms;
  }
  void
  Synchronize()
  {
    CheckCuda(cudaDeviceSynchronize(), "cudaDeviceSynchronize");
  }
  double
  KernelMilliseconds() const
  {
    return m_KernelMs;
  }

private:
  std::vector<void *> m_Buffers;
  cudaEvent_t         m_Start{}, m_Stop{};
  double              m_KernelMs = 0.0;
};
} // namespace obscura::kernels
#endif // __CUDACC__

namespace obscura::kernels
{
/** Runs `run(executor)` (a generic lambda over the executor type) on the chosen backend and records the
 * kernels' time: the one switch of every entry point. Without nvcc the device branch throws NoCudaBuild. */
template <class Run>
void
RunOn(Backend backend, const char * kernel, KernelTiming * timing, Run && run)
{
  if (backend == Backend::Emulated)
  {
    EmulatedExecutor executor;
    run(executor);
    if (timing)
      timing->kernelMs = executor.KernelMilliseconds();
    return;
  }
#if defined(__CUDACC__)
  DeviceExecutor executor;
  run(executor);
  executor.Synchronize();
  if (timing)
    timing->kernelMs = executor.KernelMilliseconds();
#else
  throw NoCudaBuild(kernel);
#endif
}
} // namespace obscura::kernels
#endif
