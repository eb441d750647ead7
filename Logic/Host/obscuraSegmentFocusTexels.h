// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraSegmentFocusTexels_h
#define obscuraSegmentFocusTexels_h
/** \file
 * \brief The voxels of vtkObscuraVolumeIllumination's two segment focus+context textures, in texture layout (x
 * fastest): the focus colours over the context's grey ramp (obscura::FocusColorModulation) and, per voxel, whether it
 * is focus and its distance to the focus in mm (the cutaway's margin).
 * \sa vtkObscuraVolumeIllumination::SetSegmentation */
#include "obscuraImageTypes.h"

#include <array>
#include <map>
#include <vector>

namespace obscura::host
{
/** The focus labels: \a focusLabels, or every non-zero label of \a map when it is empty; obscura::Error for a value
 * that is no label. */
std::vector<int>
FocusSelection(const LabelMapType * map, const std::vector<int> & focusLabels);

/** RGBA bytes (alpha unused: four-byte texels keep every row aligned for the upload) of the segment colours: each
 * focus label's from \a colours, else the categorical palette's in selection order. */
std::vector<unsigned char>
SegmentColourTexels(const VolumeType * volume, const LabelMapType * map, const std::vector<int> & selection,
                    const std::map<int, std::array<double, 3>> & colours);

/** Two floats per voxel: 1 on a focus voxel (else 0), and the distance in mm to the nearest focus voxel (0 inside). */
std::vector<float>
FocusDistanceTexels(const LabelMapType * map, const std::vector<int> & selection);
} // namespace obscura::host
#endif
