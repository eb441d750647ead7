// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraCudaDevice.h"

namespace obscura
{
bool
CudaCompiledIn()
{
  return false;
}

std::string
CudaBuiltArchitectures()
{
  return "";
}

bool
CudaDeviceAvailable(std::string & reason)
{
  reason = "built without CUDA; using the CPU path";
  return false;
}

std::string
CudaDeviceName()
{
  return "";
}
} // namespace obscura
