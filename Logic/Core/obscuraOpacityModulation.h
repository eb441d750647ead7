// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraOpacityModulation_h
#define obscuraOpacityModulation_h
#include "obscuraImageTypes.h"
#include <algorithm>
#include <cmath>
#include <functional>

namespace obscura
{
/** \brief The thresholded opacity factor the thesis uses twice: focus+context by normalised VOMI (eq. 3.9) and
 * opacity modulation by normalised |ΔD| (eq. 7.5): k_l x if x < t_l, k_h x if x > t_h, else 1. */
inline float
ThresholdedOpacityFactor(float x, double tl, double th, double kl, double kh)
{
  if (x < tl)
    return static_cast<float>(kl * x);
  if (x > th)
    return static_cast<float>(kh * x);
  return 1.0f;
}

/** \brief Saliency-driven opacity (thesis sec. 5.5.2, fig. 5.7): voxels below `threshold` become transparent; above
 * it the factor rises linearly from 1 at the threshold to `gain` at saliency 1 (gain 1 keeps the opacity of the
 * salient voxels, gain 2 doubles it for the most salient). A threshold of 1 keeps only saliency 1, at `gain`. */
inline float
SaliencyOpacityFactor(float saliency, double threshold, double gain)
{
  if (saliency < threshold)
    return 0.0f;
  if (threshold >= 1.0)
    return static_cast<float>(gain);
  return static_cast<float>(1.0 + (gain - 1.0) * (std::min(1.0, double(saliency)) - threshold) / (1.0 - threshold));
}

/** \brief A volume f(v) of another on its grid (an opacity factor, a normalised copy). */
inline VolumeType::Pointer
MapVolume(const VolumeType * in, const std::function<float(float)> & f)
{
  auto out = VolumeType::New();
  out->CopyInformation(in);
  out->SetRegions(in->GetLargestPossibleRegion());
  out->Allocate();
  const float *     src = in->GetBufferPointer();
  float *           dst = out->GetBufferPointer();
  const std::size_t n = in->GetLargestPossibleRegion().GetNumberOfPixels();
  std::transform(src, src + n, dst, f);
  return out;
}

/** \brief |v| / max |v| in [0, 1] (the thesis' normalised absolute spatial importance). A volume of zeros, where
 * nothing stands out, stays zero rather than dividing by zero; NaNs are treated as 0. */
inline VolumeType::Pointer
NormalizedAbsolute(const VolumeType * in)
{
  const float *     src = in->GetBufferPointer();
  const std::size_t n = in->GetLargestPossibleRegion().GetNumberOfPixels();
  float             peak = 0.0f;
  for (std::size_t i = 0; i < n; ++i)
    peak = std::max(peak, std::abs(src[i])); // std::max(peak, NaN) keeps peak
  const float scale = peak > 0.0f ? 1.0f / peak : 0.0f;
  return MapVolume(in, [scale](float v) { return std::isnan(v) ? 0.0f : std::min(1.0f, std::abs(v) * scale); });
}
} // namespace obscura
#endif
