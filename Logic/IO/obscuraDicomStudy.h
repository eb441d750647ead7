// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraDicomStudy_h
#define obscuraDicomStudy_h
#include "obscuraImageTypes.h"

#include <string>
#include <vector>

namespace obscura
{
struct VolumeReadNotes; // obscuraVolumeIO.h

/** \brief One DICOM series of a study, as listed by ListDicomSeries(). */
struct DicomSeriesInfo
{
  std::string uid;             ///< SeriesInstanceUID (0020,000E)
  std::string modality;        ///< Modality (0008,0060), e.g. "CT"
  std::string description;     ///< SeriesDescription (0008,103E), may be empty
  int         sliceCount{ 0 }; ///< number of image files of the series
  /** Every file has ImagePositionPatient (0020,0032) and ImageOrientationPatient (0020,0037). */
  bool hasGeometry{ false };
  /** hasGeometry and all slices share one orientation: a candidate volume (a 3-plane localizer is not). */
  bool                     singleOrientation{ false };
  std::vector<std::string> files; ///< the series' files, sorted by name (not by position)
};

/** \brief Lists the image series of a DICOM study: \a path is a directory (scanned recursively) or a DICOMDIR.
 *
 * For a DICOMDIR the folder that holds it is scanned rather than the DICOMDIR records: those records are often
 * stale or partial (media written by hand, files added later), while the files themselves are the truth; the
 * listing is thus the same as for the folder. Non-DICOM files and DICOM files that are no images (a DICOMDIR, a
 * file without SeriesInstanceUID) are skipped. Series are sorted by UID so that the listing is deterministic.
 * Throws "<path>: no DICOM images found" when nothing is left. */
std::vector<DicomSeriesInfo>
ListDicomSeries(const std::string & path);

/** \brief Reads one series of a DICOM study as a float32 volume in LPS, with the rescale slope/intercept applied
 * (CT in HU).
 *
 * \a uid selects the series; an unknown UID is an error that lists the available ones. By default the largest
 * series with a single slice orientation is read (ties: smallest UID), which skips scouts and 3-plane localizers.
 * Slices are sorted by their position along the slice normal (row cosines x column cosines), so the volume's
 * origin is the lowest slice, its direction the cosines and its third spacing the median gap between slices.
 * Bits Stored, High Bit and Pixel Representation (e.g. signed 12-bit CT) are honoured by GDCM.
 *
 * A regular series (slice positions within 0.1 degree of the normal, every gap within max(0.01 mm, 1%) of the
 * median: DS values carry few digits) is the slices stacked as they are. A gantry-tilted or unevenly spaced series
 * is regularised, as 3D Slicer's acquisition geometry regularisation and dcm2niix's tilt correction do: resampled
 * onto the grid with the slices' row, column and normal as its axes, their pixel spacing in-plane, the median gap
 * along the normal, and an extent that covers every slice. Each voxel is interpolated linearly between the two
 * acquired slices around it along the normal, each sampled bilinearly at the voxel's (sheared) in-plane position;
 * voxels outside the acquired slab (beyond the last slice or a slice's edge) get the series' minimum value. The
 * one-line notice ("<path>: series <uid>: regularised ...", with the tilt, the min/median/max gaps and the largest
 * displacement) is printed on stderr and returned in \a notes, which also receives the figures for any series.
 *
 * Refused, with a one-line error naming \a path and the series UID: a series of one slice, missing geometry,
 * mixed orientations, duplicate positions, a tilt over 30 degrees, and a gap over twice the median (a missing
 * stretch or a second stack: interpolating across it would invent the data of a volume a clinician looks at). */
VolumeType::Pointer
ReadDicomSeries(const std::string & path, const std::string & uid = "", VolumeReadNotes * notes = nullptr);

/** \brief Reads a single DICOM image file (one or more frames) as float32 with the rescale applied, without the
 * volume checks of ReadDicomSeries(): a single slice is allowed. For inspecting one slice's values and geometry
 * (ReadVolume() refuses a single-slice file, as it needs a volume). Known limitation: a file whose uncompressed
 * Pixel Data is cut short (pydicom's MR_truncated.dcm) is refused by CheckDicomFilesParse. */
VolumeType::Pointer
ReadDicomFile(const std::string & path);

/** \brief Parses every file completely (tags, pixel data and an image's geometry) in a forked child process and throws
 * a one-line obscura::Error naming the first file that is corrupt, truncated (incomplete pixel data) or makes GDCM
 * abort. Debian's GDCM asserts on some corrupt files, which would otherwise kill the calling process. */
void
CheckDicomFilesParse(const std::vector<std::string> & files);

/** \brief True when \a path is a readable DICOM file (DICM preamble or a parsable dataset). */
bool
IsDicomFile(const std::string & path);

/** \brief True when \a path is a DICOMDIR (Media Storage Directory SOP class, 1.2.840.10008.1.3.10). */
bool
IsDicomDir(const std::string & path);
} // namespace obscura
#endif
