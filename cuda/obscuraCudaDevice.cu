// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraCudaDevice.h"
#include <cuda_runtime.h>

namespace obscura
{
bool
CudaCompiledIn()
{
  return true;
}

bool
CudaDeviceAvailable(std::string & reason)
{
  int               count = 0;
  const cudaError_t err = cudaGetDeviceCount(&count);
  if (err != cudaSuccess || count == 0)
  {
    reason = std::string("no CUDA device (") + (err != cudaSuccess ? cudaGetErrorString(err) : "0 devices") +
             "); using the CPU path";
    return false;
  }
  reason.clear();
  return true;
}

std::string
CudaDeviceName()
{
  cudaDeviceProp prop{};
  int            count = 0;
  if (cudaGetDeviceCount(&count) != cudaSuccess || count == 0 || cudaGetDeviceProperties(&prop, 0) != cudaSuccess)
    return "";
  return prop.name;
}
} // namespace obscura
