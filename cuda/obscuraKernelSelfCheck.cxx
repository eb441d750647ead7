// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraKernelSelfCheck.h"
#include "obscuraAmbientOcclusion.h"
#include "obscuraBinVisibility.h"
#include "obscuraEmulatedExecutor.h"
#include "obscuraEntropyRateCounts.h"
#include "obscuraGradient.h"
#include "obscuraKernelCompare.h"
#include "obscuraObscurance.h"
#include "obscuraRender.h"
#include "obscuraSeparable.h"
#include "obscuraVisibility.h"

#include <chrono>
#include <cmath>
#include <functional>
#include <memory>
#include <sstream>
#include <vector>

namespace obscura::kernels
{
namespace
{
/** The reference: the kernels' blocks one after the other on host memory (outputs are the caller's buffers). */
class SerialExecutor : public HostBuffers<>
{
public:
  static constexpr const char *
  Name()
  {
    return "serial";
  }
  void
  ShareProgress(float, float, int = 1)
  {}
  template <class Kernel>
  void
  Launch(const LaunchShape & shape, const Kernel & kernel)
  {
    const Extent3 blocks = shape.Blocks();
    for (std::size_t b = 0; b < blocks.Count(); ++b)
      RunBlock(shape, blocks, b, kernel);
  }
};

/** A phantom with edges, a plateau, ties and a smooth ramp (what each family's branches meet), 20x16x12 voxels,
 * anisotropic spacing. */
struct Phantom
{
  Extent3            extent{ 20, 16, 12 };
  double             spacing[3] = { 0.8, 1.0, 1.5 };
  std::vector<float> values;
  Phantom()
  {
    values.resize(extent.Count());
    for (int k = 0; k < extent.z; ++k)
      for (int j = 0; j < extent.y; ++j)
        for (int i = 0; i < extent.x; ++i)
        {
          const double r = std::hypot(i - 9.5, j - 7.5, (k - 5.5) * 1.5);
          const float  v = r < 5.0 ? 1000.0f : static_cast<float>(std::floor(40.0 * std::sin(0.7 * i + 0.3 * j) + k));
          values[extent.Offset(i, j, k)] = (i + j + k) % 7 == 0 ? 0.0f : v;
        }
  }
};

/** One family's comparison: the device's result and the reference's (floats widened, exactly), and the bound
 * between them. */
struct Family
{
  const char *                                                 name;
  std::function<void(Backend, std::vector<double> &)>          device;
  std::function<void(SerialExecutor &, std::vector<double> &)> reference;
  double                                                       deviceBound = 0.0;
};

/** A family of `count` float outputs, written by `device(backend, out)` and `reference(executor, out)`. */
template <class Device, class Reference>
Family
FloatFamily(const char * name, std::size_t count, Device device, Reference reference, double deviceBound = 0.0)
{
  return { name,
           [=](Backend b, std::vector<double> & out) {
             std::vector<float> f(count, 0.0f);
             device(b, f.data());
             out.assign(f.begin(), f.end());
           },
           [=](SerialExecutor & ex, std::vector<double> & out) {
             std::vector<float> f(count, 0.0f);
             reference(ex, f.data());
             out.assign(f.begin(), f.end());
           },
           deviceBound };
}

std::vector<Family>
Families(const Phantom & ph)
{
  const float * v = ph.values.data();
  const auto    e = ph.extent;
  const auto    n = e.Count();
  GradientGrid  gradientGrid;
  gradientGrid.extent = e;
  for (int a = 0; a < 3; ++a)
    gradientGrid.spacing[a] = ph.spacing[a];
  static const int   radius[3] = { 2, 1, 2 };
  static const float halfX[3] = { 0.4f, 0.2f, 0.1f }, halfY[2] = { 0.5f, 0.25f }, halfZ[3] = { 0.4f, 0.2f, 0.1f };
  static const float * const half[3] = { halfX, halfY, halfZ };
  std::vector<Family>        f;
  f.push_back(FloatFamily(
    "gradient",
    3 * n,
    [=](Backend b, float * out) { CentralDifferenceGradient(b, gradientGrid, v, out); },
    [=](SerialExecutor & ex, float * out) { RunCentralDifferenceGradient(ex, gradientGrid, v, out); }));
  f.push_back(FloatFamily(
    "clamped Gaussian",
    n,
    [=](Backend b, float * out) { ClampedGaussian(b, e, v, half, radius, true, out); },
    [=](SerialExecutor & ex, float * out) { RunClampedGaussian(ex, e, v, half, radius, true, out); }));
  f.push_back(FloatFamily(
    "box minimum and maximum",
    2 * n,
    [=](Backend b, float * out) { BoxMinimumMaximum(b, e, v, radius, out, out + n); },
    [=](SerialExecutor & ex, float * out) { RunBoxMinimumMaximum(ex, e, v, radius, out, out + n); }));
  f.push_back(FloatFamily(
    "box mean and variance",
    2 * n,
    [=](Backend b, float * out) { BoxMeanVariance(b, e, v, radius, out, out + n); },
    [=](SerialExecutor & ex, float * out) { RunBoxMeanVariance(ex, e, v, radius, out, out + n); }));
  AmbientOcclusionParameters ao;
  for (int a = 0; a < 3; ++a)
  {
    ao.radius[a] = radius[a];
    ao.spacing[a] = ph.spacing[a];
  }
  f.push_back(FloatFamily(
    "volumetric AO",
    n,
    [=](Backend b, float * out) { VolumetricAmbientOcclusion(b, e, v, ao, out); },
    [=](SerialExecutor & ex, float * out) { RunVolumetricAmbientOcclusion(ex, e, v, ao, out); },
    1.0 / 8388608.0));
  return f;
}

/** The obscurance sweep (12 directions, colour bleeding off) and the saliency of its result. */
void
AddObscuranceFamilies(const Phantom & ph, std::vector<Family> & f)
{
  static const double omega[] = { 1, 0, 0, 0, 1, 0, 0, 0, 1, 0.6, 0.8, 0, 0, 0.6, 0.8, 0.8, 0, 0.6 };
  ObscuranceGrid      grid;
  grid.extent = ph.extent;
  for (int a = 0; a < 3; ++a)
  {
    grid.spacing[a] = ph.spacing[a];
    grid.toPhysical[4 * a] = 1.0 / ph.spacing[a];
    grid.physicalToIndex[4 * a] = 1.0 / ph.spacing[a];
  }
  ObscuranceParameters p;
  p.directions = 6;
  p.omega = omega;
  p.dmax = 6.0;
  p.hemisphere = false;
  const float *             v = ph.values.data();
  const auto                n = ph.extent.Count();
  static const int          radius[3] = { 1, 1, 1 };
  static const SaliencyPair pairs[] = {
    { 1, 0, 0, 0.5, 0, 0 }, { 0, 1, 0, 0, 0.5, 0 }, { 0, 0, 1, 0, 0, 0.5 }, { 1, 1, 0, 0.2, 0.2, 0 }
  };
  const Extent3 e = ph.extent;
  f.push_back(FloatFamily(
    "obscurance sweep",
    n,
    [=](Backend b, float * out) { Obscurance(b, grid, p, v, out, nullptr); },
    [=](SerialExecutor & ex, float * out) { RunObscurance(ex, grid, p, v, out, nullptr); }));
  f.push_back(FloatFamily(
    "obscurance saliency",
    n,
    [=](Backend b, float * out) { ObscuranceSaliency(b, e, radius, pairs, 4, v, out); },
    [=](SerialExecutor & ex, float * out) { RunObscuranceSaliency(ex, e, radius, pairs, 4, v, out); }));
}

/** A ray grid over the phantom's bounding sphere from an oblique view (what SetKernelRays makes of a VolumeGeometry
 * and a ViewFrame), samples half a millimetre apart. */
template <class Parameters>
void
SetPhantomRays(const Phantom & ph, Parameters & p)
{
  static const double view[3] = { 0.36, 0.48, 0.8 }, u[3] = { 0.8, -0.6, 0.0 }, w[3] = { 0.48, 0.64, -0.6 };
  p.extent = ph.extent;
  const int size[3] = { ph.extent.x, ph.extent.y, ph.extent.z };
  double    centre[3], squared = 0.0;
  for (int a = 0; a < 3; ++a)
  {
    centre[a] = 0.5 * (size[a] - 1) * ph.spacing[a];
    squared += centre[a] * centre[a];
  }
  const double radius = std::sqrt(squared);
  for (int a = 0; a < 3; ++a)
  {
    p.physicalToIndex[4 * a] = 1.0 / ph.spacing[a];
    p.front[a] = centre[a] + radius * view[a];
    p.u[a] = u[a];
    p.w[a] = w[a];
    p.direction[a] = -view[a] / ph.spacing[a];
  }
  p.raySpacing = 1.0;
  p.rays = static_cast<int>(std::ceil(2.0 * radius / p.raySpacing));
  p.half = 0.5 * p.rays * p.raySpacing;
  p.step = 0.5;
  p.threshold = 1e-4;
}

template <class T>
void
Append(std::vector<double> & out, const std::vector<T> & values)
{
  out.insert(out.end(), values.begin(), values.end());
}

/** The visibility cast (vis(z|v), vis(b|v) over 4 intensity bins, the rays' energies) and the transfer-function
 * optimiser's bin cast (coverage, signed occlusion, the rays' sums), one viewpoint each. */
void
AddRayCastingFamilies(const Phantom & ph, std::vector<Family> & f)
{
  VisibilityCastParameters vp;
  SetPhantomRays(ph, vp);
  vp.voxelScale = VisibilityFixedScale(RaysPerVoxelBound(ph.spacing, vp.raySpacing));
  vp.binScale = VisibilityFixedScale(double(vp.rays) * vp.rays);
  vp.tableLast = 15;
  vp.scalarScale = 15.0 / 1000.0;
  vp.blocks = { (ph.extent.x + 3) / 4, (ph.extent.y + 3) / 4, (ph.extent.z + 3) / 4 };
  vp.intensityBins = 4;
  vp.intensityWidth = 250.0;
  const float * v = ph.values.data();
  auto          visibility = [=](auto && cast, std::vector<double> & out) {
    std::vector<double> alpha(16), voxels(ph.extent.Count()), bins(4), energy(vp.rays * vp.rays),
      transparency(energy.size());
    std::vector<unsigned int>  samples(energy.size());
    std::vector<unsigned char> blocks(vp.blocks.Count(), 0); // every block visible
    for (int i = 0; i < 16; ++i)
      alpha[i] = 0.0125 * (i % 5);
    VisibilityCastArrays a;
    a.volume = v;
    a.alphaTable = alpha.data();
    a.blockDistances = blocks.data();
    a.voxelVisibility = voxels.data();
    a.binVisibility = bins.data();
    a.rayEnergy = energy.data();
    a.rayTransparency = transparency.data();
    a.raySamples = samples.data();
    cast(vp, a);
    out.clear();
    for (const auto * part : { &voxels, &bins, &energy, &transparency })
      Append(out, *part);
    Append(out, samples);
  };
  f.push_back({ "visibility cast",
                [=](Backend b, std::vector<double> & out) {
                  visibility([&](const auto & p, const auto & a) { VisibilityCast(b, p, a); }, out);
                },
                [=](SerialExecutor & ex, std::vector<double> & out) {
                  visibility([&](const auto & p, const auto & a) { RunVisibilityCast(ex, p, a); }, out);
                } });
  BinCastParameters bp;
  SetPhantomRays(ph, bp);
  bp.intensityBins = 4;
  bp.invWidth = 1.0 / 250.0;
  const double samplesBound = double(bp.rays) * bp.rays * (std::floor(2.0 * bp.half / bp.step) + 2.0);
  bp.coverageScale = VisibilityFixedScale(samplesBound);
  bp.occlusionScale = VisibilityFixedScale(samplesBound * 2.0);
  auto bins = [=](auto && cast, std::vector<double> & out) {
    static const double        alpha[4] = { 0.05, 0.1, 0.02, 0.2 }, weight[4] = { 1.0, -0.5, 2.0, 0.3 };
    std::vector<double>        coverage(4), occlusion(4), absorbed(bp.rays * bp.rays);
    std::vector<unsigned char> met(absorbed.size());
    std::vector<unsigned int>  samples(absorbed.size());
    BinCastArrays              a;
    a.volume = v;
    a.alpha = alpha;
    a.weight = weight;
    a.coverage = coverage.data();
    a.occlusion = occlusion.data();
    a.absorbed = absorbed.data();
    a.met = met.data();
    a.samples = samples.data();
    cast(bp, a);
    out.clear();
    for (const auto * part : { &coverage, &occlusion, &absorbed })
      Append(out, *part);
    Append(out, met);
    Append(out, samples);
  };
  f.push_back({ "bin visibility cast",
                [=](Backend b, std::vector<double> & out) {
                  bins([&](const auto & p, const auto & a) { BinVisibilityCast(b, p, a); }, out);
                },
                [=](SerialExecutor & ex, std::vector<double> & out) {
                  bins([&](const auto & p, const auto & a) { RunBinCast(ex, p, a); }, out);
                } });
}

/** The exploded views' entropy-rate block counting: two bundles of 12 x 12 rays, 8 symbols, blocks of 3. */
void
AddEntropyRateFamily(const Phantom & ph, std::vector<Family> & f)
{
  EntropyRateGrid grid;
  grid.extent = ph.extent;
  const int size[3] = { ph.extent.x, ph.extent.y, ph.extent.z };
  for (int a = 0; a < 3; ++a)
  {
    grid.physicalToIndex[4 * a] = 1.0 / ph.spacing[a];
    grid.centre[a] = 0.5 * (size[a] - 1) * ph.spacing[a];
  }
  EntropyRateProbe probe;
  probe.bins = 8;
  probe.rays = 12;
  probe.half = 0.5 * (probe.rays - 1) * probe.raySpacing;
  probe.kMax = 12;
  probe.scale = 8.0 / 1000.0;
  EntropyRateBundle bundles[2] = { { { 0.8, -0.6, 0.0 }, { 0.48, 0.64, -0.6 }, {} },
                                   { { 1.0, 0.0, 0.0 }, { 0.0, 1.0, 0.0 }, {} } };
  const double      views[2][3] = { { 0.36, 0.48, 0.8 }, { 0.0, 0.0, 1.0 } };
  for (int b = 0; b < 2; ++b)
    for (int a = 0; a < 3; ++a)
      bundles[b].step[a] = 0.5 * views[b][a] / ph.spacing[a];
  std::uint64_t longSpace, shortSpace;
  BlockSpaces(probe.bins, probe.blockLength, longSpace, shortSpace);
  const float * v = ph.values.data();
  auto          counts = [=](auto && count, std::vector<double> & out) {
    std::vector<std::uint64_t> longCounts(2 * longSpace), shortCounts(2 * shortSpace), samples(2);
    count(longCounts.data(), shortCounts.data(), samples.data());
    out.clear();
    for (const auto * part : { &longCounts, &shortCounts, &samples })
      Append(out, *part);
  };
  f.push_back(
    { "entropy-rate counting",
      [=](Backend b, std::vector<double> & out) {
        counts([&](auto * l, auto * s, auto * n) { EntropyRateCounts(b, grid, probe, v, 2, bundles, l, s, n); }, out);
      },
      [=](SerialExecutor & ex, std::vector<double> & out) {
        counts([&](auto * l, auto * s, auto * n) { RunEntropyRateCounts(ex, grid, probe, v, 2, bundles, l, s, n); },
               out);
      } });
}

/** The render family's arrays over the phantom (what its RenderVolume points to, kept alive by its functions): a
 * gradient, an ambient and an opacity-modulation volume, one transfer table of kEntries entries over the ramp (the
 * plateau in its last entry), gradient opacity and the specular table. */
struct RenderPhantomArrays
{
  static constexpr int kEntries = 16;
  std::vector<float>   gradient, ambient, opacity, opacityTable, rgb, gradientOpacity{ 0.2f, 0.6f, 1.0f, 1.0f };
  std::vector<double>  alpha, specular;
  RenderTable          table;

  explicit RenderPhantomArrays(const Phantom & ph)
  {
    const std::size_t n = ph.extent.Count();
    gradient.resize(3 * n);
    ambient.resize(n);
    opacity.resize(n);
    for (std::size_t i = 0; i < n; ++i)
    {
      for (int c = 0; c < 3; ++c)
        gradient[3 * i + c] = 0.001f * ph.values[(i + 1 + c) % n] - 0.001f * ph.values[i];
      ambient[i] = static_cast<float>((i * 37) % 101) / 100.0f;
      opacity[i] = static_cast<float>((i * 13) % 17) / 8.0f;
    }
    alpha.resize(kEntries);
    opacityTable.resize(kEntries);
    rgb.resize(3 * kEntries);
    for (int e = 0; e < kEntries; ++e)
    {
      alpha[e] = e < 2 ? 0.0 : 0.02 * (e % 6);
      opacityTable[e] = static_cast<float>(alpha[e] * 2.0);
      for (int c = 0; c < 3; ++c)
        rgb[3 * e + c] = static_cast<float>(((e + 5 * c) % kEntries) / double(kEntries));
    }
    specular.resize(kSpecularEntries + 2);
    for (int i = 0; i <= kSpecularEntries + 1; ++i)
      specular[i] = 0.3 * std::pow(std::min(1.0, double(i) / kSpecularEntries), 8.0);
    table.scale = (kEntries - 1) / 64.0;
    table.last = kEntries - 1;
    table.scalarMax = 64.0;
    table.gradientCount = 4;
    table.gradientMax = 1.0;
  }
};

/** The shaded render (a 24 x 20 image, gradient opacity, Blinn-Phong with the obscurance ambient mode, the depth
 * cue, every sample: no empty-space map; colours and each pixel's transparency), composited twice: without and with
 * opacity modulation (its expm1 and log1p are CUDA's on the device). */
void
AddRenderFamily(const Phantom & ph, std::vector<Family> & f)
{
  constexpr int               kEntries = RenderPhantomArrays::kEntries, kWidth = 24, kHeight = 20;
  const auto                  arrays = std::make_shared<RenderPhantomArrays>(ph);
  const RenderPhantomArrays & h = *arrays;
  RenderVolume                volume;
  const int                   size[3] = { ph.extent.x, ph.extent.y, ph.extent.z };
  double                      centre[3], radius = 0.0;
  for (int a = 0; a < 3; ++a)
  {
    volume.grid.size[a] = size[a];
    volume.grid.physicalToIndex[4 * a] = 1.0 / ph.spacing[a];
    volume.grid.blocks[a] = (size[a] + 3) / 4;
    centre[a] = 0.5 * (size[a] - 1) * ph.spacing[a];
    radius += centre[a] * centre[a];
  }
  radius = std::sqrt(radius);
  volume.values = ph.values.data();
  volume.gradient = h.gradient.data();
  volume.ambient = h.ambient.data();
  volume.tables = &h.table;
  volume.tableCount = 1;
  volume.alpha = h.alpha.data();
  volume.opacityTable = h.opacityTable.data();
  volume.rgb = h.rgb.data();
  volume.gradientOpacity = h.gradientOpacity.data();
  volume.entries = kEntries;
  volume.gradientEntries = 4;
  volume.specular = h.specular.data();
  RenderParameters p;
  p.width = kWidth;
  p.height = kHeight;
  p.step = 0.5;
  p.shade = p.gradientOpacity = p.measures = true;
  p.ambientMode = AmbientMode::Obscurance;
  p.effects.depthCue = 0.5;
  p.effects.depthRadius = radius;
  RenderCamera        camera; // parallel, along the phantom rays' oblique view
  static const double view[3] = { 0.36, 0.48, 0.8 }, u[3] = { 0.8, -0.6, 0.0 }, w[3] = { 0.48, 0.64, -0.6 };
  for (int a = 0; a < 3; ++a)
  {
    camera.position[a] = p.effects.depthCentre[a] = centre[a];
    camera.position[a] += 2.0 * radius * view[a];
    camera.forward[a] = -view[a];
    camera.right[a] = u[a];
    camera.up[a] = w[a];
  }
  camera.halfW = camera.halfH = radius;
  const float * modulation = h.opacity.data();
  auto          render = [=](auto && frames, std::vector<double> & out) {
    out.clear();
    for (bool modulated : { false, true })
    {
      RenderVolume v = volume;
      v.opacity = modulated ? modulation : nullptr;
      std::vector<float>  rgba(4 * kWidth * kHeight);
      std::vector<double> focusSum(kWidth * kHeight), transparency(kWidth * kHeight);
      frames(v, p, [&](int, RenderFrame & frame) {
        frame.camera = camera;
        frame.rgba = rgba.data();
        frame.focusSum = focusSum.data();
        frame.transparency = transparency.data();
      });
      Append(out, rgba);
      Append(out, transparency);
    }
  };
  auto noCut = [](int, const double *, RenderFrame &) {};
  auto done = [](int, const RenderFrame &) {};
  f.push_back(
    { "render",
      [=](Backend b, std::vector<double> & out) {
        (void)arrays;
        render([&](const auto & v, const auto & q, auto && prepare) { RenderFrames(b, v, q, 1, prepare, noCut, done); },
               out);
      },
      [=](SerialExecutor & ex, std::vector<double> & out) {
        (void)arrays;
        render(
          [&](const auto & v, const auto & q, auto && prepare) { RunRenderFrames(ex, v, q, 1, prepare, noCut, done); },
          out);
      },
      1.0 / 8388608.0 });
}

/** Holds the emulated device's faults aside (check=N kept) and restores them and its counters afterwards. */
class EmulatedStateGuard
{
public:
  EmulatedStateGuard()
    : m_Faults(EmulatedDeviceFaults())
    , m_Launches(EmulatedDeviceCounters().launches)
    , m_Allocations(EmulatedDeviceCounters().allocations)
    , m_Uploads(EmulatedDeviceCounters().uploads)
    , m_UploadedBytes(EmulatedDeviceCounters().uploadedBytes)
    , m_Peak(EmulatedDeviceCounters().peakBytes)
  {
    EmulatedDeviceFaults() = EmulatedFaults{};
    EmulatedDeviceFaults().failCheck = m_Faults.failCheck;
  }
  ~EmulatedStateGuard()
  {
    EmulatedDeviceFaults() = m_Faults;
    EmulatedCounters & c = EmulatedDeviceCounters();
    c.launches = m_Launches;
    c.allocations = m_Allocations;
    c.uploads = m_Uploads;
    c.uploadedBytes = m_UploadedBytes;
    c.peakBytes = m_Peak;
  }
  EmulatedStateGuard(const EmulatedStateGuard &) = delete;
  EmulatedStateGuard &
  operator=(const EmulatedStateGuard &) = delete;

private:
  EmulatedFaults m_Faults;
  std::size_t    m_Launches, m_Allocations, m_Uploads, m_UploadedBytes, m_Peak;
};
} // namespace

SelfCheckResult
KernelSelfCheck(Backend backend)
{
  const auto          start = std::chrono::steady_clock::now();
  EmulatedStateGuard  guard;
  const Phantom       phantom;
  std::vector<Family> families = Families(phantom);
  AddObscuranceFamilies(phantom, families);
  AddRayCastingFamilies(phantom, families);
  AddEntropyRateFamily(phantom, families);
  AddRenderFamily(phantom, families);
  SelfCheckResult result;
  for (const Family & f : families)
  {
    std::vector<double> device, reference;
    SerialExecutor      serial;
    std::string         error;
    try
    {
      f.device(backend, device);
      f.reference(serial, reference);
    }
    catch (const std::exception & e)
    {
      error = e.what();
    }
    if (backend == Backend::Emulated && EmulatedDeviceFaults().failCheck == result.families && !device.empty())
      device[device.size() / 2] += 1.0; // the injected wrong result
    ++result.families;
    const double bound = backend == Backend::Device ? f.deviceBound : 0.0;
    const double off = error.empty() ? MaxAbsDifference(device.data(), reference.data(), device.size()) : 0.0;
    if (result.pass && (!error.empty() || device.size() != reference.size() || !(off <= bound)))
    {
      std::ostringstream line;
      line << f.name << ": ";
      if (!error.empty())
        line << error.substr(0, error.find('\n'));
      else
        line << "max |device - CPU| = " << off << ", bound " << bound;
      result.pass = false;
      result.failure = line.str();
    }
  }
  result.milliseconds = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return result;
}
} // namespace obscura::kernels
