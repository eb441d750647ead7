// SPDX-License-Identifier: BSD-3-Clause
// Output volumes are written raw unless asked (WriteCompression, a module's --compress): the file's own header says
// which, and the voxels read back are the same either way.
#include "obscuraTestData.h"
#include "obscuraTestErrors.h"
#include "obscuraTestVolumes.h"
#include "obscuraVolumeIO.h"
#include <gtest/gtest.h>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>

using namespace obscura;

namespace
{
const std::string kVolume = obscura_test::kSourceDir + "/Testing/Data/test-volume.mha";

std::string
Dir()
{
  return obscura_test::ScratchDir("WriteCompression", ::testing::UnitTest::GetInstance()->current_test_info()->name());
}

std::string
FileText(const std::string & path)
{
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

/** The header line that says how the voxels are stored: NRRD's "encoding: ..." or MetaImage's
 * "CompressedData = ...". */
std::string
StorageLine(const std::string & path)
{
  const std::string text = FileText(path);
  for (const char * key : { "encoding: ", "CompressedData = " })
    if (const std::size_t at = text.find(key); at != std::string::npos)
      return text.substr(at, text.find('\n', at) - at);
  return "(none)";
}

bool
IsGzipFile(const std::string & path)
{
  const std::string text = FileText(path);
  return text.size() > 2 && static_cast<unsigned char>(text[0]) == 0x1f && static_cast<unsigned char>(text[1]) == 0x8b;
}

void
ExpectSameVoxels(const VolumeType * a, const std::string & path)
{
  const VolumeType::Pointer b = ReadVolume(path);
  ASSERT_EQ(a->GetLargestPossibleRegion(), b->GetLargestPossibleRegion()) << path;
  EXPECT_EQ(a->GetSpacing(), b->GetSpacing()) << path;
  EXPECT_EQ(a->GetOrigin(), b->GetOrigin()) << path;
  EXPECT_EQ(0,
            std::memcmp(a->GetBufferPointer(),
                        b->GetBufferPointer(),
                        a->GetLargestPossibleRegion().GetNumberOfPixels() * sizeof(float)))
    << path;
}

/** Runs a module; true when it exits 0. */
bool
RunModule(const std::string & name, const std::string & args)
{
  const std::string cmd = obscura_test::kBinDir + "/" + name + " " + args + " > /dev/null";
  return std::system(cmd.c_str()) == 0;
}
} // namespace

TEST(WriteCompression, RawByDefaultGzipWhenAskedSameVoxels)
{
  const std::string         dir = Dir();
  const VolumeType::Pointer v = obscura_test::MakeVolume(
    17, 13, 11, 0.75, [](int x, int y, int z) { return float(x * 0.25 - y * y + 3 * z) / 7.f; });
  ASSERT_EQ(GetDefaultWriteCompression(), WriteCompression::Raw);
  WriteImage(v.GetPointer(), dir + "/default.nrrd");
  WriteImage(v.GetPointer(), dir + "/default.mha");
  WriteImage(v.GetPointer(), dir + "/raw.nrrd", WriteCompression::Raw);
  WriteImage(v.GetPointer(), dir + "/gzip.nrrd", WriteCompression::Gzip);
  WriteImage(v.GetPointer(), dir + "/gzip.mha", WriteCompression::Gzip);
  EXPECT_EQ(StorageLine(dir + "/default.nrrd"), "encoding: raw");
  EXPECT_EQ(StorageLine(dir + "/raw.nrrd"), "encoding: raw");
  EXPECT_EQ(StorageLine(dir + "/gzip.nrrd"), "encoding: gzip");
  EXPECT_EQ(StorageLine(dir + "/default.mha"), "CompressedData = False");
  EXPECT_EQ(StorageLine(dir + "/gzip.mha"), "CompressedData = True");
  // A raw NRRD is its header and the voxels' bytes, nothing else.
  const std::string raw = FileText(dir + "/raw.nrrd");
  EXPECT_EQ(0,
            std::memcmp(raw.data() + raw.size() - 17 * 13 * 11 * sizeof(float),
                        v->GetBufferPointer(),
                        17 * 13 * 11 * sizeof(float)));
  for (const char * f : { "default.nrrd", "default.mha", "raw.nrrd", "gzip.nrrd", "gzip.mha" })
    ExpectSameVoxels(v, dir + "/" + f);

  // The process default is what WriteImage(image, path) uses; NIfTI follows its name whatever the default.
  SetDefaultWriteCompression(WriteCompression::Gzip);
  WriteImage(v.GetPointer(), dir + "/defaultGzip.nrrd");
  SetDefaultWriteCompression(WriteCompression::Raw);
  EXPECT_EQ(StorageLine(dir + "/defaultGzip.nrrd"), "encoding: gzip");
  WriteImage(v.GetPointer(), dir + "/plain.nii");
  WriteImage(v.GetPointer(), dir + "/named.nii.gz");
  EXPECT_FALSE(IsGzipFile(dir + "/plain.nii"));
  EXPECT_TRUE(IsGzipFile(dir + "/named.nii.gz"));
  for (const char * f : { "defaultGzip.nrrd", "plain.nii", "named.nii.gz" })
    ExpectSameVoxels(v, dir + "/" + f);
}

TEST(WriteCompression, ModulesWriteRawUnlessCompressIsGiven)
{
  const std::string dir = Dir();
  ASSERT_TRUE(RunModule("ObscuraSpatialImportance", kVolume + " " + dir + "/raw.nrrd --radius 2"));
  ASSERT_TRUE(RunModule("ObscuraSpatialImportance", kVolume + " " + dir + "/gzip.nrrd --radius 2 --compress"));
  ASSERT_TRUE(
    RunModule("ObscuraVolumetricAO", kVolume + " " + dir + "/ao.mha --radius 2 --variance " + dir + "/variance.nrrd"));
  ASSERT_TRUE(
    RunModule("ObscuraVolumetricAO",
              kVolume + " " + dir + "/aoGzip.mha --radius 2 --compress --variance " + dir + "/varianceGzip.nrrd"));
  EXPECT_EQ(StorageLine(dir + "/raw.nrrd"), "encoding: raw");
  EXPECT_EQ(StorageLine(dir + "/gzip.nrrd"), "encoding: gzip");
  EXPECT_EQ(StorageLine(dir + "/ao.mha"), "CompressedData = False");
  EXPECT_EQ(StorageLine(dir + "/aoGzip.mha"), "CompressedData = True");
  EXPECT_EQ(StorageLine(dir + "/variance.nrrd"), "encoding: raw");
  EXPECT_EQ(StorageLine(dir + "/varianceGzip.nrrd"), "encoding: gzip");
  ExpectSameVoxels(ReadVolume(dir + "/raw.nrrd"), dir + "/gzip.nrrd");
  ExpectSameVoxels(ReadVolume(dir + "/ao.mha"), dir + "/aoGzip.mha");
  ExpectSameVoxels(ReadVolume(dir + "/variance.nrrd"), dir + "/varianceGzip.nrrd");
}
