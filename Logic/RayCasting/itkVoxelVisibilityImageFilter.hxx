// SPDX-License-Identifier: BSD-3-Clause
#ifndef itkVoxelVisibilityImageFilter_hxx
#define itkVoxelVisibilityImageFilter_hxx
#include "itkVoxelVisibilityImageFilter.h"
#include "itkImageAlgorithm.h"
#include <algorithm>

namespace itk
{
template <typename TInputImage, typename TOutputImage>
VoxelVisibilityImageFilter<TInputImage, TOutputImage>::VoxelVisibilityImageFilter()
{
  m_ViewDirection.Fill(0.0);
  m_ViewDirection[2] = 1.0;
  this->SetNumberOfRequiredInputs(1);
}

template <typename TInputImage, typename TOutputImage>
void
VoxelVisibilityImageFilter<TInputImage, TOutputImage>::GenerateData()
{
  const TInputImage * input = this->GetInput();
  TOutputImage *      output = this->GetOutput();
  output->SetBufferedRegion(output->GetRequestedRegion());
  output->Allocate();

  // The engine runs its loops for this filter (the filter passed through, rather than progress at stage
  // granularity): the empty-space map and both strip phases on this filter's threader with its number of work
  // units, the phases reporting this filter's progress (half each) and stopping on AbortGenerateData.
  obscura::VisibilityRayCaster caster;
  caster.SetVolume(input, this);
  if (const auto * gm = dynamic_cast<const TInputImage *>(this->ProcessObject::GetInput(1)))
    caster.SetGradientMagnitude(gm);
  caster.SetClassification(m_Classification);
  caster.SetRaySpacing(m_RaySpacing);
  caster.SetSampleDistance(m_SampleDistance);
  caster.SetEarlyTerminationTransparency(m_EarlyTerminationTransparency);
  caster.SetDevice(m_Device);
  obscura::VisibilityRequest request;
  request.voxelVisibility = true;
  const obscura::VisibilityResult result =
    caster.Cast(glm::dvec3(m_ViewDirection[0], m_ViewDirection[1], m_ViewDirection[2]), request, this);
  m_TotalEnergy = result.totalEnergy;
  using OutputPixelType = typename TOutputImage::PixelType;
  std::transform(result.voxelVisibility.begin(),
                 result.voxelVisibility.end(),
                 output->GetBufferPointer(),
                 [](double v) { return static_cast<OutputPixelType>(v); });
}

template <typename TInputImage, typename TOutputImage>
void
VoxelVisibilityImageFilter<TInputImage, TOutputImage>::PrintSelf(std::ostream & os, Indent indent) const
{
  Superclass::PrintSelf(os, indent);
  os << indent << "ViewDirection: " << m_ViewDirection << std::endl;
  os << indent << "RaySpacing: " << m_RaySpacing << std::endl;
  os << indent << "SampleDistance: " << m_SampleDistance << std::endl;
  os << indent << "EarlyTerminationTransparency: " << m_EarlyTerminationTransparency << std::endl;
  os << indent << "TransferFunctionEntries: " << m_Classification.Size() << std::endl;
  os << indent << "TotalEnergy: " << m_TotalEnergy << std::endl;
  os << indent << "Device: " << (m_Device.kernels ? m_Device.label : obscura::CpuLabel()) << std::endl;
}
} // namespace itk
#endif
