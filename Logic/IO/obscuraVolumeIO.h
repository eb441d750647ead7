// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraVolumeIO_h
#define obscuraVolumeIO_h
#include "obscuraImageTypes.h"

#include "itkImageIOBase.h"

#include <functional>
#include <initializer_list>
#include <ostream>
#include <string>
#include <sys/types.h>
#include <vector>

namespace obscura
{
/** \brief What ReadVolume() found and did beyond reading the voxels, for a caller's report. For a DICOM series the
 * geometry figures are always filled; for any other file they stay 0 and \a regularised false. */
struct VolumeReadNotes
{
  /** The series was resampled onto a regular grid (gantry tilt or uneven slice gaps; see ReadDicomSeries()). */
  bool regularised{ false };
  /** The one-line notice printed on stderr when regularised ("<path>: series <uid>: regularised ..."), else empty. */
  std::string notice;
  double      tiltDegrees{ 0.0 }; ///< largest angle between a slice's offset from the first slice and the normal
  double      gapMin{ 0.0 };      ///< smallest gap between consecutive slices along the normal (mm)
  double      gapMedian{ 0.0 };   ///< the (lower) median gap: the regular grid's slice spacing (mm)
  double      gapMax{ 0.0 };      ///< largest gap (mm)
  /** Largest distance (mm) between where an acquired slice lies and where stacking the slices at the median gap
   * along the normal from the first slice would put it: how far a voxel moves if the series is taken as regular. */
  double largestDisplacementMm{ 0.0 };
};

/** \brief Reads the volume a module renders: a file (NRRD .nrrd/.nhdr, NIfTI .nii/.nii.gz, MetaImage .mha/.mhd,
 * a DICOM file) or a DICOM study (a directory, or a DICOMDIR file), as float32.
 *
 * Everything downstream assumes a real 3D grid with positive spacing and finite voxels, so this is where such
 * inputs are refused, each with a one-line obscura::Error "<path>: <problem>": a missing or unreadable file, an
 * unknown format, an image that is 2D or has a single slice, several components per voxel, zero or negative
 * spacing, NaN/Inf voxels, an empty image, and anything ITK itself cannot read. NIfTI scl_slope/scl_inter and
 * DICOM rescale slope/intercept are applied by the readers. A DICOM study is read by ReadDicomSeries() (see
 * obscuraDicomStudy.h); \a seriesUID selects its series and is an error for anything that is not a study.
 * \a notes, when given, is reset and then receives what the DICOM reader found (a tilted or unevenly spaced series
 * is regularised, with a notice). */
VolumeType::Pointer
ReadVolume(const std::string & path, const std::string & seriesUID = "", VolumeReadNotes * notes = nullptr);

/** \brief Reads a label map: any image whose voxels are integers in 0..65535 (Slicer's label map range).
 *
 * Values are checked exactly (the file is read in double), so a probability map or an intensity image given
 * where a mask is expected is refused ("... voxels are not integer labels") instead of being truncated into
 * nonsense labels. The header checks are those of ReadVolume(): a mask of a volume is itself a 3D grid. */
LabelMapType::Pointer
ReadLabelMap(const std::string & path);

/** \brief Opens an image file and reads its header: the first step of every reader here.
 *
 * Gives one-line errors for a missing, unreadable or directory path, an unknown format ("unknown image format"),
 * a corrupt header ("is not a valid NRRD file"), a DICOM file GDCM cannot parse or aborts on (CheckDicomFilesParse),
 * and ITK's own header errors. The returned ImageIO has read the
 * header (dimensions, sizes, spacing, component type, metadata) but no voxels. */
itk::ImageIOBase::Pointer
ReadImageHeader(const std::string & path);

/** \brief True when the file name \a path ends with \a extension (".nii.gz", ".seg.nrrd": multi-part
 * extensions, which std::filesystem's extension() does not see). */
bool
HasExtension(const std::string & path, const std::string & extension);

/** \brief The first line of an ITK exception's description, without ITK's file/line location: what goes after
 * "<path>: " in an obscura::Error. */
std::string
ItkErrorLine(const itk::ExceptionObject & e);

/** \brief Writes a file atomically: \a write fills a hidden temporary in the same directory (named like \a path,
 * keeping its extension, since writers such as ITK's and OpenImageIO's pick the format from it), which is then
 * renamed onto \a path. If \a write returns false or throws, or the rename fails, the temporary is removed, the
 * previous content of \a path is untouched, and an obscura::Error names \a path (\a write may throw its own). */
void
WriteFileAtomically(const std::string & path, const std::function<bool(const std::string & temporary)> & write);

/** \brief Writes a text file (a CSV table, a report) atomically: \a body fills a stream whose numbers are written
 * with 17 significant digits, so they read back to the same double. */
void
WriteTextAtomically(const std::string & path, const std::function<void(std::ostream & out)> & body);

/** \brief How WriteImage() stores the voxels. Raw is what hosts read fastest and what is written fastest (about ten
 * times faster than gzip for a float volume); Gzip is zlib at kGzipLevel, for users who want small files. */
enum class WriteCompression
{
  Raw,
  Gzip
};
/** The zlib level of WriteCompression::Gzip (ITK's ImageFileWriter::SetCompressionLevel; NRRD and MetaImage take
 * zlib's 1..9; NIfTI compresses by its name, .nii.gz): 1, the fastest, since float volumes gain under 1% from higher
 * levels (README, "Decisions worth knowing"). */
constexpr int kGzipLevel = 1;

/** The compression WriteImage(image, path) uses in this process: Raw until a module's --compress sets Gzip. Set it
 * before any work starts (it is read by every write, from any thread). */
void
SetDefaultWriteCompression(WriteCompression compression);
WriteCompression
GetDefaultWriteCompression();

/** \brief Writes \a image to \a path atomically: to a hidden temporary file in the same directory, then renamed.
 *
 * A reader (or a crashed run) therefore never sees a half-written output: on any failure the temporary is
 * removed, the previous content of \a path (if any) is untouched, and an obscura::Error names \a path. Only
 * single-file formats are accepted (.nrrd, .nii, .nii.gz, .mha): a detached header (.nhdr, .mhd) names its data
 * file, which a rename would break. The voxels are written raw unless \a compression says gzip (see
 * WriteCompression). Origin, spacing, direction and the image's metadata dictionary are written as they are.
 * Instantiated for VolumeType, LabelMapType, AccumulatorImageType and RGBVolumeType. */
template <class TImage>
void
WriteImage(const TImage * image, const std::string & path, WriteCompression compression);

/** \brief WriteImage() with the process's default compression (SetDefaultWriteCompression(): raw unless a module
 * was given --compress). */
template <class TImage>
void
WriteImage(const TImage * image, const std::string & path)
{
  WriteImage(image, path, GetDefaultWriteCompression());
}

/** \brief Throws obscura::Error("<out>", "refusing to overwrite the input <input>") when \a out is one of
 * \a inputs (same file after resolving symbolic links, "..", and hard links).
 *
 * Modules call it before any work so that "inputs are never modified" holds even for a user who passes the same
 * name twice. Inputs that do not exist are ignored (there is nothing to protect). */
void
EnsureNotAnInput(const std::string & out, const std::vector<std::string> & inputs);

/** \brief Removes the outputs of a module run that did not finish: RAII, "a failed run leaves nothing".
 *
 * Register each output path with Add() before producing it; call Commit() once the run has succeeded. If the
 * guard is destroyed without Commit() (an exception, an early return), every registered path that was created or
 * replaced since its Add() is deleted. "Created or replaced" is decided by the file's identity (device and inode):
 * WriteImage() renames a new file into place, so a replaced output gets a new inode, while a file that was there
 * before and never written by this run keeps its own and is left alone. */
class OutputGuard
{
public:
  OutputGuard() = default;
  OutputGuard(const OutputGuard &) = delete;
  OutputGuard &
  operator=(const OutputGuard &) = delete;
  ~OutputGuard();

  /** Registers \a path as an output of this run, remembering which file (if any) is there now. */
  void
  Add(const std::string & path);

  /** Marks the run successful: the outputs are kept. */
  void
  Commit()
  {
    m_Committed = true;
  }

private:
  struct Entry
  {
    std::string path;
    bool        existed;
    dev_t       device;
    ino_t       inode;
  };
  std::vector<Entry> m_Entries;
  bool               m_Committed{ false };
};

/** Checks every non-empty output path against the inputs (EnsureNotAnInput) and registers it with `guard`: what a
 * run does before it writes anything. */
void
GuardOutputs(OutputGuard & guard, const std::vector<std::string> & inputs,
             std::initializer_list<const std::string *> outputs);
} // namespace obscura
#endif
