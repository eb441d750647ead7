// SPDX-License-Identifier: BSD-3-Clause
#ifndef itkBoxMeanVarianceImageFilter_hxx
#define itkBoxMeanVarianceImageFilter_hxx
#include "itkBoxMeanVarianceImageFilter.h"
#include "obscuraSeparable.h"
#include "obscuraMagnitudeScale.h"
#include "obscuraThreaderExecutor.h"

namespace itk
{
template <typename TInputImage, typename TOutputImage>
void
BoxMeanVarianceImageFilter<TInputImage, TOutputImage>::GenerateData()
{
  const TInputImage * input = this->GetInput();
  float *             meanOut = this->AllocateOutput(0)->GetBufferPointer();
  float *             varOut = nullptr;
  if (m_ComputeVariance)
    varOut = this->AllocateOutput(1)->GetBufferPointer();
  else // an empty output rather than a stale one
  {
    this->GetOutput(1)->SetBufferedRegion(typename TOutputImage::RegionType());
    this->GetOutput(1)->Allocate();
  }
  int radius[3];
  this->KernelRadius(this->GetEffectiveRadius(input), radius);
  const auto         extent = this->KernelExtent(input);
  std::vector<float> copy;
  // Beyond 2^61 the squares (and the float xy-box variance, the mean's float deviation) overflow, below 2^-64 they
  // underflow: the passes then run on the volume scaled by a power of two (MagnitudeScale), and the outputs are
  // scaled back, the variance saturated at FLT_MAX.
  using Pixel = typename TInputImage::PixelType;
  const std::size_t  n = extent.Count();
  const Pixel *      voxels = input->GetBufferPointer();
  const double       scale = obscura::MagnitudeScale(voxels, n, 61);
  std::vector<Pixel> scaled;
  if (scale != 1.0)
    voxels = obscura::ScaledCopy(voxels, n, scale, scaled);
  auto onKernels = [&] {
    const float * volume = this->KernelInput(input, copy);
    if constexpr (std::is_same<Pixel, float>::value)
      volume = voxels; // the kernels run on float pixels only
    obscura::kernels::BoxMeanVariance(
      obscura::KernelBackendOf(this->GetDevice()), extent, volume, radius, meanOut, varOut);
  };
  this->RunOnDevice("box mean and variance", onKernels, [&] {
    obscura::ThreaderExecutor ex(this);
    ex.ShareProgress(0.0f, 1.0f, obscura::kernels::kBoxMomentsLaunches);
    obscura::kernels::RunBoxMeanVariance(ex, extent, voxels, radius, meanOut, varOut);
  });
  for (std::size_t i = 0; scale != 1.0 && i < n; ++i)
  {
    meanOut[i] = obscura::Unscaled(meanOut[i], scale);
    if (varOut)
      varOut[i] = obscura::Unscaled(varOut[i] / scale, scale);
  }
}
} // namespace itk
#endif
