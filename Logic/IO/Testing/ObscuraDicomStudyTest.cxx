// DICOM study listing and series reading (Logic/IO/obscuraDicomStudy.h) on pydicom's real test files. Expected
// tags and voxel values were read independently with pydicom (raw PixelData words * slope + intercept).
#include "obscuraDicomStudy.h"
#include "obscuraError.h"
#include "obscuraTestData.h"
#include "obscuraTestErrors.h"
#include "obscuraVolumeIO.h"

#include "gdcmReader.h"
#include "gdcmWriter.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <functional>

namespace fs = std::filesystem;
using namespace obscura;

using obscura_test::ErrorOf;
using obscura_test::ExpectMessage;

namespace
{
const std::string kStudy = obscura_test::kPydicomData + "/dicomdirtests";
const std::string kCT5N = kStudy + "/98892001/CT5N";
const std::string kCT5NUID = "1.3.6.1.4.1.5962.1.1.0.0.0.1194734704.16302.0.6";
const std::string kCT2UID = "1.3.6.1.4.1.5962.1.1.0.0.0.1196530851.28319.0.2";         // one slice 200 mm away
const std::string kCT2NUID = "1.3.6.1.4.1.5962.1.1.0.0.0.1194734704.16302.0.2";        // two scouts, two planes
const std::string kMR700UID = "1.3.6.1.4.1.5962.1.1.0.0.0.1196533885.18148.0.118";     // rotating localizer
const std::string kLocalizerUID = "1.3.6.1.4.1.5962.1.1.0.0.0.1196533885.18148.0.481"; // one slice
const std::string kTinyAlphaUID = "1.2.826.0.1.3680043.8.498.73052100648462801855733330064330327590";
// CT5N's files from the lowest slice (z = -1.2375) to the highest (z = 8.7625); stored in reverse order.
const std::vector<std::string> kCT5NAscending{ "3353", "3023", "2693", "2392", "2062" };

std::string
Scratch(const std::string & name)
{
  return obscura_test::ScratchDir("DicomStudy", name);
}

/** Copies a DICOM file, changing its dataset on the way (gdcm keeps every other element as it was). */
void
CopyEdited(const std::string & src, const std::string & dst, const std::function<void(gdcm::DataSet &)> & edit)
{
  gdcm::Reader reader;
  reader.SetFileName(src.c_str());
  ASSERT_TRUE(reader.Read()) << src;
  edit(reader.GetFile().GetDataSet());
  gdcm::Writer writer;
  writer.SetFile(reader.GetFile());
  writer.SetFileName(dst.c_str());
  ASSERT_TRUE(writer.Write()) << dst;
}

/** Replaces the bytes of an existing element (its VR stays), padding text to an even length as DICOM requires. */
void
SetBytes(gdcm::DataSet & ds, const gdcm::Tag & tag, std::string bytes)
{
  if (bytes.size() % 2)
    bytes += ' ';
  gdcm::DataElement element = ds.GetDataElement(tag);
  element.SetByteValue(bytes.data(), static_cast<uint32_t>(bytes.size()));
  ds.Replace(element);
}

const gdcm::Tag kPositionTag(0x0020, 0x0032);
} // namespace

TEST(DicomStudy, ListsTheMixedStudy)
{
  const std::vector<DicomSeriesInfo> series = ListDicomSeries(kStudy);
  // 14 image series, 81 image files (pydicom's count); the DICOMDIRs and README files are skipped.
  ASSERT_EQ(series.size(), 14u);
  int files = 0;
  for (const DicomSeriesInfo & s : series)
    files += s.sliceCount;
  EXPECT_EQ(files, 81);
  EXPECT_TRUE(std::is_sorted(
    series.begin(), series.end(), [](const DicomSeriesInfo & a, const DicomSeriesInfo & b) { return a.uid < b.uid; }));

  auto find = [&series](const std::string & uid) {
    auto it = std::find_if(series.begin(), series.end(), [&uid](const DicomSeriesInfo & s) { return s.uid == uid; });
    EXPECT_NE(it, series.end()) << uid;
    return *it;
  };
  const DicomSeriesInfo ct5n = find(kCT5NUID);
  EXPECT_EQ(ct5n.modality, "CT");
  EXPECT_EQ(ct5n.description, "SmartScore - Gated 0.5 sec");
  EXPECT_EQ(ct5n.sliceCount, 5);
  EXPECT_TRUE(ct5n.hasGeometry);
  EXPECT_TRUE(ct5n.singleOrientation);
  EXPECT_EQ(ct5n.files.size(), 5u);
  const DicomSeriesInfo mr700 = find(kMR700UID);
  EXPECT_EQ(mr700.sliceCount, 7);
  EXPECT_TRUE(mr700.hasGeometry);
  EXPECT_FALSE(mr700.singleOrientation);
  const DicomSeriesInfo tiny = find(kTinyAlphaUID);
  EXPECT_EQ(tiny.sliceCount, 50);
  EXPECT_FALSE(tiny.hasGeometry);
  EXPECT_EQ(find(kCT2UID).sliceCount, 4);
  EXPECT_EQ(find(kCT2NUID).sliceCount, 2);
  EXPECT_FALSE(find(kCT2NUID).singleOrientation);
}

TEST(DicomStudy, DicomDirGivesTheSameListing)
{
  EXPECT_TRUE(IsDicomDir(kStudy + "/DICOMDIR"));
  EXPECT_FALSE(IsDicomDir(kCT5N + "/2062"));
  const auto fromFolder = ListDicomSeries(kStudy);
  const auto fromDicomDir = ListDicomSeries(kStudy + "/DICOMDIR");
  ASSERT_EQ(fromFolder.size(), fromDicomDir.size());
  for (std::size_t i = 0; i < fromFolder.size(); ++i)
  {
    EXPECT_EQ(fromFolder[i].uid, fromDicomDir[i].uid);
    EXPECT_EQ(fromFolder[i].files, fromDicomDir[i].files);
  }
}

TEST(DicomStudy, DefaultSeriesIsCT5NSortedAscending)
{
  // The largest series with one orientation: CT5N (MR700 has 7 slices but rotates, TINY_ALPHA has no geometry).
  for (const std::string & path : { kStudy, kStudy + "/DICOMDIR" })
  {
    SCOPED_TRACE(path);
    VolumeType::Pointer v = ReadVolume(path);
    EXPECT_EQ(v->GetLargestPossibleRegion().GetSize(), (VolumeType::SizeType{ { 16, 16, 5 } }));
    EXPECT_NEAR(v->GetOrigin()[0], -72.199997, 1e-6);
    EXPECT_NEAR(v->GetOrigin()[1], -143.0, 1e-6);
    EXPECT_NEAR(v->GetOrigin()[2], -1.2375, 1e-6); // the lowest slice
    EXPECT_NEAR(v->GetSpacing()[0], 0.488281, 1e-6);
    EXPECT_NEAR(v->GetSpacing()[1], 0.488281, 1e-6);
    EXPECT_NEAR(v->GetSpacing()[2], 2.5, 1e-6);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        EXPECT_NEAR(v->GetDirection()[i][j], i == j ? 1.0 : 0.0, 1e-9);
    // HU = stored * 1 - 1024, per slice from the lowest (file 3353) to the highest (file 2062).
    EXPECT_EQ(v->GetPixel({ { 0, 0, 0 } }), -33.0f);
    EXPECT_EQ(v->GetPixel({ { 5, 3, 0 } }), -127.0f);
    EXPECT_EQ(v->GetPixel({ { 7, 9, 0 } }), -74.0f);
    EXPECT_EQ(v->GetPixel({ { 15, 15, 2 } }), -666.0f);
    EXPECT_EQ(v->GetPixel({ { 0, 0, 4 } }), -50.0f);
    EXPECT_EQ(v->GetPixel({ { 15, 15, 4 } }), -729.0f);
    const double expectedSums[5] = { -17594, -9701, -10964, -48364, -90697 };
    for (int k = 0; k < 5; ++k)
    {
      double sum = 0;
      for (int y = 0; y < 16; ++y)
        for (int x = 0; x < 16; ++x)
          sum += v->GetPixel({ { x, y, k } });
      EXPECT_EQ(sum, expectedSums[k]) << "slice " << k;
    }
  }
  // Selecting it by UID, or reading its own folder, gives the same volume.
  VolumeType::Pointer byUID = ReadDicomSeries(kStudy, kCT5NUID);
  VolumeType::Pointer folder = ReadVolume(kCT5N);
  EXPECT_EQ(byUID->GetPixel({ { 15, 15, 4 } }), -729.0f);
  EXPECT_EQ(folder->GetPixel({ { 15, 15, 4 } }), -729.0f);
  EXPECT_EQ(folder->GetOrigin(), byUID->GetOrigin());
}

TEST(DicomStudy, SingleFileValuesMatchPydicom)
{
  VolumeType::Pointer ct = ReadDicomFile(obscura_test::kPydicomData + "/CT_small.dcm");
  EXPECT_EQ(ct->GetLargestPossibleRegion().GetSize(), (VolumeType::SizeType{ { 128, 128, 1 } }));
  EXPECT_EQ(ct->GetPixel({ { 0, 0, 0 } }), -849.0f); // stored 175, intercept -1024
  EXPECT_EQ(ct->GetPixel({ { 64, 64, 0 } }), 904.0f);
  EXPECT_EQ(ct->GetPixel({ { 10, 100, 0 } }), 94.0f);
  EXPECT_EQ(ct->GetPixel({ { 127, 127, 0 } }), -115.0f);
  EXPECT_NEAR(ct->GetSpacing()[0], 0.661468, 1e-6);
  EXPECT_NEAR(ct->GetOrigin()[0], -158.135803, 1e-5);
  EXPECT_NEAR(ct->GetOrigin()[2], -75.699997, 1e-5);

  // The same MR slice in several transfer syntaxes gives the same voxels (lossless ones only).
  VolumeType::Pointer mr = ReadDicomFile(obscura_test::kPydicomData + "/MR_small.dcm");
  EXPECT_EQ(mr->GetPixel({ { 0, 0, 0 } }), 905.0f);
  EXPECT_EQ(mr->GetPixel({ { 32, 32, 0 } }), 182.0f);
  EXPECT_EQ(mr->GetPixel({ { 10, 50, 0 } }), 357.0f);
  EXPECT_EQ(mr->GetPixel({ { 63, 63, 0 } }), 862.0f);
  double sum = 0;
  for (unsigned int i = 0; i < 64 * 64; ++i)
    sum += mr->GetBufferPointer()[i];
  EXPECT_EQ(sum, 2125338.0);
  for (const char * variant : { "MR_small_bigendian.dcm", "MR_small_implicit.dcm", "MR_small_RLE.dcm" })
  {
    VolumeType::Pointer other = ReadDicomFile(obscura_test::kPydicomData + "/" + variant);
    ASSERT_EQ(other->GetLargestPossibleRegion().GetSize(), mr->GetLargestPossibleRegion().GetSize()) << variant;
    EXPECT_EQ(std::memcmp(other->GetBufferPointer(), mr->GetBufferPointer(), 64 * 64 * sizeof(float)), 0) << variant;
  }
}

TEST(DicomStudy, BadSeriesAreRefusedWithTheReason)
{
  ExpectMessage(
    ErrorOf([] { ReadDicomSeries(kStudy, kCT2UID); }),
    { kStudy + ": series " + kCT2UID + ": has irregular slice spacing (gaps min 1.25, median 1.25, max 202.5 mm)" });
  ExpectMessage(ErrorOf([] { ReadDicomSeries(kStudy, kCT2NUID); }),
                { kStudy + ": series " + kCT2NUID + ": mixes slice orientations" });
  ExpectMessage(ErrorOf([] { ReadVolume(kStudy, kMR700UID); }),
                { kStudy + ": series " + kMR700UID + ": mixes slice orientations" });
  ExpectMessage(ErrorOf([] { ReadDicomSeries(kStudy, kLocalizerUID); }),
                { kStudy + ": series " + kLocalizerUID + ": has only one slice; a volume needs at least 2" });
  ExpectMessage(ErrorOf([] { ReadDicomSeries(kStudy, kTinyAlphaUID); }),
                { kStudy + ": series " + kTinyAlphaUID + ": has no image geometry" });
  ExpectMessage(ErrorOf([] { ReadDicomSeries(kStudy, "9.9.9"); }),
                { kStudy + ": no series with UID 9.9.9; available: ", kCT5NUID + " (CT, 5 slices)", kCT2UID });
}

TEST(DicomStudy, BadFilesAndFolders)
{
  const std::string truncated = obscura_test::kPydicomData + "/MR_truncated.dcm";
  // gdcm reads this file's short Pixel Data with a warning only; CheckDicomFilesParse turns that into an error,
  // before the single-slice check could hide it.
  ExpectMessage(ErrorOf([&] { ReadVolume(truncated); }),
                { truncated + ": is truncated: its pixel data is incomplete" });
  ExpectMessage(ErrorOf([&] { ReadDicomFile(truncated); }), { truncated + ": is truncated" });
  // A slice cut short inside a study is named, not skipped (skipping would turn into a spacing error).
  const std::string study = Scratch("cut-study");
  const std::string ct5n = obscura_test::kPydicomData + "/dicomdirtests/98892001/CT5N";
  std::string       victim;
  for (const auto & entry : fs::directory_iterator(ct5n))
  {
    fs::copy_file(entry.path(), study + "/" + entry.path().filename().string(), fs::copy_options::overwrite_existing);
    victim = study + "/" + entry.path().filename().string();
  }
  const auto bytes = fs::file_size(victim);
  fs::resize_file(victim, bytes - 100); // the end of the pixel data
  ExpectMessage(ErrorOf([&] { ReadVolume(study); }), { victim + ": is truncated" });
  const std::string text = obscura_test::kPydicomData + "/dicomdirtests/README.txt";
  EXPECT_FALSE(IsDicomFile(text));
  ExpectMessage(ErrorOf([&] { ReadDicomFile(text); }), { text + ": is not a DICOM file" });

  const std::string empty = Scratch("empty");
  ExpectMessage(ErrorOf([&] { ListDicomSeries(empty); }), { empty + ": no DICOM images found" });
  const std::string onlyText = Scratch("text");
  fs::copy_file(text, onlyText + "/README.txt");
  ExpectMessage(ErrorOf([&] { ReadVolume(onlyText); }), { onlyText + ": no DICOM images found" });
  ExpectMessage(ErrorOf([&] { ListDicomSeries(empty + "/missing"); }), { empty + "/missing: no such file" });
}

TEST(DicomStudy, DuplicatePositionsAreRefused)
{
  const std::string dir = Scratch("duplicate");
  for (const std::string & f : kCT5NAscending)
    fs::copy_file(kCT5N + "/" + f, dir + "/" + f);
  fs::copy_file(kCT5N + "/2693", dir + "/2693-again");
  ExpectMessage(ErrorOf([&] { ReadVolume(dir); }),
                { dir + ": series " + kCT5NUID + ": has 1 duplicate slice positions" });
}

TEST(DicomStudy, GantryTiltIsRefused)
{
  const std::string dir = Scratch("tilt");
  // Shift each slice along y by tan(5 deg) * its height: a 5 degree sheared stack, same 2.5 mm gaps along z.
  for (std::size_t k = 0; k < kCT5NAscending.size(); ++k)
    CopyEdited(kCT5N + "/" + kCT5NAscending[k], dir + "/" + kCT5NAscending[k], [k](gdcm::DataSet & ds) {
      const double y = -143.0 + std::tan(5.0 * M_PI / 180.0) * 2.5 * k, z = -1.2375 + 2.5 * k;
      SetBytes(ds, kPositionTag, "-72.199997\\" + std::to_string(y) + "\\" + std::to_string(z));
    });
  const std::string message = ErrorOf([&] { ReadVolume(dir); });
  ExpectMessage(message, { dir + ": series " + kCT5NUID + ": slice positions are 5", "degrees off the slice normal" });

  // The unsheared copies read fine: the edit itself is not what is refused.
  const std::string straight = Scratch("straight");
  for (std::size_t k = 0; k < kCT5NAscending.size(); ++k)
    CopyEdited(kCT5N + "/" + kCT5NAscending[k], straight + "/" + kCT5NAscending[k], [k](gdcm::DataSet & ds) {
      SetBytes(ds, kPositionTag, "-72.199997\\-143.0\\" + std::to_string(-1.2375 + 2.5 * k));
    });
  EXPECT_NEAR(ReadVolume(straight)->GetSpacing()[2], 2.5, 1e-6);
}

TEST(DicomStudy, SignedTwelveBitPixelsAreSignExtended)
{
  // CT5N rewritten as Bits Stored 12 / High Bit 11 / signed, with junk in the 4 unused high bits: a reader that
  // ignores Bits Stored would see 0xAFFF = -20481 instead of the 12-bit value -1.
  const std::string dir = Scratch("bits12");
  const uint16_t    words[3] = { 0xAFFF /* -1 */, 0x5123 /* 0x123 = 291 */, 0x0800 /* -2048 */ };
  for (const std::string & f : kCT5NAscending)
    CopyEdited(kCT5N + "/" + f, dir + "/" + f, [&words](gdcm::DataSet & ds) {
      const uint16_t bitsStored = 12, highBit = 11;
      SetBytes(ds, gdcm::Tag(0x0028, 0x0101), std::string(reinterpret_cast<const char *>(&bitsStored), 2));
      SetBytes(ds, gdcm::Tag(0x0028, 0x0102), std::string(reinterpret_cast<const char *>(&highBit), 2));
      gdcm::DataElement     pixels = ds.GetDataElement(gdcm::Tag(0x7fe0, 0x0010));
      std::vector<uint16_t> data(16 * 16, 0x0400); // 1024: 0 HU
      std::copy(words, words + 3, data.begin());
      pixels.SetByteValue(reinterpret_cast<const char *>(data.data()), static_cast<uint32_t>(data.size() * 2));
      ds.Replace(pixels);
    });
  VolumeType::Pointer v = ReadVolume(dir);
  EXPECT_EQ(v->GetPixel({ { 0, 0, 2 } }), -1.0f - 1024.0f);
  EXPECT_EQ(v->GetPixel({ { 1, 0, 2 } }), 291.0f - 1024.0f);
  EXPECT_EQ(v->GetPixel({ { 2, 0, 2 } }), -2048.0f - 1024.0f);
  EXPECT_EQ(v->GetPixel({ { 3, 0, 2 } }), 0.0f);
}
