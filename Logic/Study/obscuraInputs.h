// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraInputs_h
#define obscuraInputs_h
#include "obscuraClassification.h"
#include "obscuraImageTypes.h"
#include "obscuraResults.h" // FormatNumber
#include "obscuraSegmentation.h"
#include "obscuraTransferFunction.h"
#include <cstdint>
#include <string>
#include <vector>

namespace obscura
{
/** \brief A preset name (e.g. "MR-Brain") or a Slicer .vp.json path. */
TransferFunction
LoadTransferFunction(const std::string & presetOrPath);
bool
IsPresetName(const std::string & presetOrPath);

/** \brief Samples a transfer function over the volume's intensity range. A function that leaves the whole range
 * transparent is an obscura::Error naming it and the volume (nothing could be seen or measured). */
Classification
ClassifyVolume(const TransferFunction & tf, const VolumeType * volume, const std::string & tfName,
               const std::string & volumeName);

/** Every non-zero label value a label map holds, ascending. */
std::vector<unsigned short>
LabelsPresent(const LabelMapType * labels);

/** \brief A mask on the volume's grid: reads a label map or .seg.nrrd, resamples it (nearest neighbour), resolves
 * the segment selection (names or values; empty: every segment of its table, or every non-zero label) and checks
 * that it overlaps the volume. With `table`, also its label table, holding every selected label (a label the file's
 * table lacks is added by value, without a colour). */
LabelMapType::Pointer
LoadMask(const std::string & path, const std::string & segments, const VolumeType * volume,
         std::vector<unsigned short> & selection, LabelTable * table = nullptr);

/** The least share of a mask's selected voxels that must lie in the study's object for the mask to belong to it. */
constexpr double kMinimumMaskShareInObject = 0.8;

/** \brief Refuses a mask that does not belong to the study: one whose selected segments (on the volume's grid)
 * lie mostly outside the volume's object (its non-background voxels, obscuraBackground.h), as an atlas in another
 * space or of another subject does (the MNI atlas on a head CT). An obscura::Error naming both files and the share
 * when under kMinimumMaskShareInObject of the selected voxels are in the object; returns that share otherwise. A
 * volume without a detected background (object everywhere) accepts any mask that overlaps it. */
double
CheckMaskInObject(const LabelMapType * labels, const std::vector<unsigned short> & selection,
                  const std::vector<std::uint8_t> & object, const std::string & maskPath,
                  const std::string & volumePath);
} // namespace obscura
#endif
