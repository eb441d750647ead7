// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraCudaDevice.h"
#include <cstdlib>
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
} // namespace

DeviceChoice
ResolveComputeDevice(ComputeDevice requested)
{
  DeviceChoice choice;
  choice.label = CpuLabel();
  if (requested == ComputeDevice::Cpu)
    return choice;
  if (EmulationRequested())
  {
    choice.kernels = choice.emulated = true;
    choice.label = "CUDA kernels, emulated on the CPU";
    return choice;
  }
  std::string reason;
  if (CudaDeviceAvailable(reason))
  {
    choice.kernels = true;
    choice.label = "CUDA (" + CudaDeviceName() + ")";
    return choice;
  }
  if (requested == ComputeDevice::Cuda)
    throw std::runtime_error("--device cuda: " + reason.substr(0, reason.find(';')));
  choice.notice = "device auto: " + reason;
  return choice;
}
} // namespace obscura
