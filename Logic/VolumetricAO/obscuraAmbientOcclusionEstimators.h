// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraAmbientOcclusionEstimators_h
#define obscuraAmbientOcclusionEstimators_h
/** \file
 * \brief Per-voxel estimators of volumetric ambient occlusion VAO(p) = Pr[v <= v_p] (thesis sec. 6.3, eq. 6.4)
 * from box statistics of the neighbourhood, and the variance opacity factor of eq. 6.13.
 *
 * All return a value in [0, 1] and never NaN, whatever their (finite) inputs: flat neighbourhoods, E[v] at v_min
 * or v_max, zero variance, moments a rounding outside their range.
 *
 * Ties. Eq. 6.4 counts a neighbour whose value equals v_p as unoccluded (eps(0) = 1), and so does every
 * estimator at its point masses: a flat neighbourhood gives 1, the Gaussian of variance 0 is the step
 * [v_p >= mean]. Real data put a point mass at one value (CT air, MRI background), where a continuous estimate
 * is far off: t^beta gives 0 at v_p = v_min while the count gives the share of tied neighbours. TieMass carries
 * the exact share p0 of the box at one value b (a separable box mean of [v == b]); the CDF reconstruction and the
 * Gaussian then estimate the mixture p0 [b <= v_p] + (1 - p0) F_rest(v_p), F_rest fitted to the moments of the
 * other voxels. For t^beta these include the rest's own lower and upper ends (the box minimum and maximum without
 * the tied voxels): with the box minimum, which is b itself, as its lower end, F_rest spans [b, v_max] although no
 * rest voxel lies near b, and its beta and t are those of the wrong interval. Penner's Chebyshev estimate is kept
 * as published (the thesis' baseline). */
#include "obscuraAmbientOcclusionKernel.h"

namespace obscura
{
// One source for the filter and the kernels: the estimators are the kernels' own functions (both compilers build
// them), so the CPU path and the emulated launch compute the same bits (cuda/kernels/obscuraAmbientOcclusionKernel.h).

/** The share of a point mass and the rest's ends (TieMass in the kernel header: the fields and their meaning). */
using kernels::TieMass;
/** Winitzki's approximation of erf (eqs. 6.10-6.11), relative error below 4e-4; +-1 beyond |x| = 8. */
using kernels::WinitzkiErf;
/** (a) CDF reconstruction t^beta (eqs. 6.5-6.8), with the tie mass of the file comment. */
using kernels::CdfReconstructionOcclusion;
/** (b) Gaussian CDF from E[v] and the variance (eq. 6.9), erf by Winitzki (eq. 6.10) or erf. */
using kernels::GaussianOcclusion;
/** (c) Penner's variance occlusion: one-sided Chebyshev (Cantelli) bound, v_p <= E[v] counted unoccluded. */
using kernels::ChebyshevOcclusion;
/** The factor min(sigma^2 / sigma^2_max, 1) of eq. 6.13 (alpha' = alpha * factor); 1 when sigma^2_max <= 0. */
using kernels::VarianceOpacityFactor;
} // namespace obscura
#endif
