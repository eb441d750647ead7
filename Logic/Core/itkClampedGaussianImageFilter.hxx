// SPDX-License-Identifier: BSD-3-Clause
#ifndef itkClampedGaussianImageFilter_hxx
#define itkClampedGaussianImageFilter_hxx
#include "itkClampedGaussianImageFilter.h"
#include "obscuraSeparable.h"
#include "obscuraMagnitudeScale.h"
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
  // Beyond 2^125 the pair sums w_k (a_k + b_k) overflow float, below 2^-64 the products lose the denormals' bits:
  // the passes then run on the volume scaled by a power of two (MagnitudeScale) and the output is scaled back
  // (saturated at +-FLT_MAX: G*V - V may lie beyond float).
  const std::size_t  n = extent.Count();
  const double       scale = obscura::MagnitudeScale(volume, n, 125);
  std::vector<float> scaled;
  if (scale != 1.0)
    volume = obscura::ScaledCopy(volume, n, scale, scaled);
  auto onKernels = [&] {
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
  float * out = output->GetBufferPointer();
  for (std::size_t i = 0; scale != 1.0 && i < n; ++i)
    out[i] = obscura::Unscaled(out[i], scale);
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
