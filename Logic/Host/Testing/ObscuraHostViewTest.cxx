// SPDX-License-Identifier: BSD-3-Clause
// obscura-test-links: ObscuraLogic VTK::RenderingOpenGL2 VTK::RenderingVolumeOpenGL2
// vtkObscuraVolumeIllumination on VTK's own GPU ray caster (Mesa under Xvfb), on a synthetic ball where the
// effects have closed forms: a constant ambient A scales an unshaded image by A (per channel for colour bleeding),
// a negative colour offset subtracts, a zero opacity factor empties it; switches and weights never upload or
// rebuild; bad volumes are one ErrorEvent each; the cutaway lets a buried focus through.
#include "obscuraHostView.h"
#include "vtkObscuraVolumeIllumination.h"
#include <gtest/gtest.h>
#include <vtkCallbackCommand.h>
#include <vtkColorTransferFunction.h>
#include <vtkFloatArray.h>
#include <vtkPiecewiseFunction.h>
#include <vtkUnsignedShortArray.h>
#include <algorithm>
#include <cmath>

namespace
{
constexpr int kN = 40;

template <class TArray, class TFunction>
vtkSmartPointer<vtkImageData>
Ball(int components, TFunction value)
{
  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetDimensions(kN, kN, kN);
  image->SetSpacing(1.0, 1.0, 1.0);
  vtkNew<TArray> a;
  a->SetNumberOfComponents(components);
  a->SetNumberOfTuples(vtkIdType(kN) * kN * kN);
  for (int z = 0; z < kN; ++z)
    for (int y = 0; y < kN; ++y)
      for (int x = 0; x < kN; ++x)
      {
        const double r = std::sqrt((x - 19.5) * (x - 19.5) + (y - 19.5) * (y - 19.5) + (z - 19.5) * (z - 19.5));
        for (int c = 0; c < components; ++c)
          a->SetComponent((vtkIdType(z) * kN + y) * kN + x, c, value(r, c));
      }
  image->GetPointData()->SetScalars(a);
  return image;
}

vtkSmartPointer<vtkImageData>
Constant(int components, double v)
{
  return Ball<vtkFloatArray>(components, [v](double, int) { return v; });
}

/** A soft ball: intensity 100 at the centre falling to 0 at radius 18; a translucent, unshaded ramp. */
struct BallView
{
  vtkSmartPointer<vtkImageData> ball =
    Ball<vtkFloatArray>(1, [](double r, int) { return std::max(0.0, 100.0 - 100.0 * r / 18.0); });
  vtkNew<vtkVolumeProperty>               property;
  std::unique_ptr<obscura_test::HostView> view;
  vtkNew<vtkObscuraVolumeIllumination>    illumination;
  std::vector<std::string>                errors;
  vtkNew<vtkCallbackCommand>              onError;
  obscura::Camera                         camera;

  explicit BallView(bool shade)
  {
    vtkNew<vtkColorTransferFunction> colour;
    colour->AddRGBPoint(0, 1.0, 0.6, 0.3);
    colour->AddRGBPoint(100, 0.9, 0.9, 1.0);
    vtkNew<vtkPiecewiseFunction> opacity;
    opacity->AddPoint(0, 0.0);
    opacity->AddPoint(15, 0.0);
    opacity->AddPoint(100, 0.3);
    property->SetColor(colour);
    property->SetScalarOpacity(opacity);
    property->SetInterpolationTypeToLinear();
    property->SetShade(shade);
    view = std::make_unique<obscura_test::HostView>(ball, property, 96, 96, 0.5);
    camera.position = { 19.5, -200.0, 19.5 };
    camera.focalPoint = { 19.5, 19.5, 19.5 };
    camera.viewUp = { 0, 0, 1 };
    camera.parallel = true;
    camera.parallelScale = 22.0;
    onError->SetClientData(&errors);
    onError->SetCallback([](vtkObject * o, unsigned long, void * list, void *) {
      static_cast<std::vector<std::string> *>(list)->push_back(
        static_cast<vtkObscuraVolumeIllumination *>(o)->GetLastErrorMessage());
    });
    illumination->AddObserver(vtkCommand::ErrorEvent, onError);
    EXPECT_TRUE(illumination->Attach(view->renderer, view->volume));
  }
  std::vector<float>
  Render()
  {
    return view->Render(camera);
  }
};

double
MaxDifference(const std::vector<float> & a, const std::vector<float> & b, double scaleB = 1.0)
{
  double d = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
    d = std::max(d, std::abs(double(a[i]) - scaleB * b[i]));
  return d;
}
double
Sum(const std::vector<float> & a)
{
  double s = 0.0;
  for (float v : a)
    s += v;
  return s;
}
} // namespace

TEST(HostViewIllumination, ConstantAmbientScalesAnUnshadedImage)
{
  BallView   v(false);
  const auto plain = v.Render();
  ASSERT_GT(Sum(plain), 100.0) << "the ball is drawn";
  ASSERT_TRUE(v.illumination->SetAmbientVolume(Constant(1, 0.6)));
  // The ambient volume is sampled as 8-bit texels: 0.6 is 153/255 exactly. Unshaded, every mode but obscurance draws
  // k_i A C (eq. 3.6): the composite is the plain image times A, up to the 8-bit read-back (half a level each side).
  for (int mode : { vtkObscuraVolumeIllumination::AmbientScale, vtkObscuraVolumeIllumination::AmbientOnly })
  {
    v.illumination->SetAmbientMode(mode);
    EXPECT_LE(MaxDifference(v.Render(), plain, 0.6), 1.01 / 255.0) << "mode " << mode;
  }
  v.illumination->SetAmbientIntensity(1.5);
  EXPECT_LE(MaxDifference(v.Render(), plain, 0.9), 1.01 / 255.0);
  // Colour bleeding: an RGB ambient scales each channel by its own value.
  v.illumination->SetAmbientIntensity(1.0);
  const double bleed[3] = { 0.2, 1.0, 0.6 }; // 51, 255 and 153 of 255
  ASSERT_TRUE(v.illumination->SetAmbientVolume(Ball<vtkFloatArray>(3, [&bleed](double, int c) { return bleed[c]; })));
  const auto coloured = v.Render();
  double     worst = 0.0;
  for (std::size_t i = 0; i < plain.size(); ++i)
    worst = std::max(worst, std::abs(double(coloured[i]) - bleed[i % 3] * plain[i]));
  EXPECT_LE(worst, 1.01 / 255.0);
  // The low/high remap (sec. 5.5.1): A = 0.6 above high = 0.5 becomes 1, below low = 0.7 becomes 0.
  ASSERT_TRUE(v.illumination->SetAmbientVolume(Constant(1, 0.6)));
  v.illumination->SetAmbientHigh(0.5);
  EXPECT_LE(MaxDifference(v.Render(), plain), 1.01 / 255.0);
  v.illumination->SetAmbientHigh(1.0);
  v.illumination->SetAmbientLow(0.7);
  EXPECT_EQ(Sum(v.Render()), 0.0);
  EXPECT_TRUE(v.errors.empty());
}

TEST(HostViewIllumination, OffsetAndOpacityModulationHaveTheirClosedForms)
{
  BallView   v(false);
  const auto plain = v.Render();
  // A zero factor empties the image; weight 0 leaves the transfer function's opacity; a factor of 1 changes nothing.
  ASSERT_TRUE(v.illumination->SetOpacityModulationVolume(Constant(1, 0.0)));
  EXPECT_EQ(Sum(v.Render()), 0.0);
  v.illumination->SetOpacityModulationWeight(0.0);
  EXPECT_LE(MaxDifference(v.Render(), plain), 1.01 / 255.0);
  v.illumination->SetOpacityModulationWeight(1.0);
  ASSERT_TRUE(v.illumination->SetOpacityModulationVolume(Constant(1, 1.0)));
  EXPECT_LE(MaxDifference(v.Render(), plain), 2.01 / 255.0); // two pow()s per sample
  // A factor below 1 thins the ball: less light everywhere, and monotonically.
  ASSERT_TRUE(v.illumination->SetOpacityModulationVolume(Constant(1, 0.25)));
  const double thinned = Sum(v.Render());
  EXPECT_LT(thinned, 0.8 * Sum(plain));
  EXPECT_GT(thinned, 0.0);
  v.illumination->SetOpacityModulationEnabled(false);
  // Colour offset (eqs. 7.3-7.4) on a white ball: every sample's colour 1 + D; D = -0.5 halves the image.
  vtkNew<vtkColorTransferFunction> white;
  white->AddRGBPoint(0, 1, 1, 1);
  white->AddRGBPoint(100, 1, 1, 1);
  v.property->SetColor(white);
  const auto grey = v.Render();
  ASSERT_TRUE(v.illumination->SetColorOffsetVolume(Constant(1, -1.0)));
  v.illumination->SetColorOffsetScale(0.5);
  EXPECT_LE(MaxDifference(v.Render(), grey, 0.5), 1.01 / 255.0);
  v.illumination->SetColorOffsetScale(2.0); // clamped at 0
  EXPECT_EQ(Sum(v.Render()), 0.0);
  EXPECT_TRUE(v.errors.empty());
}

TEST(HostViewIllumination, SwitchesAndWeightsNeitherUploadNorRebuild)
{
  BallView v(true);
  ASSERT_TRUE(v.illumination->SetAmbientVolume(Constant(1, 0.3)));
  ASSERT_TRUE(v.illumination->SetOpacityModulationVolume(Constant(1, 0.5)));
  ASSERT_TRUE(v.illumination->SetColorOffsetVolume(Constant(1, 0.1)));
  v.illumination->SetAmbientEnabled(false);
  v.illumination->SetOpacityModulationEnabled(false);
  v.illumination->SetColorOffsetEnabled(false);
  const auto off = v.Render();
  const int  uploads = v.illumination->GetNumberOfUploads();
  const int  builds = v.illumination->GetNumberOfShaderBuilds();
  EXPECT_EQ(uploads, 3);
  std::vector<double> sums;
  for (int k = 0; k < 6; ++k)
  {
    v.illumination->SetAmbientEnabled(k % 2 == 0);
    v.illumination->SetAmbientMode(k % 4);
    v.illumination->SetAmbientWeight(0.2 + 0.1 * k);
    v.illumination->SetOpacityModulationEnabled(k % 3 == 0);
    v.illumination->SetColorOffsetEnabled(k == 4);
    sums.push_back(Sum(v.Render()));
  }
  EXPECT_EQ(v.illumination->GetNumberOfUploads(), uploads);
  EXPECT_EQ(v.illumination->GetNumberOfShaderBuilds(), builds);
  EXPECT_NE(sums[0], sums[1]); // the switches do change the picture
  v.illumination->SetAmbientEnabled(false);
  v.illumination->SetOpacityModulationEnabled(false);
  v.illumination->SetColorOffsetEnabled(false);
  EXPECT_EQ(MaxDifference(v.Render(), off), 0.0); // and switching all off gives the same image back
  // The host's own shading switch rebuilds the shader once (its lighting code changes), still without an upload.
  v.property->ShadeOff();
  v.Render();
  EXPECT_EQ(v.illumination->GetNumberOfUploads(), uploads);
  EXPECT_TRUE(v.errors.empty());
}

TEST(HostViewIllumination, BadVolumesAreOneErrorEach)
{
  BallView             v(false);
  vtkNew<vtkImageData> small;
  small->SetDimensions(8, 8, 8);
  small->AllocateScalars(VTK_FLOAT, 1);
  EXPECT_FALSE(v.illumination->SetAmbientVolume(small));
  EXPECT_FALSE(v.illumination->SetOpacityModulationVolume(Constant(3, 1.0)));
  EXPECT_FALSE(v.illumination->SetColorOffsetVolume(Constant(1, std::nan(""))));
  ASSERT_EQ(v.errors.size(), 3u);
  EXPECT_EQ(v.errors[0], "ambient volume: 8x8x8 voxels, not the volume's 40x40x40");
  EXPECT_EQ(v.errors[1], "opacity modulation volume: 3 components; 1 needed");
  EXPECT_EQ(v.errors[2], "colour offset volume: voxel 0 is not a finite number");
  const auto plain = v.Render(); // nothing was set: the host's picture as it was
  EXPECT_EQ(v.illumination->GetNumberOfUploads(), 0);
  EXPECT_GT(Sum(plain), 100.0);
  // A host that changes the mapper's grid: the volumes are dropped with one error, the new grid drawn plainly.
  ASSERT_TRUE(v.illumination->SetAmbientVolume(Constant(1, 0.0)));
  EXPECT_EQ(Sum(v.Render()), 0.0);
  vtkNew<vtkImageData> other_grid;
  other_grid->SetDimensions(20, 20, 20);
  other_grid->AllocateScalars(VTK_FLOAT, 1);
  std::fill_n(static_cast<float *>(other_grid->GetScalarPointer()), 8000, 100.0f);
  v.view->mapper->SetInputData(other_grid);
  EXPECT_GT(Sum(v.Render()), 0.0);
  ASSERT_EQ(v.errors.size(), 4u);
  EXPECT_EQ(v.errors[3],
            "volume: the mapper's input is now 20x20x20 voxels; the effect volumes were dropped, set them again");
  vtkNew<vtkObscuraVolumeIllumination> other;
  vtkNew<vtkVolume>                    unmapped;
  other->AddObserver(vtkCommand::ErrorEvent, v.onError);
  EXPECT_FALSE(other->Attach(v.view->renderer, unmapped));
  EXPECT_EQ(v.errors.back().rfind("volume: not rendered by vtkOpenGLGPUVolumeRayCastMapper", 0), 0u);
  // A mapper without an input, and segmentations that cannot be: one error each, nothing set.
  vtkNew<vtkOpenGLGPUVolumeRayCastMapper> empty;
  vtkNew<vtkVolume>                       unfed;
  unfed->SetMapper(empty);
  EXPECT_FALSE(other->Attach(v.view->renderer, unfed));
  EXPECT_EQ(v.errors.back(), "volume: its mapper has no input image");
  // (The mapper now draws the 20^3 grid above.)
  const auto labelsOf = [](int n) {
    vtkNew<vtkImageData> labels;
    labels->SetDimensions(n, n, n);
    labels->AllocateScalars(VTK_UNSIGNED_SHORT, 1);
    std::fill_n(static_cast<unsigned short *>(labels->GetScalarPointer()), n * n * n, 1);
    return vtkSmartPointer<vtkImageData>(labels);
  };
  const std::size_t before = v.errors.size();
  const int         uploads = v.illumination->GetNumberOfUploads();
  EXPECT_FALSE(v.illumination->SetSegmentation(labelsOf(30), { 1 }));
  EXPECT_FALSE(v.illumination->SetSegmentation(labelsOf(20), { 70000 }));
  ASSERT_EQ(v.errors.size(), before + 2);
  EXPECT_EQ(v.errors[before], "label map: is not on the volume's voxel grid");
  EXPECT_EQ(v.errors[before + 1], "label map: focus label 70000 is not a label value");
  EXPECT_FALSE(v.illumination->GetSegmentFocusEnabled());
  v.Render();
  EXPECT_EQ(v.illumination->GetNumberOfUploads(), uploads);
}

TEST(HostViewIllumination, CutawayLetsABuriedFocusThrough)
{
  BallView v(false);
  // The focus: a ball of radius 6 at the centre, deep inside the translucent ball, label 7.
  auto labels = Ball<vtkUnsignedShortArray>(1, [](double r, int) { return r < 6.0 ? 7.0 : 0.0; });
  v.illumination->SetSegmentColor(7, 0.0, 1.0, 0.0);
  ASSERT_TRUE(v.illumination->SetSegmentation(labels, { 7 }));
  v.illumination->SetFocusMeasuresOutput(true);
  v.property->GetScalarOpacity()->AddPoint(40, 0.3); // an opaque shell hides the focus
  // The centre pixel's focus share (red = focus opacity, green = total): hidden without the cut, shown with it.
  const int centre = (48 * 96 + 48) * 3;
  v.illumination->SetCutawayEnabled(false);
  const auto hidden = v.Render();
  v.illumination->SetCutawayEnabled(true);
  v.illumination->SetContextOpacity(0.15);
  const auto shown = v.Render();
  EXPECT_LT(hidden[centre], 0.5 * hidden[centre + 1]);
  EXPECT_GE(shown[centre], 0.5 * shown[centre + 1]);
  EXPECT_GT(shown[centre + 2], 0.5) << "the centre ray reaches the focus";
  // Outside the focus' silhouette and beyond the margin the context is untouched: the same opacity either way.
  const int corner = (48 * 96 + 14) * 3;
  EXPECT_EQ(hidden[corner + 1], shown[corner + 1]);
  EXPECT_EQ(shown[corner + 2], 0.0f);
  // The colours: in the image, the centre is the segment's green over the grey context.
  v.illumination->SetFocusMeasuresOutput(false);
  const auto picture = v.Render();
  EXPECT_GT(picture[centre + 1], picture[centre] + 0.1);
  EXPECT_TRUE(v.errors.empty());
}
