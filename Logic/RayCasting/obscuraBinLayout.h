// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraBinLayout_h
#define obscuraBinLayout_h
#include "obscuraBinIndex.h"

namespace obscura
{
/** \brief How a sample falls into a bin of the channel V -> B (thesis sec. 8.3.1, 8.4.1.1, 8.4.1.2): the one bin
 * layout of both visibility casters (per-bin visibility vis(b|v) and the optimiser's coverage e_b).
 *
 * intensity bin = floor((v - intensityLow) / intensityWidth) clamped to [0, intensityBins); with gradientBins > 1
 * the bin is intensity bin * gradientBins + floor(|grad| / gradientWidth) (clamped); with slotCount > 1 (a mask)
 * it is offset by slot * intensityBins * gradientBins, the slot being the nearest voxel's entry of the slot map:
 * the thesis' mask bit generalised to several segments. Data with its own levels (integers, or a scale slope) use
 * intensityLow = min - step/2 and intensityWidth = step, so that every level is the centre of its own bin. */
struct BinLayout
{
  /** `bins` equal intensity bins over [minimum, maximum] (and one gradient bin, one slot). */
  static BinLayout
  Uniform(double minimum, double maximum, int bins)
  {
    BinLayout layout;
    layout.intensityBins = bins;
    layout.intensityLow = minimum;
    layout.intensityWidth = (maximum - minimum) / bins;
    return layout;
  }

  int    intensityBins = 256;
  double intensityLow = 0.0, intensityWidth = 1.0 / 256.0;
  int    gradientBins = 1;
  double gradientWidth = 1.0;
  int    slotCount = 1;

  int
  BinCount() const
  {
    return intensityBins * gradientBins * slotCount;
  }
  int
  IntensityBin(double v) const
  {
    return Clamp((v - intensityLow) / intensityWidth, intensityBins);
  }
  int
  GradientBin(double g) const
  {
    return Clamp(g / gradientWidth, gradientBins);
  }
  int
  Bin(double v, double g, int slot) const
  {
    return (slot * intensityBins + IntensityBin(v)) * gradientBins + (gradientBins > 1 ? GradientBin(g) : 0);
  }
  /** Centre of a bin's intensity interval and of its gradient interval. */
  double
  IntensityCentre(int bin) const
  {
    return intensityLow + ((bin / gradientBins) % intensityBins + 0.5) * intensityWidth;
  }
  double
  GradientCentre(int bin) const
  {
    return (bin % gradientBins + 0.5) * gradientWidth;
  }
  int
  Slot(int bin) const
  {
    return bin / (gradientBins * intensityBins);
  }
  /** floor(t) clamped to [0, n) (kernels::BinIndex, the visibility kernels' too). */
  static int
  Clamp(double t, int n)
  {
    return kernels::BinIndex(t, n);
  }
};

} // namespace obscura
#endif
