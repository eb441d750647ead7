// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraSlotClassification_h
#define obscuraSlotClassification_h
#include "obscuraClassification.h"
#include "obscuraTransferFunction.h"

#include <vector>

namespace obscura
{
/** \brief An augmented transfer function (thesis sec. 8.4.1.2: a voxel of slot s maps to value + s * span, slot s
 * owning [low + s * span, low + (s + 1) * span)) split into one classification per slot over the plain volume's
 * range [volumeMin, volumeMax], for VolumeRenderer::SetSlots.
 *
 * Slot s's classification maps a plain value v to augmented(v + s * span) wherever v + s * span lies between the
 * first and the last node the slot owns; beyond them it holds the end node's value (as the design's own bins clamp
 * a value to the slot's first or last bin) instead of blending towards the neighbouring slot's nodes, which is the
 * augmented volume's border artefact again. The scalar opacity and the colour are split so, each on its own nodes;
 * a function with no node in a slot is evaluated as augmented(v + s * span) there. Gradient opacity, unit distance
 * and everything else are shared by every slot. Tables have 4096 entries, as BuildClassification()'s default.
 * Throws obscura::Error("SlotClassifications", ...) unless slotCount >= 1, span > 0, volumeMin < volumeMax (all
 * finite) and [volumeMin, volumeMax] lies within slot 0's [low, low + span]. */
std::vector<Classification>
SlotClassifications(const TransferFunction & augmented, int slotCount, double low, double span, double volumeMin,
                    double volumeMax);
} // namespace obscura
#endif
