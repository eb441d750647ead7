// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraSlotClassification.h"
#include "obscuraError.h"

#include <cmath>
#include <sstream>

namespace obscura
{
namespace
{
/** The nodes slot s owns, moved onto the plain axis; all nodes moved when it owns none. */
template <class TPoint>
std::vector<TPoint>
SlotNodes(const std::vector<TPoint> & nodes, double lo, double hi, double shift)
{
  std::vector<TPoint> own;
  for (const TPoint & p : nodes)
    if (p.x >= lo && p.x < hi)
      own.push_back(p);
  if (own.empty())
    own = nodes;
  for (TPoint & p : own)
    p.x -= shift;
  return own;
}
} // namespace

std::vector<Classification>
SlotClassifications(const TransferFunction & augmented, int slotCount, double low, double span, double volumeMin,
                    double volumeMax)
{
  auto fail = [&](const std::string & what) {
    std::ostringstream text;
    text << what << " (slotCount " << slotCount << ", low " << low << ", span " << span << ", volume range ["
         << volumeMin << ", " << volumeMax << "])";
    throw Error("SlotClassifications", text.str());
  };
  if (slotCount < 1)
    fail("needs at least one slot");
  if (!(std::isfinite(low) && std::isfinite(span) && span > 0.0))
    fail("the slot span must be finite and positive");
  if (!(std::isfinite(volumeMin) && std::isfinite(volumeMax) && volumeMin < volumeMax))
    fail("the volume range must be a finite increasing interval");
  // Rounding of low + s * span must not move a slot's first node (at its start) out of it, nor pull the next slot's
  // in: the design's nodes change 1e-9 of a span below a slot's end.
  const double tolerance = 1e-11 * span;
  if (volumeMin < low - tolerance || volumeMax > low + span + tolerance)
    fail("the volume range must lie within slot 0's interval [low, low + span]");
  std::vector<Classification> out;
  for (int s = 0; s < slotCount; ++s)
  {
    const double     shift = s * span, lo = low + shift - tolerance, hi = low + shift + span - tolerance;
    TransferFunction slot = augmented;
    slot.SetScalarOpacityPoints(SlotNodes(augmented.GetScalarOpacityPoints(), lo, hi, shift));
    slot.SetColorPoints(SlotNodes(augmented.GetColorPoints(), lo, hi, shift));
    out.push_back(slot.BuildClassification(volumeMin, volumeMax));
  }
  return out;
}
} // namespace obscura
