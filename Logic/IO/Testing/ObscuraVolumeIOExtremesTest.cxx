// SPDX-License-Identifier: BSD-3-Clause
// The readers on extreme numbers, through files ITK writes: spacings from 1e-6 to 1e6 mm, a 0.02 mm micro-CT and a
// 0.1 x 0.1 x 10 mm grid, denormal and float-maximum voxels, values beyond float, one- and two-slice files.
#include "obscuraTestErrors.h"
#include "obscuraTestVolumes.h"
#include "obscuraVolumeIO.h"

#include "itkImageFileWriter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

using namespace obscura;
using obscura_test::ErrorOf;
using obscura_test::ExpectMessage;

namespace
{
const char * const kFormats[] = { ".nrrd", ".mha", ".nii", ".nii.gz" };

std::string
Scratch(const std::string & name)
{
  return obscura_test::ScratchDir("VolumeIOExtremes", name);
}

/** A float volume of the given size and spacing whose voxel i holds values[i % values.size()]. */
VolumeType::Pointer
Volume(int nx, int ny, int nz, const VolumeType::SpacingType & spacing, const std::vector<float> & values)
{
  auto v = obscura_test::MakeVolume(
    nx, ny, nz, 1.0, [&](int x, int y, int z) { return values[std::size_t((z * ny + y) * nx + x) % values.size()]; });
  v->SetSpacing(spacing);
  return v;
}

VolumeType::SpacingType
Spacing(double x, double y, double z)
{
  VolumeType::SpacingType s;
  s[0] = x;
  s[1] = y;
  s[2] = z;
  return s;
}

/** What a format keeps of a spacing: NIfTI's pixdim is a 32-bit float, NRRD and MetaImage keep the double. */
double
Kept(double spacing, const std::string & format)
{
  return format.rfind(".nii", 0) == 0 ? double(float(spacing)) : spacing;
}
} // namespace

TEST(VolumeIOExtremes, SpacingsFromAMicrometreToAKilometreAreReadAsWritten)
{
  // Every finite positive spacing is a valid grid: read back as written (NIfTI: to float's precision, 6e-8
  // relative), the voxels untouched.
  const std::string        dir = Scratch("spacing");
  const std::vector<float> values{ 0.f, 1.f, 2.f, 3.f, 4.f };
  for (const auto & spacing : { Spacing(1e-6, 1e-6, 1e-6),
                                Spacing(1e-3, 1e-3, 1e-3),
                                Spacing(0.02, 0.02, 0.02),
                                Spacing(1e3, 1e3, 1e3),
                                Spacing(1e6, 1e6, 1e6),
                                Spacing(0.1, 0.1, 10.0) })
    for (const std::string format : kFormats)
    {
      const std::string path = dir + "/v" + std::string(format).replace(0, 1, "_") + format;
      WriteImage<VolumeType>(Volume(4, 3, 2, spacing, values), path);
      const auto back = ReadVolume(path);
      for (unsigned int d = 0; d < 3; ++d)
        EXPECT_NEAR(back->GetSpacing()[d], Kept(spacing[d], format), 1e-15 * spacing[d])
          << format << " axis " << d << " spacing " << spacing[d];
      EXPECT_EQ(back->GetPixel({ { 1, 2, 1 } }), values[((1 * 3 + 2) * 4 + 1) % values.size()]);
    }
}

TEST(VolumeIOExtremes, DenormalAndFloatMaximumVoxelsAreReadBitForBit)
{
  // Float voxels are kept as stored, bit for bit: the smallest denormal, a denormal, float's largest and smallest
  // normal numbers, their negatives, 1e30, zero and negative zero (no flush to zero, no clamp).
  const float              tiny = std::numeric_limits<float>::denorm_min(), big = std::numeric_limits<float>::max();
  const std::vector<float> values{
    tiny, -tiny, 3.0e-40f, big, -big, std::numeric_limits<float>::min(), 1e30f, 0.f, -0.f
  };
  const std::string dir = Scratch("voxels");
  for (const std::string format : kFormats)
  {
    const std::string path = dir + "/v" + std::string(format).replace(0, 1, "_") + format;
    const auto        volume = Volume(3, 3, 2, Spacing(1, 1, 1), values);
    WriteImage<VolumeType>(volume, path);
    const auto back = ReadVolume(path);
    EXPECT_EQ(0, std::memcmp(back->GetBufferPointer(), volume->GetBufferPointer(), 18 * sizeof(float))) << format;
  }
}

TEST(VolumeIOExtremes, ValuesBeyondFloatAreRefusedWithTheReason)
{
  // A double file holding 1e39 cannot become a float volume: the read says how many voxels and why.
  const std::string dir = Scratch("double");
  using DoubleImage = itk::Image<double, 3>;
  auto image = DoubleImage::New();
  image->SetRegions(DoubleImage::SizeType{ { 2, 2, 2 } });
  image->Allocate();
  image->FillBuffer(1.0);
  image->SetPixel({ { 1, 0, 1 } }, 1e39);
  image->SetPixel({ { 0, 1, 0 } }, -1e300);
  for (const std::string format : { ".nrrd", ".mha" })
  {
    const std::string path = dir + "/wide" + std::string(format).replace(0, 1, "_") + format;
    auto              writer = itk::ImageFileWriter<DoubleImage>::New();
    writer->SetInput(image);
    writer->SetFileName(path);
    writer->Update();
    ExpectMessage(ErrorOf([&] { ReadVolume(path); }),
                  { path + ": has 2 NaN or infinite voxels as float (a value beyond float's range, +-3.4e38, is "
                           "infinite)" });
  }
}

TEST(VolumeIOExtremes, OneAndTwoSliceFilesAreRead)
{
  // A header with three axes and one or two slices is a volume: read with its size and its slice spacing.
  const std::string dir = Scratch("slices");
  for (const int slices : { 1, 2 })
    for (const std::string format : kFormats)
    {
      const std::string path = dir + "/s" + std::to_string(slices) + std::string(format).replace(0, 1, "_") + format;
      WriteImage<VolumeType>(Volume(5, 4, slices, Spacing(0.5, 0.5, 3.0), { 1.f, 2.f, 7.f }), path);
      const auto back = ReadVolume(path);
      EXPECT_EQ(back->GetLargestPossibleRegion().GetSize(),
                (VolumeType::SizeType{ { 5, 4, itk::SizeValueType(slices) } }))
        << path;
      EXPECT_EQ(back->GetSpacing()[2], 3.0) << path;
      EXPECT_EQ(back->GetPixel({ { 4, 3, slices - 1 } }),
                Volume(5, 4, slices, Spacing(1, 1, 1), { 1.f, 2.f, 7.f })->GetPixel({ { 4, 3, slices - 1 } }))
        << path;
    }
}
