// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraVolumeIO.h"
#include "obscuraAtomicFile.h"

#include "obscuraDicomStudy.h"
#include "obscuraError.h"
#include "obscuraItkReader.h"
#include "obscuraNiftiFile.h"

#include "itkImageFileReader.h"
#include "itkImageFileWriter.h"
#include "itkImageIOFactory.h"

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <algorithm>
#include <atomic>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <optional>
#include <map>
#include <sstream>
#include <sys/stat.h>
#include <unistd.h>

namespace obscura
{
namespace
{
/** The format a file name promises, for a clearer message than "unknown format" when the content is bad. */
std::string
FormatFromExtension(const std::string & path)
{
  for (const char * ext : { ".nrrd", ".nhdr" })
    if (HasExtension(path, ext))
      return "NRRD";
  for (const char * ext : { ".nii", ".nii.gz" })
    if (HasExtension(path, ext))
      return "NIfTI";
  for (const char * ext : { ".mha", ".mhd" })
    if (HasExtension(path, ext))
      return "MetaImage";
  if (HasExtension(path, ".dcm"))
    return "DICOM";
  return "";
}

std::string
SizeString(const itk::ImageIOBase * io)
{
  std::ostringstream s;
  for (unsigned int d = 0; d < io->GetNumberOfDimensions(); ++d)
    s << (d ? "x" : "") << io->GetDimensions(d);
  return s.str();
}

/** Header-level checks shared by volumes and label maps: everything downstream needs a scalar 3D grid. */
void
CheckVolumeHeader(const itk::ImageIOBase * io, const std::string & path)
{
  const unsigned int dims = io->GetNumberOfDimensions();
  if (dims == 0) // a MetaImage "NDims = 0": GetDimensions(0) would read past its empty size list
    throw Error(path, "has no axes (0 dimensions in its header); a 3D volume is needed");
  for (unsigned int d = 0; d < dims; ++d)
    if (io->GetDimensions(d) == 0)
      throw Error(path, "is empty (size " + SizeString(io) + ")");
  // Trailing axes of length 1 (a NIfTI "4D" file with one time point) are harmless; longer ones are not.
  for (unsigned int d = 3; d < dims; ++d)
    if (io->GetDimensions(d) > 1)
      throw Error(path,
                  "is a " + std::to_string(dims) + "D image (" + SizeString(io) + "); a single 3D volume is needed");
  const std::string plane =
    std::to_string(io->GetDimensions(0)) + "x" + std::to_string(dims > 1 ? io->GetDimensions(1) : 1);
  // A header with a third axis of one slice is a one-slice volume (its spacing says how thick the slice is); a 2D
  // image says nothing of a third axis, and one DICOM slice has no spacing: a series' is measured between slices.
  if (dims < 3)
    throw Error(path, "is a 2D image (" + plane + "); a 3D volume is needed");
  if (io->GetDimensions(2) == 1 && std::string(io->GetNameOfClass()) == "GDCMImageIO")
    throw Error(path,
                "is one DICOM slice (" + plane +
                  "); a volume needs at least 2 (the slice spacing is measured between slices)");
  if (io->GetNumberOfComponents() != 1)
    throw Error(
      path, "has " + std::to_string(io->GetNumberOfComponents()) + " components per voxel; a scalar volume is needed");
  for (unsigned int d = 0; d < 3; ++d)
  {
    const double s = io->GetSpacing(d);
    if (!(s > 0.0) || !std::isfinite(s))
    {
      std::ostringstream msg;
      msg << "has invalid spacing " << s << " along axis " << d << "; spacing must be positive";
      throw Error(path, msg.str());
    }
  }
}

/** Reads the voxels through an ImageIO whose header is already read. */
template <class TImage>
typename TImage::Pointer
ReadVoxels(itk::ImageIOBase * io, const std::string & path)
{
  return RunItkReader<TImage>(io, path, true)->GetOutput();
}

/** A study rather than a file: handed to the DICOM series reader. */
bool
IsDicomStudy(const std::string & path, const struct stat & st)
{
  return S_ISDIR(st.st_mode) || IsDicomDir(path);
}

/** The single-file output formats (see WriteImage) and the extension ITK needs to pick the ImageIO. */
std::string
OutputExtension(const std::string & path)
{
  for (const char * ext : { ".nii.gz", ".nrrd", ".nii", ".mha" })
    if (HasExtension(path, ext))
      return ext;
  throw Error(path, "unsupported output format (use .nrrd, .nii, .nii.gz or .mha: one file, written atomically)");
}
} // namespace

bool
HasExtension(const std::string & path, const std::string & extension)
{
  return path.size() >= extension.size() &&
         path.compare(path.size() - extension.size(), extension.size(), extension) == 0;
}

std::string
ItkErrorLine(const itk::ExceptionObject & e)
{
  std::string        text = e.GetDescription();
  std::istringstream lines(text);
  std::string        line;
  while (std::getline(lines, line))
  {
    const auto first = line.find_first_not_of(" \t\r");
    if (first != std::string::npos)
      return line.substr(first);
  }
  return "unknown ITK error";
}

itk::ImageIOBase::Pointer
ReadImageHeader(const std::string & path)
{
  struct stat st;
  if (::stat(path.c_str(), &st) != 0)
    throw Error(path, std::string("cannot open: ") + std::strerror(errno));
  if (S_ISDIR(st.st_mode))
    throw Error(path, "is a directory, not an image file");
  if (::access(path.c_str(), R_OK) != 0)
    throw Error(path, std::string("cannot be read: ") + std::strerror(errno));
  // GDCM may abort on a corrupt DICOM file inside ITK's reader (already in CreateImageIO): parsed in a child first.
  if (IsDicomFile(path))
    CheckDicomFilesParse({ path });

  itk::ImageIOBase::Pointer io =
    itk::ImageIOFactory::CreateImageIO(path.c_str(), itk::ImageIOFactory::IOFileModeEnum::ReadMode);
  if (!io)
  {
    const std::string format = FormatFromExtension(path);
    if (!format.empty())
      throw Error(path, "is not a valid " + format + " file (corrupt or truncated header)");
    throw Error(path,
                "unknown image format (supported: NRRD .nrrd/.nhdr, NIfTI .nii/.nii.gz, MetaImage "
                ".mha/.mhd, DICOM)");
  }
  // A file named for one format is read by that format's ImageIO only: ITK's factory picks any ImageIO whose
  // signature test passes (a .nii holding a PNG signature went to libpng, which aborts on the rest).
  const std::string                               named = FormatFromExtension(path), reader = io->GetNameOfClass();
  static const std::map<std::string, std::string> kReaderOf = {
    { "NRRD", "NrrdImageIO" }, { "NIfTI", "NiftiImageIO" }, { "MetaImage", "MetaImageIO" }, { "DICOM", "GDCMImageIO" }
  };
  if (!named.empty() && kReaderOf.at(named) != reader)
    throw Error(path, "is not a valid " + named + " file (its content has another format's signature, " + reader + ")");
  io->SetFileName(path);
  const bool nifti = reader == "NiftiImageIO";
  if (nifti)
    CheckNiftiHeader(path);
  try
  {
    io->ReadImageInformation();
  }
  catch (const itk::ExceptionObject & e)
  {
    throw Error(path, "cannot read header: " + ItkErrorLine(e));
  }
  if (nifti)
    CheckNiftiFile(path, io);
  return io;
}

VolumeType::Pointer
ReadVolume(const std::string & path, const std::string & seriesUID, VolumeReadNotes * notes)
{
  if (notes)
    *notes = VolumeReadNotes();
  struct stat st;
  if (::stat(path.c_str(), &st) == 0 && IsDicomStudy(path, st))
    return ReadDicomSeries(path, seriesUID, notes);
  if (!seriesUID.empty())
    throw Error(path, "a series UID (" + seriesUID + ") was given but this is not a DICOM study directory");

  itk::ImageIOBase::Pointer io = ReadImageHeader(path);
  CheckVolumeHeader(io, path);
  VolumeType::Pointer volume = ReadNifti1Voxels(io, path);
  if (!volume)
    volume = ReadVoxels<VolumeType>(io, path);

  // A float is NaN or infinite exactly when its exponent bits are all ones: a branch-free count the compiler
  // vectorises (the iterator and std::isfinite cost about 25 ms of CT_AVM's 0.2 s read).
  static_assert(sizeof(float) == sizeof(std::uint32_t) && std::numeric_limits<float>::is_iec559);
  const float *            voxels = volume->GetBufferPointer();
  const itk::SizeValueType count = volume->GetBufferedRegion().GetNumberOfPixels();
  itk::SizeValueType       nonFinite = 0;
  for (itk::SizeValueType i = 0; i < count; ++i)
  {
    std::uint32_t bits;
    std::memcpy(&bits, voxels + i, sizeof(bits));
    nonFinite += (bits & 0x7f800000u) == 0x7f800000u;
  }
  if (nonFinite > 0)
  {
    // Wider types (double, or integers under a scale slope) are converted to float: what lies beyond float's range
    // becomes infinite there, so say so rather than call a finite file infinite.
    const bool converted = io->GetComponentType() != itk::IOComponentEnum::FLOAT;
    throw Error(path,
                "has " + std::to_string(nonFinite) + " NaN or infinite voxels" +
                  (converted ? " as float (a value beyond float's range, +-3.4e38, is infinite)" : ""));
  }
  return volume;
}

LabelMapType::Pointer
ReadLabelMap(const std::string & path)
{
  itk::ImageIOBase::Pointer io = ReadImageHeader(path);
  CheckVolumeHeader(io, path);
  // Double holds every integer type's values exactly (up to 2^53), so the checks below see the file's values.
  using ExactImageType = itk::Image<double, 3>;
  ExactImageType::Pointer exact = ReadVoxels<ExactImageType>(io, path);

  auto labels = LabelMapType::New();
  labels->CopyInformation(exact);
  labels->SetRegions(exact->GetBufferedRegion());
  labels->Allocate();
  itk::SizeValueType        nonInteger = 0, outOfRange = 0;
  double                    example = 0.0;
  const double *            in = exact->GetBufferPointer();
  LabelMapType::PixelType * out = labels->GetBufferPointer();
  const itk::SizeValueType  n = exact->GetBufferedRegion().GetNumberOfPixels();
  for (itk::SizeValueType i = 0; i < n; ++i)
  {
    const double v = in[i];
    const bool   integer = v == std::floor(v); // false for NaN too
    if (integer && v >= 0.0 && v <= 65535.0)
    {
      out[i] = static_cast<LabelMapType::PixelType>(v);
      continue;
    }
    if (nonInteger + outOfRange == 0)
      example = v;
    ++(integer ? outOfRange : nonInteger);
  }
  if (nonInteger > 0 || outOfRange > 0)
  {
    std::ostringstream msg;
    msg << "is not a label map: " << nonInteger << " voxels are not integer labels and " << outOfRange
        << " are outside 0..65535 (e.g. " << example << ")";
    throw Error(path, msg.str());
  }
  return labels;
}

void
WriteFileAtomically(const std::string & path, const std::function<bool(const std::string & temporary)> & write)
{
  const std::filesystem::path target(path);
  const std::filesystem::path dir = target.has_parent_path() ? target.parent_path() : std::filesystem::path(".");
  std::error_code             ec;
  if (!std::filesystem::is_directory(dir, ec))
    throw Error(path, "output directory " + dir.string() + " does not exist");
  AtomicFile file(path);
  if (file.CreationError() != 0)
    throw Error(path, std::string("cannot write: ") + std::strerror(file.CreationError()));
  if (!write(file.Temporary())) // a throw leaves the temporary to AtomicFile's destructor
    throw Error(path, "cannot write");
  if (const int err = file.Commit())
    throw Error(path, std::string("cannot write: ") + std::strerror(err));
}

void
WriteTextAtomically(const std::string & path, const std::function<void(std::ostream & out)> & body)
{
  WriteFileAtomically(path, [&](const std::string & tmp) {
    std::ofstream out(tmp);
    out << std::setprecision(17);
    body(out);
    return bool(out.flush());
  });
}

namespace
{
std::atomic<WriteCompression> gDefaultWriteCompression{ WriteCompression::Raw };
}

void
SetDefaultWriteCompression(WriteCompression compression)
{
  gDefaultWriteCompression = compression;
}

WriteCompression
GetDefaultWriteCompression()
{
  return gDefaultWriteCompression;
}

template <class TImage>
void
WriteImage(const TImage * image, const std::string & path, WriteCompression compression)
{
  if (!image)
    throw Error(path, "no image to write");
  OutputExtension(path); // refuses formats a rename would break
  WriteFileAtomically(path, [&](const std::string & tmp) {
    auto writer = itk::ImageFileWriter<TImage>::New();
    writer->SetInput(image);
    writer->SetFileName(tmp);
    writer->SetUseCompression(compression == WriteCompression::Gzip);
    if (compression == WriteCompression::Gzip)
      writer->SetCompressionLevel(kGzipLevel);
    try
    {
      writer->Update();
    }
    catch (const itk::ExceptionObject & e)
    {
      throw Error(path, "cannot write: " + ItkErrorLine(e));
    }
    return true;
  });
}

template void
WriteImage<VolumeType>(const VolumeType *, const std::string &, WriteCompression);
template void
WriteImage<LabelMapType>(const LabelMapType *, const std::string &, WriteCompression);
template void
WriteImage<AccumulatorImageType>(const AccumulatorImageType *, const std::string &, WriteCompression);
template void
WriteImage<RGBVolumeType>(const RGBVolumeType *, const std::string &, WriteCompression);

void
EnsureNotAnInput(const std::string & out, const std::vector<std::string> & inputs)
{
  struct stat outStat;
  if (::stat(out.c_str(), &outStat) != 0)
    return; // a file that does not exist yet cannot be one of the (existing) inputs
  for (const std::string & input : inputs)
  {
    struct stat inStat;
    // Device and inode identify the file itself, whatever links or relative paths lead to it.
    if (::stat(input.c_str(), &inStat) == 0 && inStat.st_dev == outStat.st_dev && inStat.st_ino == outStat.st_ino)
      throw Error(out, "refusing to overwrite the input " + input);
  }
}

void
OutputGuard::Add(const std::string & path)
{
  struct stat st;
  const bool  existed = ::stat(path.c_str(), &st) == 0;
  m_Entries.push_back({ path, existed, existed ? st.st_dev : 0, existed ? st.st_ino : 0 });
}

OutputGuard::~OutputGuard()
{
  if (m_Committed)
    return;
  for (const Entry & e : m_Entries)
  {
    struct stat st;
    if (::stat(e.path.c_str(), &st) != 0)
      continue;
    const bool sameFile = e.existed && st.st_dev == e.device && st.st_ino == e.inode;
    if (!sameFile)
      std::remove(e.path.c_str());
  }
}
void
GuardOutputs(OutputGuard & guard, const std::vector<std::string> & inputs,
             std::initializer_list<const std::string *> outputs)
{
  for (const std::string * o : outputs)
    if (!o->empty())
    {
      EnsureNotAnInput(*o, inputs);
      guard.Add(*o);
    }
}
} // namespace obscura
