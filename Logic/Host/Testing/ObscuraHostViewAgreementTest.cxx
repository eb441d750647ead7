// SPDX-License-Identifier: BSD-3-Clause
// obscura-test-links: ObscuraLogic VTK::RenderingOpenGL2 VTK::RenderingVolumeOpenGL2
// The host's view against Obscura's own renderer (issue 28, item 4), where the data is present: for the same camera,
// transfer function and effect, VTK's GPU ray caster with vtkObscuraVolumeIllumination (Mesa under Xvfb) and
// obscura::VolumeRenderer (what ObscuraRender runs, set up as the scene sets it up) agree to a mean absolute
// difference of at most 0.04 per channel over the object's pixels, and the effect's own contrast (how much darker
// the 25% most occluded object pixels get, relative to the rest, when the effect is switched on) is within 20% of
// Obscura's. VOMI AO, volumetric AO and obscurance on CT_AVM; the segment focus+context of the AAL hippocampi on
// ch2bet, whose host render also reaches focusCoverage >= 0.8. OBSCURA_HOSTVIEW_PNG=dir writes the image pairs.
#include "itkCentralDifferenceGradientImageFilter.h"
#include "obscuraBackground.h"
#include "obscuraClassification.h"
#include "obscuraFocusContextColors.h"
#include "obscuraFraming.h"
#include "obscuraHostView.h"
#include "obscuraInputs.h"
#include "obscuraRenderedImage.h"
#include "obscuraSegmentation.h"
#include "obscuraStudyDefaults.h"
#include "obscuraTestData.h"
#include "obscuraVolumeIO.h"
#include "vtkObscuraLogic.h"
#include "vtkObscuraVolumeIllumination.h"
#include <gtest/gtest.h>
#include <algorithm>
#include <cstdlib>
#include <iostream>
#include <numeric>

using namespace obscura;

namespace
{
constexpr int    kSize = 256;
constexpr double kMaxMeanDifference = 0.04;
constexpr double kContrastTolerance = 0.2;

/** One study on both renderers: Obscura's VolumeRenderer and the host's mapper, the same transfer function. */
struct Pair
{
  VolumeType::Pointer                     volume;
  GradientImageType::Pointer              gradient;
  VolumeGeometry                          g;
  TransferFunction                        tf;
  StudyDefaults                           defaults;
  vtkSmartPointer<vtkImageData>           image;
  vtkSmartPointer<vtkVolumeProperty>      property;
  std::unique_ptr<obscura_test::HostView> host;
  vtkNew<vtkObscuraVolumeIllumination>    illumination;
  VolumeRenderer                          renderer;
  RenderSettings                          settings;
  Camera                                  camera;

  void
  Load(const std::string & path, const glm::dvec3 & direction, bool whiteColours)
  {
    volume = ReadVolume(path);
    g = VolumeGeometry::FromImage(volume.GetPointer());
    defaults = ChooseStudyDefaults(volume, "", DetectBackground(volume));
    tf = whiteColours ? WhiteColors(defaults.transferFunction) : defaults.transferFunction;
    auto filter = itk::CentralDifferenceGradientImageFilter<VolumeType, GradientImageType>::New();
    filter->SetInput(volume);
    filter->Update();
    gradient = filter->GetOutput();
    renderer.SetVolume(volume);
    renderer.SetGradient(gradient);
    renderer.SetClassification(ClassifyVolume(tf, volume, "agreement", "volume"));
    settings.width = settings.height = kSize;
    settings.shade = tf.GetShade();
    settings.ambient = tf.GetLighting().ambient;
    settings.diffuse = tf.GetLighting().diffuse;
    settings.specular = tf.GetLighting().specular;
    settings.specularPower = tf.GetLighting().specularPower;
    camera = FramingCamera(g, defaults.objectBox, direction, true);
    image = ToVTKImage(volume.GetPointer());
    property = tf.ToVolumeProperty();
    const double step = 0.5 * std::min({ g.spacing.x, g.spacing.y, g.spacing.z });
    host = std::make_unique<obscura_test::HostView>(image, property, kSize, kSize, step);
    ASSERT_TRUE(illumination->Attach(host->renderer, host->volume));
  }
  std::vector<float>
  Obscura() const
  {
    return renderer.Render(camera, settings);
  }
  std::vector<float>
  Host()
  {
    return host->Render(camera);
  }
};

double
Luminance(const float * rgb)
{
  return 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2];
}

/** The object's pixels: where either image draws (Obscura's alpha or the host's colour above 1/255 ... 0.02). */
std::vector<std::size_t>
ObjectPixels(const std::vector<float> & obscuraRgba, const std::vector<float> & hostRgb)
{
  std::vector<std::size_t> pixels;
  for (std::size_t p = 0; p < hostRgb.size() / 3; ++p)
    if (obscuraRgba[4 * p + 3] > 0.02f || Luminance(&hostRgb[3 * p]) > 0.02)
      pixels.push_back(p);
  return pixels;
}

/** Mean absolute difference per channel over \a pixels (the worst channel). */
double
MeanDifference(const std::vector<float> & obscuraRgba, const std::vector<float> & hostRgb,
               const std::vector<std::size_t> & pixels)
{
  double worst = 0.0;
  for (int c = 0; c < 3; ++c)
  {
    double sum = 0.0;
    for (std::size_t p : pixels)
      sum += std::abs(double(obscuraRgba[4 * p + c]) - hostRgb[3 * p + c]);
    worst = std::max(worst, pixels.empty() ? 1.0 : sum / pixels.size());
  }
  return worst;
}

/** The effect's contrast: with L the luminance and r = L_on / L_off per object pixel, the 25% of pixels of lowest
 * r are the most occluded; 1 - (mean L_on / mean L_off over those) / (the same over the rest) is how much darker
 * the effect makes them than the rest (0: no contrast). */
double
EffectContrast(const std::vector<float> & on, const std::vector<float> & off, int onStride, int offStride,
               const std::vector<std::size_t> & pixels)
{
  std::vector<std::pair<double, std::size_t>> ratio;
  for (std::size_t p : pixels)
  {
    const double lOff = Luminance(&off[offStride * p]);
    if (lOff > 0.02)
      ratio.push_back({ Luminance(&on[onStride * p]) / lOff, p });
  }
  std::sort(ratio.begin(), ratio.end());
  const std::size_t quarter = ratio.size() / 4;
  double            onLow = 0, offLow = 0, onRest = 0, offRest = 0;
  for (std::size_t k = 0; k < ratio.size(); ++k)
  {
    const std::size_t p = ratio[k].second;
    (k < quarter ? onLow : onRest) += Luminance(&on[onStride * p]);
    (k < quarter ? offLow : offRest) += Luminance(&off[offStride * p]);
  }
  return 1.0 - (onLow / offLow) / (onRest / offRest);
}

void
MaybeWrite(const std::string & name, const std::vector<float> & obscuraRgba, const std::vector<float> & hostRgb)
{
  const char * dir = std::getenv("OBSCURA_HOSTVIEW_PNG");
  if (!dir)
    return;
  std::vector<float> rgba(obscuraRgba.size());
  for (std::size_t p = 0; p < hostRgb.size() / 3; ++p)
  {
    for (int c = 0; c < 3; ++c)
      rgba[4 * p + c] = hostRgb[3 * p + c];
    rgba[4 * p + 3] = 1.0f;
  }
  WriteRenderedImage(obscuraRgba, kSize, kSize, std::string(dir) + "/" + name + "-obscura.png");
  WriteRenderedImage(rgba, kSize, kSize, std::string(dir) + "/" + name + "-host.png");
}

/** An ambient effect on both renderers: returns after asserting the agreement and the contrast. */
void
ExpectAmbientAgreement(Pair & pair, const std::string & name, vtkImageData * ambientImage,
                       RenderSettings::AmbientMode mode, double low, double high)
{
  const VolumeType::Pointer ambient = FromVTKImage(ambientImage, name);
  pair.settings.ambientMode = RenderSettings::AmbientMode::Scale;
  pair.renderer.SetAmbientVolume(nullptr);
  pair.illumination->SetAmbientEnabled(false);
  const auto obscuraOff = pair.Obscura();
  const auto hostOff = pair.Host();

  pair.renderer.SetAmbientVolume(ambient);
  pair.settings.ambientMode = mode;
  pair.settings.ambientLow = low;
  pair.settings.ambientHigh = high;
  ASSERT_TRUE(pair.illumination->SetAmbientVolume(ambientImage));
  pair.illumination->SetAmbientMode(static_cast<int>(mode)); // the property holds the one enum's values
  pair.illumination->SetAmbientLow(low);
  pair.illumination->SetAmbientHigh(high);
  const auto obscuraOn = pair.Obscura();
  const auto hostOn = pair.Host();
  MaybeWrite(name, obscuraOn, hostOn);

  const auto   pixels = ObjectPixels(obscuraOn, hostOn);
  const double plain = MeanDifference(obscuraOff, hostOff, ObjectPixels(obscuraOff, hostOff));
  const double withEffect = MeanDifference(obscuraOn, hostOn, pixels);
  const double contrastObscura = EffectContrast(obscuraOn, obscuraOff, 4, 4, pixels);
  const double contrastHost = EffectContrast(hostOn, hostOff, 3, 3, pixels);
  std::cout << name << ": " << pixels.size() << " object pixels, mean |difference| " << withEffect
            << " (without the effect " << plain << "); contrast Obscura " << contrastObscura << ", host "
            << contrastHost << "\n";
  EXPECT_LE(plain, kMaxMeanDifference) << name << " without the effect";
  EXPECT_LE(withEffect, kMaxMeanDifference) << name;
  EXPECT_GT(contrastObscura, 0.02) << name << ": the effect shows";
  EXPECT_NEAR(contrastHost, contrastObscura, kContrastTolerance * contrastObscura) << name;
}
} // namespace

TEST(HostViewAgreement, AmbientEffectsOnCTAVM)
{
  const std::string path = obscura_test::kSharedData + "/CT_AVM.nii.gz";
  if (!obscura_test::FileExists(path))
    GTEST_SKIP() << path << " is not present";
  Pair pair;
  pair.Load(path, { 0.0, -1.0, 0.0 }, false); // anterior
  vtkNew<vtkObscuraLogic> logic;
  ASSERT_TRUE(logic->SetVolume(pair.image));
  ASSERT_TRUE(logic->SetVolumeProperty(pair.property));
  logic->SetViewpoints(42);
  vtkImageData * vomi = logic->ComputeAmbientOcclusion();
  ASSERT_NE(vomi, nullptr) << logic->GetLastErrorMessage();
  // VOMI AO as the thesis adds it (eq. 3.7), volumetric AO scaling the ambient coefficient, obscurance darkening
  // the local lighting (eq. 5.5) after the low/high remap: each of the renderer's shaded modes once.
  ExpectAmbientAgreement(pair, "vomi-ao", vomi, RenderSettings::AmbientMode::Additive, 0.0, 1.0);
  logic->SetVolumetricAORadiusMm(pair.defaults.volumetricAORadiusMm);
  vtkImageData * vao = logic->ComputeVolumetricAmbientOcclusion();
  ASSERT_NE(vao, nullptr) << logic->GetLastErrorMessage();
  ExpectAmbientAgreement(pair, "volumetric-ao", vao, RenderSettings::AmbientMode::Scale, 0.0, 1.0);
  logic->SetObscuranceMaximumDistance(pair.defaults.obscuranceDmaxMm);
  ASSERT_TRUE(logic->ComputeObscurances()) << logic->GetLastErrorMessage();
  ExpectAmbientAgreement(pair, "obscurance", logic->GetObscurance(), RenderSettings::AmbientMode::Obscurance, 0.1, 0.9);
}

namespace
{
struct SegmentFigures
{
  double obscuraCoverage = 0.0, hostCoverage = 0.0, difference = 1.0;
};

/** The segment focus+context of the AAL segments \a spec on ch2bet from \a direction, on both renderers. */
SegmentFigures
SegmentAgreement(const std::string & ch2bet, const std::string & aal, const std::string & spec,
                 const glm::dvec3 & direction, const std::string & name)
{
  Pair pair;
  pair.Load(ch2bet, direction, true);
  const Segmentation                atlas = ReadSegmentation(aal);
  const LabelMapType::Pointer       labels = ResampleLabelMapToVolume(atlas.labelMap, pair.volume);
  const std::vector<unsigned short> selection = SelectSegments(atlas.table, spec);
  const std::vector<Segment>        colours = FocusSegmentColors(atlas.table, selection, true);
  const float *                     v = pair.volume->GetBufferPointer();
  const auto [lo, hi] = std::minmax_element(v, v + pair.g.VoxelCount());

  // Obscura: the scene's mask render (white colours times FocusColorModulation, the cutaway on the focus map).
  std::vector<std::uint8_t> focus(pair.g.VoxelCount(), 0);
  for (std::size_t i = 0; i < focus.size(); ++i)
    focus[i] = std::find(selection.begin(), selection.end(), labels->GetBufferPointer()[i]) != selection.end();
  const RGBVolumeType::Pointer modulation =
    FocusColorModulation(pair.volume, labels, colours, IntensityAxis::Uniform(*lo, *hi, 256));
  pair.renderer.SetColorModulation(modulation);
  pair.renderer.SetFocusMask(&focus);
  pair.settings.focusContext = RenderSettings::FocusContext::Cutaway;
  FocusMeasures measures;
  const auto    obscuraImage = pair.renderer.Render(pair.camera, pair.settings, &measures);

  // The host: the label map and the same colours; the context's grey comes from the same function.
  auto labelImage = vtkSmartPointer<vtkImageData>::New();
  labelImage->CopyStructure(pair.image);
  labelImage->AllocateScalars(VTK_UNSIGNED_SHORT, 1);
  std::copy_n(
    labels->GetBufferPointer(), pair.g.VoxelCount(), static_cast<unsigned short *>(labelImage->GetScalarPointer()));
  std::vector<int> focusLabels;
  for (const Segment & s : colours)
  {
    focusLabels.push_back(s.label);
    pair.illumination->SetSegmentColor(s.label, (*s.color)[0], (*s.color)[1], (*s.color)[2]);
  }
  EXPECT_TRUE(pair.illumination->SetSegmentation(labelImage, focusLabels));
  const auto hostImage = pair.Host();
  MaybeWrite(name, obscuraImage, hostImage);
  pair.illumination->SetFocusMeasuresOutput(true);
  const auto hostMeasures = pair.Host();

  // The host's focusCoverage on Obscura's focus silhouette (the coverage map's green and red pixels): covered where
  // the focus gives at least half the pixel's opacity (red: the focus' share, green: the total).
  std::size_t silhouette = 0, covered = 0;
  for (std::size_t p = 0; p < std::size_t(kSize) * kSize; ++p)
  {
    const float * m = &measures.coverageMap[4 * p];
    const bool    inFocus =
      (m[0] == 1.0f && m[1] == 0.0f && m[2] == 0.0f) || (m[0] == 0.0f && m[1] == 1.0f && m[2] == 0.0f);
    if (!inFocus)
      continue;
    ++silhouette;
    const float * h = &hostMeasures[3 * p];
    covered += h[0] > 0.0f && h[0] >= FocusMeasures::kCoveredShare * h[1];
  }
  SegmentFigures f;
  f.obscuraCoverage = measures.focusCoverage;
  f.hostCoverage = silhouette ? double(covered) / silhouette : 0.0;
  const auto pixels = ObjectPixels(obscuraImage, hostImage);
  f.difference = MeanDifference(obscuraImage, hostImage, pixels);
  std::cout << name << ": " << selection.size() << " segments, " << pixels.size()
            << " object pixels, mean |difference| " << f.difference << "; focusCoverage Obscura " << f.obscuraCoverage
            << ", host " << f.hostCoverage << " (" << silhouette << " silhouette pixels)\n";
  return f;
}
} // namespace

TEST(HostViewAgreement, SegmentFocusContextOnCh2betHippocampi)
{
  const std::string ch2bet = obscura_test::kMricronData + "/ch2bet.nii.gz",
                    aal = obscura_test::kMricronData + "/aal.nii.gz";
  if (!obscura_test::FileExists(ch2bet) || !obscura_test::FileExists(aal))
    GTEST_SKIP() << ch2bet << " or " << aal << " is not present";
  // From the patient's right, as the cutaway's real-data test: the hippocampi lie deep in the temporal lobes.
  const SegmentFigures f = SegmentAgreement(ch2bet, aal, "Hippocampus_L,Hippocampus_R", { -1.0, 0.0, 0.0 }, "segments");
  EXPECT_GE(f.obscuraCoverage, 0.8);
  EXPECT_GE(f.hostCoverage, 0.8);
  EXPECT_LE(f.difference, kMaxMeanDifference);
}

TEST(HostViewAgreement, TwentySegmentsAtOnceOnCh2bet)
{
  const std::string ch2bet = obscura_test::kMricronData + "/ch2bet.nii.gz",
                    aal = obscura_test::kMricronData + "/aal.nii.gz";
  if (!obscura_test::FileExists(ch2bet) || !obscura_test::FileExists(aal))
    GTEST_SKIP() << ch2bet << " or " << aal << " is not present";
  // AAL's first twenty labels (the frontal and central gyri, left and right), seen from above.
  std::string spec;
  for (int label = 1; label <= 20; ++label)
    spec += (spec.empty() ? "" : ",") + std::to_string(label);
  const SegmentFigures f = SegmentAgreement(ch2bet, aal, spec, { 0.0, 0.0, 1.0 }, "twenty-segments");
  EXPECT_LE(f.difference, kMaxMeanDifference);
  EXPECT_NEAR(f.hostCoverage, f.obscuraCoverage, 0.1);
}
