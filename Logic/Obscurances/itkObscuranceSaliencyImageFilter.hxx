// SPDX-License-Identifier: BSD-3-Clause
#ifndef itkObscuranceSaliencyImageFilter_hxx
#define itkObscuranceSaliencyImageFilter_hxx
#include "itkObscuranceSaliencyImageFilter.h"
#include "obscuraMagnitudeScale.h"
#include "obscuraObscurance.h"
#include "obscuraThreaderExecutor.h"
#include <algorithm>
#include <cmath>

namespace itk
{
template <typename TInputImage, typename TOutputImage>
ObscuranceSaliencyImageFilter<TInputImage, TOutputImage>::ObscuranceSaliencyImageFilter()
{
  this->SetNumberOfRequiredInputs(1);
}

template <typename TInputImage, typename TOutputImage>
void
ObscuranceSaliencyImageFilter<TInputImage, TOutputImage>::BeforeThreadedGenerateData()
{
  if (m_Radius < 1)
    itkExceptionMacro("Radius must be at least 1");
  const auto   spacing = this->GetInput()->GetSpacing();
  const double minSpacing = std::min({ spacing[0], spacing[1], spacing[2] });
  // The same physical half-width on every axis: Radius voxels of the smallest spacing, in whole voxels (at least 1).
  for (int i = 0; i < 3; ++i)
    m_AxisRadius[i] = std::max(1, int(std::lround(m_Radius * minSpacing / spacing[i])));
  const int * r = m_AxisRadius.data();
  // Denominators sum_k w c_i^2 over the whole box, then the half box k > 0 (lexicographic) as pairs (k, -k).
  double norm[3] = { 0.0, 0.0, 0.0 };
  for (int z = -r[2]; z <= r[2]; ++z)
    for (int y = -r[1]; y <= r[1]; ++y)
      for (int x = -r[0]; x <= r[0]; ++x)
      {
        const double c[3] = { x * spacing[0], y * spacing[1], z * spacing[2] };
        const double len = std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
        if (len > 0.0)
          for (int i = 0; i < 3; ++i)
            norm[i] += c[i] * c[i] / len;
      }
  m_Pairs.clear();
  for (int z = -r[2]; z <= r[2]; ++z)
    for (int y = -r[1]; y <= r[1]; ++y)
      for (int x = -r[0]; x <= r[0]; ++x)
      {
        if (!(z > 0 || (z == 0 && (y > 0 || (y == 0 && x > 0)))))
          continue;
        const double c[3] = { x * spacing[0], y * spacing[1], z * spacing[2] };
        const double w = 1.0 / std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
        m_Pairs.push_back({ x, y, z, w * c[0] / norm[0], w * c[1] / norm[1], w * c[2] / norm[2] });
      }
}

template <typename TInputImage, typename TOutputImage>
void
ObscuranceSaliencyImageFilter<TInputImage, TOutputImage>::GenerateData()
{
  namespace k = obscura::kernels;
  this->AllocateOutputs();
  this->BeforeThreadedGenerateData();
  const auto &     size = this->GetInput()->GetLargestPossibleRegion().GetSize();
  const k::Extent3 extent{ int(size[0]), int(size[1]), int(size[2]) };
  const float *    in = this->GetInput()->GetBufferPointer();
  float *          out = this->GetOutput()->GetBufferPointer();
  // The raw |grad O| is stored in float: O beyond 2^100 (whose gradient over fine spacings overflows) or below 2^-64
  // (denormals) runs scaled by a power of two, which the division by the maximum removes exactly.
  std::vector<float> scaled;
  m_Scale = obscura::MagnitudeScale(in, extent.Count(), 100);
  if (m_Scale != 1.0)
    in = obscura::ScaledCopy(in, extent.Count(), m_Scale, scaled);
  auto onKernels = [&] {
    this->UpdateProgress(0.0f);
    k::ObscuranceSaliency(
      obscura::KernelBackendOf(m_Device), extent, m_AxisRadius.data(), m_Pairs.data(), int(m_Pairs.size()), in, out);
  };
  auto onCpu = [&] {
    obscura::ThreaderExecutor executor(this);
    k::RunObscuranceSaliency(executor, extent, m_AxisRadius.data(), m_Pairs.data(), int(m_Pairs.size()), in, out);
  };
  m_DeviceUsed = obscura::RunKernelsOrCpu(m_Device, "obscurance saliency", onKernels, onCpu);
  this->AfterThreadedGenerateData();
  this->UpdateProgress(1.0f);
}

template <typename TInputImage, typename TOutputImage>
void
ObscuranceSaliencyImageFilter<TInputImage, TOutputImage>::AfterThreadedGenerateData()
{
  TOutputImage *    output = this->GetOutput();
  auto *            out = output->GetBufferPointer();
  const std::size_t n = output->GetBufferedRegion().GetNumberOfPixels();
  double            maximum = 0.0; // of the finite gradients: a non-finite O keeps its own boxes non-finite only
  for (std::size_t i = 0; i < n; ++i)
    maximum = std::isfinite(out[i]) ? std::max(maximum, double(out[i])) : maximum;
  m_MaximumGradient = maximum / m_Scale;
  if (maximum > 0.0)
    for (std::size_t i = 0; i < n; ++i)
      out[i] = static_cast<typename TOutputImage::PixelType>(double(out[i]) / maximum);
}

template <typename TInputImage, typename TOutputImage>
void
ObscuranceSaliencyImageFilter<TInputImage, TOutputImage>::PrintSelf(std::ostream & os, Indent indent) const
{
  Superclass::PrintSelf(os, indent);
  os << indent << "Radius: " << m_Radius << std::endl;
  os << indent << "AxisRadius: " << m_AxisRadius[0] << " " << m_AxisRadius[1] << " " << m_AxisRadius[2] << std::endl;
  os << indent << "MaximumGradient: " << m_MaximumGradient << std::endl;
}
} // namespace itk
#endif
