// SPDX-License-Identifier: BSD-3-Clause
// obscura-real-data: Segmentation.AalResampledOntoCh2betterMatchesThePhysicalPoints
// obscura-real-data: Segmentation.FlippedAtlasResampledOntoCh2 Segmentation.MaskOutsideTheVolumeIsAnError
// Masks and segments (Logic/IO/obscuraSegmentation.h) on MRIcron's atlases (aal, Harvard-Oxford) and templates
// (ch2, ch2better), and on ITK's k-means segmentation. References are computed independently: label tables from
// the text files, resampled labels by mapping each voxel's physical point into the atlas.
#include "obscuraError.h"
#include "obscuraSegmentation.h"
#include "obscuraTestData.h"
#include "obscuraTestErrors.h"
#include "obscuraVolumeIO.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

namespace fs = std::filesystem;
using namespace obscura;

using obscura_test::ErrorOf;
using obscura_test::ExpectMessage;

namespace
{
const std::string kAal = obscura_test::kMricronData + "/aal.nii.gz";
const std::string kAalTable = obscura_test::kMricronData + "/aal.nii.txt";
const std::string kKmeansSeg = obscura_test::kItkData + "/KmeansTest_T1KmeansPrelimSegmentation.nii.gz";

std::string
Scratch(const std::string & name)
{
  return obscura_test::ScratchDir("Segmentation", name);
}

/** Checks every \a stride-th voxel of the resampled mask against the atlas label at the same physical point.
 * Where the point lies half-way between atlas voxels (a 0.5 mm grid on a 1 mm one), both neighbours are nearest
 * and either label is right; elsewhere the label must be that of the one nearest voxel. */
void
ExpectResampledMatchesAtlas(const LabelMapType * atlas, const VolumeType * volume, const LabelMapType * resampled,
                            itk::SizeValueType stride, long & inside)
{
  ASSERT_EQ(resampled->GetLargestPossibleRegion(), volume->GetLargestPossibleRegion());
  const auto         n = volume->GetLargestPossibleRegion().GetNumberOfPixels();
  const auto         atlasRegion = atlas->GetLargestPossibleRegion();
  itk::SizeValueType mismatches = 0;
  for (itk::SizeValueType offset = 0; offset < n; offset += stride)
  {
    const auto            index = volume->ComputeIndex(offset);
    VolumeType::PointType point;
    volume->TransformIndexToPhysicalPoint(index, point);
    const auto continuous = atlas->TransformPhysicalPointToContinuousIndex<double>(point);
    // Candidate atlas indices: the rounded one, and both sides along an axis where the point is a tie.
    std::vector<LabelMapType::IndexType> candidates(1);
    for (unsigned int d = 0; d < 3; ++d)
    {
      const double      c = continuous[d];
      const bool        tie = std::abs(c - std::floor(c) - 0.5) < 1e-6;
      const std::size_t count = candidates.size();
      for (std::size_t i = 0; i < count; ++i)
      {
        candidates[i][d] = tie ? static_cast<long>(std::floor(c)) : static_cast<long>(std::lround(c));
        if (tie)
        {
          candidates.push_back(candidates[i]);
          candidates.back()[d] = static_cast<long>(std::floor(c)) + 1;
        }
      }
    }
    bool match = false;
    bool anyLabel = false;
    for (const auto & candidate : candidates)
    {
      const unsigned short expected = atlasRegion.IsInside(candidate) ? atlas->GetPixel(candidate) : 0;
      match = match || resampled->GetPixel(index) == expected;
      anyLabel = anyLabel || expected != 0;
    }
    inside += anyLabel ? 1 : 0;
    mismatches += match ? 0 : 1;
  }
  EXPECT_EQ(mismatches, 0u);
}
} // namespace

TEST(Segmentation, ReadsTheAalTable)
{
  const LabelTable table = ReadLabelTable(kAalTable);
  ASSERT_EQ(table.segments.size(), 116u); // aal.nii.txt: lines 1..116, "<value> <name> <code>"
  EXPECT_EQ(table.source, kAalTable);
  EXPECT_EQ(table.segments.front().name, "Precentral_L");
  EXPECT_EQ(table.segments.front().label, 1);
  EXPECT_EQ(table.segments[36].name, "Hippocampus_L");
  EXPECT_EQ(table.segments[36].label, 37);
  EXPECT_EQ(table.segments.back().name, "Vermis_10");
  EXPECT_EQ(table.segments.back().label, 116);

  // JHU lists background as "0 Unclassified": skipped, the 48 tracts remain.
  const LabelTable jhu = ReadLabelTable(obscura_test::kMricronData + "/JHU-WhiteMatter-labels-1mm.nii.txt");
  EXPECT_EQ(jhu.segments.front().label, 1);
  EXPECT_EQ(jhu.segments.front().name, "Middle_cerebellar_peduncle");
}

TEST(Segmentation, SelectionByNameAndByValueAgree)
{
  const LabelTable table = ReadLabelTable(kAalTable);
  EXPECT_EQ(SelectSegments(table, "Hippocampus_L,Hippocampus_R"), (std::vector<unsigned short>{ 37, 38 }));
  EXPECT_EQ(SelectSegments(table, "37,38"), (std::vector<unsigned short>{ 37, 38 }));
  EXPECT_EQ(SelectSegments(table, " 38 , Hippocampus_L,37"), (std::vector<unsigned short>{ 38, 37 }));

  ExpectMessage(ErrorOf([&] { SelectSegments(table, "Hippocampus_L,hippocampus_r"); }),
                { kAalTable + ": no segment named 'hippocampus_r'; valid names include Precentral_L, Precentral_R",
                  "(116 segments in all)" });
  ExpectMessage(ErrorOf([&] { SelectSegments(table, "37,117"); }),
                { kAalTable + ": no segment with label value '117'" });
  ExpectMessage(ErrorOf([&] { SelectSegments(table, " , "); }), { kAalTable + ": empty segment selection" });
}

TEST(Segmentation, SidecarTableAndGeneratedTable)
{
  const Segmentation aal = ReadSegmentation(kAal);
  EXPECT_EQ(aal.table.source, kAalTable); // aal.nii.gz -> aal.nii.txt
  EXPECT_EQ(aal.table.segments.size(), 116u);
  EXPECT_EQ(aal.labelMap->GetLargestPossibleRegion().GetSize(), (LabelMapType::SizeType{ { 181, 217, 181 } }));

  // No table beside ITK's k-means map: one segment per label present (0 is background).
  const Segmentation kmeans = ReadSegmentation(kKmeansSeg);
  ASSERT_EQ(kmeans.table.segments.size(), 6u);
  EXPECT_EQ(kmeans.table.segments.front().name, "Label_1");
  EXPECT_EQ(kmeans.table.segments.back().label, 6);
}

TEST(Segmentation, AalResampledOntoCh2betterMatchesThePhysicalPoints)
{
  const LabelMapType::Pointer aal = ReadLabelMap(kAal);
  const VolumeType::Pointer   ch2better = ReadVolume(obscura_test::kMricronData + "/ch2better.nii.gz");
  ASSERT_EQ(ch2better->GetLargestPossibleRegion().GetSize(), (VolumeType::SizeType{ { 301, 370, 316 } }));
  const LabelMapType::Pointer resampled = ResampleLabelMapToVolume(aal, ch2better);
  long                        inside = 0;
  // A prime stride samples every row phase, including the half-voxel ties of a 0.5 mm grid on a 1 mm one.
  ExpectResampledMatchesAtlas(aal, ch2better, resampled, 1009, inside);
  EXPECT_GT(inside, 5000); // the sample really reaches into the labelled brain
  const std::vector<unsigned short> hippocampi =
    SelectSegments(ReadLabelTable(kAalTable), "Hippocampus_L,Hippocampus_R");
  // Each 1 mm atlas voxel covers 8 voxels of 0.5 mm: the count is about 8 times the atlas count.
  const std::size_t atlasCount = CheckMaskOverlap(aal, hippocampi, kAal);
  const std::size_t resampledCount = CheckMaskOverlap(resampled, hippocampi, kAal);
  EXPECT_NEAR(static_cast<double>(resampledCount) / atlasCount, 8.0, 0.4);
}

TEST(Segmentation, FlippedAtlasResampledOntoCh2)
{
  // Harvard-Oxford's x axis runs the other way from ch2's and its origin differs: physical space must match.
  const LabelMapType::Pointer ho =
    ReadLabelMap(obscura_test::kMricronData + "/HarvardOxford-cort-maxprob-thr0-1mm.nii.gz");
  const VolumeType::Pointer ch2 = ReadVolume(obscura_test::kMricronData + "/ch2.nii.gz");
  ASSERT_EQ(ho->GetDirection()[0][0] * ch2->GetDirection()[0][0], -1.0);
  const LabelMapType::Pointer resampled = ResampleLabelMapToVolume(ho, ch2);
  long                        inside = 0;
  ExpectResampledMatchesAtlas(ho, ch2, resampled, 101, inside);
  EXPECT_GT(inside, 1000);
}

TEST(Segmentation, MaskOutsideTheVolumeIsAnError)
{
  LabelMapType::Pointer     aal = ReadLabelMap(kAal);
  const VolumeType::Pointer ch2 = ReadVolume(obscura_test::kMricronData + "/ch2.nii.gz");
  auto                      origin = aal->GetOrigin();
  origin[0] += 1000.0; // one metre to the side
  aal->SetOrigin(origin);
  const LabelMapType::Pointer resampled = ResampleLabelMapToVolume(aal, ch2);
  ExpectMessage(ErrorOf([&] {
                  CheckMaskOverlap(resampled, { 37, 38 }, kAal);
                }),
                { kAal + ": the selected segments (labels 37, 38) do not overlap the volume" });
  ExpectMessage(ErrorOf([&] { CheckMaskOverlap(resampled, {}, kAal); }), { kAal + ": no segment selected" });
}

TEST(Segmentation, SegNrrdRoundTrip)
{
  const std::string  dir = Scratch("segnrrd");
  const Segmentation kmeans = ReadSegmentation(kKmeansSeg);
  LabelTable         table;
  table.source = "test";
  const char * names[6] = { "Background", "CSF", "Gray matter", "White matter", "Fat", "Skull" };
  for (unsigned short label = 1; label <= 6; ++label)
    table.segments.push_back({ names[label - 1], label, std::nullopt });
  table.segments[2].color = std::array<double, 3>{ { 0.25, 0.5, 0.75 } };
  const std::string path = dir + "/kmeans.seg.nrrd";
  WriteSegmentation(kmeans.labelMap, table, path);
  EXPECT_EQ(fs::directory_iterator(dir)->path().filename(), "kmeans.seg.nrrd"); // and nothing else

  const Segmentation back = ReadSegmentation(path);
  ASSERT_EQ(back.table.segments.size(), 6u);
  for (std::size_t i = 0; i < 6; ++i)
  {
    EXPECT_EQ(back.table.segments[i].name, table.segments[i].name);
    EXPECT_EQ(back.table.segments[i].label, table.segments[i].label);
    ASSERT_TRUE(back.table.segments[i].color.has_value());
  }
  EXPECT_EQ(*back.table.segments[2].color, (std::array<double, 3>{ { 0.25, 0.5, 0.75 } }));
  for (unsigned int i = 0; i < 3; ++i)
  {
    EXPECT_NEAR(back.labelMap->GetOrigin()[i], kmeans.labelMap->GetOrigin()[i], 1e-9);
    EXPECT_NEAR(back.labelMap->GetSpacing()[i], kmeans.labelMap->GetSpacing()[i], 1e-9);
    for (unsigned int j = 0; j < 3; ++j)
      EXPECT_NEAR(back.labelMap->GetDirection()[i][j], kmeans.labelMap->GetDirection()[i][j], 1e-9);
  }
  const auto n = kmeans.labelMap->GetBufferedRegion().GetNumberOfPixels();
  ASSERT_EQ(back.labelMap->GetBufferedRegion().GetNumberOfPixels(), n);
  EXPECT_TRUE(std::equal(
    kmeans.labelMap->GetBufferPointer(), kmeans.labelMap->GetBufferPointer() + n, back.labelMap->GetBufferPointer()));

  // The extent written for "Fat" (label 5) is its bounding box, computed here by brute force.
  long box[6] = { 1 << 20, -1, 1 << 20, -1, 1 << 20, -1 };
  for (itk::SizeValueType offset = 0; offset < n; ++offset)
    if (kmeans.labelMap->GetBufferPointer()[offset] == 5)
    {
      const auto index = kmeans.labelMap->ComputeIndex(offset);
      for (int d = 0; d < 3; ++d)
      {
        box[2 * d] = std::min<long>(box[2 * d], index[d]);
        box[2 * d + 1] = std::max<long>(box[2 * d + 1], index[d]);
      }
    }
  std::ifstream in(path, std::ios::binary);
  std::string   header, line;
  while (std::getline(in, line) && !line.empty())
    header += line + "\n";
  std::ostringstream extent;
  extent << "Segment4_Extent:=" << box[0] << " " << box[1] << " " << box[2] << " " << box[3] << " " << box[4] << " "
         << box[5] << "\n";
  EXPECT_NE(header.find(extent.str()), std::string::npos) << header;
  for (const char * key : { "Segment4_ID:=Segment_5\n",
                            "Segment4_Name:=Fat\n",
                            "Segment4_LabelValue:=5\n",
                            "Segment4_Layer:=0\n",
                            "Segmentation_MasterRepresentation:=Binary labelmap\n",
                            "space: left-posterior-superior\n" })
    EXPECT_NE(header.find(key), std::string::npos) << key;

  ExpectMessage(ErrorOf([&] { WriteSegmentation(kmeans.labelMap, table, dir + "/kmeans.nrrd"); }),
                { dir + "/kmeans.nrrd: a segmentation is written as .seg.nrrd" });
}

TEST(Segmentation, BadTablesAndMultiLayerSegmentations)
{
  const std::string dir = Scratch("bad");
  std::ofstream(dir + "/bad.txt") << "1 Left\n\n# comment\nseven Right\n";
  ExpectMessage(ErrorOf([&] { ReadLabelTable(dir + "/bad.txt"); }),
                { dir + "/bad.txt:4: expected '<label value 0..65535> <name>', got 'seven Right'" });
  std::ofstream(dir + "/dup.txt") << "1 Left\n1 Right\n";
  ExpectMessage(ErrorOf([&] { ReadLabelTable(dir + "/dup.txt"); }),
                { dir + "/dup.txt:2: label value 1 is used by both 'Left' and 'Right'" });
  std::ofstream(dir + "/empty.txt") << "0 Background\n";
  ExpectMessage(ErrorOf([&] { ReadLabelTable(dir + "/empty.txt"); }),
                { dir + "/empty.txt: label table has no segments" });

  // Two layers of 2x2x2, as Slicer writes overlapping segments.
  std::ofstream(dir + "/layers.seg.nrrd", std::ios::binary)
    << "NRRD0004\ntype: unsigned char\ndimension: 4\nsizes: 2 2 2 2\nkinds: list domain domain domain\n"
       "encoding: raw\nSegment0_ID:=a\nSegment0_Name:=a\nSegment0_Layer:=0\nSegment1_ID:=b\nSegment1_Name:=b\n"
       "Segment1_Layer:=1\n\n"
    << std::string(16, '\1');
  ExpectMessage(ErrorOf([&] { ReadSegmentation(dir + "/layers.seg.nrrd"); }),
                { dir + "/layers.seg.nrrd: is a multi-layer segmentation (2 layers" });
  ExpectMessage(ErrorOf([&] { ReadLabelTable(dir + "/missing.seg.nrrd"); }),
                { dir + "/missing.seg.nrrd: cannot open" });
}

// ---------------------------------------------------------------------------------------------------------------
// Segment colours: MRIcron's binary colour tables, the colour's source, the palette.
namespace
{
std::string
ReadBytes(const std::string & path)
{
  std::ifstream     in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::array<double, 3>
Rgb255(int r, int g, int b)
{
  return { r / 255.0, g / 255.0, b / 255.0 };
}

/** A 2x2x2 label map with labels 0, 1, 2, 300 (and background), written to \a path. */
void
WriteSmallLabelMap(const std::string & path)
{
  auto map = LabelMapType::New();
  map->SetRegions(LabelMapType::SizeType{ { 2, 2, 2 } });
  map->Allocate();
  const unsigned short labels[8] = { 0, 1, 2, 300, 0, 0, 0, 0 };
  std::copy(labels, labels + 8, map->GetBufferPointer());
  WriteImage<LabelMapType>(map, path);
}

/** 768 bytes, planar: entry i is (i, 255 - i, 7). */
std::string
PlanarLut()
{
  std::string bytes(768, '\0');
  for (int i = 0; i < 256; ++i)
  {
    bytes[i] = static_cast<char>(i);
    bytes[256 + i] = static_cast<char>(255 - i);
    bytes[512 + i] = static_cast<char>(7);
  }
  return bytes;
}
} // namespace

TEST(SegmentColors, ReadsMricronLookupTablePlanar)
{
  const std::string lutPath = obscura_test::kMricronData + "/aal.nii.lut";
  if (!obscura_test::FileExists(lutPath))
    GTEST_SKIP() << lutPath << " absent (package mricron-data): the colour table reader is not checked on it";
  const std::string bytes = ReadBytes(lutPath);
  ASSERT_EQ(bytes.size(), 768u);
  const auto lut = ReadLookupTable(lutPath);
  // 256 reds, then 256 greens, then 256 blues.
  for (int i = 0; i < 256; ++i)
    for (int c = 0; c < 3; ++c)
      ASSERT_EQ(lut[i][c], static_cast<unsigned char>(bytes[256 * c + i]) / 255.0) << i << " " << c;
  // Known entries of aal.nii.lut (xxd): the background is white, AAL's left and right of a structure share a
  // colour, the hippocampi (37, 38) are yellow.
  EXPECT_EQ(lut[0], Rgb255(255, 255, 255));
  EXPECT_EQ(lut[1], Rgb255(204, 204, 204));
  EXPECT_EQ(lut[3], Rgb255(203, 149, 149));
  EXPECT_EQ(lut[3], lut[4]);
  EXPECT_EQ(lut[37], Rgb255(203, 203, 0));
  EXPECT_EQ(lut[38], lut[37]);

  // The layout is the one of every MRIcron .lut: read so, the hot-iron map is a red ramp from black (interleaved
  // bytes would give greys), and bone is grey with a blue tint.
  const std::string hot = obscura_test::kMricronData + "/../lut/HOTIRON.lut";
  if (obscura_test::FileExists(hot))
  {
    const auto h = ReadLookupTable(hot);
    EXPECT_EQ(h[0], Rgb255(0, 0, 0));
    EXPECT_EQ(h[1], Rgb255(2, 0, 0));
    EXPECT_EQ(h[7], Rgb255(14, 0, 0));
    EXPECT_EQ(h[255], Rgb255(255, 255, 255));
    for (int i = 0; i < 255; ++i)
      for (int c = 0; c < 3; ++c)
        EXPECT_LE(h[i][c], h[i + 1][c]) << i;
  }
}

TEST(SegmentColors, SourcePrecedence)
{
  // An atlas with a .lut beside it: every segment from the table, entry = label value.
  if (obscura_test::FileExists(obscura_test::kMricronData + "/aal.nii.lut"))
  {
    const auto lut = ReadLookupTable(obscura_test::kMricronData + "/aal.nii.lut");
    EXPECT_EQ(FindLookupTable(kAal), obscura_test::kMricronData + "/aal.nii.lut"); // aal.nii.gz -> aal.nii.lut
    const Segmentation aal = ReadSegmentation(kAal);
    for (const Segment & s : aal.table.segments)
    {
      ASSERT_TRUE(s.color.has_value()) << s.name;
      EXPECT_EQ(s.colorSource, SegmentColorSource::LookupTable) << s.name;
      EXPECT_EQ(*s.color, lut[s.label]) << s.name;
    }
  }
  // A text table read alone has no colours (as before).
  EXPECT_FALSE(ReadLabelTable(kAalTable).segments.front().color.has_value());
  EXPECT_EQ(ReadLabelTable(kAalTable).segments.front().colorSource, SegmentColorSource::None);

  const std::string dir = Scratch("colours");
  const std::string map = dir + "/small.nii.gz";
  WriteSmallLabelMap(map);
  std::ofstream(dir + "/small.nii.txt") << "1 One\n2 Two\n300 Big\n";
  // No colour table: the palette, by rank in label order.
  Segmentation seg = ReadSegmentation(map);
  ASSERT_EQ(seg.table.segments.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i)
  {
    EXPECT_EQ(seg.table.segments[i].colorSource, SegmentColorSource::Palette);
    EXPECT_EQ(*seg.table.segments[i].color, CategoricalPalette()[i]);
  }
  // A colour table as <stem>.lut: labels 1 and 2 from it, 300 (beyond its 256 entries) from the palette.
  std::ofstream(dir + "/small.nii.lut", std::ios::binary) << PlanarLut();
  seg = ReadSegmentation(map);
  EXPECT_EQ(seg.table.segments[0].colorSource, SegmentColorSource::LookupTable);
  EXPECT_EQ(*seg.table.segments[0].color, Rgb255(1, 254, 7));
  EXPECT_EQ(*seg.table.segments[1].color, Rgb255(2, 253, 7));
  EXPECT_EQ(seg.table.segments[2].colorSource, SegmentColorSource::Palette);
  EXPECT_EQ(*seg.table.segments[2].color, CategoricalPalette()[2]);
  // <file>.lut comes first.
  std::string other = PlanarLut();
  other[1] = static_cast<char>(99);
  std::ofstream(dir + "/small.nii.gz.lut", std::ios::binary) << other;
  EXPECT_EQ(FindLookupTable(map), dir + "/small.nii.gz.lut");
  EXPECT_EQ(*ReadSegmentation(map).table.segments[0].color, Rgb255(99, 254, 7));

  // A .seg.nrrd: its own Segment<N>_Color first, the colour table beside it for a segment without one.
  std::ofstream(dir + "/two.seg.nrrd", std::ios::binary)
    << "NRRD0004\ntype: unsigned short\ndimension: 3\nsizes: 2 1 2\nendian: little\nencoding: raw\n"
       "Segment0_ID:=a\nSegment0_Name:=a\nSegment0_LabelValue:=1\nSegment0_Color:=0.25 0.5 0.75\n"
       "Segment1_ID:=b\nSegment1_Name:=b\nSegment1_LabelValue:=2\n\n"
    << std::string("\1\0\2\0\0\0\0\0", 8);
  seg = ReadSegmentation(dir + "/two.seg.nrrd");
  ASSERT_EQ(seg.table.segments.size(), 2u);
  EXPECT_EQ(seg.table.segments[0].colorSource, SegmentColorSource::Segmentation);
  EXPECT_EQ(*seg.table.segments[0].color, (std::array<double, 3>{ { 0.25, 0.5, 0.75 } }));
  EXPECT_EQ(seg.table.segments[1].colorSource, SegmentColorSource::Palette);
  EXPECT_EQ(*seg.table.segments[1].color, CategoricalPalette()[1]);
  std::ofstream(dir + "/two.seg.nrrd.lut", std::ios::binary) << PlanarLut();
  seg = ReadSegmentation(dir + "/two.seg.nrrd");
  EXPECT_EQ(seg.table.segments[0].colorSource, SegmentColorSource::Segmentation);
  EXPECT_EQ(seg.table.segments[1].colorSource, SegmentColorSource::LookupTable);
  EXPECT_EQ(*seg.table.segments[1].color, Rgb255(2, 253, 7));

  // Palette colours are written as made up; read back, all colours are the file's own.
  LabelTable written;
  written.source = "test";
  written.segments.push_back({ "One", 1, Rgb255(1, 254, 7), SegmentColorSource::LookupTable });
  written.segments.push_back({ "Two", 2, CategoricalPalette()[1], SegmentColorSource::Palette });
  WriteSegmentation(ReadLabelMap(map), written, dir + "/p.seg.nrrd");
  const std::string header = ReadBytes(dir + "/p.seg.nrrd");
  EXPECT_NE(header.find("Segment0_ColorAutoGenerated:=0\n"), std::string::npos);
  EXPECT_NE(header.find("Segment1_ColorAutoGenerated:=1\n"), std::string::npos);
  EXPECT_EQ(ReadSegmentation(dir + "/p.seg.nrrd").table.segments[1].colorSource, SegmentColorSource::Segmentation);
}

TEST(SegmentColors, PaletteIsDeterministic)
{
  // Okabe & Ito's colours, black left out; none is grey.
  const auto & palette = CategoricalPalette();
  ASSERT_EQ(palette.size(), 7u);
  EXPECT_EQ(palette[0], Rgb255(230, 159, 0));
  EXPECT_EQ(palette[1], Rgb255(86, 180, 233));
  EXPECT_EQ(palette[2], Rgb255(0, 158, 115));
  EXPECT_EQ(palette[3], Rgb255(240, 228, 66));
  EXPECT_EQ(palette[4], Rgb255(0, 114, 178));
  EXPECT_EQ(palette[5], Rgb255(213, 94, 0));
  EXPECT_EQ(palette[6], Rgb255(204, 121, 167));
  for (const auto & c : palette)
    EXPECT_GT(std::max({ c[0], c[1], c[2] }) - std::min({ c[0], c[1], c[2] }), 0.3);

  // By rank in label order, whatever the order of the table's lines; the palette repeats every 7 labels.
  LabelTable shuffled;
  shuffled.source = "shuffled";
  for (unsigned short label : { 9, 3, 20, 1, 5, 8, 2, 4, 7, 6 })
    shuffled.segments.push_back({ "L" + std::to_string(label), label, std::nullopt });
  LabelTable again = shuffled;
  AssignSegmentColors(shuffled, "");
  std::reverse(again.segments.begin(), again.segments.end());
  AssignSegmentColors(again, "");
  const std::vector<unsigned short> sorted{ 1, 2, 3, 4, 5, 6, 7, 8, 9, 20 };
  for (const Segment & s : shuffled.segments)
  {
    const std::size_t rank = std::find(sorted.begin(), sorted.end(), s.label) - sorted.begin();
    EXPECT_EQ(s.colorSource, SegmentColorSource::Palette);
    EXPECT_EQ(*s.color, palette[rank % 7]) << s.name;
    for (const Segment & t : again.segments)
    {
      if (t.label == s.label)
      {
        EXPECT_EQ(*t.color, *s.color) << s.name;
      }
    }
  }

  // ITK's k-means map (no table, no colour table): labels 1..6 get the first six colours, on every read.
  const Segmentation a = ReadSegmentation(kKmeansSeg), b = ReadSegmentation(kKmeansSeg);
  ASSERT_EQ(a.table.segments.size(), 6u);
  for (std::size_t i = 0; i < 6; ++i)
  {
    EXPECT_EQ(*a.table.segments[i].color, palette[i]);
    EXPECT_EQ(*b.table.segments[i].color, *a.table.segments[i].color);
  }
}

TEST(SegmentColors, BadLookupTableIsAnErrorNamingTheFile)
{
  const std::string dir = Scratch("badlut");
  std::ofstream(dir + "/short.lut", std::ios::binary) << std::string(767, '\1');
  ExpectMessage(
    ErrorOf([&] { ReadLookupTable(dir + "/short.lut"); }),
    { dir + "/short.lut: is 767 bytes; a binary colour table (.lut) is 768: 256 red, 256 green, 256 blue bytes" });
  std::ofstream(dir + "/text.lut") << "0 0 0 0\n1 255 0 0\n";
  ExpectMessage(ErrorOf([&] { ReadLookupTable(dir + "/text.lut"); }), { dir + "/text.lut: is 18 bytes" });
  ExpectMessage(ErrorOf([&] { ReadLookupTable(dir + "/missing.lut"); }),
                { dir + "/missing.lut: cannot open colour table" });
  // Found beside a label map, the bad table stops the read with the same message.
  WriteSmallLabelMap(dir + "/small.nii");
  std::ofstream(dir + "/small.nii.lut", std::ios::binary) << std::string(1024, '\0');
  const std::string message = ErrorOf([&] { ReadSegmentation(dir + "/small.nii"); });
  ExpectMessage(message, { dir + "/small.nii.lut: is 1024 bytes" });
  EXPECT_EQ(message.find('\n'), std::string::npos);
}
