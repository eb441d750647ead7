// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraCudaDevice.h"
#include <cuda_runtime.h>

#ifndef OBSCURA_CUDA_ARCHITECTURES
#  define OBSCURA_CUDA_ARCHITECTURES ""
#endif

namespace obscura
{
namespace
{
constexpr int kProbeAnswer = 0x0b5c;

__global__ void
ProbeKernel(int * answer)
{
  *answer = kProbeAnswer;
}

/** One line for a failed runtime call; clears the error so later calls start clean. */
std::string
Failed(const char * what, cudaError_t err)
{
  cudaGetLastError();
  return std::string(what) + " (" + cudaGetErrorString(err) + ")";
}

/** Runs the probe kernel on one thread and reads its answer back: "" when it works, else why not. */
std::string
TestLaunch()
{
  int *       answer = nullptr;
  cudaError_t err = cudaMalloc(&answer, sizeof(int));
  if (err != cudaSuccess)
    return Failed("cannot allocate device memory", err);
  ProbeKernel<<<1, 1>>>(answer);
  int host = 0;
  err = cudaGetLastError();
  if (err == cudaSuccess)
    err = cudaMemcpy(&host, answer, sizeof(int), cudaMemcpyDeviceToHost);
  cudaFree(answer);
  if (err != cudaSuccess)
    return Failed("a test kernel failed", err);
  return host == kProbeAnswer ? "" : "a test kernel returned a wrong answer";
}
} // namespace

bool
CudaCompiledIn()
{
  return true;
}

std::string
CudaBuiltArchitectures()
{
  return OBSCURA_CUDA_ARCHITECTURES;
}

bool
CudaDeviceAvailable(std::string & reason)
{
  int            count = 0;
  cudaError_t    err = cudaGetDeviceCount(&count);
  cudaDeviceProp prop{};
  if (err == cudaSuccess && count > 0)
    err = cudaGetDeviceProperties(&prop, 0);
  if (err != cudaSuccess || count == 0)
  {
    reason = std::string("no CUDA device (") + (err != cudaSuccess ? cudaGetErrorString(err) : "0 devices") +
             "); using the CPU path";
    cudaGetLastError();
    return false;
  }
  const std::string card = std::string(prop.name) + " (compute capability " + std::to_string(prop.major) + "." +
                           std::to_string(prop.minor) + ")";
  if (CudaCodeFor(CudaBuiltArchitectures(), prop.major, prop.minor).empty())
  {
    reason = card + ": this build has no code for it (built for " + CudaBuiltArchitectures() + "); using the CPU path";
    return false;
  }
  cudaFuncAttributes attributes{};
  err = cudaFuncGetAttributes(&attributes, ProbeKernel); // loads the module: fails without an image for the card
  std::string problem = err != cudaSuccess ? Failed("no kernel image loads", err) : TestLaunch();
  if (!problem.empty())
  {
    reason = card + ": " + problem + "; using the CPU path";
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
