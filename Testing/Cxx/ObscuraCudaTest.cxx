// SPDX-License-Identifier: BSD-3-Clause
// obscura-test-links: ObscuraCuda
#include "obscuraCudaDevice.h"
#include <gtest/gtest.h>
#include <sys/stat.h>

// A build with or without CUDA, on a machine with or without a GPU, must answer without crashing; without a GPU
// the answer is "no" with a one-line reason the callers print as their CPU-fallback notice.
TEST(CudaDevice, AbsentDeviceMeansCpuWithAOneLineReason)
{
  struct stat st;
  const bool  gpuNode = ::stat("/dev/nvidia0", &st) == 0;
  std::string reason;
  const bool  available = obscura::CudaDeviceAvailable(reason);
  if (!obscura::CudaCompiledIn() || !gpuNode)
  {
    EXPECT_FALSE(available);
    EXPECT_FALSE(reason.empty());
    EXPECT_EQ(reason.find('\n'), std::string::npos);
    EXPECT_NE(reason.find("CPU"), std::string::npos) << reason;
  }
  else if (available)
  {
    EXPECT_TRUE(reason.empty());
  }
}
