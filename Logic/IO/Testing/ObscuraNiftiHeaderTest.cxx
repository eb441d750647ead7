// SPDX-License-Identifier: BSD-3-Clause
// The NIfTI-1 header checks made before ITK reads a header (CheckNiftiHeader, obscuraNiftiFile.h): each number ITK
// cannot take, in a header written by ITK itself and then poked, is refused with one line naming the file and the
// field; the numbers next to the bound still read.
#include "obscuraError.h"
#include "obscuraNiftiFile.h"
#include "obscuraTestData.h"
#include "obscuraTestErrors.h"
#include "obscuraVolumeIO.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <vector>

using namespace obscura;
using obscura_test::ErrorOf;

namespace
{
/** A 4x3x2 float volume as ITK writes it to `<dir>/clean.nii` (qform and sform codes set), and its bytes. */
std::vector<char>
CleanNifti(const std::string & dir)
{
  auto volume = VolumeType::New();
  volume->SetRegions(VolumeType::SizeType{ { 4, 3, 2 } });
  volume->Allocate();
  for (std::size_t i = 0; i < 24; ++i)
    volume->GetBufferPointer()[i] = static_cast<float>(i);
  WriteImage(volume.GetPointer(), dir + "/clean.nii");
  std::ifstream in(dir + "/clean.nii", std::ios::binary);
  return { std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>() };
}

/** `bytes` with the float at `offset` set to `value`, written to `<dir>/<name>.nii`; its path. */
std::string
Poked(const std::string & dir, const std::string & name, std::vector<char> bytes, std::size_t offset, float value)
{
  std::memcpy(bytes.data() + offset, &value, sizeof(value));
  const std::string path = dir + "/" + name + ".nii";
  std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return path;
}

struct HeaderFloat
{
  const char * name;
  std::size_t  offset;
};
const HeaderFloat kCheckedFloats[] = { { "pixdim[1]", 80 },  { "pixdim[3]", 88 },  { "vox_offset", 108 },
                                       { "quatern_b", 256 }, { "qoffset_z", 276 }, { "srow_x[0]", 280 },
                                       { "srow_x[3]", 292 }, { "srow_y[1]", 300 }, { "srow_z[3]", 324 } };
} // namespace

TEST(NiftiHeader, NonFiniteAndHugeNumbersAreRefusedByName)
{
  const std::string       dir = obscura_test::ScratchDir("NiftiHeader", "numbers");
  const std::vector<char> clean = CleanNifti(dir);
  ASSERT_EQ(ReadVolume(dir + "/clean.nii")->GetBufferPointer()[23], 23.0f);
  for (const HeaderFloat & field : kCheckedFloats)
    for (const float value : { std::numeric_limits<float>::quiet_NaN(),
                               std::numeric_limits<float>::infinity(),
                               -std::numeric_limits<float>::infinity(),
                               1.01e20f,
                               3e38f })
    {
      const std::string  path = Poked(dir, "bad", clean, field.offset, value);
      std::ostringstream expected;
      expected << path << ": has an unusable " << field.name << " (" << static_cast<double>(value)
               << ") in its NIfTI header: it must be finite and within +-1e+20";
      EXPECT_EQ(ErrorOf([&] { ReadVolume(path); }), expected.str());
    }
}

TEST(NiftiHeader, NumbersWithinTheBoundStillRead)
{
  const std::string       dir = obscura_test::ScratchDir("NiftiHeader", "bound");
  const std::vector<char> clean = CleanNifti(dir);
  // A spacing of 1e6 mm and an sform offset of 1e19 mm read (the sform's translation is read when its code is set).
  const auto far = ReadVolume(Poked(dir, "far", clean, 292, 1e19f));
  EXPECT_EQ(far->GetBufferPointer()[23], 23.0f);
  const auto wide = ReadVolume(Poked(dir, "wide", clean, 80, 1e6f));
  EXPECT_EQ(wide->GetLargestPossibleRegion().GetNumberOfPixels(), 24u);
}

TEST(NiftiHeader, BadAxesAndNegativeOffsetsAreRefused)
{
  const std::string       dir = obscura_test::ScratchDir("NiftiHeader", "axes");
  const std::vector<char> clean = CleanNifti(dir);
  auto                    withShort = [&](const std::string & name, std::size_t offset, std::int16_t value) {
    std::vector<char> bytes = clean;
    std::memcpy(bytes.data() + offset, &value, sizeof(value));
    const std::string path = dir + "/" + name + ".nii";
    std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    return path;
  };
  const std::string none = withShort("none", 40, 0);
  EXPECT_EQ(ErrorOf([&] { ReadVolume(none); }),
            none + ": has an invalid dim[0] (0) in its NIfTI header: the number of axes must be 1..7");
  const std::string eight = withShort("eight", 40, 8);
  EXPECT_EQ(ErrorOf([&] { ReadVolume(eight); }),
            eight + ": has an invalid dim[0] (8) in its NIfTI header: the number of axes must be 1..7");
  const std::string before = Poked(dir, "before", clean, 108, -352.0f);
  EXPECT_EQ(ErrorOf([&] { ReadVolume(before); }),
            before + ": has a negative vox_offset (-352) in its NIfTI header: the voxels start after it");
  const std::string negative = withShort("negative", 44, -3);
  EXPECT_EQ(ErrorOf([&] { ReadVolume(negative); }),
            negative + ": has an invalid dim[2] (-3) in its NIfTI header: an axis has at least one voxel");
}

TEST(NiftiHeader, ByteSwappedHeadersAreCheckedToo)
{
  const std::string dir = obscura_test::ScratchDir("NiftiHeader", "swapped");
  std::vector<char> bytes = CleanNifti(dir);
  const float       nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(bytes.data() + 300, &nan, sizeof(nan)); // srow_y[1]
  // The fields the check reads, swapped (the voxels are left as they are: the header is refused first).
  auto swap = [&](std::size_t offset, std::size_t size) {
    std::reverse(bytes.begin() + static_cast<std::ptrdiff_t>(offset),
                 bytes.begin() + static_cast<std::ptrdiff_t>(offset + size));
  };
  swap(0, 4);
  for (std::size_t d = 0; d < 8; ++d)
    swap(40 + 2 * d, 2);
  for (std::size_t f = 0; f < 8; ++f)
    swap(76 + 4 * f, 4);
  swap(108, 4);
  swap(252, 2);
  swap(254, 2);
  for (std::size_t f = 0; f < 18; ++f)
    swap(256 + 4 * f, 4);
  const std::string path = dir + "/swapped.nii";
  std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  // The check alone: this made-up file's bytes also parse as DICOM, which the reader tries first.
  EXPECT_EQ(ErrorOf([&] { CheckNiftiHeader(path); }),
            path + ": has an unusable srow_y[1] (nan) in its NIfTI header: it must be finite and within +-1e+20");
}
