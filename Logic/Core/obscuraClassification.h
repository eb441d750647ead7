// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraClassification_h
#define obscuraClassification_h
#include "obscuraTableIndex.h"
#include <cmath>
#include <vector>

namespace obscura
{
/** \brief A transfer function sampled into lookup tables for the ray engines (post-classification).
 *
 * Built by the TransferFunction layer from Slicer-style piecewise functions. Opacities stored here are the
 * opacities per `unitDistance` millimetres (Slicer's scalarOpacityUnitDistance); the engines correct them for their
 * own sample step with OpacityForStep(). When `gradientOpacity` is non-empty the opacity is the product
 * scalarOpacity(s) * gradientOpacity(|grad s|) (Slicer's 2D convention); otherwise no gradient is needed. */
struct Classification
{
  double             scalarMin = 0.0;    ///< value of the first table entry
  double             scalarMax = 1.0;    ///< value of the last table entry
  std::vector<float> rgb;                ///< 3 * n colour entries in [0,1]
  std::vector<float> opacity;            ///< n entries in [0,1], per unitDistance
  double             unitDistance = 1.0; ///< mm (Slicer's scalarOpacityUnitDistance)
  double             gradientMax = 1.0;  ///< |grad| of the last gradient entry (units of intensity per mm)
  std::vector<float> gradientOpacity;    ///< optional, m entries in [0,1]

  std::size_t
  Size() const
  {
    return opacity.size();
  }
  bool
  UsesGradient() const
  {
    return !gradientOpacity.empty();
  }
  /** Index of the table entry for scalar value s (nearest, clamped to the table). */
  std::size_t
  ScalarIndex(double s) const
  {
    const double n1 = static_cast<double>(opacity.size() - 1);
    return kernels::TableIndex((s - scalarMin) / (scalarMax - scalarMin) * n1, opacity.size() - 1);
  }
  std::size_t
  GradientIndex(double g) const
  {
    const double n1 = static_cast<double>(gradientOpacity.size() - 1);
    return kernels::TableIndex(g / gradientMax * n1, gradientOpacity.size() - 1);
  }
  /** ScalarIndex with the division hoisted out of the sample loop: the engines call it for every sample. */
  using ScalarIndexer = kernels::ScalarIndexer;
  ScalarIndexer
  Indexer() const
  {
    return { scalarMin, double(opacity.size() - 1) / (scalarMax - scalarMin), opacity.size() - 1 };
  }

  /** Opacity over a step of `step` mm from an opacity per unitDistance: 1 - (1 - a)^(step / unitDistance). */
  static double
  OpacityForStep(double a, double step, double unitDistance)
  {
    if (a >= 1.0)
      return 1.0;
    if (a <= 0.0)
      return 0.0;
    // log1p/expm1 keep tiny opacities exact where 1 - (1 - a) would cancel.
    return -std::expm1(step / unitDistance * std::log1p(-a));
  }
  /** The whole opacity table corrected for a step (what the engines look up per sample). Double, since the
   * per-step opacities of thin media are small and are multiplied along hundreds of samples. */
  std::vector<double>
  OpacityTableForStep(double step) const
  {
    std::vector<double> out(opacity.size());
    for (std::size_t i = 0; i < opacity.size(); ++i)
      out[i] = OpacityForStep(opacity[i], step, unitDistance);
    return out;
  }
  /** True when no entry has any opacity: nothing can be seen. */
  bool
  FullyTransparent() const
  {
    for (float a : opacity)
      if (a > 0.0f)
        return false;
    return true;
  }
};
} // namespace obscura
#endif
