// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraKernelSelfCheck.h"
#include "obscuraAmbientOcclusion.h"
#include "obscuraEmulatedExecutor.h"
#include "obscuraGradient.h"
#include "obscuraKernelCompare.h"
#include "obscuraObscurance.h"
#include "obscuraSeparable.h"

#include <chrono>
#include <cmath>
#include <functional>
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

/** One family's comparison: the device's result and the reference's, and the bound between them. */
struct Family
{
  const char *                                                name;
  std::function<void(Backend, std::vector<float> &)>          device;
  std::function<void(SerialExecutor &, std::vector<float> &)> reference;
  double                                                      deviceBound = 0.0;
};

std::vector<Family>
Families(const Phantom & ph)
{
  const float * v = ph.values.data();
  const auto    e = ph.extent;
  const auto    n = e.Count();
  auto          gradientGrid = [&] {
    GradientGrid g;
    g.extent = e;
    for (int a = 0; a < 3; ++a)
      g.spacing[a] = ph.spacing[a];
    return g;
  };
  static const int   radius[3] = { 2, 1, 2 };
  static const float halfX[3] = { 0.4f, 0.2f, 0.1f }, halfY[2] = { 0.5f, 0.25f }, halfZ[3] = { 0.4f, 0.2f, 0.1f };
  static const float * const half[3] = { halfX, halfY, halfZ };
  std::vector<Family>        f;
  f.push_back({ "gradient",
                [=](Backend b, std::vector<float> & out) {
                  out.assign(3 * n, 0.0f);
                  CentralDifferenceGradient(b, gradientGrid(), v, out.data());
                },
                [=](SerialExecutor & ex, std::vector<float> & out) {
                  out.assign(3 * n, 0.0f);
                  RunCentralDifferenceGradient(ex, gradientGrid(), v, out.data());
                } });
  f.push_back({ "clamped Gaussian",
                [=](Backend b, std::vector<float> & out) {
                  out.assign(n, 0.0f);
                  ClampedGaussian(b, e, v, half, radius, true, out.data());
                },
                [=](SerialExecutor & ex, std::vector<float> & out) {
                  out.assign(n, 0.0f);
                  RunClampedGaussian(ex, e, v, half, radius, true, out.data());
                } });
  f.push_back({ "box minimum and maximum",
                [=](Backend b, std::vector<float> & out) {
                  out.assign(2 * n, 0.0f);
                  BoxMinimumMaximum(b, e, v, radius, out.data(), out.data() + n);
                },
                [=](SerialExecutor & ex, std::vector<float> & out) {
                  out.assign(2 * n, 0.0f);
                  RunBoxMinimumMaximum(ex, e, v, radius, out.data(), out.data() + n);
                } });
  f.push_back({ "box mean and variance",
                [=](Backend b, std::vector<float> & out) {
                  out.assign(2 * n, 0.0f);
                  BoxMeanVariance(b, e, v, radius, out.data(), out.data() + n);
                },
                [=](SerialExecutor & ex, std::vector<float> & out) {
                  out.assign(2 * n, 0.0f);
                  RunBoxMeanVariance(ex, e, v, radius, out.data(), out.data() + n);
                } });
  AmbientOcclusionParameters ao;
  for (int a = 0; a < 3; ++a)
  {
    ao.radius[a] = radius[a];
    ao.spacing[a] = ph.spacing[a];
  }
  f.push_back({ "volumetric AO",
                [=](Backend b, std::vector<float> & out) {
                  out.assign(n, 0.0f);
                  VolumetricAmbientOcclusion(b, e, v, ao, out.data());
                },
                [=](SerialExecutor & ex, std::vector<float> & out) {
                  out.assign(n, 0.0f);
                  RunVolumetricAmbientOcclusion(ex, e, v, ao, out.data());
                },
                1.0 / 8388608.0 });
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
  const float * v = ph.values.data();
  const auto    n = ph.extent.Count();
  f.push_back({ "obscurance sweep",
                [=](Backend b, std::vector<float> & out) {
                  out.assign(n, 0.0f);
                  Obscurance(b, grid, p, v, out.data(), nullptr);
                },
                [=](SerialExecutor & ex, std::vector<float> & out) {
                  out.assign(n, 0.0f);
                  RunObscurance(ex, grid, p, v, out.data(), nullptr);
                } });
  static const int          radius[3] = { 1, 1, 1 };
  static const SaliencyPair pairs[] = {
    { 1, 0, 0, 0.5, 0, 0 }, { 0, 1, 0, 0, 0.5, 0 }, { 0, 0, 1, 0, 0, 0.5 }, { 1, 1, 0, 0.2, 0.2, 0 }
  };
  const Extent3 e = ph.extent;
  f.push_back({ "obscurance saliency",
                [=](Backend b, std::vector<float> & out) {
                  out.assign(n, 0.0f);
                  ObscuranceSaliency(b, e, radius, pairs, 4, v, out.data());
                },
                [=](SerialExecutor & ex, std::vector<float> & out) {
                  out.assign(n, 0.0f);
                  RunObscuranceSaliency(ex, e, radius, pairs, 4, v, out.data());
                } });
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
  SelfCheckResult result;
  for (const Family & f : families)
  {
    std::vector<float> device, reference;
    SerialExecutor     serial;
    std::string        error;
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
      device[device.size() / 2] += 1.0f; // the injected wrong result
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
