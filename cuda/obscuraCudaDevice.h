// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraCudaDevice_h
#define obscuraCudaDevice_h
/** \file
 * \brief Which device runs a stage: the user's `--device auto|cpu|cuda`, resolved against the build and the
 * machine. Plain C++ (no CUDA, no ITK): the modules, the scenes and the filters all ask here. */
#include <memory>
#include <mutex>
#include <ostream>
#include <string>
#include <vector>

namespace obscura::kernels
{
class DeviceContext; // obscuraDeviceContext.h
}

namespace obscura
{
/** Whether a usable CUDA device is present at run time: a device answers, this build holds code its compute
 * capability runs (CudaCodeFor), and a one-thread test kernel runs on it and returns its answer. Always safe to
 * call: a build without CUDA, a machine without a GPU, or a card the build has no code for answers false and fills
 * `reason` with a one-line explanation for the fallback notice. */
bool
CudaDeviceAvailable(std::string & reason);
/** Whether this build contains the CUDA (nvcc-compiled) launch path at all. */
bool
CudaCompiledIn();
/** The architectures the kernels were built for, as CMake's CUDA_ARCHITECTURES ("75-real;80-real;90-virtual");
 * "" in a build without CUDA. */
std::string
CudaBuiltArchitectures();
/** Which of the built `architectures` (CMake's CUDA_ARCHITECTURES syntax) a card of compute capability
 * major.minor runs: "sm_XY" for native code (the same major version, the highest minor not above the card's),
 * else "compute_XY PTX" for the newest PTX not above the card (the driver compiles it), else "" (no code for this
 * card). CMake's symbolic values ("all", "native", ...) answer "unknown": only the test launch can tell. */
std::string
CudaCodeFor(const std::string & architectures, int major, int minor);
/** The first device's name ("NVIDIA H100 80GB HBM3"), or "" without one. */
std::string
CudaDeviceName();

/** What the user asked for (`--device`, a scene's or a session's "device"); its names, "auto", "cpu" and "cuda",
 * are obscura::EnumNames<ComputeDevice> (obscuraFilterDevice.h). */
enum class ComputeDevice
{
  Auto, ///< the GPU when the build has CUDA and a device answers, else the CPU with a one-line notice
  Cpu,  ///< the production CPU path
  Cuda  ///< the CUDA kernels; an error when no device answers
};

/** \brief The stages of a run that fell back from the kernels to the CPU, and why: one line each. Shared by every
 * copy of the run's DeviceChoice (filters and casters hold copies), so the run's report can name them. */
class DeviceFallbacks
{
public:
  void
  Add(const std::string & notice)
  {
    const std::lock_guard<std::mutex> lock(m_Mutex);
    m_Notices.push_back(notice);
  }
  std::vector<std::string>
  Notices() const
  {
    const std::lock_guard<std::mutex> lock(m_Mutex);
    return m_Notices;
  }
  /** The device failed (a CUDA error: the context may be lost): the run's later stages do not try it again. The
   * first failure is kept. */
  void
  DeviceFailed(const std::string & why)
  {
    const std::lock_guard<std::mutex> lock(m_Mutex);
    if (m_DeviceFailure.empty())
      m_DeviceFailure = why;
  }
  /** The first failure DeviceFailed recorded; empty while the device works. */
  std::string
  DeviceFailure() const
  {
    const std::lock_guard<std::mutex> lock(m_Mutex);
    return m_DeviceFailure;
  }

private:
  mutable std::mutex       m_Mutex;
  std::vector<std::string> m_Notices;
  std::string              m_DeviceFailure;
};

/** \brief Where the kernels of a run go, decided once per run.
 *
 * With OBSCURA_CUDA_EMULATE=1 in the environment, `cuda` and `auto` run the kernels through the CPU-emulated
 * launch (the same per-thread code, on the CPU): tests use it to drive the GPU path of every filter and module on
 * a machine without a GPU.
 *
 * Under `auto` a stage whose kernels fail (a CUDA error, a kernel limit) runs on the CPU instead
 * (obscura::RunKernelsOrCpu, obscuraFilterDevice.h); under `cuda` it fails. */
struct DeviceChoice
{
  bool          kernels = false;  ///< run the kernels (on the GPU, or emulated); false: the production CPU path
  bool          emulated = false; ///< the kernels run through the CPU-emulated launch
  std::string   label;            ///< for reports: "CPU", "CUDA (NVIDIA H100 ...)", "CUDA kernels, emulated on the CPU"
  std::string   notice;           ///< one line when `auto` fell back to the CPU (why); empty otherwise
  ComputeDevice requested = ComputeDevice::Cpu; ///< what the user asked for; only `auto` falls back to the CPU
  /** Where the stages that fell back record why (set by ResolveComputeDevice for `auto`; null: not recorded). */
  std::shared_ptr<DeviceFallbacks> fallbacks;

  /** Whether a failing kernel path gives way to the CPU path (`auto`) rather than failing the run. */
  bool
  FallsBack() const
  {
    return requested == ComputeDevice::Auto;
  }
  /// The scene's or session's device context (inputs kept on the device across its stages); none: each stage
  /// uploads its own.
  std::shared_ptr<kernels::DeviceContext> context;

  // For ITK's itkSetMacro (a filter is modified only by a different choice) and its debug print.
  bool
  operator==(const DeviceChoice & o) const
  {
    return kernels == o.kernels && emulated == o.emulated && label == o.label && notice == o.notice &&
           requested == o.requested && fallbacks == o.fallbacks && context == o.context;
  }
  bool
  operator!=(const DeviceChoice & o) const
  {
    return !(*this == o);
  }
};
inline std::ostream &
operator<<(std::ostream & os, const DeviceChoice & d)
{
  return os << (d.label.empty() ? "CPU" : d.label);
}

/** Resolves a request. `cuda` without a device (and without emulation), or whose kernels fail the self-check,
 * throws std::runtime_error with one line: "--device cuda: no CUDA device (...)". `auto` then chooses the CPU,
 * with the reason in `notice`. */
DeviceChoice
ResolveComputeDevice(ComputeDevice requested);

/** The label of a stage that has no kernel, whatever was asked: "CPU". */
inline const char *
CpuLabel()
{
  return "CPU";
}
} // namespace obscura
#endif
