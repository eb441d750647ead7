// SPDX-License-Identifier: BSD-3-Clause
#ifndef itkClampedGaussianImageFilter_hxx
#define itkClampedGaussianImageFilter_hxx
#include "itkClampedGaussianImageFilter.h"
#include "obscuraSeparable.h"
#include "obscuraThreaderExecutor.h"

namespace itk
{
template <typename TInputImage, typename TOutputImage>
void
ClampedGaussianImageFilter<TInputImage, TOutputImage>::GenerateData()
{
  const TInputImage * input = this->GetInput();
  TOutputImage *      output = this->AllocateOutput(0);
  const RadiusType    r = this->GetEffectiveRadius(input);
  using obscura::separable::GaussianHalfKernel;
  const std::vector<float> kx = GaussianHalfKernel(r[0]), ky = GaussianHalfKernel(r[1]), kz = GaussianHalfKernel(r[2]);
  const float * const      half[3] = { kx.data(), ky.data(), kz.data() };
  std::vector<float>       copy;
  int                      radius[3];
  this->KernelRadius(r, radius);
  const auto    extent = this->KernelExtent(input);
  const float * volume = this->KernelInput(input, copy); // exact: the passes take each voxel as float
  auto          onKernels = [&] {
    obscura::kernels::ClampedGaussian(obscura::KernelBackendOf(this->GetDevice()),
                                      extent,
                                      volume,
                                      half,
                                      radius,
                                      m_SubtractInput,
                                      output->GetBufferPointer());
  };
  this->RunOnDevice("clamped Gaussian", onKernels, [&] {
    obscura::ThreaderExecutor ex(this);
    ex.ShareProgress(0.0f, 1.0f, obscura::kernels::ClampedGaussianLaunches(radius));
    obscura::kernels::RunClampedGaussian(ex, extent, volume, half, radius, m_SubtractInput, output->GetBufferPointer());
  });
}

template <typename TInputImage, typename TOutputImage>
void
ClampedGaussianImageFilter<TInputImage, TOutputImage>::PrintSelf(std::ostream & os, Indent indent) const
{
  Superclass::PrintSelf(os, indent);
  os << indent << "SubtractInput: " << m_SubtractInput << std::endl;
}
} // namespace itk
#endif
