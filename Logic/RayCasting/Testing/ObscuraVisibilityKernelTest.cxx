// SPDX-License-Identifier: BSD-3-Clause
// The visibility ray caster on the kernel (SetDevice with kernels, through the CPU-emulated launch) against the
// production CPU cast: per ray results bit-identical, vis(z|v) and vis(b|v) within the fixed-point bound
// (kernels::FixedPointSumBound), on a volume with anisotropic spacing, an oblique direction matrix, empty space
// (the kernel's block leaps), gradient opacity, gradient bins and slots.
#include "itkVoxelVisibilityImageFilter.h"
#include "obscuraBinVisibilityRayCaster.h"
#include "obscuraTestVolumes.h"
#include "obscuraVisibilityRayCaster.h"
#include <gtest/gtest.h>
#include <algorithm>
#include <cmath>
#include <random>

using namespace obscura;
using obscura_test::MakeClassification;
using obscura_test::MakeVolume;

namespace
{
DeviceChoice
Emulated()
{
  DeviceChoice d;
  d.kernels = true;
  d.emulated = true;
  d.label = "CUDA kernels, emulated on the CPU";
  return d;
}

/** A noisy ball in an empty box, on an anisotropic, rotated grid. */
VolumeType::Pointer
Ball(unsigned seed)
{
  std::mt19937                          rng(seed);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  auto                                  v = MakeVolume(40, 36, 30, 1.0, [&](int x, int y, int z) {
    const double r = std::hypot(x - 19.5, y - 17.5, z - 14.5);
    return r < 13.0 ? 0.3f + 0.7f * u(rng) : 0.0f;
  });
  VolumeType::SpacingType               spacing;
  spacing[0] = 0.9;
  spacing[1] = 1.1;
  spacing[2] = 1.4;
  v->SetSpacing(spacing);
  VolumeType::DirectionType direction;
  const double              c = std::cos(0.4), s = std::sin(0.4);
  direction.SetIdentity();
  direction[0][0] = c;
  direction[0][1] = -s;
  direction[1][0] = s;
  direction[1][1] = c;
  v->SetDirection(direction);
  VolumeType::PointType origin;
  origin[0] = -12.0;
  origin[1] = 3.5;
  origin[2] = 40.0;
  v->SetOrigin(origin);
  return v;
}

Classification
Steps()
{
  // Zero below 0.2: the background is empty, so blocks are leapt over.
  return MakeClassification(0.0, 1.0, 512, [](double s) { return s < 0.2 ? 0.f : static_cast<float>(0.4 * s); });
}

double
MaxAbs(const double * a, const double * b, std::size_t n)
{
  double worst = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    worst = std::max(worst, std::abs(a[i] - b[i]));
  return worst;
}

void
ExpectSameRays(const VisibilityResult & cpu, const VisibilityResult & gpu)
{
  ASSERT_EQ(cpu.raysU, gpu.raysU);
  ASSERT_EQ(cpu.rayEnergy.size(), gpu.rayEnergy.size());
  std::size_t hit = 0;
  for (std::size_t r = 0; r < cpu.rayEnergy.size(); ++r)
  {
    ASSERT_EQ(cpu.rayEnergy[r], gpu.rayEnergy[r]) << "ray " << r;
    ASSERT_EQ(cpu.rayTransparency[r], gpu.rayTransparency[r]) << "ray " << r;
    hit += cpu.rayEnergy[r] > 0.0;
  }
  EXPECT_GT(hit, 200u);
  EXPECT_EQ(cpu.totalEnergy, gpu.totalEnergy);
  EXPECT_EQ(cpu.samples, gpu.samples);
}
} // namespace

TEST(VisibilityKernel, VoxelVisibilityWithinTheFixedPointBound)
{
  const auto          volume = Ball(3);
  VisibilityRayCaster caster;
  caster.SetVolume(volume);
  caster.SetClassification(Steps());
  for (const glm::dvec3 view : { glm::dvec3(0.3, -0.8, 0.5), glm::dvec3(0, 0, 1), glm::dvec3(-1, 2, -0.5) })
  {
    caster.SetDevice(DeviceChoice{});
    const VisibilityResult cpu = caster.Cast(view, VisibilityRequest{});
    caster.SetDevice(Emulated());
    const VisibilityResult gpu = caster.Cast(view, VisibilityRequest{});
    ExpectSameRays(cpu, gpu);
    const double spacing[3] = { 0.9, 1.1, 1.4 };
    const double largest = *std::max_element(cpu.voxelVisibility.begin(), cpu.voxelVisibility.end());
    const double scale = caster.PrepareKernelCast(view, VisibilityRequest{}).parameters.voxelScale;
    const double bound = kernels::FixedPointSumBound(
      kernels::VoxelContributionsBound(spacing, caster.GetRaySpacing(), caster.GetSampleDistance()), largest, scale);
    EXPECT_GT(largest, 0.01);
    EXPECT_EQ(scale, std::ldexp(1.0, 57)); // (2 * 1.99 / 0.9 + 1)^2 = 25 rays per voxel at most: 25 <= 2^5
    EXPECT_LT(bound, 1e-12);
    EXPECT_LE(MaxAbs(cpu.voxelVisibility.data(), gpu.voxelVisibility.data(), cpu.voxelVisibility.size()), bound);
    // Integer sums: a second run (other thread interleavings) gives the same bits.
    const VisibilityResult again = caster.Cast(view, VisibilityRequest{});
    EXPECT_EQ(MaxAbs(gpu.voxelVisibility.data(), again.voxelVisibility.data(), gpu.voxelVisibility.size()), 0.0);
  }
}

TEST(VisibilityKernel, GradientOpacityGradientBinsAndSlots)
{
  const auto     volume = Ball(4);
  const auto     gradient = Ball(5); // any volume on the same grid serves as |grad|
  Classification cls = Steps();
  cls.gradientMax = 1.0;
  cls.gradientOpacity.resize(64);
  for (std::size_t i = 0; i < cls.gradientOpacity.size(); ++i)
    cls.gradientOpacity[i] = static_cast<float>(0.2 + 0.8 * i / 63.0);
  BinLayout layout = BinLayout::Uniform(0.0, 1.0, 16);
  layout.gradientBins = 4;
  layout.gradientWidth = 0.25;
  layout.slotCount = 2;
  std::vector<std::uint8_t> slots(volume->GetLargestPossibleRegion().GetNumberOfPixels());
  for (std::size_t v = 0; v < slots.size(); ++v)
    slots[v] = (v / 40) % 36 < 18 ? 1 : 0;

  VisibilityRayCaster caster;
  caster.SetVolume(volume);
  caster.SetGradientMagnitude(gradient);
  caster.SetClassification(cls);
  caster.SetBinLayout(layout);
  caster.SetSlots(&slots);
  VisibilityRequest request;
  request.binVisibility = true;
  const glm::dvec3       view(0.6, 0.2, -0.7);
  const VisibilityResult cpu = caster.Cast(view, request);
  caster.SetDevice(Emulated());
  const VisibilityResult gpu = caster.Cast(view, request);
  const auto             kernel = caster.PrepareKernelCast(view, request).parameters;
  ExpectSameRays(cpu, gpu);
  ASSERT_EQ(cpu.binVisibility.size(), std::size_t(layout.BinCount()));
  ASSERT_EQ(gpu.binVisibility.size(), cpu.binVisibility.size());
  int filled = 0;
  for (double b : cpu.binVisibility)
    filled += b > 0.0;
  EXPECT_GT(filled, 40); // both slots, several gradient bins
  const double largest = *std::max_element(cpu.binVisibility.begin(), cpu.binVisibility.end());
  EXPECT_LE(MaxAbs(cpu.binVisibility.data(), gpu.binVisibility.data(), cpu.binVisibility.size()),
            kernels::FixedPointSumBound(double(cpu.samples), largest, kernel.binScale));
  const double spacing[3] = { 0.9, 1.1, 1.4 };
  EXPECT_LE(MaxAbs(cpu.voxelVisibility.data(), gpu.voxelVisibility.data(), cpu.voxelVisibility.size()),
            kernels::FixedPointSumBound(
              kernels::VoxelContributionsBound(spacing, caster.GetRaySpacing(), caster.GetSampleDistance()),
              *std::max_element(cpu.voxelVisibility.begin(), cpu.voxelVisibility.end()),
              kernel.voxelScale));
}

TEST(VisibilityKernel, FilterUsesTheKernelWhenAsked)
{
  const auto volume = Ball(6);
  auto       run = [&](const DeviceChoice & device) {
    auto filter = itk::VoxelVisibilityImageFilter<>::New();
    filter->SetInput(volume);
    filter->SetClassification(Steps());
    itk::VoxelVisibilityImageFilter<>::VectorType view;
    view[0] = -0.2;
    view[1] = 0.9;
    view[2] = 0.4;
    filter->SetViewDirection(view);
    filter->SetDevice(device);
    filter->Update();
    EXPECT_EQ(filter->GetDevice().kernels, device.kernels);
    return std::make_pair(filter->GetTotalEnergy(), AccumulatorImageType::Pointer(filter->GetOutput()));
  };
  const auto   cpu = run(DeviceChoice{});
  const auto   gpu = run(Emulated());
  const double spacing[3] = { 0.9, 1.1, 1.4 };
  EXPECT_EQ(cpu.first, gpu.first);
  const std::size_t n = volume->GetLargestPossibleRegion().GetNumberOfPixels();
  const auto *      a = cpu.second->GetBufferPointer();
  const auto *      b = gpu.second->GetBufferPointer();
  double            worst = 0.0, largest = 0.0;
  for (std::size_t i = 0; i < n; ++i)
  {
    worst = std::max(worst, std::abs(double(a[i]) - double(b[i])));
    largest = std::max(largest, double(a[i]));
  }
  EXPECT_GT(largest, 0.01);
  EXPECT_LE(worst,
            kernels::FixedPointSumBound(kernels::VoxelContributionsBound(spacing, 0.9, 0.45),
                                        largest,
                                        kernels::VisibilityFixedScale(kernels::RaysPerVoxelBound(spacing, 0.9))));
}

TEST(BinVisibilityKernel, CoverageOcclusionAndEnergiesMatchTheCpuCast)
{
  const auto volume = Ball(8);
  const auto gradient = Ball(9);
  BinLayout  layout = BinLayout::Uniform(0.0, 1.0, 24);
  layout.gradientBins = 3;
  layout.gradientWidth = 0.34;
  layout.slotCount = 2;
  std::vector<std::uint8_t> slots(volume->GetLargestPossibleRegion().GetNumberOfPixels());
  for (std::size_t v = 0; v < slots.size(); ++v)
    slots[v] = (v / (40 * 36)) % 30 < 15 ? 1 : 0;
  std::mt19937                           rng(11);
  std::uniform_real_distribution<double> opacity(0.0, 0.3), signedWeight(-2.0, 2.0);
  std::vector<double>                    alpha(layout.BinCount()), weights(layout.BinCount());
  for (int b = 0; b < layout.BinCount(); ++b)
  {
    alpha[b] = b % 5 == 0 ? 0.0 : opacity(rng); // some bins fully transparent: their coverage still counts
    weights[b] = signedWeight(rng);
  }
  BinVisibilityRayCaster caster;
  caster.SetVolume(volume);
  caster.SetGradientMagnitude(gradient);
  caster.SetLayout(layout);
  caster.SetSlots(&slots);
  caster.SetEarlyTerminationTransparency(1e-6);
  for (const glm::dvec3 view : { glm::dvec3(0.2, 0.5, -0.8), glm::dvec3(1, 0, 0) })
  {
    BinVisibilityRayCaster::Result cpu, gpu;
    caster.SetDevice(DeviceChoice{});
    caster.Cast(view, alpha, cpu, &weights);
    caster.SetDevice(Emulated());
    caster.Cast(view, alpha, gpu, &weights);
    EXPECT_EQ(cpu.energy, gpu.energy);
    EXPECT_EQ(cpu.maximumEnergy, gpu.maximumEnergy);
    EXPECT_EQ(cpu.samples, gpu.samples);
    EXPECT_GT(cpu.samples, 10000u);
    const kernels::BinCastParameters p = caster.PrepareKernelCast(view, 2.0);
    const double                     samples = double(cpu.samples);
    const double                     largest = *std::max_element(cpu.coverage.begin(), cpu.coverage.end());
    EXPECT_LE(MaxAbs(cpu.coverage.data(), gpu.coverage.data(), cpu.coverage.size()),
              kernels::FixedPointSumBound(samples, largest, p.coverageScale));
    // O_b: each sample adds one suffix sum of w alpha T (at most max |w| = 2); O+ and O- are each within the sum
    // bound of their exact values, and the CPU's signed double sum within (m - 1) 2^-53 of the sum of |terms|.
    ASSERT_EQ(gpu.occlusion.size(), cpu.occlusion.size());
    const double occlusionBound = 2.0 * kernels::FixedPointSumBound(samples, 2.0 * samples, p.occlusionScale);
    EXPECT_LE(MaxAbs(cpu.occlusion.data(), gpu.occlusion.data(), cpu.occlusion.size()), occlusionBound);
    double largestOcclusion = 0.0;
    for (double o : cpu.occlusion)
      largestOcclusion = std::max(largestOcclusion, std::abs(o));
    EXPECT_GT(largestOcclusion, 1.0);
    // Without weights: no occlusion, the same coverage.
    BinVisibilityRayCaster::Result plain;
    caster.Cast(view, alpha, plain);
    EXPECT_TRUE(plain.occlusion.empty());
    EXPECT_EQ(MaxAbs(plain.coverage.data(), gpu.coverage.data(), plain.coverage.size()), 0.0);
  }
}

// The GPU's tape holds rays of up to 8192 samples; longer rays are the CPU's (its tape grows): under `auto` the cast
// runs there, with the notice, and gives the CPU cast's sums; under `cuda` it fails with one line.
TEST(BinVisibilityKernel, RaysPastTheTapeRunOnTheCpuUnderAutoAndFailUnderCuda)
{
  const auto             volume = Ball(8);
  BinLayout              layout = BinLayout::Uniform(0.0, 1.0, 8);
  std::vector<double>    alpha(layout.BinCount(), 1e-6);
  BinVisibilityRayCaster caster;
  caster.SetVolume(volume);
  caster.SetLayout(layout);
  caster.SetRaySpacing(8.0);
  caster.SetSampleDistance(0.005); // about 12,500 samples across the ball's box
  const glm::dvec3               view(0.2, 0.5, -0.8);
  BinVisibilityRayCaster::Result cpu, fellBack;
  caster.Cast(view, alpha, cpu);
  EXPECT_GT(cpu.samples, 8192u * 4);
  DeviceChoice automatic = Emulated();
  automatic.requested = ComputeDevice::Auto;
  automatic.fallbacks = std::make_shared<DeviceFallbacks>();
  caster.SetDevice(automatic);
  caster.Cast(view, alpha, fellBack);
  EXPECT_FALSE(caster.GetDeviceUsed().kernels);
  EXPECT_NE(caster.GetDeviceUsed().notice.find("bin visibility cast: bin visibility kernel: a ray has more than 8192"),
            std::string::npos)
    << caster.GetDeviceUsed().notice;
  ASSERT_EQ(automatic.fallbacks->Notices().size(), 1u);
  EXPECT_EQ(cpu.energy, fellBack.energy);
  EXPECT_EQ(cpu.samples, fellBack.samples);
  EXPECT_EQ(cpu.coverage, fellBack.coverage);
  DeviceChoice strict = Emulated();
  strict.requested = ComputeDevice::Cuda;
  caster.SetDevice(strict);
  try
  {
    caster.Cast(view, alpha, fellBack);
    ADD_FAILURE() << "a ray past the GPU's tape under cuda must fail";
  }
  catch (const std::runtime_error & e)
  {
    const std::string what = e.what();
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    EXPECT_NE(what.find("--device auto or cpu"), std::string::npos) << what;
  }
}
