// SPDX-License-Identifier: BSD-3-Clause
#ifndef itkVoxelVisibilityImageFilter_h
#define itkVoxelVisibilityImageFilter_h
#include "itkWholeImageFilter.h"
#include "obscuraVisibilityRayCaster.h"

namespace itk
{
/** \class VoxelVisibilityImageFilter
 * \brief Per-voxel visibility vis(z|v) of a volume seen from one viewpoint (thesis sec. 2.9, 3.3).
 *
 * Casts parallel rays from the viewpoint direction towards the volume centre, composites the classified samples
 * front to back and splats each sample's contribution alpha_i * T_i onto its 8 neighbouring voxels with trilinear
 * weights (obscura::VisibilityRayCaster). The output has the input's geometry; its voxel values sum to the
 * energy absorbed from all rays (GetTotalEnergy()). This is the building block of the visibility channel
 * V -> Z: p(z|v) = vis(z|v) / vis(v) with vis(v) the total energy.
 *
 * The input must be a float volume (obscura::VolumeType). An optional second input, the gradient magnitude, is
 * required only by a transfer function with gradient opacity.
 *
 * Multi-threaded on the filter's multi-threader with its number of work units (the ray caster is given the
 * filter: it reports the filter's progress over its two strip phases and stops on AbortGenerateData); the output
 * is bit-identical for any number of work units.
 * \ingroup Obscura
 */
template <typename TInputImage = obscura::VolumeType, typename TOutputImage = obscura::AccumulatorImageType>
class ITK_TEMPLATE_EXPORT VoxelVisibilityImageFilter : public WholeImageFilter<TInputImage, TOutputImage>
{
public:
  ITK_DISALLOW_COPY_AND_MOVE(VoxelVisibilityImageFilter);

  using Self = VoxelVisibilityImageFilter;
  using Superclass = WholeImageFilter<TInputImage, TOutputImage>;
  using Pointer = SmartPointer<Self>;
  using ConstPointer = SmartPointer<const Self>;
  using InputImageType = TInputImage;
  using OutputImageType = TOutputImage;
  using VectorType = Vector<double, 3>;

  static_assert(std::is_same<typename TInputImage::PixelType, float>::value && TInputImage::ImageDimension == 3,
                "VoxelVisibilityImageFilter samples float 3D volumes (obscura::VolumeType)");

  itkNewMacro(Self);
  itkTypeMacro(VoxelVisibilityImageFilter, WholeImageFilter);

  /** Direction from the volume centre towards the viewer, in physical space. */
  itkSetMacro(ViewDirection, VectorType);
  itkGetConstMacro(ViewDirection, VectorType);
  /** Millimetres between rays (0: the smallest voxel spacing). */
  itkSetMacro(RaySpacing, double);
  itkGetConstMacro(RaySpacing, double);
  /** Millimetres between samples (0: half the smallest voxel spacing). */
  itkSetMacro(SampleDistance, double);
  itkGetConstMacro(SampleDistance, double);
  itkSetMacro(EarlyTerminationTransparency, double);
  itkGetConstMacro(EarlyTerminationTransparency, double);
  /** Sum of vis(z|v) over all rays, i.e. vis(v). Valid after Update(). */
  itkGetConstMacro(TotalEnergy, double);

  void
  SetClassification(const obscura::Classification & c)
  {
    m_Classification = c;
    this->Modified();
  }
  const obscura::Classification &
  GetClassification() const
  {
    return m_Classification;
  }

  void
  SetGradientMagnitudeImage(const TInputImage * g)
  {
    this->SetNthInput(1, const_cast<TInputImage *>(g));
  }
  const TInputImage *
  GetGradientMagnitudeImage() const
  {
    return dynamic_cast<const TInputImage *>(this->ProcessObject::GetInput(1));
  }

  /** The device of the run (default the CPU threads): with kernels, the cast runs the visibility
   * kernel (obscura::VisibilityRayCaster::SetDevice), vis(z|v) within its fixed-point bound of the CPU's. */
  itkSetMacro(Device, obscura::DeviceChoice);
  itkGetConstReferenceMacro(Device, obscura::DeviceChoice);

protected:
  VoxelVisibilityImageFilter();
  ~VoxelVisibilityImageFilter() override = default;
  void
  PrintSelf(std::ostream & os, Indent indent) const override;
  /** Every ray may cross any voxel: the whole input is needed (WholeImageFilter). The ray engine runs its own loops
   * (strips of rays), to which the filter lends its threader, work units, progress and abort. */
  void
  GenerateData() override;

private:
  VectorType              m_ViewDirection;
  double                  m_RaySpacing{ 0.0 };
  double                  m_SampleDistance{ 0.0 };
  double                  m_EarlyTerminationTransparency{ 1e-4 };
  double                  m_TotalEnergy{ 0.0 };
  obscura::Classification m_Classification;
  obscura::DeviceChoice   m_Device;
};
} // namespace itk

#ifndef ITK_MANUAL_INSTANTIATION
#  include "itkVoxelVisibilityImageFilter.hxx"
#endif
#endif
