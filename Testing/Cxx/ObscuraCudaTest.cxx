// SPDX-License-Identifier: BSD-3-Clause
// obscura-test-links: ObscuraCuda
#include "obscuraCudaDevice.h"
#include <gtest/gtest.h>
#include <algorithm>
#include <cstdlib>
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

// Which built code a card runs, by CUDA's compatibility rules: native code of its major version and a minor not
// above its own, else PTX not above it, which the driver compiles; nothing for an older card.
TEST(CudaDevice, CodeForACardFollowsTheCompatibilityRules)
{
  using obscura::CudaCodeFor;
  const std::string built = "75-real;80-real;90-real;90-virtual";
  EXPECT_EQ(CudaCodeFor(built, 7, 5), "sm_75");
  EXPECT_EQ(CudaCodeFor(built, 8, 0), "sm_80");
  EXPECT_EQ(CudaCodeFor(built, 8, 6), "sm_80"); // a later minor runs the major's code
  EXPECT_EQ(CudaCodeFor(built, 8, 9), "sm_80");
  EXPECT_EQ(CudaCodeFor(built, 9, 0), "sm_90");
  EXPECT_EQ(CudaCodeFor(built, 10, 0), "compute_90 PTX"); // a later major JIT-compiles the newest PTX
  EXPECT_EQ(CudaCodeFor(built, 12, 0), "compute_90 PTX");
  EXPECT_EQ(CudaCodeFor(built, 7, 0), "");              // older than everything built
  EXPECT_EQ(CudaCodeFor("75", 8, 6), "compute_75 PTX"); // CMake's bare number: native and PTX
  EXPECT_EQ(CudaCodeFor("75", 7, 5), "sm_75");
  EXPECT_EQ(CudaCodeFor("86-real", 8, 0), ""); // native code never runs on a lower minor
  EXPECT_EQ(CudaCodeFor("90a-real", 9, 0), "sm_90");
  EXPECT_EQ(CudaCodeFor("90a-real", 10, 0), "");
  EXPECT_EQ(CudaCodeFor("80,90-virtual", 9, 0), "compute_90 PTX");
  EXPECT_EQ(CudaCodeFor("native", 9, 0), "unknown");
  EXPECT_EQ(CudaCodeFor("", 9, 0), "");
}

// The build's own default targets the cards the project is checked on (A100, H100) natively, and later ones by PTX.
TEST(CudaDevice, TheBuildNamesWhatItTargets)
{
  const std::string built = obscura::CudaBuiltArchitectures();
  if (!obscura::CudaCompiledIn())
  {
    EXPECT_EQ(built, "");
    return;
  }
  EXPECT_FALSE(built.empty());
  for (std::size_t begin = 0; begin < built.size();) // each target runs on its own card
  {
    const std::size_t end = std::min(built.find(',', begin), built.size());
    const int         arch = std::atoi(built.c_str() + begin);
    if (arch > 0)
    {
      EXPECT_NE(obscura::CudaCodeFor(built, arch / 10, arch % 10), "") << built;
    }
    begin = end + 1;
  }
  if (built == "75-real,80-real,90-real,90-virtual") // Obscura's default; a user's CMAKE_CUDA_ARCHITECTURES wins
  {
    EXPECT_EQ(obscura::CudaCodeFor(built, 9, 0), "sm_90");
    EXPECT_EQ(obscura::CudaCodeFor(built, 8, 0), "sm_80");
  }
}
