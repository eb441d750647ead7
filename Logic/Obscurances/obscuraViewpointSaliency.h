// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraViewpointSaliency_h
#define obscuraViewpointSaliency_h
#include "obscuraClassification.h"
#include "obscuraImageTypes.h"
#include "obscuraViewpointSphere.h"
#include <functional>
#include <vector>

namespace obscura
{
/** \brief Viewpoint saliency S(v) = sum_z S(z) vis(z|v) over a viewpoint sphere (thesis sec. 5.5.2, eq. 5.6).
 *
 * vis(z|v) comes from obscura::VisibilityRayCaster (default ray spacing and sample distance). The "per unit area"
 * variant divides S(v) by the projected area of what the viewer sees: sum over rays of (1 - transparency left) *
 * raySpacing^2, in mm^2 (an opaque object counts its silhouette, a translucent one its absorbed share). */
struct ViewpointSaliency
{
  std::vector<double> saliency;        ///< S(v), one per viewpoint
  std::vector<double> projectedArea;   ///< mm^2
  std::vector<double> saliencyPerArea; ///< S(v) / area (0 where nothing is seen)
  int                 mostSalient = 0, leastSalient = 0, mostSalientPerArea = 0; ///< lowest index on ties
};

/** Casts every viewpoint of `sphere`; `saliency` must be on the grid of `volume`. `gradientMagnitude` is needed only
 * for a classification with gradient opacity. `progress(done, total)` is called after each viewpoint. */
ViewpointSaliency
ComputeViewpointSaliency(const VolumeType * volume, const Classification & classification, const VolumeType * saliency,
                         const ViewpointSphere & sphere, const VolumeType * gradientMagnitude = nullptr,
                         const std::function<void(int, int)> & progress = {});
} // namespace obscura
#endif
