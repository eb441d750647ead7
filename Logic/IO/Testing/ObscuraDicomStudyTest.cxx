// SPDX-License-Identifier: BSD-3-Clause
// DICOM study listing and series reading (Logic/IO/obscuraDicomStudy.h) on pydicom's real test files. Expected
// tags and voxel values were read independently with pydicom (raw PixelData words * slope + intercept).
#include "obscuraDicomStudy.h"
#include "obscuraError.h"
#include "obscuraTestData.h"
#include "obscuraTestErrors.h"
#include "obscuraVolumeIO.h"

#include "gdcmReader.h"
#include "gdcmWriter.h"

#include "itkGDCMImageIO.h"
#include "itkImageRegionConstIteratorWithIndex.h"
#include "itkImageSeriesReader.h"
#include "itkMultiThreaderBase.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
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

TEST(DicomStudy, RegularSeriesIsReadAsStackedWithoutNotice)
{
  // The slices stacked by ITK's own series reader, in the ascending order, are the reference.
  auto reader = itk::ImageSeriesReader<VolumeType>::New();
  reader->SetImageIO(itk::GDCMImageIO::New());
  std::vector<std::string> files;
  for (const std::string & f : kCT5NAscending)
    files.push_back(kCT5N + "/" + f);
  reader->SetFileNames(files);
  reader->Update();
  VolumeType::Pointer stacked = reader->GetOutput();

  VolumeReadNotes notes;
  notes.regularised = true; // reset by the reader
  notes.notice = "stale";
  VolumeType::Pointer v = ReadVolume(kCT5N, "", &notes);
  EXPECT_FALSE(notes.regularised);
  EXPECT_EQ(notes.notice, "");
  EXPECT_NEAR(notes.tiltDegrees, 0.0, 1e-9);
  EXPECT_NEAR(notes.gapMin, 2.5, 1e-9);
  EXPECT_NEAR(notes.gapMedian, 2.5, 1e-9);
  EXPECT_NEAR(notes.gapMax, 2.5, 1e-9);
  EXPECT_NEAR(notes.largestDisplacementMm, 0.0, 1e-9);
  ASSERT_EQ(v->GetLargestPossibleRegion(), stacked->GetLargestPossibleRegion());
  EXPECT_EQ(std::memcmp(v->GetBufferPointer(), stacked->GetBufferPointer(), 16 * 16 * 5 * sizeof(float)), 0);
  EXPECT_EQ(v->GetSpacing(), stacked->GetSpacing());
  EXPECT_EQ(v->GetOrigin(), stacked->GetOrigin());

  // A file that is no DICOM series leaves the notes at their defaults.
  const std::string nrrd = Scratch("notes") + "/v.nrrd";
  WriteImage(v.GetPointer(), nrrd);
  notes.regularised = true;
  notes.gapMedian = 7.0;
  ReadVolume(nrrd, "", &notes);
  EXPECT_FALSE(notes.regularised);
  EXPECT_EQ(notes.gapMedian, 0.0);
}

namespace
{
// Crafted series: 16 columns x 12 rows, 0.4 mm between columns and 0.5 mm between rows, oblique cosines with exact
// decimal values. A slice is placed by its origin (u, v, t) in the (row, column, normal) frame and stores
// f + 1024 (rescale intercept -1024), f linear in the patient position: every stored value is an integer.
using Vec = std::array<double, 3>;
const Vec                    kRow{ 0.6, 0.8, 0.0 }, kColumn{ 0.0, 0.0, -1.0 }, kNormal{ -0.8, 0.6, 0.0 };
constexpr double             kSx = 0.4, kSy = 0.5;
constexpr itk::SizeValueType kColumns = 16, kRows = 12;
constexpr double             kAlpha = 10.0, kBeta = 40.0, kGamma = -10.0, kOffset = 1500.0;

double
Linear(double u, double v, double t)
{
  return kAlpha * u + kBeta * v + kGamma * t + kOffset;
}

double
DotV(const Vec & a, const Vec & b)
{
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

void
WriteCraftedSeries(const std::string & dir, const std::vector<Vec> & frames)
{
  const std::string template_ = kCT5N + "/" + kCT5NAscending[0];
  for (std::size_t k = 0; k < frames.size(); ++k)
  {
    const auto [u0, v0, t0] = frames[k];
    // Named from the highest slice down, as CT5N's files are: the reader sorts by position, not by name.
    CopyEdited(template_, dir + "/slice" + std::to_string(frames.size() - k), [&](gdcm::DataSet & ds) {
      char position[128];
      std::snprintf(position,
                    sizeof(position),
                    "%.6f\\%.6f\\%.6f",
                    u0 * kRow[0] + v0 * kColumn[0] + t0 * kNormal[0],
                    u0 * kRow[1] + v0 * kColumn[1] + t0 * kNormal[1],
                    u0 * kRow[2] + v0 * kColumn[2] + t0 * kNormal[2]);
      SetBytes(ds, kPositionTag, position);
      SetBytes(ds, gdcm::Tag(0x0020, 0x0037), "0.6\\0.8\\0\\0\\0\\-1");
      SetBytes(ds, gdcm::Tag(0x0028, 0x0030), "0.5\\0.4"); // row spacing \ column spacing
      const uint16_t rows = kRows, columns = kColumns;
      SetBytes(ds, gdcm::Tag(0x0028, 0x0010), std::string(reinterpret_cast<const char *>(&rows), 2));
      SetBytes(ds, gdcm::Tag(0x0028, 0x0011), std::string(reinterpret_cast<const char *>(&columns), 2));
      std::vector<int16_t> data(kRows * kColumns);
      for (itk::SizeValueType j = 0; j < kRows; ++j)
        for (itk::SizeValueType i = 0; i < kColumns; ++i)
          data[j * kColumns + i] = static_cast<int16_t>(std::lround(Linear(u0 + i * kSx, v0 + j * kSy, t0) + 1024.0));
      gdcm::DataElement pixels = ds.GetDataElement(gdcm::Tag(0x7fe0, 0x0010));
      pixels.SetByteValue(reinterpret_cast<const char *>(data.data()), static_cast<uint32_t>(data.size() * 2));
      ds.Replace(pixels);
    });
  }
}

/** Checks a regularised crafted series voxel by voxel against the definition: inside the acquired slab (between
 * the first and last slice along the normal, and within the pixel centres of the slices weighted at the voxel's
 * (sheared) in-plane position) the linear function itself, outside it the series' minimum. Returns the number of
 * voxels inside. */
std::size_t
ExpectLinearInsideMinimumOutside(const VolumeType * v, const std::vector<Vec> & frames)
{
  double minimum = std::numeric_limits<double>::max();
  for (const auto & [u0, v0, t0] : frames)
    for (itk::SizeValueType j = 0; j < kRows; ++j)
      for (itk::SizeValueType i = 0; i < kColumns; ++i)
        minimum = std::min(minimum, Linear(u0 + i * kSx, v0 + j * kSy, t0));
  auto        within = [](double value, double high) { return value >= -1e-9 && value <= high + 1e-9; };
  std::size_t inside = 0, wrong = 0;
  for (itk::ImageRegionConstIteratorWithIndex<VolumeType> it(v, v->GetLargestPossibleRegion()); !it.IsAtEnd(); ++it)
  {
    VolumeType::PointType x;
    v->TransformIndexToPhysicalPoint(it.GetIndex(), x);
    const Vec    p{ x[0], x[1], x[2] };
    const double u = DotV(p, kRow), w = DotV(p, kColumn), t = DotV(p, kNormal);
    bool         in = within(t - frames.front()[2], frames.back()[2] - frames.front()[2]);
    for (std::size_t k = 0; in && k + 1 < frames.size(); ++k)
    {
      const double t0 = frames[k][2], t1 = frames[k + 1][2];
      if (t < t0 - 1e-9 || t > t1 + 1e-9 || (t > t1 - 1e-9 && k + 2 < frames.size()))
        continue; // not this pair (a voxel on an inner slice belongs to the pair above it)
      for (std::size_t s : { k, k + 1 })
        if (std::abs(t - frames[s][2]) < std::abs(t1 - t0) - 1e-9) // a slice of weight > 0
          in = in && within((u - frames[s][0]) / kSx, kColumns - 1.0) && within((w - frames[s][1]) / kSy, kRows - 1.0);
      break;
    }
    const double expected = in ? Linear(u, w, t) : minimum;
    inside += in ? 1 : 0;
    if (std::abs(it.Get() - expected) > 1e-6 * std::abs(expected))
      if (++wrong <= 5)
        ADD_FAILURE() << "voxel " << it.GetIndex() << (in ? " inside" : " outside") << ": " << it.Get()
                      << " instead of " << expected;
  }
  EXPECT_EQ(wrong, 0u);
  return inside;
}

void
ExpectGrid(const VolumeType * v, const VolumeType::SizeType & size, const Vec & origin, double sliceSpacing)
{
  EXPECT_EQ(v->GetLargestPossibleRegion().GetSize(), size);
  for (unsigned int i = 0; i < 3; ++i)
  {
    EXPECT_NEAR(v->GetOrigin()[i], origin[0] * kRow[i] + origin[1] * kColumn[i] + origin[2] * kNormal[i], 1e-9);
    EXPECT_NEAR(v->GetDirection()[i][0], kRow[i], 1e-12);
    EXPECT_NEAR(v->GetDirection()[i][1], kColumn[i], 1e-12);
    EXPECT_NEAR(v->GetDirection()[i][2], kNormal[i], 1e-12);
  }
  EXPECT_NEAR(v->GetSpacing()[0], kSx, 1e-9);
  EXPECT_NEAR(v->GetSpacing()[1], kSy, 1e-9);
  EXPECT_NEAR(v->GetSpacing()[2], sliceSpacing, 1e-9);
}
} // namespace

TEST(DicomStudy, TiltedSeriesAreRegularised)
{
  if (!obscura_test::FileExists(kCT5N))
    GTEST_SKIP() << kCT5N << " absent (python3-pydicom): the crafted series are built from it";
  struct Case
  {
    const char *         name;
    int                  slices;
    Vec                  shift; // of each slice's origin per slice, in the frame
    VolumeType::SizeType size;
    double               tilt, displacement;
    const char *         figures;
  };
  // 0.4 mm along the column per 1.5 mm: atan(4/15); (0.6, 0.8) mm in-plane per 1.8 mm: atan(1/1.8). Both shifts
  // fall between pixel centres, so the bilinear sampling is exercised. Sizes by hand: (extent / spacing) + 1,
  // rounded up, e.g. 15 x 0.4 + 4 x 0.6 = 8.4 mm of rows -> 22 columns.
  const Case cases[] = {
    { "tilt15",
      5,
      { 0.0, 0.4, 1.5 },
      { { 16, 16, 5 } },
      std::atan(0.4 / 1.5) * 180 / M_PI,
      1.6,
      "regularised (tilt 14.93 degrees, gaps min 1.50, median 1.50, max 1.50 mm; largest voxel displacement 1.60 "
      "mm): resampled linearly onto 16x16x5 voxels, 1.50 mm apart along the slice normal" },
    { "tilt29",
      5,
      { 0.6, 0.8, 1.8 },
      { { 22, 19, 5 } },
      std::atan(1.0 / 1.8) * 180 / M_PI,
      4.0,
      "regularised (tilt 29.05 degrees, gaps min 1.80, median 1.80, max 1.80 mm; largest voxel displacement 4.00 mm)" },
    // The smallest series: one pair of slices, one gap.
    { "tilt15-two-slices",
      2,
      { 0.0, 0.4, 1.5 },
      { { 16, 13, 2 } },
      std::atan(0.4 / 1.5) * 180 / M_PI,
      0.4,
      "regularised (tilt 14.93 degrees, gaps min 1.50, median 1.50, max 1.50 mm; largest voxel displacement 0.40 "
      "mm): resampled linearly onto 16x13x2 voxels" },
  };
  for (const Case & c : cases)
  {
    SCOPED_TRACE(c.name);
    std::vector<Vec> frames;
    for (int k = 0; k < c.slices; ++k)
      frames.push_back({ 3.0 + k * c.shift[0], -20.0 + k * c.shift[1], 40.0 + k * c.shift[2] });
    const std::string dir = Scratch(c.name);
    WriteCraftedSeries(dir, frames);
    VolumeReadNotes     notes;
    VolumeType::Pointer v = ReadVolume(dir, "", &notes);
    EXPECT_TRUE(notes.regularised);
    EXPECT_NEAR(notes.tiltDegrees, c.tilt, 1e-6);
    EXPECT_NEAR(notes.gapMin, c.shift[2], 1e-9);
    EXPECT_NEAR(notes.gapMedian, c.shift[2], 1e-9);
    EXPECT_NEAR(notes.gapMax, c.shift[2], 1e-9);
    EXPECT_NEAR(notes.largestDisplacementMm, c.displacement, 1e-6);
    ExpectMessage(notes.notice, { dir + ": series " + kCT5NUID + ": " + c.figures });
    ExpectGrid(v, c.size, frames.front(), c.shift[2]);
    const std::size_t inside = ExpectLinearInsideMinimumOutside(v, frames);
    // The slab is the slices' own footprint: at least one slice's worth and less than the box around them.
    EXPECT_GE(inside, c.slices * kRows * kColumns * 7 / 10);
    EXPECT_LT(inside, v->GetLargestPossibleRegion().GetNumberOfPixels());
  }
}

TEST(DicomStudy, UnevenlySpacedSeriesAreRegularised)
{
  if (!obscura_test::FileExists(kCT5N))
    GTEST_SKIP() << kCT5N << " absent (python3-pydicom): the crafted series are built from it";
  // Gaps 1, 1, 2, 1, 1.5 mm (median 1, the largest twice it: the limit), untilted and tilted by atan(0.25).
  const double along[] = { 0.0, 1.0, 2.0, 4.0, 5.0, 6.5 };
  for (const double slope : { 0.0, 0.25 })
  {
    SCOPED_TRACE(slope);
    std::vector<Vec> frames;
    for (const double t : along)
      frames.push_back({ 3.0, -20.0 + slope * t, 40.0 + t });
    const std::string dir = Scratch(slope == 0.0 ? "uneven" : "uneven-tilted");
    WriteCraftedSeries(dir, frames);
    VolumeReadNotes     notes;
    VolumeType::Pointer v = ReadVolume(dir, "", &notes);
    EXPECT_TRUE(notes.regularised);
    EXPECT_NEAR(notes.tiltDegrees, std::atan(slope) * 180 / M_PI, 1e-6);
    EXPECT_NEAR(notes.gapMin, 1.0, 1e-9);
    EXPECT_NEAR(notes.gapMedian, 1.0, 1e-9);
    EXPECT_NEAR(notes.gapMax, 2.0, 1e-9);
    // Stacked at 1 mm the last slice would sit at 5 mm instead of 6.5 mm (and, tilted, 1.625 mm off in-plane).
    EXPECT_NEAR(notes.largestDisplacementMm, std::hypot(1.5, 1.625 * slope / 0.25), 1e-6);
    ExpectMessage(notes.notice, { "gaps min 1.00, median 1.00, max 2.00 mm", "1.00 mm apart along the slice normal" });
    // 6.5 mm at 1 mm: 8 planes, the last beyond the slab. Tilted: 1.625 + 11 x 0.5 mm of columns -> 16 rows.
    ExpectGrid(v, { { 16, slope == 0.0 ? 12u : 16u, 8 } }, frames.front(), 1.0);
    const std::size_t inside = ExpectLinearInsideMinimumOutside(v, frames);
    EXPECT_GE(inside, 6 * kRows * kColumns * 7 / 10);
    // The planes at 3 mm and 6 mm fall between slices (weights 1/2 and 2/3): the blend itself is checked there.
    EXPECT_NE(v->GetPixel({ { 5, 5, 3 } }), v->GetPixel({ { 5, 5, 2 } }));
  }
}

TEST(DicomStudy, AnEvenNumberOfGapsTakesTheLowerMedian)
{
  if (!obscura_test::FileExists(kCT5N))
    GTEST_SKIP() << kCT5N << " absent (python3-pydicom): the crafted series are built from it";
  // Gaps 1 and 2 mm: the lower median, 1 mm, is a gap of the series; 2 mm is then at the limit.
  const std::vector<Vec> frames{ { 3.0, -20.0, 40.0 }, { 3.0, -20.0, 41.0 }, { 3.0, -20.0, 43.0 } };
  const std::string      dir = Scratch("even-gaps");
  WriteCraftedSeries(dir, frames);
  VolumeReadNotes     notes;
  VolumeType::Pointer v = ReadVolume(dir, "", &notes);
  EXPECT_NEAR(notes.gapMedian, 1.0, 1e-9);
  EXPECT_NEAR(notes.largestDisplacementMm, 1.0, 1e-9); // the last slice, at 3 mm instead of 2 mm
  ExpectGrid(v, { { 16, 12, 4 } }, frames.front(), 1.0);
  // Every voxel is inside: the plane at 2 mm lies halfway between the slices at 1 and 3 mm.
  EXPECT_EQ(ExpectLinearInsideMinimumOutside(v, frames), 16u * 12u * 4u);
}

TEST(DicomStudy, RegularisationIsBitIdenticalForAnyThreadCount)
{
  if (!obscura_test::FileExists(kCT5N))
    GTEST_SKIP() << kCT5N << " absent (python3-pydicom): the crafted series are built from it";
  std::vector<Vec> frames;
  for (const double t : { 0.0, 1.0, 2.0, 4.0, 5.0, 6.5 })
    frames.push_back({ 3.0 + 0.1 * t, -20.0 + 0.25 * t, 40.0 + t });
  const std::string dir = Scratch("threads");
  WriteCraftedSeries(dir, frames);
  const auto saved = itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads();
  itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(1);
  VolumeType::Pointer one = ReadVolume(dir);
  itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(4);
  VolumeType::Pointer four = ReadVolume(dir);
  itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(saved);
  ASSERT_EQ(one->GetLargestPossibleRegion(), four->GetLargestPossibleRegion());
  EXPECT_EQ(std::memcmp(one->GetBufferPointer(),
                        four->GetBufferPointer(),
                        one->GetLargestPossibleRegion().GetNumberOfPixels() * sizeof(float)),
            0);
}

TEST(DicomStudy, TiltAndGapsBeyondTheLimitsAreRefused)
{
  if (!obscura_test::FileExists(kCT5N))
    GTEST_SKIP() << kCT5N << " absent (python3-pydicom): the crafted series are built from it";
  // 1.05 mm in-plane per 1.5 mm: 35.0 degrees.
  std::vector<Vec> frames;
  for (int k = 0; k < 5; ++k)
    frames.push_back({ 3.0, -20.0 + 1.05 * k, 40.0 + 1.5 * k });
  const std::string steep = Scratch("tilt35");
  WriteCraftedSeries(steep, frames);
  ExpectMessage(ErrorOf([&] { ReadVolume(steep); }),
                { steep + ": series " + kCT5NUID + ": slice positions are 34.99",
                  "degrees off the slice normal (gantry tilt or sheared stack), beyond the 30 degrees that are "
                  "regularised" });
  // Gaps 1, 1, 3, 1, 1 mm: 3 times the median.
  frames.clear();
  for (const double t : { 0.0, 1.0, 2.0, 5.0, 6.0, 7.0 })
    frames.push_back({ 3.0, -20.0, 40.0 + t });
  const std::string gap = Scratch("gap3");
  WriteCraftedSeries(gap, frames);
  ExpectMessage(ErrorOf([&] { ReadVolume(gap); }),
                { gap + ": series " + kCT5NUID + ": has irregular slice spacing (gaps min 1, median 1, max 3 mm)",
                  "a gap over twice the median" });

  // CT5N sheared by 5 degrees (real pixel data) is now read, on the 5-slice grid of its own cosines.
  const std::string dir = Scratch("tilt");
  for (std::size_t k = 0; k < kCT5NAscending.size(); ++k)
    CopyEdited(kCT5N + "/" + kCT5NAscending[k], dir + "/" + kCT5NAscending[k], [k](gdcm::DataSet & ds) {
      const double y = -143.0 + std::tan(5.0 * M_PI / 180.0) * 2.5 * k, z = -1.2375 + 2.5 * k;
      SetBytes(ds, kPositionTag, "-72.199997\\" + std::to_string(y) + "\\" + std::to_string(z));
    });
  VolumeReadNotes     notes;
  VolumeType::Pointer v = ReadVolume(dir, "", &notes);
  EXPECT_TRUE(notes.regularised);
  EXPECT_NEAR(notes.tiltDegrees, 5.0, 1e-4);
  EXPECT_EQ(v->GetLargestPossibleRegion().GetSize()[2], 5u);
  // Voxel (7, 9) of the lowest slice is an acquired pixel, unmoved: its HU value.
  EXPECT_EQ(v->GetPixel({ { 7, 9, 0 } }), -74.0f);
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
