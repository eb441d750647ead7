// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraNiftiFile.h"
#include "obscuraError.h"
#include "obscuraItkReader.h"
#include "itk_zlib.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>

namespace obscura
{
namespace
{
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
/** The largest magnitude a header number may have: far beyond any scanner's millimetres or seconds, and small
 * enough that VNL's float SVD of a transform built from such numbers neither overflows nor loops. */
constexpr double kLargestHeaderNumber = 1e20;

/** A float of a NIfTI-1 header, in either byte order. */
float
HeaderFloat(const char * header, std::size_t offset, bool swapped)
{
  std::uint32_t bits;
  std::memcpy(&bits, header + offset, 4);
  if (swapped)
    bits = __builtin_bswap32(bits);
  float value;
  std::memcpy(&value, &bits, 4);
  return value;
}

std::int16_t
HeaderShort(const char * header, std::size_t offset, bool swapped)
{
  std::uint16_t bits;
  std::memcpy(&bits, header + offset, 2);
  if (swapped)
    bits = __builtin_bswap16(bits);
  return static_cast<std::int16_t>(bits);
}

/** niftilib's byte-order rule (need_nhdr_swap): the order in which dim[0] is 1..7, else the one of sizeof_hdr 348. */
bool
NiftiHeaderIsSwapped(const char * header)
{
  const std::int16_t native = HeaderShort(header, 40, false), swapped = HeaderShort(header, 40, true);
  if (native != 0)
    return (native < 1 || native > 7) && swapped >= 1 && swapped <= 7;
  std::int32_t sizeofHeader;
  std::memcpy(&sizeofHeader, header, 4);
  return sizeofHeader == 0x5c010000;
}

void
CheckHeaderNumber(const std::string & path, const std::string & name, double value)
{
  if (!(std::abs(value) <= kLargestHeaderNumber))
  {
    std::ostringstream message;
    message << "has an unusable " << name << " (" << value << ") in its NIfTI header: it must be finite and within "
            << "+-" << kLargestHeaderNumber;
    throw Error(path, message.str());
  }
}
} // namespace

void
CheckNiftiHeader(const std::string & path)
{
  gzFile file = gzopen(path.c_str(), "rb");
  if (!file)
    throw Error(path, "cannot open");
  char      header[348];
  const int headerBytes = gzread(file, header, sizeof(header));
  gzclose(file);
  if (headerBytes != static_cast<int>(sizeof(header)))
    return;
  // niftilib reads any header with NIfTI-1's magic, whatever its sizeof_hdr, in the byte order that makes dim[0]
  // 1..7; a header of size 348 without the magic is ANALYZE 7.5, whose bytes at the transforms mean other things.
  std::int32_t sizeofHeader;
  std::memcpy(&sizeofHeader, header, 4);
  // niftilib's NIFTI_VERSION: "n+N" or "niN" and a NUL, N in 1..9, is NIfTI whatever N says (a 348-byte header
  // with "n+2" is read as NIfTI-1, transforms included).
  const bool nifti1 = header[344] == 'n' && (header[345] == '+' || header[345] == 'i') && header[346] >= '1' &&
                      header[346] <= '9' && header[347] == '\0';
  if (!nifti1 && sizeofHeader != 348 && sizeofHeader != 0x5c010000) // NIfTI-2 or not NIfTI: ITK's
    return;
  const bool swapped = NiftiHeaderIsSwapped(header);
  const int  axes = HeaderShort(header, 40, swapped);
  if (axes < 1 || axes > 7)
    throw Error(path,
                "has an invalid dim[0] (" + std::to_string(axes) +
                  ") in its NIfTI header: the number of axes "
                  "must be 1..7");
  for (int d = 1; d <= axes; ++d)
  {
    const int length = HeaderShort(header, 40 + 2 * d, swapped);
    if (length < 1)
      throw Error(path,
                  "has an invalid dim[" + std::to_string(d) + "] (" + std::to_string(length) +
                    ") in its NIfTI header: an axis has at least one voxel");
    if (d <= 3) // the spacings; a time step or further pixdim is not read into a volume
      CheckHeaderNumber(path, "pixdim[" + std::to_string(d) + "]", HeaderFloat(header, 76 + 4 * d, swapped));
  }
  const float voxOffset = HeaderFloat(header, 108, swapped);
  CheckHeaderNumber(path, "vox_offset", voxOffset);
  if (voxOffset < 0.0f)
  {
    std::ostringstream message;
    message << "has a negative vox_offset (" << voxOffset << ") in its NIfTI header: the voxels start after it";
    throw Error(path, message.str());
  }
  if (nifti1 &&
      HeaderShort(header, 252, swapped) > 0) // qform_code: quatern_b, c, d and qoffset_x, y, z are used (of qfac,
  {                                          // pixdim[0], only the sign)
    static const char * const names[] = {
      "quatern_b", "quatern_c", "quatern_d", "qoffset_x", "qoffset_y", "qoffset_z"
    };
    for (int i = 0; i < 6; ++i)
      CheckHeaderNumber(path, names[i], HeaderFloat(header, 256 + 4 * i, swapped));
  }
  if (nifti1 && HeaderShort(header, 254, swapped) > 0) // sform_code: srow_x, srow_y, srow_z are used
    for (int i = 0; i < 12; ++i)
      CheckHeaderNumber(path,
                        std::string("srow_") + "xyz"[i / 4] + "[" + std::to_string(i % 4) + "]",
                        HeaderFloat(header, 280 + 4 * i, swapped));
}

// One pass: ITK's own path makes a second pass over the float volume for the rescale.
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
  if (sizeofHeader != 348 || NiftiHeaderIsSwapped(header)) // byte-swapped or NIfTI-2: leave the size check to ITK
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
} // namespace obscura
