// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraCudaDevice.h"
#include "obscuraKernelSelfCheck.h"
#include <algorithm>
#include <cstdlib>
#include <map>
#include <mutex>
#include <stdexcept>

namespace obscura
{
namespace
{
bool
EmulationRequested()
{
  const char * e = std::getenv("OBSCURA_CUDA_EMULATE");
  return e && std::string(e) == "1";
}

/** The self-check's verdict on `backend`, run once per process: "" when every family passed, else why not. */
std::string
SelfCheckFailure(kernels::Backend backend)
{
  static std::mutex                                    mutex;
  static std::map<kernels::Backend::Kind, std::string> verdicts; // per launch kind: the device, or emulated
  const std::lock_guard<std::mutex>                    lock(mutex);
  const auto                                           found = verdicts.find(backend.kind);
  if (found != verdicts.end())
    return found->second;
  const kernels::SelfCheckResult r = kernels::KernelSelfCheck(backend);
  return verdicts[backend.kind] = r.pass ? "" : "the kernel self-check failed (" + r.failure + ")";
}

/** `choice` with the kernels, once they passed the self-check; else the CPU under `auto` (with the notice), or
 * the one-line error under `cuda`. */
DeviceChoice
Checked(DeviceChoice choice, ComputeDevice requested)
{
  const std::string failure = SelfCheckFailure(choice.emulated ? kernels::Backend::Emulated : kernels::Backend::Device);
  if (failure.empty())
    return choice;
  if (requested == ComputeDevice::Cuda)
    throw std::runtime_error("--device cuda: " + failure);
  choice.kernels = choice.emulated = false;
  choice.label = CpuLabel();
  choice.notice = "device auto: " + failure + "; using the CPU path";
  return choice;
}
} // namespace

DeviceChoice
ResolveComputeDevice(ComputeDevice requested)
{
  DeviceChoice choice;
  choice.label = CpuLabel();
  choice.requested = requested;
  if (requested == ComputeDevice::Cpu)
    return choice;
  if (requested == ComputeDevice::Auto)
    choice.fallbacks = std::make_shared<DeviceFallbacks>();
  if (EmulationRequested())
  {
    choice.kernels = choice.emulated = true;
    choice.label = "CUDA kernels, emulated on the CPU";
    return Checked(choice, requested);
  }
  std::string reason;
  if (CudaDeviceAvailable(reason))
  {
    choice.kernels = true;
    choice.label = "CUDA (" + CudaDeviceName() + ")";
    return Checked(choice, requested);
  }
  if (requested == ComputeDevice::Cuda)
    throw std::runtime_error("--device cuda: " + reason.substr(0, reason.find(';')));
  choice.notice = "device auto: " + reason;
  return choice;
}
} // namespace obscura

namespace obscura
{
std::string
CudaCodeFor(const std::string & architectures, int major, int minor)
{
  const int   card = 10 * major + minor;
  int         native = -1, ptx = -1;
  std::size_t begin = 0;
  while (begin <= architectures.size())
  {
    std::size_t end = architectures.find_first_of(";,", begin);
    if (end == std::string::npos)
      end = architectures.size();
    const std::string entry = architectures.substr(begin, end - begin);
    begin = end + 1;
    if (entry.empty())
      continue;
    const std::size_t digits = entry.find_first_not_of("0123456789");
    if (digits == 0)
      return "unknown"; // all, all-major, native: CMake resolves them at build time
    const int         arch = std::stoi(entry.substr(0, digits));
    const std::string kind = digits == std::string::npos ? "" : entry.substr(digits);
    const bool        real = kind.find("-virtual") == std::string::npos; // "80" means both
    const bool        virtualCode = kind.find("-real") == std::string::npos;
    const bool        runs = kind.compare(0, 1, "a") == 0 ? arch == card : arch <= card; // "90a": that card only
    if (real && arch / 10 == major && runs)
      native = std::max(native, arch);
    if (virtualCode && runs)
      ptx = std::max(ptx, arch);
  }
  if (native >= 0)
    return "sm_" + std::to_string(native);
  if (ptx >= 0)
    return "compute_" + std::to_string(ptx) + " PTX";
  return "";
}
} // namespace obscura
