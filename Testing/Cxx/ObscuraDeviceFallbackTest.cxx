// SPDX-License-Identifier: BSD-3-Clause
// A device that fails (issue 30): the one switch between a stage's kernels and its CPU path (RunKernelsOrCpu) gives
// way to the CPU under `auto` and fails in one line under `cuda`; the kernels' self-check passes on the emulated
// launch, fails when a family's result is wrong, and leaves the injected faults and the counters as they were; a
// filter on a failing device writes the CPU's bytes and says why.
#include "itkBoxMeanVarianceImageFilter.h"
#include "itkVolumetricObscuranceImageFilter.h"
#include "obscuraEmulatedExecutor.h"
#include "obscuraFilterDevice.h"
#include "obscuraKernelSelfCheck.h"
#include "obscuraTestVolumes.h"
#include <gtest/gtest.h>
#include <cstring>
#include <stdexcept>

using namespace obscura;

namespace
{
DeviceChoice
EmulatedUnder(ComputeDevice requested)
{
  DeviceChoice d;
  d.kernels = d.emulated = true;
  d.label = "CUDA kernels, emulated on the CPU";
  d.requested = requested;
  if (requested == ComputeDevice::Auto)
    d.fallbacks = std::make_shared<DeviceFallbacks>();
  return d;
}

/** Faults set for one test and cleared after it, whatever it asserts. */
class DeviceFallback : public ::testing::Test
{
protected:
  void
  SetUp() override
  {
    kernels::EmulatedDeviceFaults() = kernels::EmulatedFaults{};
  }
  void
  TearDown() override
  {
    kernels::EmulatedDeviceFaults() = kernels::EmulatedFaults{};
  }
};

template <class TImage>
bool
SameBytes(const TImage * a, const TImage * b)
{
  const std::size_t n = a->GetBufferedRegion().GetNumberOfPixels();
  return n == b->GetBufferedRegion().GetNumberOfPixels() &&
         std::memcmp(a->GetBufferPointer(), b->GetBufferPointer(), n * sizeof(typename TImage::PixelType)) == 0;
}
/** The box mean and variance of radius 2 of \p volume on \p device. */
itk::BoxMeanVarianceImageFilter<VolumeType, VolumeType>::Pointer
BoxMomentsOn(const VolumeType * volume, const DeviceChoice & device)
{
  auto f = itk::BoxMeanVarianceImageFilter<VolumeType, VolumeType>::New();
  f->SetInput(volume);
  f->SetRadius(2);
  f->SetDevice(device);
  f->Update();
  return f;
}
} // namespace

TEST_F(DeviceFallback, AutoRunsTheCpuPathWithTheNoticeAndCudaFailsInOneLine)
{
  int                cpuRuns = 0;
  const auto         failing = [] { throw std::runtime_error("CUDA: kernel launch: no kernel image\n(second line)"); };
  const DeviceChoice automatic = EmulatedUnder(ComputeDevice::Auto);
  const DeviceChoice used = RunKernelsOrCpu(automatic, "some stage", failing, [&] { ++cpuRuns; });
  EXPECT_EQ(cpuRuns, 1);
  EXPECT_FALSE(used.kernels);
  EXPECT_EQ(used.label, "CPU");
  EXPECT_EQ(used.notice, "some stage: CUDA failed (CUDA: kernel launch: no kernel image); ran on the CPU");
  ASSERT_EQ(automatic.fallbacks->Notices().size(), 1u);
  EXPECT_EQ(DeviceSummary(automatic), automatic.label + " (" + used.notice + ")");
  // A limit is not a device failure: the notice says what the limit was (on a run whose device has not failed).
  const DeviceChoice limited = RunKernelsOrCpu(
    EmulatedUnder(ComputeDevice::Auto),
    "sweep",
    [] { throw kernels::KernelLimit("the stack holds 256"); },
    [&] { ++cpuRuns; });
  EXPECT_EQ(limited.notice, "sweep: the stack holds 256; ran on the CPU");
  // Kernels that work (on a run whose device has not failed): the choice itself, the CPU path untouched.
  const DeviceChoice working = EmulatedUnder(ComputeDevice::Auto);
  EXPECT_EQ(RunKernelsOrCpu(
              working, "s", [] {}, [&] { ++cpuRuns; }),
            working);
  EXPECT_EQ(cpuRuns, 2);
  try
  {
    RunKernelsOrCpu(EmulatedUnder(ComputeDevice::Cuda), "some stage", failing, [&] { ++cpuRuns; });
    ADD_FAILURE() << "cuda must fail";
  }
  catch (const std::runtime_error & e)
  {
    EXPECT_STREQ(e.what(), "some stage: CUDA failed (CUDA: kernel launch: no kernel image)");
  }
  EXPECT_EQ(cpuRuns, 2);
}

TEST_F(DeviceFallback, AfterACudaErrorTheRunsLaterStagesDoNotTryTheDevice)
{
  // A limit and a memory shortfall depend on the stage: the next stage still tries the kernels.
  const DeviceChoice automatic = EmulatedUnder(ComputeDevice::Auto);
  int                kernelRuns = 0, cpuRuns = 0;
  RunKernelsOrCpu(
    automatic, "sweep", [] { throw kernels::KernelLimit("the stack holds 256"); }, [&] { ++cpuRuns; });
  RunKernelsOrCpu(
    automatic, "cast", [] { throw kernels::DeviceMemoryShortfall("cast", 10, 5, 1); }, [&] { ++cpuRuns; });
  RunKernelsOrCpu(
    automatic, "gradient", [&] { ++kernelRuns; }, [&] { ++cpuRuns; });
  EXPECT_EQ(kernelRuns, 1);
  EXPECT_EQ(automatic.fallbacks->DeviceFailure(), "");
  // A CUDA error: later stages of the run go to the CPU without a launch, and say why.
  RunKernelsOrCpu(
    automatic,
    "render",
    [] { throw std::runtime_error("CUDA: an illegal memory access was encountered"); },
    [&] { ++cpuRuns; });
  const DeviceChoice later = RunKernelsOrCpu(
    automatic, "visibility cast", [&] { ++kernelRuns; }, [&] { ++cpuRuns; });
  EXPECT_EQ(kernelRuns, 1);
  EXPECT_EQ(cpuRuns, 4);
  EXPECT_FALSE(later.kernels);
  EXPECT_EQ(later.notice,
            "visibility cast: the device failed earlier (render: CUDA failed (CUDA: an illegal memory access was "
            "encountered)); ran on the CPU");
  // Another run (its own DeviceChoice) tries the device again.
  const DeviceChoice next = EmulatedUnder(ComputeDevice::Auto);
  EXPECT_TRUE(RunKernelsOrCpu(
                next, "s", [&] { ++kernelRuns; }, [&] { ++cpuRuns; })
                .kernels);
  EXPECT_EQ(kernelRuns, 2);
}

TEST_F(DeviceFallback, AFilterAfterAFailedLaunchRunsOnTheCpuWithoutLaunching)
{
  const VolumeType::Pointer volume =
    obscura_test::MakeVolume(14, 12, 10, 1.0, [](int x, int y, int z) { return float((x * 5 + y * 3 + z) % 13); });
  const DeviceChoice automatic = EmulatedUnder(ComputeDevice::Auto);
  auto               run = [&](const DeviceChoice & device) { return BoxMomentsOn(volume, device); };
  const auto         cpu = run(DeviceChoice{});
  kernels::EmulatedDeviceFaults().failLaunch = 0; // the first launch of the run fails
  const auto first = run(automatic);
  kernels::EmulatedDeviceFaults().failLaunch = -1;
  const std::size_t launches = kernels::EmulatedDeviceCounters().launches;
  const auto        second = run(automatic);
  EXPECT_EQ(kernels::EmulatedDeviceCounters().launches, launches); // not tried
  EXPECT_TRUE(SameBytes(cpu->GetOutput(), second->GetOutput()));
  EXPECT_TRUE(SameBytes(cpu->GetOutput(), first->GetOutput()));
  EXPECT_NE(second->GetDeviceUsed().notice.find("the device failed earlier"), std::string::npos)
    << second->GetDeviceUsed().notice;
}

TEST_F(DeviceFallback, TheSelfCheckPassesOnTheEmulatedLaunchAndLeavesTheFaultsAndCounters)
{
  kernels::EmulatedDeviceFaults().failLaunch = 0;
  kernels::EmulatedDeviceFaults().failAllocation = 0;
  const std::size_t              launches = kernels::EmulatedDeviceCounters().launches;
  const kernels::SelfCheckResult r = kernels::KernelSelfCheck(kernels::Backend::Emulated);
  EXPECT_TRUE(r.pass) << r.failure;
  EXPECT_EQ(r.families, 11);
  std::cout << "self-check, emulated: " << r.families << " families in " << r.milliseconds << " ms\n";
  EXPECT_EQ(kernels::EmulatedDeviceFaults().failLaunch, 0);
  EXPECT_EQ(kernels::EmulatedDeviceFaults().failAllocation, 0);
  EXPECT_EQ(kernels::EmulatedDeviceCounters().launches, launches);
}

TEST_F(DeviceFallback, TheSelfCheckFailsWhenAFamilysResultIsWrong)
{
  for (long family = 0; family < 11; ++family)
  {
    kernels::EmulatedDeviceFaults().failCheck = family;
    const kernels::SelfCheckResult r = kernels::KernelSelfCheck(kernels::Backend::Emulated);
    EXPECT_FALSE(r.pass) << family;
    EXPECT_NE(r.failure.find("max |device - CPU| = "), std::string::npos) << r.failure;
  }
}

TEST_F(DeviceFallback, AFilterWhoseLaunchFailsWritesTheCpusBytesAndSaysWhy)
{
  const VolumeType::Pointer volume =
    obscura_test::MakeVolume(14, 12, 10, 1.0, [](int x, int y, int z) { return float((x * 7 + y * 3 + z) % 11); });
  auto run = [&](const DeviceChoice & device, long failLaunch) {
    kernels::EmulatedDeviceFaults().failLaunch = failLaunch;
    return BoxMomentsOn(volume, device);
  };
  const auto cpu = run(DeviceChoice{}, -1);
  // The second launch fails, after the first wrote part of the outputs.
  const auto fellBack = run(EmulatedUnder(ComputeDevice::Auto), 1);
  EXPECT_TRUE(SameBytes(cpu->GetOutput(0), fellBack->GetOutput(0)));
  EXPECT_TRUE(SameBytes(cpu->GetOutput(1), fellBack->GetOutput(1)));
  EXPECT_FALSE(fellBack->GetDeviceUsed().kernels);
  EXPECT_NE(fellBack->GetDeviceUsed().notice.find("box mean and variance: CUDA failed (CUDA: kernel launch"),
            std::string::npos)
    << fellBack->GetDeviceUsed().notice;
  const auto ran = run(EmulatedUnder(ComputeDevice::Auto), -1);
  EXPECT_TRUE(ran->GetDeviceUsed().kernels);
  EXPECT_THROW(run(EmulatedUnder(ComputeDevice::Cuda), 1), std::runtime_error);
}

TEST_F(DeviceFallback, TheObscuranceStackLimitIsACpuRunUnderAuto)
{
  const VolumeType::Pointer volume =
    obscura_test::MakeVolume(12, 12, 12, 1.0, [](int x, int y, int z) { return float((x + 2 * y + 3 * z) % 5); });
  auto run = [&](const DeviceChoice & device) {
    auto f = itk::VolumetricObscuranceImageFilter<VolumeType, VolumeType>::New();
    f->SetInput(volume);
    f->SetNumberOfDirections(12);
    f->SetMaximumDistance(300.0); // more line steps than the GPU sweep's stack holds
    f->SetDevice(device);
    f->Update();
    return f;
  };
  const auto cpu = run(DeviceChoice{});
  const auto fellBack = run(EmulatedUnder(ComputeDevice::Auto));
  EXPECT_TRUE(SameBytes(cpu->GetOutput(), fellBack->GetOutput()));
  EXPECT_NE(fellBack->GetDeviceUsed().notice.find("volumetric obscurances: the CUDA obscurance sweep holds"),
            std::string::npos)
    << fellBack->GetDeviceUsed().notice;
  EXPECT_THROW(run(EmulatedUnder(ComputeDevice::Cuda)), std::runtime_error);
}
