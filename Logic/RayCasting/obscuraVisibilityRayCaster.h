// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraVisibilityRayCaster_h
#define obscuraVisibilityRayCaster_h
#include "obscuraBinLayout.h"
#include "obscuraClassification.h"
#include "obscuraEmptySpaceMap.h"
#include "obscuraFilterDevice.h"
#include "obscuraHugePageAllocator.h"
#include "obscuraImageTypes.h"
#include "obscuraRayGeometry.h"
#include "obscuraVisibilityKernel.h"
#include <cstdint>
#include <vector>

namespace itk
{
class ProcessObject;
}

namespace obscura
{
/** The ray-grid fields of a kernel's parameters (kernels::VisibilityCastParameters, kernels::BinCastParameters):
 * parallel rays `raySpacing` apart over the bounding sphere's disc facing `frame.view`, travelling along -view. */
template <class TParameters>
void
SetKernelRays(TParameters & p, const VolumeGeometry & g, const ViewFrame & frame, double raySpacing, int rays,
              double step, double threshold)
{
  const glm::dvec3 dIndex = g.physicalToIndex * (-frame.view);
  const glm::dvec3 front = g.centre + g.radius * frame.view;
  p.extent = { g.size[0], g.size[1], g.size[2] };
  for (int c = 0; c < 3; ++c)
  {
    for (int r = 0; r < 3; ++r)
      p.physicalToIndex[3 * c + r] = g.physicalToIndex[c][r];
    p.origin[c] = g.origin[c];
    p.front[c] = front[c];
    p.u[c] = frame.u[c];
    p.w[c] = frame.w[c];
    p.direction[c] = dIndex[c];
  }
  p.raySpacing = raySpacing;
  p.half = 0.5 * rays * raySpacing;
  p.step = step;
  p.threshold = threshold;
  p.rays = rays;
}

/** What one cast should produce: each output is computed only when asked for. */
struct VisibilityRequest
{
  bool voxelVisibility = true; ///< vis(z|v) for every voxel
  bool binVisibility = false;  ///< vis(b|v) for the bin layout
};

/** \brief The measurements of one viewpoint. */
struct VisibilityResult
{
  std::vector<double, HugePageAllocator<double>>
                      voxelVisibility;      ///< vis(z|v), one per voxel, x fastest (empty unless requested)
  std::vector<double> binVisibility;        ///< vis(b|v) (empty unless requested)
  std::vector<double> rayEnergy;            ///< per ray: sum of alpha_i T_i (the absorbed energy)
  std::vector<double> rayTransparency;      ///< per ray: transparency left where the ray stopped (1 if it missed)
  int                 raysU = 0, raysW = 0; ///< ray grid; ray (i, j) is stored at j * raysU + i
  double              totalEnergy = 0.0;    ///< sum over rays of rayEnergy (reduced in ray order)
  std::size_t         samples = 0;          ///< samples interpolated (those in transparent blocks are skipped)
};

/** \brief The visibility ray caster: the measuring instrument of thesis chapters 3, 5 and 8.
 *
 * For a viewpoint v it casts parallel rays, spaced `raySpacing` mm apart, over the disc of the volume's
 * bounding sphere, towards the volume centre. Along each ray, samples `sampleDistance` mm apart are trilinearly
 * interpolated, classified (post-classification) and composited front to back: sample i contributes
 * alpha_i * T_i, with T the transparency left in front of it. That contribution is
 *  - splatted onto the sample's 8 neighbouring voxels with the same trilinear weights (vis(z|v)),
 *  - added to the sample's bin (vis(b|v)),
 *  - summed per ray (the absorbed energy E); the ray ends when T falls below the early-termination threshold.
 * Per ray, energy + remaining transparency = 1 up to rounding (a telescoping sum).
 *
 * Samples in 8^3 blocks that the transfer function leaves fully transparent are skipped (EmptySpaceMap): they
 * would contribute nothing, so results are unchanged.
 *
 * One source for every device (cuda/kernels/obscuraVisibilityKernel.h): on the CPU (the default) the kernel's
 * strips of image-plane columns run on ITK's threader (ThreaderExecutor), strips wide enough that two strips with
 * one strip between them never touch the same voxel; even strips run in parallel, then odd strips, so each voxel
 * receives its contributions in the same order whatever the thread count, and per-strip bin partials are reduced
 * in strip order: results are bit-identical for any number of threads. Threads come from the filter a cast is
 * given (its work units; each of the two strip phases is half of its progress, and its AbortGenerateData stops
 * the cast with itk::ProcessAborted), or else from ITK's global settings.
 *
 * With a device choice that has kernels (SetDevice), Cast() runs the kernel one thread per ray instead: per-ray
 * results, total energy and sample count are the same bits; vis(z|v) and vis(b|v) are 128-bit fixed-point sums,
 * within kernels::FixedPointSumBound() of the CPU's. */
class VisibilityRayCaster
{
public:
  /** `filter`, when given, lends its threader and work units to the empty-space map built here. */
  void
  SetVolume(const VolumeType * volume, const itk::ProcessObject * filter = nullptr);
  /** Needed only when the classification uses gradient opacity or the bin layout has gradient bins. */
  void
  SetGradientMagnitude(const VolumeType * gradientMagnitude)
  {
    m_GradientMagnitude = gradientMagnitude;
  }
  void
  SetClassification(const Classification & c)
  {
    m_Classification = c;
  }
  /** Millimetres between parallel rays; 0 (default) means the smallest voxel spacing. */
  void
  SetRaySpacing(double mm)
  {
    m_RaySpacing = mm;
  }
  /** Millimetres between samples along a ray; 0 (default) means half the smallest voxel spacing. */
  void
  SetSampleDistance(double mm)
  {
    m_SampleDistance = mm;
  }
  /** A ray stops when its transparency drops below this (default 1e-4). */
  void
  SetEarlyTerminationTransparency(double t)
  {
    m_EarlyTermination = t;
  }
  /** The bins of vis(b|v) (intensity, gradient magnitude, slot: obscuraBinLayout.h). */
  void
  SetBinLayout(const BinLayout & layout)
  {
    m_Layout = layout;
  }
  /** Slot per voxel (0..slotCount-1) on the volume's grid; needed when the layout has slotCount > 1. A sample
   * takes the slot of its nearest voxel (the largest trilinear weight, ties to the lowest corner). */
  void
  SetSlots(const std::vector<std::uint8_t> * slots)
  {
    m_Slots = slots;
  }

  /** Where Cast() runs: the kernel's strips on the CPU threads (default) or one thread per ray (device.kernels). */
  void
  SetDevice(const DeviceChoice & device)
  {
    m_Device = device;
  }
  const DeviceChoice &
  GetDevice() const
  {
    return m_Device;
  }
  /** What ran the last Cast(): GetDevice(), or the CPU with the one-line notice of why its kernel gave way. */
  const DeviceChoice &
  GetDeviceUsed() const
  {
    return m_DeviceUsed;
  }

  double
  GetRaySpacing() const;
  double
  GetSampleDistance() const;
  const VolumeGeometry &
  GetGeometry() const
  {
    return m_Geometry;
  }

  /** Casts one viewpoint. `viewDirection` points from the volume centre towards the viewer (need not be unit).
   * `filter`, when given, is the ITK filter (or obscura::ProgressShare of one) the cast runs for: its threads and
   * work units, its progress, its abort (see obscuraFilterThreading.h). */
  VisibilityResult
  Cast(const glm::dvec3 & viewDirection, const VisibilityRequest & request,
       itk::ProcessObject * filter = nullptr) const;
  /** The same into an existing result, reusing its buffers: a loop over viewpoints pays the allocation of the
   * per-voxel buffer once instead of once per viewpoint. */
  void
  Cast(const glm::dvec3 & viewDirection, const VisibilityRequest & request, VisibilityResult & result,
       itk::ProcessObject * filter = nullptr) const;

  /** What the kernel is given for one cast besides the volume, gradient and slots: its parameters and the
   * host-made tables (per-step opacities, empty-space distances). */
  struct KernelCast
  {
    kernels::VisibilityCastParameters parameters;
    std::vector<double>               alphaTable;
    EmptySpaceMap::BlockDistances     blockDistances;
  };
  KernelCast
  PrepareKernelCast(const glm::dvec3 & viewDirection, const VisibilityRequest & request) const;

private:
  /** Cast() after its checks: the kernel's strips on the CPU, or one thread per ray on the device. */
  void
  CastOnKernel(const glm::dvec3 & viewDirection, const VisibilityRequest & request, VisibilityResult & result,
               itk::ProcessObject * filter) const;

  DeviceChoice                      m_Device;
  mutable DeviceChoice              m_DeviceUsed;
  const VolumeType *                m_Volume = nullptr;
  const VolumeType *                m_GradientMagnitude = nullptr;
  VolumeGeometry                    m_Geometry;
  EmptySpaceMap                     m_EmptySpace;
  Classification                    m_Classification;
  BinLayout                         m_Layout;
  const std::vector<std::uint8_t> * m_Slots = nullptr;
  double                            m_RaySpacing = 0.0;
  double                            m_SampleDistance = 0.0;
  double                            m_EarlyTermination = 1e-4;
};
} // namespace obscura
#endif
