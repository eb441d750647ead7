#ifndef obscuraDicomStudy_h
#define obscuraDicomStudy_h
#include "obscuraImageTypes.h"

#include <string>
#include <vector>

namespace obscura
{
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
 * Refused, with a one-line error naming \a path and the series UID: a series of one slice, missing geometry,
 * mixed orientations, gantry tilt (slice positions more than 0.1 degree off the normal), duplicate positions, and
 * irregular slice spacing. Irregular spacing is refused, with the min/median/max gaps, rather than resampled onto
 * a regular grid: resampling would silently invent the data of the missing slices in a volume a clinician looks
 * at, while an explicit refusal lets the user pick the series or resample knowingly with another tool. Gaps within
 * max(0.01 mm, 1% of the median gap) of the median count as regular (DS values carry few digits). */
VolumeType::Pointer
ReadDicomSeries(const std::string & path, const std::string & uid = "");

/** \brief Reads a single DICOM image file (one or more frames) as float32 with the rescale applied, without the
 * volume checks of ReadDicomSeries(): a single slice is allowed. For inspecting one slice's values and geometry
 * (ReadVolume() refuses a single-slice file, as it needs a volume). Known limitation: a file whose uncompressed
 * Pixel Data is cut short (pydicom's MR_truncated.dcm) is refused by CheckDicomFilesParse. */
VolumeType::Pointer
ReadDicomFile(const std::string & path);

/** \brief Parses every file completely (tags and pixel data) in a forked child process and throws a one-line
 * obscura::Error naming the first file that is corrupt, truncated (incomplete pixel data) or makes GDCM abort.
 * Debian's GDCM asserts on some corrupt files, which would otherwise kill the calling process. */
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
