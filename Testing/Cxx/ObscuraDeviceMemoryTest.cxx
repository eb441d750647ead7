// SPDX-License-Identifier: BSD-3-Clause
// The device memory plan (issue #30, item 4): each kernel stage's need is a dry run of its allocations
// (obscuraPlanningExecutor.h) checked against the device's free memory before anything is allocated; line passes
// that do not fit run in batches of rows, the same bits; a stage that cannot fit throws DeviceMemoryShortfall.
#include "itkBoxMinimumMaximumImageFilter.h"
#include "itkClampedGaussianImageFilter.h"
#include "itkVolumetricAmbientOcclusionImageFilter.h"
#include "obscuraAmbientOcclusion.h"
#include "obscuraEmulatedExecutor.h"
#include "obscuraGradient.h"
#include "obscuraObscurance.h"
#include "obscuraRender.h"
#include "obscuraScene.h"
#include "obscuraSeparable.h"
#include "obscuraSession.h"
#include "obscuraTestData.h"
#include "obscuraTestDevice.h"
#include "obscuraTestVolumes.h"
#include "obscuraViewpointSphere.h"
#include "obscuraVisibility.h"
#include "obscuraVisibilityChannelLogic.h"
#include "obscuraVolumeIO.h"
#include <gtest/gtest.h>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <vector>

namespace
{
using namespace obscura::kernels;
using obscura::DeviceChoice;
using VolumeType = obscura::VolumeType;
using AO = itk::VolumetricAmbientOcclusionImageFilter<VolumeType>;
using Gaussian = itk::ClampedGaussianImageFilter<VolumeType>;
using MinMax = itk::BoxMinimumMaximumImageFilter<VolumeType>;

/** The emulated memory and counters set for one test, cleared after it. */
class DeviceMemory : public obscura_test::EmulatedDeviceTest
{};

/** A host address for a dry run's inputs and outputs: the plan reads and writes none. */
template <class T>
T *
Unread()
{
  return reinterpret_cast<T *>(alignof(std::max_align_t));
}

/** The plans of a session's device stages on `extent` with the session's default options. */
struct StagePlan
{
  const char *     stage;
  DeviceMemoryPlan plan;
};

std::vector<double>
SphereDirections(int count)
{
  std::vector<double> omega;
  for (int i = 0; i < count; ++i) // a Fibonacci sphere
  {
    const double z = 1.0 - (2.0 * i + 1.0) / count, r = std::sqrt(1.0 - z * z), phi = i * 2.399963229728653;
    omega.insert(omega.end(), { r * std::cos(phi), r * std::sin(phi), z });
  }
  return omega;
}

std::vector<StagePlan>
PlanSessionStages(const Extent3 & extent)
{
  std::vector<StagePlan> plans;
  auto                   add = [&](const char * stage, const auto & call) {
    KernelTiming t;
    call(&t);
    plans.push_back({ stage, t.plan });
  };
  const Backend plan = Backend::EmulatedPlan;
  for (auto method : { AmbientOcclusionMethod::CDFReconstruction, AmbientOcclusionMethod::GaussianCDF })
    add(method == AmbientOcclusionMethod::GaussianCDF ? "volumetric AO, Gaussian CDF, ties, radius 10"
                                                      : "volumetric AO, CDF reconstruction, ties, radius 10",
        [&](KernelTiming * t) {
          AmbientOcclusionParameters p;
          p.method = method;
          p.radius[0] = p.radius[1] = p.radius[2] = 10;
          VolumetricAmbientOcclusion(plan, extent, Unread<float>(), p, Unread<float>(), t);
        });
  const int     radius[3] = { 10, 10, 10 };
  const float   half[11] = {};
  const float * halves[3] = { half, half, half };
  add("spatial importance, radius 10", [&](KernelTiming * t) {
    ClampedGaussian(plan, extent, Unread<float>(), halves, radius, true, Unread<float>(), t);
  });
  add("box minimum and maximum, radius 10", [&](KernelTiming * t) {
    BoxMinimumMaximum(plan, extent, Unread<float>(), radius, Unread<float>(), Unread<float>(), t);
  });
  add("gradient", [&](KernelTiming * t) {
    GradientGrid g;
    g.extent = extent;
    CentralDifferenceGradient(plan, g, Unread<float>(), Unread<float>(), t);
  });
  const std::vector<double> omega = SphereDirections(42);
  add("obscurances, 42 directions, d_max 32", [&](KernelTiming * t) {
    ObscuranceGrid g;
    g.extent = extent;
    ObscuranceParameters p;
    p.directions = 42;
    p.omega = omega.data();
    p.dmax = 32.0;
    Obscurance(plan, g, p, Unread<float>(), Unread<float>(), nullptr, t);
  });
  add("visibility cast, one viewpoint, 1024^2 rays, vis(z|v)", [&](KernelTiming * t) {
    VisibilityCastParameters p;
    p.extent = extent;
    p.rays = 1024;
    p.blocks = { (extent.x + 3) / 4, (extent.y + 3) / 4, (extent.z + 3) / 4 };
    VisibilityCastArrays a;
    a.volume = Unread<float>();
    a.alphaTable = Unread<double>();
    a.blockDistances = Unread<unsigned char>();
    a.voxelVisibility = Unread<double>();
    a.rayEnergy = a.rayTransparency = Unread<double>();
    a.raySamples = Unread<unsigned int>();
    VisibilityCast(plan, p, a, t);
  });
  add("render, 1024^2 pixels, gradient and ambient", [&](KernelTiming * t) {
    RenderVolume v;
    v.grid.size[0] = extent.x, v.grid.size[1] = extent.y, v.grid.size[2] = extent.z;
    v.values = v.gradient = v.ambient = Unread<float>();
    v.blockDistance = Unread<std::uint8_t>();
    RenderParameters p;
    p.width = p.height = 1024;
    RenderFrames(plan, v, p, 1, nullptr, nullptr, nullptr, t);
  });
  return plans;
}
} // namespace

TEST_F(DeviceMemory, ACT512x512x600PlansWithin8And16GB)
{
  const Extent3 ct{ 512, 512, 600 };
  for (const std::size_t cap : { std::size_t(8) << 30, std::size_t(16) << 30 })
  {
    EmulatedDeviceFaults().memoryBytes = cap;
    const std::vector<StagePlan> plans = PlanSessionStages(ct);
    EXPECT_EQ(EmulatedDeviceCounters().allocations, 0u); // planned, nothing allocated
    for (const StagePlan & s : plans)
    {
      std::cout << (cap >> 30) << " GiB: " << s.stage << ": peak " << s.plan.peakBytes / double(1 << 30) << " GiB in "
                << s.plan.batches << " batch(es) of line rows, least " << s.plan.leastBytes / double(1 << 30)
                << " GiB\n";
      EXPECT_LE(s.plan.peakBytes, cap) << s.stage;
      EXPECT_LE(s.plan.leastBytes, s.plan.peakBytes) << s.stage;
    }
  }
}

namespace
{
/** Integer values in [0, 6]: many ties (the tie correction's background) and flat boxes. */
VolumeType::Pointer
TiedVolume(int nx, int ny, int nz)
{
  return obscura_test::MakeVolume(nx, ny, nz, 1.0, [](int x, int y, int z) {
    return static_cast<float>((x * 7 + y * 3 + z * 5 + (x * y * z) % 11) % 7);
  });
}

DeviceChoice
Emulated()
{
  DeviceChoice d;
  d.kernels = d.emulated = true;
  d.label = "CUDA kernels, emulated on the CPU";
  return d;
}

template <class TImage>
std::vector<float>
Bytes(const TImage * image)
{
  const float * p = image->GetBufferPointer();
  return std::vector<float>(p, p + image->GetLargestPossibleRegion().GetNumberOfPixels());
}

/** Room for a stage's buffers and a quarter of its scratch: its line passes in several batches of rows. */
std::size_t
CapForBatches(const DeviceMemoryPlan & whole)
{
  return whole.leastBytes + (whole.peakBytes - whole.leastBytes) / 4;
}

bool
SameBits(const std::vector<float> & a, const std::vector<float> & b)
{
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

/** A filter's output (the first, or `output`) on the CPU, or emulated within `memory` bytes (0: unlimited). */
template <class TFilter, class Configure>
std::vector<float>
RunFilter(const VolumeType * v, bool emulated, std::size_t memory, Configure && configure, int output = 0)
{
  auto f = TFilter::New();
  f->SetInput(v);
  if (emulated)
    f->SetDevice(Emulated());
  configure(f.GetPointer());
  EmulatedDeviceFaults().memoryBytes = memory;
  f->Update();
  EmulatedDeviceFaults().memoryBytes = 0;
  return Bytes(static_cast<VolumeType *>(f->GetOutputs()[output].GetPointer()));
}
} // namespace

TEST_F(DeviceMemory, LinePassesInBatchesGiveTheWholeRunsAndTheCPUsBits)
{
  const auto         v = TiedVolume(37, 23, 19);
  const Extent3      extent{ 37, 23, 19 };
  const itk::Size<3> radius = { { 3, 2, 4 } };
  const int          r[3] = { 3, 2, 4 };
  for (auto method : { AO::Method::CDFReconstruction, AO::Method::GaussianCDF })
    for (bool tangent : { false, true })
    {
      AmbientOcclusionParameters p;
      p.method = method == AO::Method::GaussianCDF ? AmbientOcclusionMethod::GaussianCDF
                                                   : AmbientOcclusionMethod::CDFReconstruction;
      std::copy(r, r + 3, p.radius);
      p.tangent = tangent;
      KernelTiming whole;
      VolumetricAmbientOcclusion(Backend::EmulatedPlan, extent, v->GetBufferPointer(), p, nullptr, &whole);
      const std::size_t cap = CapForBatches(whole.plan);
      EmulatedDeviceFaults().memoryBytes = cap;
      KernelTiming capped;
      VolumetricAmbientOcclusion(Backend::EmulatedPlan, extent, v->GetBufferPointer(), p, nullptr, &capped);
      EXPECT_GT(capped.plan.batches, 2) << method;
      EXPECT_LE(capped.plan.peakBytes, cap);
      auto configure = [&](AO * f) {
        f->SetRadius(radius);
        f->SetMethod(method);
        f->SetTieCorrection(true);
        f->SetNeighbourhood(tangent ? AO::Neighbourhood::Tangent : AO::Neighbourhood::Centred);
      };
      const std::vector<float> cpu = RunFilter<AO>(v, false, 0, configure);
      EmulatedDeviceCounters().Reset();
      const std::vector<float> all = RunFilter<AO>(v, true, 0, configure);
      const std::size_t        launches = EmulatedDeviceCounters().launches;
      EmulatedDeviceCounters().Reset();
      const std::vector<float> batched = RunFilter<AO>(v, true, cap, configure);
      EXPECT_GT(EmulatedDeviceCounters().launches, launches) << method; // the batches' launches
      EXPECT_LE(EmulatedDeviceCounters().peakBytes, cap);
      EXPECT_EQ(EmulatedDeviceCounters().peakBytes, capped.plan.peakBytes); // the plan is the run's
      EXPECT_TRUE(SameBits(all, cpu)) << method << " tangent " << tangent;
      EXPECT_TRUE(SameBits(batched, cpu)) << method << " tangent " << tangent;
    }
  // The clamped Gaussian and the box extrema alone, batched.
  const float   taps[5] = { 0.4f, 0.2f, 0.1f, 0.05f, 0.05f };
  const float * halves[3] = { taps, taps, taps };
  KernelTiming  g, m;
  ClampedGaussian(Backend::EmulatedPlan, extent, nullptr, halves, r, false, nullptr, &g);
  BoxMinimumMaximum(Backend::EmulatedPlan, extent, nullptr, r, nullptr, nullptr, &m);
  auto gaussian = [&](Gaussian * f) { f->SetRadius(radius); };
  EXPECT_TRUE(SameBits(RunFilter<Gaussian>(v, true, CapForBatches(g.plan), gaussian),
                       RunFilter<Gaussian>(v, false, 0, gaussian)));
  auto extrema = [&](MinMax * f) { f->SetRadius(radius); };
  for (int output : { 0, 1 })
    EXPECT_TRUE(SameBits(RunFilter<MinMax>(v, true, CapForBatches(m.plan), extrema, output),
                         RunFilter<MinMax>(v, false, 0, extrema, output)));
}

TEST_F(DeviceMemory, AStageThatCannotFitThrowsTheShortfallBeforeAllocating)
{
  const auto                 v = TiedVolume(20, 16, 12);
  const Extent3              extent{ 20, 16, 12 };
  AmbientOcclusionParameters p;
  p.radius[0] = p.radius[1] = p.radius[2] = 2;
  KernelTiming t;
  VolumetricAmbientOcclusion(Backend::EmulatedPlan, extent, v->GetBufferPointer(), p, nullptr, &t);
  EmulatedDeviceFaults().memoryBytes = t.plan.leastBytes - 1;
  std::vector<float> out(extent.Count(), -1.0f);
  try
  {
    VolumetricAmbientOcclusion(Backend::Emulated, extent, v->GetBufferPointer(), p, out.data());
    FAIL() << "no shortfall";
  }
  catch (const DeviceMemoryShortfall & e)
  {
    EXPECT_EQ(e.stage, "volumetric-ao");
    EXPECT_EQ(e.leastBytes, t.plan.leastBytes);
    EXPECT_EQ(e.needBytes, t.plan.peakBytes);
    EXPECT_EQ(e.freeBytes, t.plan.leastBytes - 1);
    EXPECT_NE(std::string(e.what()).find("volumetric-ao: needs "), std::string::npos) << e.what();
  }
  EXPECT_EQ(EmulatedDeviceCounters().allocations, 0u);
  EXPECT_EQ(out, std::vector<float>(extent.Count(), -1.0f)); // no half-written output
  // With exactly its least memory it runs, in batches.
  EmulatedDeviceFaults().memoryBytes = t.plan.leastBytes;
  EXPECT_NO_THROW(VolumetricAmbientOcclusion(Backend::Emulated, extent, v->GetBufferPointer(), p, out.data()));
}

namespace
{
std::string
ResultOf(const obscura::SessionReport & r, const std::string & key)
{
  for (const auto & [k, v] : r.run.results)
    if (k == key)
      return v;
  return "";
}

std::string
FileText(const std::filesystem::path & p)
{
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}
} // namespace

// A session's device context keeps the volume on the device from its first stage to its last render, and the
// design its arrays for all its casts; each stage, viewpoint and iteration of the emulated run reuses those copies,
// and the outputs are the CPU run's bytes.
TEST_F(DeviceMemory, ASessionUploadsItsVolumeOnceAndGivesTheCPUsBytes)
{
  namespace fs = std::filesystem;
  obscura::Session  s = obscura::ReadSession(obscura_test::kSourceDir + "/Testing/Data/test-session.json");
  const std::string dir = obscura_test::TempDir() + "/device-context-session";
  fs::remove_all(dir);
  s.device = obscura::ComputeDevice::Cpu;
  const obscura::SessionReport cpu = obscura::RunSession(s, dir + "/cpu");
  EXPECT_EQ(ResultOf(cpu, "deviceUploads"), ""); // the CPU path has no device context
  obscura_test::ScopedEnvironment emulate("OBSCURA_CUDA_EMULATE", "1");
  s.device = obscura::ComputeDevice::Cuda;
  const obscura::SessionReport kernels = obscura::RunSession(s, dir + "/kernels");
  // The volume, and the design's gradient magnitude (a float per voxel) and slots (a byte per voxel): each once.
  const auto        volume = obscura::ReadVolume(s.volume);
  const std::size_t voxels = volume->GetLargestPossibleRegion().GetNumberOfPixels();
  EXPECT_EQ(ResultOf(kernels, "deviceUploads"),
            "3 (" + std::to_string(2 * voxels * sizeof(float) + voxels) + " bytes)");
  EXPECT_EQ(EmulatedDeviceCounters().bytesInUse, 0u); // released at the session's end
  int compared = 0;
  for (const auto & e : fs::directory_iterator(dir + "/cpu"))
  {
    const std::string ext = e.path().extension().string();
    // The volumes and the images; the viewpoint measures' vis(z|v) sums are the kernel's fixed point, within its
    // bound of the CPU's doubles (obscuraVisibilityKernel.h), so their tables and the design are left out.
    if (ext != ".nrrd" && ext != ".png")
      continue;
    EXPECT_EQ(FileText(e.path()), FileText(dir + "/kernels/" + e.path().filename().string())) << e.path();
    ++compared;
  }
  EXPECT_GT(compared, 10);
}

// A scene of its own makes its own context: the shading gradient and the render take one upload of the volume.
TEST_F(DeviceMemory, ASceneUploadsItsVolumeOnce)
{
  obscura::Scene s;
  s.volume = obscura_test::kSourceDir + "/Testing/Data/test-volume.mha";
  s.transferFunction = obscura_test::kSourceDir + "/Testing/Data/test-ramp.vp.json";
  s.width = s.height = 32;
  s.shading = true;
  s.outputs.image = obscura_test::TempDir() + "/device-context-scene.png";
  obscura_test::ScopedEnvironment emulate("OBSCURA_CUDA_EMULATE", "1");
  s.device = obscura::ComputeDevice::Cuda;
  const obscura::SceneReport r = obscura::RunScene(s);
  std::string                uploads;
  for (const auto & [k, v] : r.results)
    uploads = k == "deviceUploads" ? v : uploads;
  const auto volume = obscura::ReadVolume(s.volume);
  EXPECT_EQ(uploads,
            "1 (" + std::to_string(volume->GetLargestPossibleRegion().GetNumberOfPixels() * sizeof(float)) + " bytes)");
  EXPECT_EQ(EmulatedDeviceCounters().bytesInUse, 0u);
}

// The visibility channel's casts, one per viewpoint, read one upload of the volume (the channel's own context when
// no scene or session gives one): its uploads come to the volume once and the per-view tables, not a volume a view.
TEST_F(DeviceMemory, TheVisibilityChannelUploadsItsVolumeOnceForAllViewpoints)
{
  const auto volume = obscura_test::MakeVolume(
    24, 20, 16, 1.0, [](int x, int y, int z) { return std::hypot(x - 11.5, y - 9.5, z - 7.5) < 7.0 ? 0.8f : 0.05f; });
  const auto cls = obscura_test::MakeClassification(0.0, 1.0, 64, [](double s) { return float(0.5 * s); });
  obscura::VisibilityChannelSettings settings;
  settings.directions = obscura::ViewpointSphere(12).Directions();
  settings.vomi = true;
  settings.device = Emulated();
  obscura::ComputeVisibilityChannel(volume, cls, nullptr, {}, settings);
  const std::size_t bytes = volume->GetLargestPossibleRegion().GetNumberOfPixels() * sizeof(float);
  EXPECT_GE(EmulatedDeviceCounters().uploadedBytes, bytes);
  EXPECT_LT(EmulatedDeviceCounters().uploadedBytes, 2 * bytes);
  EXPECT_EQ(EmulatedDeviceCounters().bytesInUse, 0u);
}
