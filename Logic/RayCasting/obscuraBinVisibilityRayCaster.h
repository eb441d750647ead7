// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraBinVisibilityRayCaster_h
#define obscuraBinVisibilityRayCaster_h
#include "obscuraBinLayout.h"
#include "obscuraBinVisibilityKernel.h"
#include "obscuraFilterDevice.h"
#include "obscuraImageTypes.h"
#include "obscuraRayGeometry.h"
#include <cstdint>
#include <vector>

namespace obscura
{
/** \brief The visibility ray caster of the transfer-function optimiser: per-bin coverage e_b for an opacity per bin.
 *
 * The opacity of a sample is the opacity of its bin (post-classification of the trilinearly interpolated intensity
 * and gradient magnitude, nearest-voxel slot), as a renderer applying the transfer function would see it; alpha is
 * the opacity per sample step. Front-to-back compositing gives the sample the visibility alpha_b * T, so the
 * visibility of bin b from the viewpoint is vis(b|v) = alpha_b * e_b with e_b = sum of T over its samples: the
 * factor e_i of eq. 8.17. Only e_b is accumulated: it is what the gradient needs when alpha_b = 0 (p_b / alpha_b =
 * e_b / E stays finite, so a bin can leave zero), and vis(b|v) follows from it. No per-voxel output.
 *
 * Geometry as VisibilityRayCaster: parallel rays `raySpacing` mm apart over the bounding sphere's disc, samples on
 * a global depth grid `sampleDistance` mm apart, early termination below a transparency.
 *
 * The bins a ray's samples fall in do not depend on the opacities, and an optimiser casts the same viewpoints at
 * every iteration: CacheBins() keeps them (16 bits a sample) so that a cast from a cached direction only
 * composites, with the same arithmetic in the same order, hence the same result bit for bit.
 *
 * One source for every device (cuda/kernels/obscuraBinVisibilityKernel.h): on the CPU (the default) the kernel's
 * blocks of rows of rays run on ITK's threader (ThreaderExecutor), from the cache or walking the volume, their
 * partial sums reduced in block order, so results are bit-identical for any thread count; rays may be of any
 * length. With a device choice that has kernels (SetDevice), Cast() runs the kernel one thread per ray instead (the
 * cache is not used there; rays of up to 8192 samples): energy, maximum energy and samples are the same bits;
 * coverage and occlusion are 128-bit fixed-point sums within kernels::FixedPointSumBound(). */
class BinVisibilityRayCaster
{
public:
  struct Result
  {
    std::vector<double> coverage; ///< e_b: sum of the transparency in front of each sample of bin b
    /** With weights w: O_b = sum over samples l of bin b of sum over the samples m behind l on its ray of
     * w_b(m) vis_m. Then d(sum_j w_j vis(j|v))/d alpha_b = w_b e_b - O_b / (1 - alpha_b): the exact derivative
     * with the occlusion that the thesis' eq. 8.18 neglects (reverse mode along each ray). */
    std::vector<double> occlusion;
    double              energy = 0.0;        ///< E = sum over rays of the absorbed energy (1 - final transparency)
    double              maximumEnergy = 0.0; ///< E_max: rays that meet at least one sample (each absorbs 1 when opaque)
    std::size_t         samples = 0;
  };

  /** Every setter of what the samples' bins depend on drops the cache. */
  void
  SetVolume(const VolumeType * volume);
  /** Needed when layout.gradientBins > 1. */
  void
  SetGradientMagnitude(const VolumeType * gradient)
  {
    m_Gradient = gradient;
    ClearCache();
  }
  /** Slot per voxel (0..slotCount-1) on the volume's grid; needed when layout.slotCount > 1. */
  void
  SetSlots(const std::vector<std::uint8_t> * slots)
  {
    m_Slots = slots;
    ClearCache();
  }
  void
  SetLayout(const BinLayout & layout)
  {
    m_Layout = layout;
    ClearCache();
  }
  const BinLayout &
  GetLayout() const
  {
    return m_Layout;
  }
  /** Millimetres between rays; 0 (default) the smallest voxel spacing. */
  void
  SetRaySpacing(double mm)
  {
    m_RaySpacing = mm;
    ClearCache();
  }
  /** Millimetres between samples; 0 (default) the smallest voxel spacing. */
  void
  SetSampleDistance(double mm)
  {
    m_SampleDistance = mm;
    ClearCache();
  }
  /** A ray stops below this transparency (default 1e-12, far below what a renderer keeps: a hidden bin must keep
   * a coverage e_b > 0, or its gradient vanishes and the optimiser can never uncover it). */
  void
  SetEarlyTerminationTransparency(double t)
  {
    m_EarlyTermination = t;
  }
  double
  GetRaySpacing() const
  {
    return m_RaySpacing > 0.0 ? m_RaySpacing : m_Geometry.MinSpacing();
  }
  double
  GetSampleDistance() const
  {
    return m_SampleDistance > 0.0 ? m_SampleDistance : m_Geometry.MinSpacing();
  }
  const VolumeGeometry &
  GetGeometry() const
  {
    return m_Geometry;
  }

  /** Where Cast() runs: the kernel's blocks on the CPU threads (default) or one thread per ray (device.kernels). */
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
  /** The kernel's parameters for a cast from this direction (`largestWeight`, the largest |w_b| of the adjoint,
   * sizes the occlusion's fixed-point scale). */
  kernels::BinCastParameters
  PrepareKernelCast(const glm::dvec3 & viewDirection, double largestWeight = 0.0) const;

  /** Casts one viewpoint (direction from the centre towards the viewer) with `alpha[b]` per sample step; with
   * `weights` (one per bin) also the occlusion sums of the adjoint (Result::occlusion). */
  void
  Cast(const glm::dvec3 & viewDirection, const std::vector<double> & alpha, Result & result,
       const std::vector<double> * weights = nullptr) const;

  /** Walks the rays of these directions once and keeps every sample's bin, until the cache would pass
   * `maximumBytes` (the directions after that are walked at each cast). No cache when the bins do not fit 16
   * bits. Set the volume, layout, gradient, slots and spacings first. */
  void
  CacheBins(const std::vector<glm::dvec3> & directions, std::size_t maximumBytes = std::size_t(1) << 30);
  void
  ClearCache();
  std::size_t
  CachedBytes() const
  {
    return m_CachedBytes;
  }
  std::size_t
  CachedDirections() const
  {
    return m_Cache.size();
  }

private:
  /** The bins of one block's rays (those that meet a sample), front to back, one ray after the other. */
  struct BlockBins
  {
    std::vector<std::uint16_t> bins;
    std::vector<std::size_t>   rayEnds;
  };
  struct CachedDirection
  {
    glm::dvec3             direction;
    std::vector<BlockBins> blocks;
  };
  /** Throws for a missing volume, gradient or slot map. */
  void
  CheckInputs() const;
  /** The volume, gradient magnitude and slot map as the kernel takes them. */
  kernels::BinCastArrays
  VolumeArrays() const;
  /** The kernel's inputs and the result's sums (sized here). */
  kernels::BinCastArrays
  CastArrays(const std::vector<double> & alpha, const std::vector<double> * weights, Result & result) const;
  /** Every sample's bin of every ray of a direction, block by block. */
  std::vector<BlockBins>
  RecordBins(const kernels::BinCastParameters & p) const;
  /** The cache's blocks of this direction; empty when it is not cached. */
  std::vector<kernels::CachedBinBlock>
  CachedBlocks(const glm::dvec3 & viewDirection) const;

  void
  CastOnKernel(const glm::dvec3 & viewDirection, const std::vector<double> & alpha, Result & result,
               const std::vector<double> * weights) const;

  DeviceChoice                      m_Device;
  mutable DeviceChoice              m_DeviceUsed;
  std::vector<CachedDirection>      m_Cache;
  std::size_t                       m_CachedBytes = 0;
  const VolumeType *                m_Volume = nullptr;
  const VolumeType *                m_Gradient = nullptr;
  const std::vector<std::uint8_t> * m_Slots = nullptr;
  VolumeGeometry                    m_Geometry;
  BinLayout                         m_Layout;
  double                            m_RaySpacing = 0.0, m_SampleDistance = 0.0, m_EarlyTermination = 1e-12;
};
} // namespace obscura
#endif
