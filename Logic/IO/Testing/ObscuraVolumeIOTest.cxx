// SPDX-License-Identifier: BSD-3-Clause
// obscura-real-data: VolumeIO.RealNiftiFilesAreReadAsItkReadsThem
// Volume reading, validation and atomic writing (Logic/IO/obscuraVolumeIO.h) on ITK's example images and on
// crafted bad inputs. Reference values come from the files' raw bytes (read independently with Python).
#include "obscuraDicomStudy.h"
#include "obscuraError.h"
#include "obscuraTestData.h"
#include "obscuraTestErrors.h"
#include "obscuraVolumeIO.h"

#include "itkImageFileReader.h"
#include "itkImageFileWriter.h"
#include "itkImageRegionConstIterator.h"
#include "itk_zlib.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>

namespace fs = std::filesystem;
using namespace obscura;

using obscura_test::ErrorOf;
using obscura_test::ExpectMessage;

namespace
{
const std::string kKmeansT1 = obscura_test::kItkData + "/KmeansTest_T1UCharRaw.nii.gz";
const std::string kBrain3Slices = obscura_test::kItkData + "/BrainProtonDensity3Slices.mha";

/** A clean scratch directory for one test. */
std::string
Scratch(const std::string & name)
{
  return obscura_test::ScratchDir("VolumeIO", name);
}

std::string
ReadBytes(const std::string & path)
{
  std::ifstream      in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void
WriteBytes(const std::string & path, const std::string & bytes)
{
  std::ofstream(path, std::ios::binary) << bytes;
}

/** A MetaImage with an inline float buffer and a chosen header: the way to craft spacing and NaN cases. */
void
WriteCraftedMha(const std::string & path, const std::string & dimSize, const std::string & spacing,
                const std::vector<float> & voxels)
{
  std::string text = "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
                     "DimSize = " +
                     dimSize + "\nElementSpacing = " + spacing + "\nElementType = MET_FLOAT\nElementDataFile = LOCAL\n";
  text.append(reinterpret_cast<const char *>(voxels.data()), voxels.size() * sizeof(float));
  WriteBytes(path, text);
}

/** Files in \a dir: after a failed write there must be no output and no temporary. */
std::vector<std::string>
Listing(const std::string & dir)
{
  std::vector<std::string> names;
  for (const auto & entry : fs::directory_iterator(dir))
    names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

template <class TImage>
void
ExpectSameGeometry(const TImage * a, const TImage * b, double tolerance)
{
  EXPECT_EQ(a->GetLargestPossibleRegion().GetSize(), b->GetLargestPossibleRegion().GetSize());
  for (unsigned int i = 0; i < 3; ++i)
  {
    EXPECT_NEAR(a->GetOrigin()[i], b->GetOrigin()[i], tolerance);
    EXPECT_NEAR(a->GetSpacing()[i], b->GetSpacing()[i], tolerance);
    for (unsigned int j = 0; j < 3; ++j)
      EXPECT_NEAR(a->GetDirection()[i][j], b->GetDirection()[i][j], tolerance);
  }
}

template <class TImage>
void
ExpectSameVoxels(const TImage * a, const TImage * b)
{
  const auto n = a->GetBufferedRegion().GetNumberOfPixels();
  ASSERT_EQ(n, b->GetBufferedRegion().GetNumberOfPixels());
  itk::SizeValueType differ = 0;
  for (itk::SizeValueType i = 0; i < n; ++i)
    differ += a->GetBufferPointer()[i] == b->GetBufferPointer()[i] ? 0 : 1;
  EXPECT_EQ(differ, 0u);
}
/** ITK's own reader, the reference the NIfTI-1 path of ReadVolume equals to the bit. */
VolumeType::Pointer
ItkRead(const std::string & path)
{
  auto reader = itk::ImageFileReader<VolumeType>::New();
  reader->SetFileName(path);
  reader->Update();
  return reader->GetOutput();
}

/** `v` as a NIfTI-1 file of pixel type TPixel (values v * gain + offset), written by ITK. */
template <class TPixel>
std::string
WriteNiftiAs(const VolumeType * v, const std::string & path, double gain, double offset)
{
  using Image = itk::Image<TPixel, 3>;
  auto image = Image::New();
  image->CopyInformation(v);
  image->SetRegions(v->GetLargestPossibleRegion());
  image->Allocate();
  for (itk::SizeValueType i = 0; i < v->GetBufferedRegion().GetNumberOfPixels(); ++i)
    image->GetBufferPointer()[i] = static_cast<TPixel>(v->GetBufferPointer()[i] * gain + offset);
  auto writer = itk::ImageFileWriter<Image>::New();
  writer->SetInput(image);
  writer->SetFileName(path);
  writer->Update();
  return path;
}

/** Sets scl_slope and scl_inter of a NIfTI-1 file (.nii) into `dir`/`name`.nii, and its gzip into
 * `dir`/gz/`name`.nii.gz (apart: an x.nii beside x.nii.gz is refused as ambiguous). Returns both paths. */
std::pair<std::string, std::string>
WithScaling(const std::string & nii, float slope, float intercept, const std::string & dir, const std::string & name)
{
  std::string bytes = ReadBytes(nii);
  std::memcpy(&bytes[112], &slope, 4);
  std::memcpy(&bytes[116], &intercept, 4);
  const std::string plain = dir + "/" + name + ".nii", gzipped = dir + "/gz/" + name + ".nii.gz";
  WriteBytes(plain, bytes);
  fs::create_directories(dir + "/gz");
  gzFile gz = gzopen(gzipped.c_str(), "wb");
  gzwrite(gz, bytes.data(), static_cast<unsigned>(bytes.size()));
  gzclose(gz);
  return { plain, gzipped };
}

void
ExpectItksReading(const std::string & path)
{
  SCOPED_TRACE(path);
  const VolumeType::Pointer ours = ReadVolume(path), itks = ItkRead(path);
  ExpectSameGeometry<VolumeType>(ours, itks, 0.0);
  ExpectSameVoxels<VolumeType>(ours, itks);
}
} // namespace

TEST(VolumeIO, NiftiVoxelsAreItksForEveryTypeAndScaling)
{
  // ReadVolume inflates 8- and 16-bit integer and float NIfTI-1 voxels itself (one pass instead of ITK's two);
  // the wider types take ITK's path. Either way the volume must be ITK's to the bit, rescaled or not (a zero
  // slope means none; a slope of 1 with an intercept is a rescale).
  const std::string                                      dir = Scratch("nifti-types");
  const VolumeType::Pointer                              v = ReadVolume(kKmeansT1);
  const std::vector<std::pair<std::string, std::string>> files{
    { "uint8", WriteNiftiAs<std::uint8_t>(v, dir + "/u8.nii", 1.0, 0.0) },
    { "int8", WriteNiftiAs<std::int8_t>(v, dir + "/s8.nii", 0.5, -64.0) },
    { "int16", WriteNiftiAs<std::int16_t>(v, dir + "/s16.nii", 117.0, -15000.0) },
    { "uint16", WriteNiftiAs<std::uint16_t>(v, dir + "/u16.nii", 250.0, 7.0) },
    { "float", WriteNiftiAs<float>(v, dir + "/f32.nii", 1.0 / 3.0, 0.1) },
    { "int32", WriteNiftiAs<std::int32_t>(v, dir + "/s32.nii", 65537.0, -3.0) },
    { "double", WriteNiftiAs<double>(v, dir + "/f64.nii", 1.0 / 7.0, 0.0) },
  };
  const std::vector<std::pair<float, float>> scalings{ { 0.0f, 0.0f },      { 1.0f, 0.0f },   { 1.0f, -7.5f },
                                                       { 2.208627f, 0.0f }, { 0.37f, 100.f }, { -3.0f, 1.0f } };
  for (const auto & [type, nii] : files)
    for (std::size_t k = 0; k < scalings.size(); ++k)
    {
      SCOPED_TRACE(type + " scaling " + std::to_string(k));
      const auto [plain, gzipped] =
        WithScaling(nii, scalings[k].first, scalings[k].second, dir, type + std::to_string(k));
      ExpectItksReading(plain);
      ExpectItksReading(gzipped);
    }
  // The rescale happened where it should: uint8 at slope 2.208627 is not the plain values (at the brightest voxel).
  const float *     first = v->GetBufferPointer();
  const std::size_t brightest = std::max_element(first, first + v->GetBufferedRegion().GetNumberOfPixels()) - first;
  const VolumeType::Pointer scaled = ReadVolume(dir + "/gz/uint83.nii.gz");
  EXPECT_GT(first[brightest], 0.0f);
  EXPECT_EQ(scaled->GetBufferPointer()[brightest], static_cast<float>(double(first[brightest]) * double(2.208627f)));
}

TEST(VolumeIO, RealNiftiFilesAreReadAsItkReadsThem)
{
  // CT_AVM is uint8 with scl_slope 2.21; the mricron templates are uint8 without a slope.
  std::vector<std::string> paths{ kKmeansT1 };
  for (const std::string name : { "CT_AVM.nii.gz", "MR_Gd.nii.gz", "chris_MRA.nii.gz" })
    paths.push_back(obscura_test::kSharedData + "/" + name);
  for (const std::string name : { "ch2.nii.gz", "ch2better.nii.gz", "ch2bet.nii.gz" })
    paths.push_back(obscura_test::kMricronData + "/" + name);
  int read = 0;
  for (const std::string & path : paths)
    if (fs::exists(path))
    {
      ExpectItksReading(path);
      ++read;
    }
  EXPECT_GE(read, 1);
}

TEST(VolumeIO, ReadsNiftiWithKnownGeometryAndValues)
{
  VolumeType::Pointer v = ReadVolume(kKmeansT1);
  // sform (-2i, 3k-254, 2j) in RAS is, in LPS, origin (0, 254, 0) and axes i->+x, j->+z, k->-y.
  EXPECT_EQ(v->GetLargestPossibleRegion().GetSize(), (VolumeType::SizeType{ { 128, 128, 62 } }));
  const double spacing[3] = { 2, 2, 3 }, origin[3] = { 0, 254, 0 };
  const double direction[3][3] = { { 1, 0, 0 }, { 0, 0, -1 }, { 0, 1, 0 } };
  for (int i = 0; i < 3; ++i)
  {
    EXPECT_NEAR(v->GetSpacing()[i], spacing[i], 1e-6);
    EXPECT_NEAR(v->GetOrigin()[i], origin[i], 1e-4);
    for (int j = 0; j < 3; ++j)
      EXPECT_NEAR(v->GetDirection()[i][j], direction[i][j], 1e-6);
  }
  EXPECT_EQ(v->GetPixel({ { 64, 64, 31 } }), 97.0f);
  double sum = 0;
  for (itk::ImageRegionConstIterator<VolumeType> it(v, v->GetBufferedRegion()); !it.IsAtEnd(); ++it)
    sum += it.Get();
  EXPECT_EQ(sum, 19533798.0); // the int16 voxels' sum, from the file's bytes
}

TEST(VolumeIO, ReadsMetaImageValues)
{
  VolumeType::Pointer v = ReadVolume(kBrain3Slices);
  EXPECT_EQ(v->GetLargestPossibleRegion().GetSize(), (VolumeType::SizeType{ { 181, 217, 3 } }));
  EXPECT_EQ(v->GetPixel({ { 90, 108, 1 } }), 228.0f);
  EXPECT_EQ(v->GetPixel({ { 100, 150, 2 } }), 167.0f);
}

TEST(VolumeIO, RoundTripKeepsGeometryAndVoxels)
{
  const std::string dir = Scratch("roundtrip");
  for (const std::string & input : { kKmeansT1, kBrain3Slices })
  {
    VolumeType::Pointer original = ReadVolume(input);
    for (const std::string ext : { ".nrrd", ".nii.gz", ".nii", ".mha" })
    {
      SCOPED_TRACE(input + " -> " + ext);
      // One stem per format: an "x.nii" beside an "x.nii.gz" is refused as ambiguous (see below).
      const std::string out = dir + "/volume" + std::string(ext).replace(0, 1, "_") + ext;
      WriteImage<VolumeType>(original, out);
      VolumeType::Pointer back = ReadVolume(out);
      // NIfTI stores its transform in float32; the others print doubles.
      ExpectSameGeometry<VolumeType>(original, back, ext.find("nii") != std::string::npos ? 1e-4 : 1e-9);
      ExpectSameVoxels<VolumeType>(original, back);
    }
  }
  // Only the four outputs: no temporary left behind.
  EXPECT_EQ(
    Listing(dir),
    (std::vector<std::string>{ "volume_mha.mha", "volume_nii.gz.nii.gz", "volume_nii.nii", "volume_nrrd.nrrd" }));
}

TEST(VolumeIO, AmbiguousNiftiNamesAreRefused)
{
  // niftilib would read the header of x.nii.gz and the voxels of x.nii.
  const std::string dir = Scratch("ambiguous");
  WriteImage<VolumeType>(ReadVolume(kKmeansT1), dir + "/x.nii");
  WriteImage<VolumeType>(ReadVolume(kBrain3Slices), dir + "/x.nii.gz");
  ExpectMessage(ErrorOf([&] { ReadVolume(dir + "/x.nii.gz"); }),
                { dir + "/x.nii.gz: ambiguous: " + dir + "/x.nii exists beside it" });
  EXPECT_EQ(ReadVolume(dir + "/x.nii")->GetPixel({ { 64, 64, 31 } }), 97.0f);
}

TEST(VolumeIO, RoundTripOfOtherPixelTypes)
{
  const std::string   dir = Scratch("types");
  VolumeType::Pointer v = ReadVolume(kKmeansT1);

  auto acc = AccumulatorImageType::New();
  acc->CopyInformation(v);
  acc->SetRegions(v->GetLargestPossibleRegion());
  acc->Allocate();
  auto rgb = RGBVolumeType::New();
  rgb->CopyInformation(v);
  rgb->SetRegions(v->GetLargestPossibleRegion());
  rgb->Allocate();
  auto labels = LabelMapType::New();
  labels->CopyInformation(v);
  labels->SetRegions(v->GetLargestPossibleRegion());
  labels->Allocate();
  const auto n = v->GetBufferedRegion().GetNumberOfPixels();
  for (itk::SizeValueType i = 0; i < n; ++i)
  {
    const float x = v->GetBufferPointer()[i];
    acc->GetBufferPointer()[i] = x / 3.0 + 1e-12 * i; // all 53 bits matter
    rgb->GetBufferPointer()[i] = RGBVolumeType::PixelType(std::array<float, 3>{ { x, x / 7.0f, -x } }.data());
    labels->GetBufferPointer()[i] = static_cast<unsigned short>(x * 250); // up to 63750
  }
  WriteImage<AccumulatorImageType>(acc, dir + "/acc.nrrd");
  WriteImage<RGBVolumeType>(rgb, dir + "/rgb.nrrd");
  WriteImage<LabelMapType>(labels, dir + "/labels.nii.gz");

  auto accBack = itk::ImageFileReader<AccumulatorImageType>::New();
  accBack->SetFileName(dir + "/acc.nrrd");
  accBack->Update();
  ExpectSameGeometry<AccumulatorImageType>(acc, accBack->GetOutput(), 1e-9);
  ExpectSameVoxels<AccumulatorImageType>(acc, accBack->GetOutput());

  auto rgbBack = itk::ImageFileReader<RGBVolumeType>::New();
  rgbBack->SetFileName(dir + "/rgb.nrrd");
  rgbBack->Update();
  ExpectSameGeometry<RGBVolumeType>(rgb, rgbBack->GetOutput(), 1e-9);
  ExpectSameVoxels<RGBVolumeType>(rgb, rgbBack->GetOutput());

  LabelMapType::Pointer labelsBack = ReadLabelMap(dir + "/labels.nii.gz");
  ExpectSameGeometry<LabelMapType>(labels, labelsBack, 1e-4);
  ExpectSameVoxels<LabelMapType>(labels, labelsBack);
}

TEST(VolumeIO, MissingAndUnreadableInputs)
{
  const std::string dir = Scratch("bad");
  ExpectMessage(ErrorOf([&] { ReadVolume(dir + "/nothing.nrrd"); }), { dir + "/nothing.nrrd: ", "No such file" });

  const std::string garbage = dir + "/garbage.nrrd";
  WriteBytes(garbage, "this is not an image\n");
  ExpectMessage(ErrorOf([&] { ReadVolume(garbage); }), { garbage + ": ", "not a valid NRRD file" });

  // A format ITK reads but that holds a picture, not a volume (PNG readers are registered).
  const std::string png = obscura_test::kItkData + "/BrainProtonDensitySlice.png";
  ExpectMessage(ErrorOf([&] { ReadVolume(png); }), { png + ": ", "is a 2D image (181x217)" });

  // The same picture under a volume's name is read by that format's reader only, which refuses it (ITK's factory
  // handed it to libpng, whose error on a damaged PNG aborted the process).
  const std::string disguised = dir + "/picture.nii";
  fs::copy_file(png, disguised, fs::copy_options::overwrite_existing);
  ExpectMessage(ErrorOf([&] { ReadVolume(disguised); }),
                { disguised + ": is not a valid NIfTI file (its content has another format's signature, PNGImageIO)" });

  const std::string unknown = dir + "/notes.xyz";
  WriteBytes(unknown, "plain text\n");
  ExpectMessage(ErrorOf([&] { ReadVolume(unknown); }), { unknown + ": ", "unknown image format" });

  // An empty directory is an (empty) DICOM study.
  fs::create_directories(dir + "/empty-study");
  ExpectMessage(ErrorOf([&] { ReadVolume(dir + "/empty-study"); }), { dir + "/empty-study: no DICOM images found" });

  // A series UID only makes sense for a study.
  ExpectMessage(ErrorOf([&] { ReadVolume(kBrain3Slices, "1.2.3"); }), { kBrain3Slices + ": ", "not a DICOM study" });
}

TEST(VolumeIO, TruncatedFilesAreErrors)
{
  const std::string   dir = Scratch("truncated");
  VolumeType::Pointer v = ReadVolume(kBrain3Slices);
  for (const std::string ext : { ".nrrd", ".nii", ".nii.gz" })
  {
    const std::string stem = std::string(ext).replace(0, 1, "_");
    const std::string full = dir + "/full" + stem + ext, cut = dir + "/cut" + stem + ext;
    WriteImage<VolumeType>(v, full);
    const std::string bytes = ReadBytes(full);
    WriteBytes(cut, bytes.substr(0, bytes.size() - 200));
    EXPECT_EQ(ReadVolume(full)->GetPixel({ { 90, 108, 1 } }), 228.0f);
    const std::string message = ErrorOf([&] { ReadVolume(cut); });
    ExpectMessage(message, { cut + ": " });
    EXPECT_TRUE(message.find("truncated") != std::string::npos ||
                message.find("cannot read voxels") != std::string::npos)
      << message;
  }
}

TEST(VolumeIO, TwoDimensionalImagesAreRefused)
{
  const std::string slice2D = obscura_test::kItkData + "/BrainProtonDensitySliceBorder20.mhd";
  ExpectMessage(ErrorOf([&] { ReadVolume(slice2D); }),
                { slice2D + ": is a 2D image (221x257); a 3D volume is needed" });
  // A single DICOM slice has no slice spacing (a series' is measured between its slices): not a volume.
  const std::string ct = obscura_test::kPydicomData + "/CT_small.dcm";
  ExpectMessage(ErrorOf([&] { ReadVolume(ct); }),
                { ct + ": is one DICOM slice (128x128); a volume needs at least 2 (the slice spacing is measured "
                       "between slices)" });
  // A header with a third axis of one slice is a one-slice volume, its thickness the header's spacing.
  const std::string dir = Scratch("oneslice");
  WriteCraftedMha(dir + "/one.mha", "3 2 1", "1 1 2.5", std::vector<float>(6, 0.0f));
  EXPECT_EQ(ReadVolume(dir + "/one.mha")->GetSpacing()[2], 2.5);
}

TEST(VolumeIO, BadSpacingIsRefused)
{
  const std::string dir = Scratch("spacing");
  WriteCraftedMha(dir + "/good.mha", "2 2 2", "1 1 0.5", std::vector<float>(8, 1.0f));
  EXPECT_EQ(ReadVolume(dir + "/good.mha")->GetSpacing()[2], 0.5);
  WriteCraftedMha(dir + "/zero.mha", "2 2 2", "1 0 1", std::vector<float>(8, 1.0f));
  ExpectMessage(ErrorOf([&] { ReadVolume(dir + "/zero.mha"); }),
                { dir + "/zero.mha: has invalid spacing 0 along axis 1" });
  WriteCraftedMha(dir + "/negative.mha", "2 2 2", "1 1 -2", std::vector<float>(8, 1.0f));
  ExpectMessage(ErrorOf([&] { ReadVolume(dir + "/negative.mha"); }),
                { dir + "/negative.mha: has invalid spacing -2 along axis 2" });
}

TEST(VolumeIO, NonFiniteVoxelsAreCounted)
{
  const std::string  dir = Scratch("nan");
  std::vector<float> voxels(27, 5.0f);
  voxels[0] = std::numeric_limits<float>::quiet_NaN();
  voxels[13] = std::numeric_limits<float>::infinity();
  voxels[26] = -std::numeric_limits<float>::infinity();
  WriteCraftedMha(dir + "/nan.mha", "3 3 3", "1 1 1", voxels);
  ExpectMessage(ErrorOf([&] { ReadVolume(dir + "/nan.mha"); }), { dir + "/nan.mha: has 3 NaN or infinite voxels" });
}

TEST(VolumeIO, EmptyImageIsRefused)
{
  const std::string dir = Scratch("empty");
  WriteCraftedMha(dir + "/empty.mha", "4 0 4", "1 1 1", {});
  ExpectMessage(ErrorOf([&] { ReadVolume(dir + "/empty.mha"); }), { dir + "/empty.mha: " });
}

TEST(VolumeIO, LabelMapsMustHoldIntegerLabels)
{
  const std::string     seg = obscura_test::kItkData + "/KmeansTest_T1KmeansPrelimSegmentation.nii.gz";
  LabelMapType::Pointer labels = ReadLabelMap(seg);
  std::vector<long>     histogram(7, 0);
  for (itk::ImageRegionConstIterator<LabelMapType> it(labels, labels->GetBufferedRegion()); !it.IsAtEnd(); ++it)
    ++histogram.at(it.Get());
  // Counted from the file's bytes.
  EXPECT_EQ(histogram, (std::vector<long>{ 126, 729202, 114711, 43423, 24061, 57084, 47201 }));
  EXPECT_EQ(labels->GetPixel({ { 64, 64, 31 } }), 6);

  const std::string dir = Scratch("labels");
  WriteCraftedMha(dir + "/fraction.mha", "2 2 2", "1 1 1", { 0, 1, 2, 3, 0.5f, 1, 1, 1 });
  ExpectMessage(ErrorOf([&] { ReadLabelMap(dir + "/fraction.mha"); }),
                { dir + "/fraction.mha: is not a label map: 1 voxels are not integer labels and 0 are outside "
                        "0..65535 (e.g. 0.5)" });
  WriteCraftedMha(dir + "/range.mha", "2 2 2", "1 1 1", { 0, -1, 2, 70000, 1, 1, 1, 1 });
  ExpectMessage(ErrorOf([&] { ReadLabelMap(dir + "/range.mha"); }),
                { dir + "/range.mha: is not a label map: 0 voxels are not integer labels and 2 are outside" });
}

TEST(VolumeIO, FailedWritesLeaveNothing)
{
  const std::string   dir = Scratch("failwrite");
  VolumeType::Pointer v = ReadVolume(kBrain3Slices);
  // Detached headers cannot be renamed atomically with their data file.
  ExpectMessage(ErrorOf([&] { WriteImage<VolumeType>(v, dir + "/out.mhd"); }),
                { dir + "/out.mhd: unsupported output format" });
  ExpectMessage(ErrorOf([&] { WriteImage<VolumeType>(v, dir + "/no/such/dir/out.nrrd"); }),
                { dir + "/no/such/dir/out.nrrd: output directory", "does not exist" });
  // The final rename fails (a directory is in the way): the temporary written before must be gone.
  fs::create_directories(dir + "/blocked.nrrd/inside");
  ExpectMessage(ErrorOf([&] { WriteImage<VolumeType>(v, dir + "/blocked.nrrd"); }),
                { dir + "/blocked.nrrd: cannot write" });
  EXPECT_EQ(Listing(dir), (std::vector<std::string>{ "blocked.nrrd" }));
}

TEST(VolumeIO, RefusesToOverwriteAnInput)
{
  const std::string dir = Scratch("inputs");
  const std::string input = dir + "/input.mha";
  fs::copy_file(kBrain3Slices, input);
  fs::copy_file(obscura_test::kItkData + "/BrainProtonDensity3Slices.raw", dir + "/BrainProtonDensity3Slices.raw");
  fs::create_directories(dir + "/sub");
  fs::create_symlink(input, dir + "/link.mha");
  fs::create_hard_link(input, dir + "/hard.mha");
  const std::string before = ReadBytes(input);

  for (const std::string & out : { input, dir + "/sub/../input.mha", dir + "/link.mha", dir + "/hard.mha" })
    ExpectMessage(ErrorOf([&] {
                    EnsureNotAnInput(out, { kKmeansT1, input });
                  }),
                  { out + ": refusing to overwrite the input " + input });
  EXPECT_EQ(ErrorOf([&] { EnsureNotAnInput(dir + "/other.mha", { input }); }), "<no error>");
  EXPECT_EQ(ErrorOf([&] { EnsureNotAnInput(kKmeansT1, { input }); }), "<no error>");
  EXPECT_EQ(ReadBytes(input), before);
}

TEST(VolumeIO, OutputGuardRemovesWhatAFailedRunWrote)
{
  const std::string   dir = Scratch("guard");
  VolumeType::Pointer v = ReadVolume(kBrain3Slices);
  const std::string   created = dir + "/created.nrrd", replaced = dir + "/replaced.nrrd",
                    untouched = dir + "/untouched.nrrd";
  WriteImage<VolumeType>(v, replaced);
  WriteImage<VolumeType>(v, untouched);
  {
    OutputGuard guard;
    guard.Add(created);
    guard.Add(replaced);
    guard.Add(untouched);
    WriteImage<VolumeType>(v, created);
    WriteImage<VolumeType>(v, replaced);
    // no Commit(): the run failed
  }
  EXPECT_EQ(Listing(dir), (std::vector<std::string>{ "untouched.nrrd" }));
  {
    OutputGuard guard;
    guard.Add(created);
    WriteImage<VolumeType>(v, created);
    guard.Commit();
  }
  EXPECT_TRUE(obscura_test::FileExists(created));
}
