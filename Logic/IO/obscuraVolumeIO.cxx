// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraVolumeIO.h"
#include "obscuraAtomicFile.h"

#include "obscuraDicomStudy.h"
#include "obscuraError.h"

#include "itkImageFileReader.h"
#include "itkImageFileWriter.h"
#include "itkImageIOFactory.h"
#include "itk_zlib.h"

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
  for (unsigned int d = 0; d < dims; ++d)
    if (io->GetDimensions(d) == 0)
      throw Error(path, "is empty (size " + SizeString(io) + ")");
  // Trailing axes of length 1 (a NIfTI "4D" file with one time point) are harmless; longer ones are not.
  for (unsigned int d = 3; d < dims; ++d)
    if (io->GetDimensions(d) > 1)
      throw Error(path,
                  "is a " + std::to_string(dims) + "D image (" + SizeString(io) + "); a single 3D volume is needed");
  if (dims < 3 || io->GetDimensions(2) == 1)
    throw Error(path,
                "is a 2D image (" + std::to_string(io->GetDimensions(0)) + "x" +
                  std::to_string(dims > 1 ? io->GetDimensions(1) : 1) + "); a 3D volume is needed");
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

/** ITK's reader of `path` through an ImageIO whose header is already read, run to the voxels or only to the output's
 * geometry, ITK's exceptions turned into one line. */
template <class TImage>
typename itk::ImageFileReader<TImage>::Pointer
RunItkReader(itk::ImageIOBase * io, const std::string & path, bool voxels)
{
  auto reader = itk::ImageFileReader<TImage>::New();
  reader->SetFileName(path);
  reader->SetImageIO(io);
  try
  {
    if (voxels)
      reader->Update();
    else
      reader->UpdateOutputInformation();
  }
  catch (const itk::ExceptionObject & e)
  {
    throw Error(path, std::string(voxels ? "cannot read voxels: " : "cannot read header: ") + ItkErrorLine(e));
  }
  return reader;
}

/** Reads the voxels through an ImageIO whose header is already read. */
template <class TImage>
typename TImage::Pointer
ReadVoxels(itk::ImageIOBase * io, const std::string & path)
{
  return RunItkReader<TImage>(io, path, true)->GetOutput();
}

/** A NIfTI-1 header field at `offset` (native byte order: the caller checked sizeof_hdr). */
template <class T>
T
NiftiField(const char * header, std::size_t offset)
{
  T value;
  std::memcpy(&value, header + offset, sizeof(T));
  return value;
}

/** Inflates `count` voxels of type T from `file` (at the voxels) and converts them to float as ITK's NIfTI reader
 * does: a plain cast, or with a rescale (its MustRescale) float(double(float(v)) * slope + intercept), its
 * RescaleFunction after its cast to float, to the bit. `end` is the offset the last voxel ends at. */
template <class T>
void
InflateNiftiVoxels(gzFile file, const std::string & path, std::uint64_t end, std::size_t count, bool rescale,
                   double slope, double intercept, float * __restrict out)
{
  std::vector<T> values(count);
  char *         bytes = reinterpret_cast<char *>(values.data());
  for (std::size_t done = 0, total = count * sizeof(T); done < total;)
  {
    const int n = gzread(file, bytes + done, static_cast<unsigned>(std::min<std::size_t>(total - done, 1u << 30)));
    if (n <= 0)
      throw Error(path,
                  "is truncated: " + std::to_string(end - total + done) + " bytes where the header needs " +
                    std::to_string(end));
    done += static_cast<std::size_t>(n);
  }
  const T * __restrict v = values.data();
  if (!rescale)
    for (std::size_t i = 0; i < count; ++i)
      out[i] = static_cast<float>(v[i]);
  else
    for (std::size_t i = 0; i < count; ++i)
      out[i] = static_cast<float>(static_cast<double>(static_cast<float>(v[i])) * slope + intercept);
}

/** The voxels of a single-file NIfTI-1 volume (.nii, .nii.gz) in the machine's byte order, inflated once into the
 * file's own type and converted once into the volume; the geometry is ITK's reader's. ITK's path makes a second
 * pass over the float volume for the rescale (about 60 ms of CT_AVM's read). Null for anything else (NIfTI-2,
 * byte-swapped, a .hdr/.img pair, types other than 8- and 16-bit integers and float): those take ITK's path. */
VolumeType::Pointer
ReadNifti1Voxels(itk::ImageIOBase * io, const std::string & path)
{
  if (!HasExtension(path, ".nii") && !HasExtension(path, ".nii.gz"))
    return nullptr;
  gzFile file = gzopen(path.c_str(), "rb");
  if (!file)
    return nullptr;
  struct Closer
  {
    gzFile f;
    ~Closer() { gzclose(f); }
  } closer{ file };
  char header[352];
  if (gzread(file, header, sizeof(header)) != static_cast<int>(sizeof(header)) ||
      NiftiField<std::int32_t>(header, 0) != 348 || std::memcmp(header + 344, "n+1", 4) != 0)
    return nullptr;
  const auto   datatype = NiftiField<std::int16_t>(header, 70);
  const double voxOffset = NiftiField<float>(header, 108);
  const double slope = NiftiField<float>(header, 112), intercept = NiftiField<float>(header, 116);
  // Types whose every value a float holds (ITK converts them to float before its rescale, so float(v) is its
  // first step too); the wider integers and doubles, which ITK rescales in double, take ITK's path.
  std::size_t bytes = 0;
  switch (datatype)
  {
    case 2:   // uint8
    case 256: // int8
      bytes = 1;
      break;
    case 4:   // int16
    case 512: // uint16
      bytes = 2;
      break;
    case 16: // float32
      bytes = 4;
      break;
    default:
      return nullptr;
  }
  if (!(voxOffset >= 352.0) || voxOffset != std::floor(voxOffset))
    return nullptr;

  const auto reader = RunItkReader<VolumeType>(io, path, false); // the geometry, as ITK's reader gives it
  auto       volume = VolumeType::New();
  volume->CopyInformation(reader->GetOutput());
  volume->SetMetaDataDictionary(reader->GetOutput()->GetMetaDataDictionary());
  volume->SetRegions(reader->GetOutput()->GetLargestPossibleRegion());
  volume->Allocate();
  const std::size_t count = volume->GetLargestPossibleRegion().GetNumberOfPixels();

  // The voxels follow the header at vox_offset (gzseek inflates up to it on a .gz).
  if (gzseek(file, static_cast<z_off_t>(voxOffset), SEEK_SET) != static_cast<z_off_t>(voxOffset))
    throw Error(path, "is truncated: no voxels after the header");
  // ITK's MustRescale: a slope that is neither 0 nor (with a zero intercept) 1.
  const double        eps = std::numeric_limits<double>::epsilon();
  const bool          rescale = std::abs(slope) > eps && (std::abs(slope - 1.0) > eps || std::abs(intercept) > eps);
  const std::uint64_t end = static_cast<std::uint64_t>(voxOffset) + count * bytes;
  float *             out = volume->GetBufferPointer();
  switch (datatype)
  {
    case 2:
      InflateNiftiVoxels<std::uint8_t>(file, path, end, count, rescale, slope, intercept, out);
      break;
    case 256:
      InflateNiftiVoxels<std::int8_t>(file, path, end, count, rescale, slope, intercept, out);
      break;
    case 4:
      InflateNiftiVoxels<std::int16_t>(file, path, end, count, rescale, slope, intercept, out);
      break;
    case 512:
      InflateNiftiVoxels<std::uint16_t>(file, path, end, count, rescale, slope, intercept, out);
      break;
    default:
      InflateNiftiVoxels<float>(file, path, end, count, rescale, slope, intercept, out);
      break;
  }
  return volume;
}

/** The ISIZE field of a gzip file (its last four bytes, little-endian), or nothing for a file that is not gzip. */
std::optional<std::uint32_t>
GzipTrailerSize(const std::string & path)
{
  std::ifstream in(path, std::ios::binary);
  unsigned char magic[2] = { 0, 0 };
  if (!in.read(reinterpret_cast<char *>(magic), 2) || magic[0] != 0x1f || magic[1] != 0x8b)
    return std::nullopt;
  unsigned char trailer[4];
  if (!in.seekg(-4, std::ios::end) || !in.read(reinterpret_cast<char *>(trailer), 4))
    return std::nullopt;
  return std::uint32_t(trailer[0]) | std::uint32_t(trailer[1]) << 8 | std::uint32_t(trailer[2]) << 16 |
         std::uint32_t(trailer[3]) << 24;
}

/** Two NIfTI traps ITK does not report. Reading "x.nii.gz" next to an "x.nii" takes the header from the first
 * and the voxels from the second (niftilib's image-name lookup), and a truncated file is read without an error,
 * the missing voxels left as garbage. Both would hand wrong data to the renderer silently. */
void
CheckNiftiFile(const std::string & path, const itk::ImageIOBase * io)
{
  if (HasExtension(path, ".nii.gz") && std::filesystem::exists(path.substr(0, path.size() - 3)))
    throw Error(path,
                "ambiguous: " + path.substr(0, path.size() - 3) +
                  " exists beside it and ITK's NIfTI reader would take that file's voxels; rename one");
  // gzopen reads plain files too: one code path reads the header of .nii and .nii.gz.
  gzFile file = gzopen(path.c_str(), "rb");
  if (!file)
    throw Error(path, "cannot open");
  char         header[352];
  const int    headerBytes = gzread(file, header, sizeof(header));
  std::int32_t sizeofHeader = 0;
  float        voxOffset = 0;
  if (headerBytes >= 112)
  {
    std::memcpy(&sizeofHeader, header, 4);
    std::memcpy(&voxOffset, header + 108, 4);
  }
  if (sizeofHeader != 348) // byte-swapped or NIfTI-2: leave the size check to ITK
  {
    gzclose(file);
    return;
  }
  // The stored size comes from the header's own dim[] and bitpix: ITK reports the size of the pixel type it
  // converts to (float when scl_slope is set), not of what the file holds.
  std::int16_t dim[8], bitpix = 0;
  std::memcpy(dim, header + 40, sizeof(dim));
  std::memcpy(&bitpix, header + 72, sizeof(bitpix));
  std::uint64_t voxels = 1;
  for (int d = 1; d <= std::clamp<int>(dim[0], 1, 7); ++d)
    voxels *= static_cast<std::uint64_t>(std::max<std::int16_t>(dim[d], 1));
  const std::uint64_t expected = static_cast<std::uint64_t>(voxOffset) + voxels * std::max<std::int16_t>(bitpix, 8) / 8;
  // A gzip member ends with its uncompressed size mod 2^32 (RFC 1952, ISIZE): when that is exactly the size the
  // header needs, the file is whole, and a second inflation of all the voxels (as long as ITK's own) is saved. The
  // last four bytes of a truncated file are compressed data, which match by chance once in 2^32.
  // A plain file's size is its length.
  const std::optional<std::uint32_t> trailerSize = GzipTrailerSize(path);
  std::uint64_t                      total = 0;
  if (!trailerSize || *trailerSize == static_cast<std::uint32_t>(expected))
  {
    gzclose(file);
    if (trailerSize)
      return;
    total = std::filesystem::file_size(path);
  }
  else
  {
    total = headerBytes > 0 ? static_cast<std::uint64_t>(headerBytes) : 0;
    std::vector<char> buffer(1 << 20);
    for (int n; (n = gzread(file, buffer.data(), static_cast<unsigned>(buffer.size()))) > 0;)
      total += static_cast<std::uint64_t>(n);
    gzclose(file);
  }
  if (total < expected)
    throw Error(path,
                "is truncated: " + std::to_string(total) + " bytes where the header needs " + std::to_string(expected));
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
  io->SetFileName(path);
  try
  {
    io->ReadImageInformation();
  }
  catch (const itk::ExceptionObject & e)
  {
    throw Error(path, "cannot read header: " + ItkErrorLine(e));
  }
  if (std::string(io->GetNameOfClass()) == "NiftiImageIO")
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

  if (::stat(path.c_str(), &st) == 0 && IsDicomFile(path))
    CheckDicomFilesParse({ path });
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
    throw Error(path, "has " + std::to_string(nonFinite) + " NaN or infinite voxels");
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
