// SPDX-License-Identifier: BSD-3-Clause
// The emulated device (obscuraEmulatedExecutor.h) behaves as a GPU's memory would and injects the faults a GPU can
// have: an element a kernel does not write reads NaN, an output aliasing an input is refused, inputs are copies, and
// a launch, an allocation or a small memory fail with the device executor's "CUDA: ..." error.
#include "obscuraEmulatedExecutor.h"
#include "obscuraTestDevice.h"
#include <gtest/gtest.h>
#include <cmath>
#include <vector>

namespace
{
using namespace obscura::kernels;

/** Writes `value` into every `stride`-th element of `out` (stride 1: every element). */
struct StrideKernel
{
  float * out = nullptr;
  int     count = 0, stride = 1;
  float   value = 1.0f;
  void
  operator()(const Index3 & i) const
  {
    if (i.x < count && i.x % stride == 0)
      out[i.x] = value;
  }
};

/** Faults set for one test and cleared after it, whatever it asserts. */
class EmulatedDevice : public obscura_test::EmulatedDeviceTest
{};

std::vector<float>
RunStride(int count, int stride)
{
  EmulatedExecutor   ex(2);
  std::vector<float> host(count, 0.0f);
  StrideKernel       k{ ex.OutputFor(host.data(), count), count, stride, 2.5f };
  ex.Launch(LaunchShape::Cover({ count, 1, 1 }, { 16, 1, 1 }), k);
  ex.Download(host.data(), k.out, count);
  return host;
}
} // namespace

TEST_F(EmulatedDevice, AnElementAKernelDoesNotWriteReadsNaN)
{
  const std::vector<float> all = RunStride(100, 1), half = RunStride(100, 2);
  for (int i = 0; i < 100; ++i)
  {
    EXPECT_EQ(all[i], 2.5f) << i;
    if (i % 2 == 0)
      EXPECT_EQ(half[i], 2.5f) << i;
    else
      EXPECT_TRUE(std::isnan(half[i])) << i << ": the caller's zero must not show through";
  }
}

TEST_F(EmulatedDevice, OutputsAndScratchForAccumulatingAreZeroed)
{
  EmulatedExecutor ex(1);
  const double *   out = ex.Output<double>(7);
  const auto *     scratch = ex.Scratch<unsigned long long>(5);
  for (int i = 0; i < 7; ++i)
    EXPECT_EQ(out[i], 0.0);
  for (int i = 0; i < 5; ++i)
    EXPECT_EQ(scratch[i], 0u);
}

TEST_F(EmulatedDevice, InputsAreCopiesAndAnAliasedOutputIsRefused)
{
  EmulatedExecutor   ex(1);
  std::vector<float> host{ 1, 2, 3, 4 };
  const float *      in = ex.Input(host.data(), host.size());
  EXPECT_NE(in, host.data());
  host[0] = 9.0f; // the device copy keeps what was uploaded
  EXPECT_EQ(in[0], 1.0f);
  EXPECT_THROW(ex.OutputFor(host.data() + 2, 2), std::logic_error);
  std::vector<float> other(4);
  EXPECT_NO_THROW(ex.OutputFor(other.data(), other.size()));
  EXPECT_EQ(EmulatedDeviceCounters().uploads, 1u);
  EXPECT_EQ(EmulatedDeviceCounters().uploadedBytes, 4 * sizeof(float));
}

TEST_F(EmulatedDevice, TheNthLaunchFailsAsACudaLaunchError)
{
  EmulatedDeviceFaults().failLaunch = 1; // the second launch from now
  EmulatedExecutor   ex(2);
  std::vector<float> host(8);
  StrideKernel       k{ ex.OutputFor(host.data(), 8), 8, 1, 1.0f };
  const LaunchShape  shape = LaunchShape::Cover({ 8, 1, 1 }, { 4, 1, 1 });
  EXPECT_NO_THROW(ex.Launch(shape, k));
  try
  {
    ex.Launch(shape, k);
    FAIL() << "the second launch should fail";
  }
  catch (const std::runtime_error & e)
  {
    EXPECT_EQ(std::string(e.what()).rfind("CUDA: ", 0), 0u) << e.what();
  }
  EXPECT_NO_THROW(ex.Launch(shape, k)); // one fault, once
  EXPECT_EQ(EmulatedDeviceCounters().launches, 3u);
}

TEST_F(EmulatedDevice, AnAllocationFailsWhenToldOrPastTheMemory)
{
  EmulatedDeviceFaults().failAllocation = 0;
  {
    EmulatedExecutor ex(1);
    EXPECT_THROW(ex.Output<float>(4), std::runtime_error);
    EXPECT_NO_THROW(ex.Output<float>(4));
  }
  EmulatedDeviceFaults().memoryBytes = 1000;
  {
    EmulatedExecutor ex(1);
    EXPECT_NO_THROW(ex.Output<double>(100)); // 800 bytes
    EXPECT_EQ(ex.FreeBytes(), 200u);
    EXPECT_THROW(ex.Output<double>(26), std::runtime_error); // 208 > 200
    EXPECT_EQ(ex.FreeBytes(), 200u);
  }
  EmulatedExecutor fresh(1); // the first executor's memory was released with it
  EXPECT_EQ(fresh.FreeBytes(), 1000u);
  EXPECT_EQ(EmulatedDeviceCounters().peakBytes, 800u); // 16 bytes, released, then 800
}

TEST_F(EmulatedDevice, FaultsParseFromTheEnvironmentsText)
{
  const EmulatedFaults f = EmulatedFaults::Parse("launch=2,memory=4096");
  EXPECT_EQ(f.failLaunch, 2);
  EXPECT_EQ(f.failAllocation, -1);
  EXPECT_EQ(f.memoryBytes, 4096u);
  EXPECT_EQ(EmulatedFaults::Parse("allocation=0").failAllocation, 0);
  EXPECT_EQ(EmulatedFaults::Parse("").failLaunch, -1);
  for (const char * bad : { "launch", "gpu=1", "launch=-1", "memory=12x" })
  {
    try
    {
      EmulatedFaults::Parse(bad);
      FAIL() << bad;
    }
    catch (const std::invalid_argument & e)
    {
      const std::string what = e.what();
      EXPECT_NE(what.find("OBSCURA_CUDA_FAULT"), std::string::npos) << what;
      EXPECT_NE(what.find(bad), std::string::npos) << what;
      EXPECT_EQ(what.find('\n'), std::string::npos);
    }
  }
}
