// SPDX-License-Identifier: BSD-3-Clause
// obscura-test-links: ObscuraRayCasting ObscuraIO ObscuraTransferFunctions
// The cutaway focus+context render on the demo's data (ch2bet, the AAL hippocampi), where present: the bar
// (focusCoverage >= 0.8, contextCoverage >= 0.5, fogLevel < 0.01) for the default cutaway from the left, where the
// uniform context factor of today's mask focus stays far below it. OBSCURA_CUTAWAY_TABLE=1 prints the table the
// defaults were chosen by (modes x the 6 axis views, 256 x 256, or OBSCURA_CUTAWAY_SIZE); OBSCURA_CUTAWAY_PNG=dir
// writes the pictures there.
#include "itkGradientImageFilter.h"
#include "itkMultiThreaderBase.h"
#include "obscuraBackground.h"
#include "obscuraFocusContextColors.h"
#include "obscuraFraming.h"
#include "obscuraRenderedImage.h"
#include "obscuraSegmentation.h"
#include "obscuraTestData.h"
#include "obscuraTestVolumes.h"
#include "obscuraTransferFunction.h"
#include "obscuraVolumeIO.h"
#include "obscuraVolumeRenderer.h"
#include <gtest/gtest.h>
#include <algorithm>
#include <chrono>
#include <cstring>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <sstream>

using namespace obscura;

namespace
{
/** The demo's focus render as the scene makes it: MR-Brain's opacity and shading, white colours modulated by the
 * focus colours (AAL's table) and the context's grey ramp, the hippocampi as the focus, the object from the
 * detected background; framed on the object. */
struct Demo
{
  VolumeType::Pointer        volume;
  GradientImageType::Pointer gradient;
  RGBVolumeType::Pointer     colours;
  VolumeType::Pointer        uniform; ///< today's mask focus: 1 on the focus, 0.15 elsewhere
  std::vector<std::uint8_t>  focus;
  Background                 background;
  VolumeGeometry             g;
  VolumeRenderer             renderer;
  TransferFunction           tf;
  float                      lowest = 0.0f, highest = 0.0f; ///< the volume's intensity range

  bool
  Load()
  {
    const std::string ch2bet = obscura_test::kMricronData + "/ch2bet.nii.gz",
                      aal = obscura_test::kMricronData + "/aal.nii.gz";
    if (!obscura_test::FileExists(ch2bet) || !obscura_test::FileExists(aal))
      return false;
    volume = ReadVolume(ch2bet);
    g = VolumeGeometry::FromImage(volume.GetPointer());
    const Segmentation                atlas = ReadSegmentation(aal);
    const LabelMapType::Pointer       labels = ResampleLabelMapToVolume(atlas.labelMap, volume);
    const std::vector<unsigned short> selection = SelectSegments(atlas.table, "Hippocampus_L,Hippocampus_R");
    background = DetectBackground(volume);
    focus.assign(g.VoxelCount(), 0);
    uniform = VolumeType::New();
    uniform->CopyInformation(volume);
    uniform->SetRegions(volume->GetLargestPossibleRegion());
    uniform->Allocate();
    float & lo = lowest;
    float & hi = highest;
    lo = hi = volume->GetBufferPointer()[0];
    for (std::size_t i = 0; i < focus.size(); ++i)
    {
      const unsigned short l = labels->GetBufferPointer()[i];
      focus[i] = std::find(selection.begin(), selection.end(), l) != selection.end();
      uniform->GetBufferPointer()[i] = focus[i] ? 1.0f : 0.15f;
      lo = std::min(lo, volume->GetBufferPointer()[i]);
      hi = std::max(hi, volume->GetBufferPointer()[i]);
    }
    colours = FocusColorModulation(
      volume, labels, FocusSegmentColors(atlas.table, selection, true), IntensityAxis::Uniform(lo, hi, 256));
    auto filter = itk::GradientImageFilter<VolumeType, float, float, GradientImageType>::New();
    filter->SetInput(volume);
    filter->Update();
    gradient = filter->GetOutput();
    tf = WhiteColors(TransferFunction::Preset("MR-Brain"));
    renderer.SetVolume(volume);
    renderer.SetGradient(gradient);
    renderer.SetClassification(tf.BuildClassification(lo, hi));
    renderer.SetColorModulation(colours);
    renderer.SetFocusMask(&focus);
    renderer.SetObjectMask(&background.object);
    return true;
  }
  RenderSettings
  Settings(int size) const
  {
    RenderSettings s;
    s.width = s.height = size;
    s.ambient = tf.GetLighting().ambient;
    s.diffuse = tf.GetLighting().diffuse;
    s.specular = tf.GetLighting().specular;
    s.specularPower = tf.GetLighting().specularPower;
    return s;
  }
  /** Renders from `direction` with the uniform factor volume or not; returns the measures and the seconds. */
  std::vector<float>
  Render(const glm::dvec3 & direction, const RenderSettings & s, bool withUniform, FocusMeasures & m, double & seconds)
  {
    renderer.SetOpacityModulation(withUniform ? uniform.GetPointer() : nullptr);
    const Camera cam = FramingCamera(g, MaskBounds(g, background.object), direction, false);
    const auto   start = std::chrono::steady_clock::now();
    auto         image = renderer.Render(cam, s, &m);
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return image;
  }
};

std::string
ViewName(const glm::dvec3 & d)
{
  const char * axis[3] = { "x", "y", "z" };
  for (int a = 0; a < 3; ++a)
    if (d[a] != 0.0)
      return std::string(d[a] > 0 ? "+" : "-") + axis[a];
  return "?";
}
} // namespace

TEST(FocusCutawayRealData, Ch2betHippocampiVisibleThroughTheCut)
{
  Demo demo;
  if (!demo.Load())
    GTEST_SKIP() << "no mricron templates";
  const char *   pngDir = std::getenv("OBSCURA_CUTAWAY_PNG");
  const bool     table = std::getenv("OBSCURA_CUTAWAY_TABLE") != nullptr;
  const char *   sizeText = std::getenv("OBSCURA_CUTAWAY_SIZE");
  const int      size = sizeText ? std::max(16, std::atoi(sizeText)) : table ? 256 : 192;
  RenderSettings off = demo.Settings(size);
  RenderSettings cutaway = off;
  cutaway.focusContext = RenderSettings::FocusContext::Cutaway; // its defaults

  struct Mode
  {
    std::string    name;
    RenderSettings settings;
    bool           uniform;
  };
  std::vector<Mode>       modes{ { "plain", off, false },
                           { "uniform 0.15", off, true },
                           { "cutaway (defaults)", cutaway, false } };
  std::vector<glm::dvec3> views{ { -1, 0, 0 } }; // from the patient's right, as the measures' real-data test
  if (table)
  {
    for (double c : { 0.0, 0.3 })
      for (double margin : { 0.02, 0.05, 0.1 })
      {
        Mode m{ "", cutaway, false };
        m.settings.contextOpacity = c;
        m.settings.cutawayMargin = margin;
        std::ostringstream name;
        name << "cutaway c=" << c << " m=" << margin;
        m.name = name.str();
        modes.push_back(m);
      }
    views = { { -1, 0, 0 }, { 1, 0, 0 }, { 0, -1, 0 }, { 0, 1, 0 }, { 0, 0, -1 }, { 0, 0, 1 } };
  }
  std::cout << size << " x " << size << ", " << itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads()
            << " threads: mode, view, focusCoverage, contextCoverage, fogLevel, focusImageShare, seconds" << std::endl;
  for (const Mode & mode : modes)
    for (const glm::dvec3 & view : views)
    {
      FocusMeasures m;
      double        seconds;
      const auto    image = demo.Render(view, mode.settings, mode.uniform, m, seconds);
      std::cout << std::left << std::setw(24) << mode.name << " " << ViewName(view) << std::fixed
                << std::setprecision(3) << "  " << m.focusCoverage << "  " << m.contextCoverage << "  "
                << std::setprecision(4) << m.fogLevel << "  " << m.focusImageShare << "  " << std::setprecision(2)
                << seconds << std::endl;
      std::cout.unsetf(std::ios::fixed);
      if (pngDir)
      {
        std::string file = mode.name + "-" + ViewName(view);
        std::replace_if(
          file.begin(), file.end(), [](char ch) { return !std::isalnum(ch) && ch != '-'; }, '_');
        WriteRenderedImage(image, size, size, std::string(pngDir) + "/" + file + ".png");
        WriteRenderedImage(m.coverageMap, size, size, std::string(pngDir) + "/" + file + "-coverage.png");
      }
      if (view != glm::dvec3(-1, 0, 0))
        continue;
      if (mode.name == "plain")
      {
        // Slots on real data: the hippocampi as slots 1 and 2, every slot with the same classification, is the
        // plain render bit for bit (and its cost beside it).
        std::vector<std::uint8_t> slots(demo.focus.size());
        for (std::size_t i = 0; i < slots.size(); ++i)
          slots[i] = demo.focus[i] ? std::uint8_t(1 + (i % 2)) : 0;
        const Classification c = demo.tf.BuildClassification(demo.lowest, demo.highest);
        demo.renderer.SetSlots(&slots, { c, c, c });
        FocusMeasures slotted;
        double        slotSeconds;
        const auto    slotImage = demo.Render(view, mode.settings, false, slotted, slotSeconds);
        demo.renderer.SetSlots(nullptr, {});
        EXPECT_EQ(0, std::memcmp(slotImage.data(), image.data(), image.size() * sizeof(float)));
        std::cout << std::left << std::setw(24) << "slots (3, alike)"
                  << " " << ViewName(view) << "  seconds " << slotSeconds << std::endl;
      }
      if (mode.name == "uniform 0.15")
      {
        EXPECT_LT(m.focusCoverage, 0.5); // today's mask focus hides the hippocampi
      }
      if (mode.name == "cutaway (defaults)")
      {
        EXPECT_GE(m.focusCoverage, 0.8);
        EXPECT_GE(m.contextCoverage, 0.5);
        EXPECT_LT(m.fogLevel, 0.01);
        EXPECT_GT(m.focusPixels, std::size_t(size) * size / 200);
      }
    }
}
