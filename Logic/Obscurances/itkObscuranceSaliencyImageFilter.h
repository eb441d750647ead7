// SPDX-License-Identifier: BSD-3-Clause
#ifndef itkObscuranceSaliencyImageFilter_h
#define itkObscuranceSaliencyImageFilter_h
#include "itkWholeImageFilter.h"
#include "obscuraFilterDevice.h"
#include "obscuraImageTypes.h"
#include "obscuraObscuranceSaliencyKernel.h"
#include <array>
#include <type_traits>
#include <vector>

namespace itk
{
/** \class ObscuranceSaliencyImageFilter
 * \brief Voxel saliency S(z) = |grad O(z)|, the obscurance gradient by the 4D linear regression of Neumann et al.
 * on a box of half-width Radius voxels of the smallest spacing with inverse-distance weights, scaled to [0, 1]
 * (thesis sec. 5.4, eq. 5.4).
 *
 * With c(k) the physical vector from z to neighbour k and w(k) = 1 / |c(k)|, the weighted least-squares plane
 * O ~ O(z) + g . c has, for the symmetric box, the per-axis solution g_i = sum_k w O(k) c_i(k) / sum_k w c_i(k)^2
 * (index-aligned axes; the magnitude is the same in any rotated frame). The thesis writes the numerators only
 * (A, B, C); with isotropic voxels the denominators are one common constant that the scaling to [0, 1] removes,
 * and with anisotropic voxels they keep the gradient physical (the regression is exact for any linear field on any
 * spacing). On anisotropic grids the box is physical too: along axis i it spans round(Radius min spacing /
 * spacing_i) voxels each side (at least 1), so that it covers the same millimetres on every axis, as the thesis'
 * 5^3 box does on its isotropic volumes; a box of 5 voxels per axis would reach twice as far along an axis of
 * double spacing and smooth the field differently along it (measured against the isotropically sampled field in
 * ObscuranceSaliencyTest). The sum runs over antisymmetric pairs
 * (O(k) - O(-k)), which halves the work and makes a constant field exactly 0. Outside the image the edge voxel is
 * repeated (zero-flux Neumann). The output is divided by its maximum (a field with no variation stays 0), so the
 * whole image is computed in one request. Default radius 2 (5^3 on isotropic volumes, the thesis' choice).
 *
 * The per-voxel pass is the kernel kernels::ObscuranceSaliencyKernel (cuda/kernels/obscuraObscuranceKernel.h, one
 * thread per voxel): on the filter's multi-threader with its work units, progress and abort
 * (obscura::ThreaderExecutor) by default, on the GPU or emulated with SetDevice() given a choice with kernels
 * (obscuraFilterDevice.h). Every voxel is computed independently, so the output is bit-identical for any number of
 * work units and any device; the scaling by the maximum is this filter's.
 * \ingroup Obscura
 */
template <typename TInputImage = obscura::VolumeType, typename TOutputImage = obscura::VolumeType>
class ITK_TEMPLATE_EXPORT ObscuranceSaliencyImageFilter : public WholeImageFilter<TInputImage, TOutputImage>
{
public:
  ITK_DISALLOW_COPY_AND_MOVE(ObscuranceSaliencyImageFilter);

  using Self = ObscuranceSaliencyImageFilter;
  using Superclass = WholeImageFilter<TInputImage, TOutputImage>;
  using Pointer = SmartPointer<Self>;
  using ConstPointer = SmartPointer<const Self>;
  using InputImageType = TInputImage;
  using OutputImageType = TOutputImage;

  static_assert(std::is_same<typename TInputImage::PixelType, float>::value &&
                  std::is_same<typename TOutputImage::PixelType, float>::value && TInputImage::ImageDimension == 3 &&
                  TOutputImage::ImageDimension == 3,
                "ObscuranceSaliencyImageFilter reads and writes float 3D volumes (obscura::VolumeType)");

  itkNewMacro(Self);
  itkTypeMacro(ObscuranceSaliencyImageFilter, WholeImageFilter);

  /** Half-width of the regression box in voxels of the smallest spacing (default 2: 5^3 voxels when isotropic). */
  itkSetMacro(Radius, unsigned int);
  itkGetConstMacro(Radius, unsigned int);
  /** Largest raw gradient magnitude before scaling (units of O per mm). Valid after Update(). */
  itkGetConstMacro(MaximumGradient, double);
  /** The box's half-width in voxels along each index axis. Valid after Update(). */
  std::array<int, 3>
  GetAxisRadius() const
  {
    return m_AxisRadius;
  }
  /** The regression box's antisymmetric pairs and their weights. Valid after Update(). */
  using PairType = obscura::kernels::SaliencyPair;
  const std::vector<PairType> &
  GetPairs() const
  {
    return m_Pairs;
  }
  /** The device of the run (default the CPU threads). */
  itkSetMacro(Device, obscura::DeviceChoice);
  itkGetConstReferenceMacro(Device, obscura::DeviceChoice);
  /** What ran the last Update(): Device, or the CPU with the one-line notice of why its kernels gave way. */
  itkGetConstReferenceMacro(DeviceUsed, obscura::DeviceChoice);

protected:
  ObscuranceSaliencyImageFilter();
  ~ObscuranceSaliencyImageFilter() override = default;
  void
  PrintSelf(std::ostream & os, Indent indent) const override;
  /** The regression box of the input's spacing. */
  void
  BeforeThreadedGenerateData() override;
  /** The scaling by the maximum. */
  void
  AfterThreadedGenerateData() override;
  /** The per-voxel kernel (kernels::RunObscuranceSaliency) on the whole image (the scaling needs the global
   * maximum: WholeImageFilter), on the filter's threads or the device. */
  void
  GenerateData() override;

private:
  using Pair = PairType;
  unsigned int          m_Radius{ 2 };
  double                m_MaximumGradient{ 0.0 };
  double                m_Scale{ 1.0 }; ///< the power of two O ran scaled by (obscura::MagnitudeScale)
  std::array<int, 3>    m_AxisRadius{ { 2, 2, 2 } };
  std::vector<Pair>     m_Pairs;
  obscura::DeviceChoice m_Device;
  obscura::DeviceChoice m_DeviceUsed;
};
} // namespace itk

#ifndef ITK_MANUAL_INSTANTIATION
#  include "itkObscuranceSaliencyImageFilter.hxx"
#endif
#endif
