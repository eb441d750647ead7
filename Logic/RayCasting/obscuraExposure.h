// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraExposure_h
#define obscuraExposure_h

#include "obscuraRayGeometry.h"
#include <cstdint>
#include <vector>

namespace obscura
{
/** \file
 * Data-driven settings of the effects whose brightness the thesis leaves to a user's slider: the obscurance
 * remap's `high` (sec. 5.5.1) and the stipple density factor f (eq. 7.6). Both are read on the exposed surface
 * of what the render shows, the voxels a camera outside can see, not on the whole volume (whose air and interior
 * would decide them). */

/** The exposed surface: voxels set in `shown` (one byte per voxel, buffer order) with a 6-neighbour not set or on
 * the volume's border. Throws obscura::Error when the size is not the voxel count. */
std::vector<std::uint8_t>
ExposedSurface(const VolumeGeometry & geometry, const std::vector<std::uint8_t> & shown);

/** The q-quantile (0 <= q <= 1; the sorted values' element floor(q (n - 1))) of `values` over the voxels set in
 * `voxels`; NaN when none is set. Exact and order-independent (a selection, not a histogram). */
double
QuantileOver(const float * values, const std::vector<std::uint8_t> & voxels, double q);

/** The obscurance remap's high for eq. 5.5: the lower quartile of the obscurance on the exposed surface. Eq. 5.5
 * has no ambient term, so an obscurance below 1 on an open surface dims it: the hemisphere form (thesis eq. 5.1,
 * the default) gives an open flat surface 1, but a real surface is rarely flat (its lower quartile is well below 1
 * on CT and MR studies alike), and the sphere mean (--domain sphere) gives a flat one about 0.5. With high at the
 * lower quartile (low 0: O' = min(1, O / high)) three quarters of the exposed surface are lit as Blinn-Phong lights
 * them and the most obscured quarter, the creases, darkens in proportion to its obscurance. 1 (no remap) when the
 * surface is empty or that quartile is not positive. */
double
ObscuranceHighFromSurface(const float * obscurance, const std::vector<std::uint8_t> & surface);

/** Eq. 7.6's density factor f for which the expected share of white samples on the exposed surface,
 * mean over it of P(white) = 1 if n >= t else min(1, f n), equals `coverage` (0 < coverage < 1), with n the
 * normalised |ΔD| and t the threshold. That share is continuous and non-decreasing in f: bisection to a relative
 * 1e-12. Returns f >= 0 (0 when the threshold alone whitens enough); when even f -> infinity (every sample with n > 0
 * white) stays below `coverage`, the largest useful f, 1 / (smallest positive n); 1 when the surface is empty. Throws
 * obscura::Error for a coverage outside (0, 1). */
double
StippleDensityForCoverage(const float * importance, const std::vector<std::uint8_t> & surface, double threshold,
                          double coverage);
} // namespace obscura

#endif
