// SPDX-License-Identifier: BSD-3-Clause
#ifndef itkVolumetricObscuranceImageFilter_hxx
#define itkVolumetricObscuranceImageFilter_hxx
#include "itkVolumetricObscuranceImageFilter.h"
#include "obscuraObscurance.h"
#include "obscuraRayGeometry.h"
#include "obscuraThreaderExecutor.h"
#include "obscuraViewpointSphere.h"
#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

namespace itk
{
template <typename TInputImage, typename TOutputImage>
VolumetricObscuranceImageFilter<TInputImage, TOutputImage>::VolumetricObscuranceImageFilter()
{
  m_AmbientColor.Fill(1.0f);
  this->SetNumberOfRequiredInputs(1);
  this->SetNumberOfRequiredOutputs(1);
  this->SetNthOutput(1, this->MakeOutput(1));
}

template <typename TInputImage, typename TOutputImage>
DataObject::Pointer
VolumetricObscuranceImageFilter<TInputImage, TOutputImage>::MakeOutput(DataObjectPointerArraySizeType idx)
{
  if (idx == 1)
    return ColorImageType::New().GetPointer();
  return Superclass::MakeOutput(idx);
}

template <typename TInputImage, typename TOutputImage>
auto
VolumetricObscuranceImageFilter<TInputImage, TOutputImage>::GetColorOutput() -> ColorImageType *
{
  return dynamic_cast<ColorImageType *>(this->ProcessObject::GetOutput(1));
}

template <typename TInputImage, typename TOutputImage>
double
VolumetricObscuranceImageFilter<TInputImage, TOutputImage>::Rho(RhoEnum rho, double x)
{
  return obscura::kernels::ObscuranceRhoValue(rho, x);
}

template <typename TInputImage, typename TOutputImage>
void
VolumetricObscuranceImageFilter<TInputImage, TOutputImage>::VerifyPreconditions() ITKv5_CONST
{
  Superclass::VerifyPreconditions();
  if (!obscura::ViewpointSphere::IsValidCount(int(m_NumberOfDirections)))
    itkExceptionMacro("NumberOfDirections must be 12, 42, 162, 642 or 2562, not " << m_NumberOfDirections);
  if (!(m_MaximumDistance > 0.0) || !std::isfinite(m_MaximumDistance))
    itkExceptionMacro("MaximumDistance must be positive and finite, not " << m_MaximumDistance);
  if ((m_ColorBleeding || m_Density == DensityEnum::Opacity) && m_Classification.Size() < 2)
    itkExceptionMacro("colour bleeding and opacity density need a classification (transfer function)");
}

template <typename TInputImage, typename TOutputImage>
void
VolumetricObscuranceImageFilter<TInputImage, TOutputImage>::GenerateData()
{
  namespace k = obscura::kernels;
  TOutputImage * output = this->GetOutput();
  output->SetBufferedRegion(output->GetRequestedRegion());
  output->Allocate();
  float * color = nullptr;
  if (m_ColorBleeding)
  {
    ColorImageType * colorOutput = this->GetColorOutput();
    colorOutput->CopyInformation(output);
    colorOutput->SetRegions(output->GetLargestPossibleRegion());
    colorOutput->Allocate();
    color = colorOutput->GetBufferPointer()->GetDataPointer();
  }
  k::ObscuranceGrid       grid;
  k::ObscuranceParameters p;
  std::vector<double>     omega;
  this->KernelInputs(grid, p, omega);
  const float * volume = this->GetInput()->GetBufferPointer();
  auto          onKernels = [&] {
    if (!k::ObscuranceFitsStack(grid, p))
    {
      std::ostringstream why;
      why << "the CUDA obscurance sweep holds " << k::kObscuranceStack << " stack entries, too few for MaximumDistance "
          << m_MaximumDistance;
      throw k::KernelLimit(why.str());
    }
    this->UpdateProgress(0.0f);
    k::Obscurance(obscura::KernelBackendOf(m_Device), grid, p, volume, output->GetBufferPointer(), color);
    this->UpdateProgress(1.0f);
  };
  auto onCpu = [&] {
    // The CPU's stack grows with the lines: any d_max.
    obscura::ThreaderExecutor executor(this);
    k::RunObscurance<k::ObscuranceLineStack>(executor, grid, p, volume, output->GetBufferPointer(), color);
  };
  m_DeviceUsed = obscura::RunKernelsOrCpu(m_Device, "volumetric obscurances", onKernels, onCpu);
}

template <typename TInputImage, typename TOutputImage>
void
VolumetricObscuranceImageFilter<TInputImage, TOutputImage>::KernelInputs(obscura::kernels::ObscuranceGrid &       grid,
                                                                         obscura::kernels::ObscuranceParameters & p,
                                                                         std::vector<double> & omega) const
{
  namespace k = obscura::kernels;
  const obscura::VolumeGeometry geometry = obscura::VolumeGeometry::FromImage(this->GetInput());
  grid.extent = { geometry.size[0], geometry.size[1], geometry.size[2] };
  for (int r = 0; r < 3; ++r)
  {
    grid.spacing[r] = geometry.spacing[r];
    for (int c = 0; c < 3; ++c)
    {
      // glm is column-major: m[c][r] is row r, column c; toPhysical is the transpose of physicalToIndex.
      grid.physicalToIndex[3 * r + c] = geometry.physicalToIndex[c][r];
      grid.toPhysical[3 * r + c] = geometry.physicalToIndex[r][c];
    }
  }
  const obscura::ViewpointSphere sphere{ int(m_NumberOfDirections) };
  omega.clear();
  for (int dir = 0; dir < sphere.Size(); ++dir)
    for (int c = 0; c < 3; ++c)
      omega.push_back(sphere.Direction(dir)[c]);
  p.directions = sphere.Size();
  p.omega = omega.data();
  p.dmax = m_MaximumDistance * std::min({ geometry.spacing.x, geometry.spacing.y, geometry.spacing.z });
  p.rho = m_Rho;
  p.hemisphere = m_Domain == DomainEnum::Hemisphere;
  p.opacityDensity = m_Density == DensityEnum::Opacity;
  p.color = m_ColorBleeding;
  for (int c = 0; c < 3; ++c)
    p.ambient[c] = std::clamp(double(m_AmbientColor[c]), 0.0, 1.0);
  if (m_Classification.Size() >= 2)
  {
    const auto indexer = m_Classification.Indexer();
    p.indexer = { indexer.minimum, indexer.scale, indexer.last };
    p.opacity = m_Classification.opacity.data();
    p.rgb = m_Classification.rgb.data();
    p.tableSize = m_Classification.Size();
  }
}

template <typename TInputImage, typename TOutputImage>
void
VolumetricObscuranceImageFilter<TInputImage, TOutputImage>::PrintSelf(std::ostream & os, Indent indent) const
{
  Superclass::PrintSelf(os, indent);
  os << indent << "NumberOfDirections: " << m_NumberOfDirections << std::endl;
  os << indent << "MaximumDistance: " << m_MaximumDistance << std::endl;
  os << indent << "Rho: " << m_Rho << std::endl;
  os << indent << "Density: " << m_Density << std::endl;
  os << indent << "Domain: " << m_Domain << std::endl;
  os << indent << "ColorBleeding: " << m_ColorBleeding << std::endl;
  os << indent << "AmbientColor: " << m_AmbientColor << std::endl;
  os << indent << "TransferFunctionEntries: " << m_Classification.Size() << std::endl;
  os << indent << "Device: " << (m_Device.label.empty() ? obscura::CpuLabel() : m_Device.label) << std::endl;
  os << indent << "DeviceUsed: " << m_DeviceUsed << std::endl;
}
} // namespace itk
#endif
