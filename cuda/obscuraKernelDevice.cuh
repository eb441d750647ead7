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
#include "obscuraDeviceContext.h"
#include "obscuraEmulatedExecutor.h"
#include "obscuraKernelLaunch.h"
#include "obscuraPlanningExecutor.h"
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

/** The device memory a stage may plan with: what cudaMemGetInfo reports free, less a reserve for the allocator's
 * rounding and the runtime's own buffers. */
inline std::size_t
DeviceFreeBytes()
{
  constexpr std::size_t reserve = std::size_t(256) << 20;
  std::size_t           free = 0, total = 0;
  CheckCuda(cudaMemGetInfo(&free, &total), "cudaMemGetInfo");
  return free > reserve ? free - reserve : 0;
}

/** \brief Runs kernels on the current CUDA device. Input() copies host data to a device buffer (an input the device
 * context keeps, once for all the context's executors); Output() and Scratch() are zeroed device buffers; all are
 * freed with the executor, or by Release() (a pass's scratch). KernelMilliseconds() sums the launches' times (CUDA
 * events), transfers excluded. */
class DeviceExecutor
{
public:
  explicit DeviceExecutor(DeviceContext * context = nullptr)
    : m_Context(context)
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
    DeviceContext::Resident * kept = m_Context ? m_Context->Find(host, count * sizeof(T)) : nullptr;
    if (kept && kept->device)
      return static_cast<const T *>(kept->device);
    void * device = nullptr;
    CheckCuda(cudaMalloc(&device, std::max<std::size_t>(1, count * sizeof(T))), "cudaMalloc");
    if (kept)
      m_Context->Uploaded(*kept, device, [](void * p, std::size_t) { cudaFree(p); });
    else
      m_Buffers.push_back(device);
    CheckCuda(cudaMemcpy(device, host, count * sizeof(T), cudaMemcpyHostToDevice), "copy to the device");
    return static_cast<const T *>(device);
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
  Release(const void * buffer)
  {
    for (std::size_t i = 0; i < m_Buffers.size(); ++i)
      if (m_Buffers[i] == buffer)
      {
        cudaFree(m_Buffers[i]);
        m_Buffers.erase(m_Buffers.begin() + static_cast<std::ptrdiff_t>(i));
        return;
      }
  }
  std::size_t
  FreeBytes() const
  {
    return DeviceFreeBytes();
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
  DeviceContext *     m_Context = nullptr;
  std::vector<void *> m_Buffers;
  cudaEvent_t         m_Start{}, m_Stop{};
  double              m_KernelMs = 0.0;
};
} // namespace obscura::kernels
#endif // __CUDACC__

namespace obscura::kernels
{
/** The device memory plan of `plan(executor)` (a dry run of a stage's allocations, PlanningExecutor) within `free`
 * bytes; a stage that does not fit, even with its line passes in batches, throws DeviceMemoryShortfall naming
 * `kernel`, before anything is allocated. */
template <class Plan>
DeviceMemoryPlan
PlanDeviceMemory(const char * kernel, std::size_t free, DeviceContext * context, Plan && plan)
{
  PlanningExecutor least(std::numeric_limits<std::size_t>::max(), true, context);
  plan(least);
  PlanningExecutor fit(free, false, context);
  try
  {
    plan(fit);
  }
  catch (const DeviceMemoryShortfall &)
  {
    PlanningExecutor whole(std::numeric_limits<std::size_t>::max(), false, context);
    plan(whole);
    throw DeviceMemoryShortfall(kernel, whole.PeakBytes(), least.PeakBytes(), free);
  }
  return { fit.PeakBytes(), least.PeakBytes(), fit.Batches() };
}

/** Runs `run(executor)` (a generic lambda over the executor type) on the chosen backend, after its memory plan
 * (`plan`, the same over a PlanningExecutor) against the device's free memory, and records the kernels' time and
 * the plan: the one switch of every entry point. Backend::EmulatedPlan plans alone. Without nvcc the device branch
 * throws NoCudaBuild. */
template <class Plan, class Run>
void
RunOn(Backend backend, const char * kernel, KernelTiming * timing, Plan && plan, Run && run)
{
  std::size_t free = 0;
  if (backend != Backend::Device)
    free = EmulatedExecutor(1).FreeBytes();
  else
  {
#if defined(__CUDACC__)
    free = DeviceFreeBytes();
#else
    throw NoCudaBuild(kernel);
#endif
  }
  const DeviceMemoryPlan planned = PlanDeviceMemory(kernel, free, backend.context, plan);
  if (timing)
    timing->plan = planned;
  if (backend == Backend::EmulatedPlan)
    return;
  if (backend == Backend::Emulated)
  {
    EmulatedExecutor executor(0, backend.context);
    run(executor);
    if (timing)
      timing->kernelMs = executor.KernelMilliseconds();
    return;
  }
#if defined(__CUDACC__)
  DeviceExecutor executor(backend.context);
  run(executor);
  executor.Synchronize();
  if (timing)
    timing->kernelMs = executor.KernelMilliseconds();
#endif
}

/** RunOn where the dry run is the run itself (a runner without host callbacks). */
template <class Run>
void
RunOn(Backend backend, const char * kernel, KernelTiming * timing, Run && run)
{
  RunOn(backend, kernel, timing, run, run);
}
} // namespace obscura::kernels
#endif
