// SPDX-License-Identifier: BSD-3-Clause
#ifndef itkVisibilityChannelImageFilter_hxx
#define itkVisibilityChannelImageFilter_hxx
#include "itkVisibilityChannelImageFilter.h"

namespace itk
{
template <typename TInputImage, typename TOutputImage>
VisibilityChannelImageFilter<TInputImage, TOutputImage>::VisibilityChannelImageFilter()
{
  this->SetNumberOfRequiredInputs(1);
  this->SetNumberOfRequiredOutputs(3);
  this->SetNthOutput(1, this->MakeOutput(1));
  this->SetNthOutput(2, this->MakeOutput(2));
}

template <typename TInputImage, typename TOutputImage>
DataObject::Pointer
VisibilityChannelImageFilter<TInputImage, TOutputImage>::MakeOutput(DataObjectPointerArraySizeType idx)
{
  if (idx == 2)
    return RGBImageType::New().GetPointer();
  return TOutputImage::New().GetPointer();
}

template <typename TInputImage, typename TOutputImage>
std::vector<glm::dvec3>
VisibilityChannelImageFilter<TInputImage, TOutputImage>::GetViewpointDirections() const
{
  return m_Viewpoints.empty() ? obscura::ViewpointSphere(m_NumberOfViewpoints).Directions() : m_Viewpoints;
}

template <typename TInputImage, typename TOutputImage>
void
VisibilityChannelImageFilter<TInputImage, TOutputImage>::GenerateData()
{
  const TInputImage * input = this->GetInput();
  // The engines run their loops for this filter (passed through, rather than progress per viewpoint only): every
  // loop on this filter's threader with its number of work units, each viewpoint's cast a share of this filter's
  // progress that stops on AbortGenerateData.
  obscura::VisibilityRayCaster caster;
  caster.SetVolume(input, this);
  caster.SetClassification(m_Classification);
  caster.SetRaySpacing(m_RaySpacing);
  caster.SetSampleDistance(m_SampleDistance);
  // Every viewpoint's cast reads the volume: uploaded once for them all.
  const obscura::DeviceChoice device = obscura::WithDeviceContext(m_Device);
  obscura::DeviceKeep         keptVolume;
  keptVolume.Keep(device, input);
  caster.SetDevice(device);

  obscura::VisibilityChannel channel;
  channel.SetCaster(&caster);
  const std::vector<glm::dvec3> views = this->GetViewpointDirections();
  channel.SetViewpoints(views);
  channel.SetViewpointColors(m_Colors);
  if (const auto * labels = dynamic_cast<const LabelImageType *>(this->ProcessObject::GetInput(1)))
    channel.SetMask(labels, m_Selection);
  if (const auto * focus = dynamic_cast<const LabelImageType *>(this->ProcessObject::GetInput(2)))
    channel.SetFocus(focus, m_FocusSelection);
  obscura::ChannelRequest request;
  request.colorAmbientOcclusion = m_ComputeColorAmbientOcclusion;
  request.viewpointEntropy = m_ComputeViewpointEntropy;
  request.viewpointInformation = m_ComputeViewpointInformation;
  channel.Compute(request, {}, this); // the engine reports this filter's progress (a share per viewpoint cast)
  m_Measures = channel.Measures();
  m_FocusMeasures = channel.FocusMeasures();
  m_MutualInformation = channel.MutualInformation();
  m_MaximumVoxelInformation = channel.MaximumVoxelInformation();

  auto fill = [&](auto * out, auto && values) {
    out->CopyInformation(input); // the pipeline's own output objects: allocated in place
    out->SetRegions(input->GetLargestPossibleRegion());
    out->Allocate();
    std::copy(values.begin(), values.end(), out->GetBufferPointer());
  };
  using OutputPixel = typename TOutputImage::PixelType;
  std::vector<OutputPixel> vomi(channel.VoxelInformation().begin(), channel.VoxelInformation().end());
  fill(this->GetOutput(0), vomi);
  if (m_ComputeAmbientOcclusion)
    fill(this->GetAmbientOcclusionOutput(), channel.AmbientOcclusion());
  if (m_ComputeColorAmbientOcclusion)
  {
    RGBImageType * cao = this->GetColorAmbientOcclusionOutput();
    cao->CopyInformation(input);
    cao->SetRegions(input->GetLargestPossibleRegion());
    cao->Allocate();
    std::copy(
      channel.ColorAmbientOcclusion().begin(), channel.ColorAmbientOcclusion().end(), &cao->GetBufferPointer()[0][0]);
  }
}

template <typename TInputImage, typename TOutputImage>
void
VisibilityChannelImageFilter<TInputImage, TOutputImage>::PrintSelf(std::ostream & os, Indent indent) const
{
  Superclass::PrintSelf(os, indent);
  os << indent << "NumberOfViewpoints: " << m_NumberOfViewpoints << " (given directions: " << m_Viewpoints.size() << ")"
     << std::endl;
  os << indent << "RaySpacing: " << m_RaySpacing << std::endl;
  os << indent << "SampleDistance: " << m_SampleDistance << std::endl;
  os << indent << "ComputeAmbientOcclusion: " << m_ComputeAmbientOcclusion << std::endl;
  os << indent << "ComputeColorAmbientOcclusion: " << m_ComputeColorAmbientOcclusion << std::endl;
  os << indent << "ComputeViewpointEntropy: " << m_ComputeViewpointEntropy << std::endl;
  os << indent << "ComputeViewpointInformation: " << m_ComputeViewpointInformation << std::endl;
  os << indent << "TransferFunctionEntries: " << m_Classification.Size() << std::endl;
  os << indent << "ViewpointColors: " << m_Colors.size() << std::endl;
  os << indent << "MaskSelection: " << m_Selection.size() << " labels" << std::endl;
  os << indent << "FocusSelection: " << m_FocusSelection.size() << " labels" << std::endl;
  os << indent << "Device: " << (m_Device.kernels ? m_Device.label : obscura::CpuLabel()) << std::endl;
  os << indent << "MutualInformation: " << m_MutualInformation << std::endl;
  os << indent << "MaximumVoxelInformation: " << m_MaximumVoxelInformation << std::endl;
}
} // namespace itk
#endif
