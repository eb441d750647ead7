// SPDX-License-Identifier: BSD-3-Clause
#ifndef itkSeparableNeighborhoodImageFilter_h
#define itkSeparableNeighborhoodImageFilter_h
#include "itkWholeImageFilter.h"
#include "obscuraFilterDevice.h"
#include "obscuraFilterThreading.h"
#include "obscuraHugePageAllocator.h"
#include "obscuraSeparableParameters.h"
#include "obscuraSeparableKernel.h"
#include <type_traits>
#include <vector>

namespace itk
{
/** \class SeparableNeighborhoodImageFilter
 * \brief Base of Obscura's separable filters over a (2R+1)^3 neighbourhood: the radius, in voxels or in
 * millimetres, and the pipeline contract they share.
 *
 * The radius is per axis in voxels (SetRadius), as the thesis states it (sec. 6.4.1, 7.3.2), or a physical radius
 * (SetRadiusInMillimetres, > 0 takes precedence) turned into the nearest whole number of voxels on each axis of the
 * input's spacing, so that on a non-cubic grid the neighbourhood is the same size in mm on every axis.
 *
 * The passes run along whole lines, so the filter asks for, and produces, the largest possible region
 * (WholeImageFilter); the output keeps the input's origin, spacing and direction. Subclasses run the family's
 * kernels (cuda/kernels/obscuraSeparableKernel.h, obscuraAmbientOcclusionKernel.h) in GenerateData on the
 * filter's multi-threader (obscura::ThreaderExecutor), with its number of work units, reporting its progress and
 * stopped by AbortGenerateData.
 *
 * With SetDevice() given a choice with kernels (obscuraFilterDevice.h), GenerateData runs the same kernels on that
 * device instead (cuda/obscuraSeparable.h, cuda/obscuraAmbientOcclusion.h), bit-identical to the threads (the AO
 * estimate within one float rounding on a GPU); inputs whose pixels do not convert to float exactly (32-bit
 * integers, double) stay on the threads. The CPU path is the default.
 * \ingroup Obscura
 */
template <typename TInputImage, typename TOutputImage>
class ITK_TEMPLATE_EXPORT SeparableNeighborhoodImageFilter : public WholeImageFilter<TInputImage, TOutputImage>
{
public:
  ITK_DISALLOW_COPY_AND_MOVE(SeparableNeighborhoodImageFilter);

  using Self = SeparableNeighborhoodImageFilter;
  using Superclass = WholeImageFilter<TInputImage, TOutputImage>;
  using Pointer = SmartPointer<Self>;
  using ConstPointer = SmartPointer<const Self>;
  using InputImageType = TInputImage;
  using OutputImageType = TOutputImage;
  static constexpr unsigned int ImageDimension = TInputImage::ImageDimension;
  using RadiusType = Size<ImageDimension>;

  static_assert(ImageDimension == 3 && TOutputImage::ImageDimension == 3, "Obscura's separable filters are 3D");

  itkTypeMacro(SeparableNeighborhoodImageFilter, WholeImageFilter);

  /** Radius in voxels per axis (default 1). */
  itkSetMacro(Radius, RadiusType);
  itkGetConstReferenceMacro(Radius, RadiusType);
  void
  SetRadius(SizeValueType r)
  {
    RadiusType radius;
    radius.Fill(r);
    this->SetRadius(radius);
  }
  /** Radius in millimetres; when > 0 it replaces the voxel radius (rounded to voxels per axis). */
  itkSetMacro(RadiusInMillimetres, double);
  itkGetConstMacro(RadiusInMillimetres, double);

  /** The device of the run (default the CPU threads). */
  void
  SetDevice(const obscura::DeviceChoice & device)
  {
    m_Device = device;
    this->Modified();
  }
  const obscura::DeviceChoice &
  GetDevice() const
  {
    return m_Device;
  }
  /** What ran the last Update(): GetDevice(), or the CPU with the one-line notice of why its kernels gave way. */
  const obscura::DeviceChoice &
  GetDeviceUsed() const
  {
    return m_DeviceUsed;
  }

  /** The radius in voxels the filter uses for \p image (for the input: GetEffectiveRadius(GetInput())). */
  RadiusType
  GetEffectiveRadius(const ImageBase<ImageDimension> * image) const
  {
    if (m_RadiusInMillimetres > 0.0 && image)
      return obscura::separable::RadiusFromMillimetres<RadiusType>(image->GetSpacing(), m_RadiusInMillimetres);
    return m_Radius;
  }

protected:
  SeparableNeighborhoodImageFilter() { m_Radius.Fill(1); }
  ~SeparableNeighborhoodImageFilter() override = default;

  void
  PrintSelf(std::ostream & os, Indent indent) const override
  {
    Superclass::PrintSelf(os, indent);
    os << indent << "Radius: " << m_Radius << std::endl;
    os << indent << "RadiusInMillimetres: " << m_RadiusInMillimetres << std::endl;
    os << indent << "Device: " << (m_Device.kernels ? m_Device.label : obscura::CpuLabel()) << std::endl;
  }

  /** Whether GenerateData runs the kernels on the device: it has them and the input's pixels become float exactly
   * (the device takes float; on the threads the moments read each pixel as double). */
  bool
  UseKernels() const
  {
    using Pixel = typename TInputImage::PixelType;
    constexpr bool exact = std::is_same<Pixel, float>::value || (std::is_integral<Pixel>::value && sizeof(Pixel) <= 2);
    return exact && m_Device.kernels;
  }
  /** GenerateData's switch: `onKernels` when UseKernels(), else (or when the kernels fail under `auto`)
   * `onCpu`, which writes every output afresh (obscura::RunKernelsOrCpu); records GetDeviceUsed(). */
  template <class OnKernels, class OnCpu>
  void
  RunOnDevice(const std::string & stage, OnKernels && onKernels, OnCpu && onCpu)
  {
    m_DeviceUsed =
      obscura::RunKernelsOrCpu(UseKernels() ? m_Device : obscura::CpuChoice(m_Device), stage, onKernels, onCpu);
  }
  /** Records a pass that has no kernel: GetDeviceUsed() is the CPU. */
  void
  RanOnCpu()
  {
    m_DeviceUsed = obscura::CpuChoice(m_Device);
  }
  /** The input's voxels as float for the kernels: its buffer, or a converted copy in \p copy. */
  static const float *
  KernelInput(const TInputImage * input, std::vector<float> & copy)
  {
    if constexpr (std::is_same<typename TInputImage::PixelType, float>::value)
      return input->GetBufferPointer();
    const std::size_t n = input->GetLargestPossibleRegion().GetNumberOfPixels();
    copy.assign(input->GetBufferPointer(), input->GetBufferPointer() + n);
    return copy.data();
  }
  static obscura::kernels::Extent3
  KernelExtent(const TInputImage * input)
  {
    const auto size = input->GetLargestPossibleRegion().GetSize();
    return { static_cast<int>(size[0]), static_cast<int>(size[1]), static_cast<int>(size[2]) };
  }
  static void
  KernelRadius(const RadiusType & radius, int out[3])
  {
    for (unsigned int d = 0; d < 3; ++d)
      out[d] = static_cast<int>(radius[d]);
  }
  /** Allocates output \p i over the largest possible region, in huge pages where the system offers them (the
   * passes write every voxel; on 4 KiB pages the first-touch faults cost as much as a pass). */
  TOutputImage *
  AllocateOutput(unsigned int i)
  {
    TOutputImage * out = this->GetOutput(i);
    out->SetBufferedRegion(out->GetLargestPossibleRegion());
    out->Allocate();
    obscura::AdviseHugePages(out->GetBufferPointer(),
                             out->GetPixelContainer()->Size() * sizeof(typename TOutputImage::PixelType));
    return out;
  }

private:
  RadiusType            m_Radius;
  double                m_RadiusInMillimetres{ 0.0 };
  obscura::DeviceChoice m_Device;
  obscura::DeviceChoice m_DeviceUsed;
};
} // namespace itk
#endif
