// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraSegmentation_h
#define obscuraSegmentation_h
#include "obscuraImageTypes.h"

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace obscura
{
/** \brief Where a segment's colour came from. */
enum class SegmentColorSource
{
  None,         ///< no colour: a text table read alone (ReadLabelTable()), or a table built by hand
  Segmentation, ///< the .seg.nrrd's own Segment<N>_Color
  LookupTable,  ///< the binary colour table beside the label map (MRIcron's <atlas>.nii.lut), entry = label value
  Palette       ///< made up: CategoricalPalette(), by the segment's rank in label order
};

/** \brief One named segment of a label map. */
struct Segment
{
  std::string    name;
  unsigned short label{ 0 };
  /** RGB in 0..1, when the source gave one (Slicer's Segment<N>_Color); WriteSegmentation() makes one up if not.
   * ReadSegmentation() gives every segment one (see AssignSegmentColors()). */
  std::optional<std::array<double, 3>> color;
  SegmentColorSource                   colorSource{ SegmentColorSource::None };
};

/** \brief The segments a label map defines, in file order; \a source names the file for error messages. */
struct LabelTable
{
  std::vector<Segment> segments;
  std::string          source;
};

/** \brief A label map with its table. */
struct Segmentation
{
  LabelMapType::Pointer labelMap;
  LabelTable            table;
};

/** \brief Reads a label table: a Slicer .seg.nrrd header, or a text table as shipped with atlases (<atlas>.nii.txt).
 *
 * Text tables have one segment a line, "<value> <name> [anything else]" separated by blanks or tabs; empty lines
 * and lines starting with '#' are skipped, and so is value 0, which is background in a label map (JHU's tables
 * list it as "Unclassified"). For a .seg.nrrd the Segment<N>_Name / _LabelValue / _Layer / _Color keys are read
 * from the NRRD header (no voxels are read); a missing _LabelValue means N+1, the convention of the Slicer
 * versions that did not write it. Only single-layer segmentations are supported: a 4D (multi-layer) one, or
 * segments on a layer other than 0, are a clear error, since overlapping segments cannot be one label map.
 * Malformed lines, duplicate values and an empty table are errors. */
LabelTable
ReadLabelTable(const std::string & path);

/** \brief Reads a label map and its table: the header of a .seg.nrrd, or else a sidecar text table next to the
 * file ("<file>.txt", or for "<name>.gz" also "<name>.txt", as <atlas>.nii.gz with <atlas>.nii.txt). Without a table,
 * one segment named "Label_<value>" is made for each non-zero value present, so selection by value still works.
 * Every segment then gets a colour by AssignSegmentColors() with the colour table FindLookupTable() finds. */
Segmentation
ReadSegmentation(const std::string & path);

/** \brief Reads a binary colour table as MRIcron ships beside its atlases (<atlas>.nii.lut) and ImageJ reads: exactly
 * 768 bytes, 256 red bytes, then 256 green, then 256 blue; entry i (scaled to 0..1) is the colour of label i.
 * Entry 0 is the background's (white in MRIcron's atlas tables) and is not a segment colour. Any other size, or
 * a file that cannot be read, is an obscura::Error naming the file. */
std::array<std::array<double, 3>, 256>
ReadLookupTable(const std::string & path);

/** \brief The colour table beside a label map: "<file>.lut", or for "<name>.gz" also "<name>.lut" (<atlas>.nii.gz
 * with <atlas>.nii.lut, the sidecar rule of the text tables); "" when there is none. */
std::string
FindLookupTable(const std::string & labelMapPath);

/** \brief The fixed categorical palette of made-up segment colours: Okabe and Ito's colour-blind-safe set
 * (orange, sky blue, bluish green, yellow, blue, vermillion, reddish purple) without its black, which would vanish
 * in a dark render and is no colour against a grey context. */
const std::vector<std::array<double, 3>> &
CategoricalPalette();

/** \brief Gives every segment of \a table a colour, keeping the ones it has (a .seg.nrrd's own): else entry
 * <label> of the colour table \a lookupTable (a path, "" for none; labels above 255 are not in it), else the
 * palette colour of the segment's rank among all the table's segments in label order, so that the colours do not
 * depend on the order of the file's lines and repeat only every CategoricalPalette().size() labels. Each
 * colourless segment's colorSource says which rule gave its colour. A bad table file is an obscura::Error. */
void
AssignSegmentColors(LabelTable & table, const std::string & lookupTable);

/** \brief Writes a Slicer-compatible single-layer .seg.nrrd, atomically (see WriteImage()).
 *
 * Each segment of \a table gets Segment<N>_ID, _Name, _LabelValue, _Layer (0), _Color and _Extent (its bounding
 * box in voxel indices, "0 -1 0 -1 0 -1" when empty) plus the Segmentation_* keys Slicer expects, so that the
 * file loads in Slicer as a segmentation and reads back with ReadLabelTable(). Segments without a color get a
 * deterministic one from their label; made-up colours (none, or SegmentColorSource::Palette) are written with
 * _ColorAutoGenerated 1. \a path must end in .seg.nrrd. */
void
WriteSegmentation(const LabelMapType * labelMap, const LabelTable & table, const std::string & path);

/** \brief Resolves a segment selection: a comma list of label values or names ("37,38",
 * "Hippocampus_L,Hippocampus_R", or both mixed). Names are case-sensitive; blanks around items are ignored.
 * Returns the distinct label values in the order given. An empty spec, an unknown name or a value that is not in
 * the table is an error naming the table file and listing a few valid names. */
std::vector<unsigned short>
SelectSegments(const LabelTable & table, const std::string & spec);

/** \brief Resamples \a mask onto the voxel grid of \a volume (origin, spacing, direction and size), by nearest
 * neighbour so that labels are never blended into labels that do not exist. The two are matched in physical space
 * (identity transform): a mask defined on a different grid (an atlas at 1 mm for a 0.5 mm volume, a flipped
 * axis) lands where it belongs. Voxels of the volume outside the mask get 0; a mask already on the volume's grid
 * comes back identical (grid points map onto voxel centres). */
LabelMapType::Pointer
ResampleLabelMapToVolume(const LabelMapType * mask, const VolumeType * volume);

/** \brief Checks that a selection of a resampled mask is usable: an empty \a selection, or one of which no voxel
 * lies in the volume, is an error naming \a maskPath ("does not overlap the volume") rather than a silently empty
 * rendering. Returns the number of selected voxels. */
std::size_t
CheckMaskOverlap(const LabelMapType * resampled, const std::vector<unsigned short> & selection,
                 const std::string & maskPath);
} // namespace obscura
#endif
