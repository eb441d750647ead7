// SPDX-License-Identifier: BSD-3-Clause
// The render stage of a scene: its effects set on the renderer, the camera, the image and its measures.
#include "obscuraSceneRun.h"
#include "obscuraAnimatedImage.h"
#include "obscuraExplodedViewLogic.h" // SelectedVoxels, the focus map of a mask
#include "obscuraExposure.h"
#include "obscuraFocusContextColors.h"
#include "obscuraFraming.h"
#include "obscuraInputs.h"
#include "obscuraOpacityModulation.h"
#include "obscuraRenderedImage.h"
#include "obscuraTurntable.h"
#include "obscuraVolumeIO.h"
#include "obscuraVolumeRenderer.h"
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

namespace obscura
{
namespace
{
/** The focus of the measures: the selected segments (mask focus), the slots above 0, or the focus intensities. */
std::vector<std::uint8_t>
FocusMap(const Scene & s, const SceneData & d)
{
  if (s.maskFocus)
    return SelectedVoxels(d.labels, d.selection);
  if (!d.slots.empty())
  {
    std::vector<std::uint8_t> focus(d.slots.size());
    for (std::size_t i = 0; i < focus.size(); ++i)
      focus[i] = d.slots[i] > 0 ? 1 : 0;
    return focus;
  }
  if (!s.focusRanges.empty())
    return MaskFromIntensityRanges(d.volume, FocusRanges(s.focusRanges, "scene " + s.name));
  return {};
}

/** The voxels the render can show: visible under their own classification (their slot's, with a slot map), and
 * not background. */
std::vector<std::uint8_t>
ShownVoxels(const SceneData & d)
{
  std::vector<std::uint8_t> shown;
  if (d.perSlot.empty())
    shown = VisibleVoxels(d.volume, d.classification);
  else
  {
    shown.assign(d.slots.size(), 0);
    for (std::size_t slot = 0; slot < d.perSlot.size(); ++slot)
    {
      const std::vector<std::uint8_t> visible = VisibleVoxels(d.volume, d.perSlot[slot]);
      for (std::size_t i = 0; i < shown.size(); ++i)
        if (d.slots[i] == slot)
          shown[i] = visible[i];
    }
  }
  if (d.background)
    for (std::size_t i = 0; i < shown.size(); ++i)
      shown[i] &= d.background->object[i];
  return shown;
}

/** The camera: on the object's box (`framing` object) or the volume's bounding sphere, magnified by `zoom`. */
Camera
SceneCamera(const Scene & s, const SceneData & d, const VolumeGeometry & geometry, const glm::dvec3 & direction,
            StageRunner & run, bool & onObject)
{
  onObject = false;
  const double aspect = double(s.width) / double(s.height);
  if (s.framing == Scene::Framing::Object)
  {
    const std::vector<std::uint8_t> shown = ShownVoxels(d);
    if (std::any_of(shown.begin(), shown.end(), [](std::uint8_t v) { return v != 0; }))
    {
      // A voxel's trilinear samples reach one voxel from its centre along each axis.
      run.Result("framing", "object");
      onObject = true;
      return FramingCameraOnVoxels(
        geometry, shown, direction, s.projection == Scene::Projection::Parallel, aspect, s.zoom, 1.0);
    }
    run.Result("framing", "volume (nothing of the object is visible)");
  }
  else
    run.Result("framing", "volume");
  Camera camera = Camera::LookingAt(geometry, direction, s.projection == Scene::Projection::Parallel);
  camera.parallelScale /= s.zoom;
  camera.viewAngle = 2.0 * std::atan(std::tan(0.5 * camera.viewAngle * M_PI / 180.0) / s.zoom) * 180.0 / M_PI;
  return camera;
}

/** The mask focus: 1 inside the selected labels, the context opacity outside. */
VolumeType::Pointer
MaskFocusFactor(const Scene & s, const SceneData & d)
{
  std::vector<bool> selected(65536, false);
  for (unsigned short l : d.selection)
    selected[l] = true;
  auto                   focus = AllocateLike<VolumeType>(d.volume.GetPointer());
  const unsigned short * lp = d.labels->GetBufferPointer();
  float *                fp = focus->GetBufferPointer();
  const std::size_t      voxels = d.volume->GetLargestPossibleRegion().GetNumberOfPixels();
  for (std::size_t i = 0; i < voxels; ++i)
    fp[i] = selected[lp[i]] ? 1.0f : static_cast<float>(s.contextOpacity);
  return focus;
}

/** The product of every opacity factor the scene asks for (mask focus, a factor volume, eq. 7.5, saliency), or
 * null when it asks for none. */
VolumeType::Pointer
OpacityFactor(const Scene & s, const SceneData & d, const VolumeType * normalizedImportance)
{
  std::vector<VolumeType::Pointer> factors;
  if (s.maskFocus && s.focusContext == Scene::FocusContext::Uniform)
    factors.push_back(MaskFocusFactor(s, d));
  if (d.opacityModulation)
    factors.push_back(d.opacityModulation);
  if (s.importance.opacity)
  {
    const Scene::Importance & im = s.importance;
    factors.push_back(MapVolume(normalizedImportance,
                                [&im](float x) { return ThresholdedOpacityFactor(x, im.tl, im.th, im.kl, im.kh); }));
  }
  if (d.saliency)
    factors.push_back(
      MapVolume(d.saliency, [&s](float x) { return SaliencyOpacityFactor(x, s.saliencyThreshold, s.saliencyGain); }));
  if (factors.empty())
    return nullptr;
  VolumeType::Pointer opacityFactor =
    factors.size() == 1 ? factors[0] : MapVolume(factors[0], [](float x) { return x; });
  float *           out = opacityFactor->GetBufferPointer();
  const std::size_t voxels = d.volume->GetLargestPossibleRegion().GetNumberOfPixels();
  for (std::size_t f = 1; f < factors.size(); ++f)
  {
    const float * m = factors[f]->GetBufferPointer();
    for (std::size_t i = 0; i < voxels; ++i)
      out[i] *= m[i];
  }
  return opacityFactor;
}

/** The turntable of a render (obscuraTurntable.h) with the renderer as RenderSceneImage set it up: one camera framing
 * the object at every angle about the patient's vertical axis, the frames as an animated GIF (and PNGs). */
void
RenderSceneTurntable(const Scene & s, const SceneData & d, const VolumeGeometry & geometry,
                     const VolumeRenderer & renderer, const RenderSettings & rs, const glm::dvec3 & viewDirection,
                     StageRunner & run)
{
  const auto t0 = std::chrono::steady_clock::now();
  // The patient's vertical (LPS superior); from within 30 degrees of it, turning about it would only spin the
  // picture, so the turn is about the picture's vertical instead.
  glm::dvec3 up(0.0, 0.0, 1.0);
  if (std::abs(glm::dot(glm::normalize(viewDirection), up)) > std::cos(M_PI / 6.0))
  {
    const Camera     look = Camera::LookingAt(geometry, viewDirection, s.projection == Scene::Projection::Parallel);
    const glm::dvec3 view = glm::normalize(look.position - look.focalPoint);
    up = glm::normalize(look.viewUp - glm::dot(look.viewUp, view) * view);
  }
  run.Result("turntableAxis", FormatNumber(up.x) + "," + FormatNumber(up.y) + "," + FormatNumber(up.z));
  std::vector<std::uint8_t> object;
  if (s.framing == Scene::Framing::Object)
    object = ShownVoxels(d);
  if (std::none_of(object.begin(), object.end(), [](std::uint8_t v) { return v != 0; }))
    object.assign(geometry.VoxelCount(), 1);
  // A sample reaches one voxel from its centre (as SceneCamera's framing).
  const auto              sp = d.volume->GetSpacing();
  const TurntableCylinder cylinder = ObjectCylinder(geometry, object, up, std::max({ sp[0], sp[1], sp[2] }));
  const Camera            start = TightenedTurntable(renderer,
                                          TurntableCamera(geometry,
                                                          cylinder,
                                                          viewDirection,
                                                          s.projection == Scene::Projection::Parallel,
                                                          double(s.width) / double(s.height),
                                                          s.zoom),
                                          cylinder.centre,
                                          up,
                                          rs,
                                          s.zoom);
  std::vector<std::vector<unsigned char>> frames;
  double                                  spanLow = std::numeric_limits<double>::infinity(), spanHigh = 0.0;
  RenderTurntable(renderer, start, cylinder.centre, up, s.turntable, rs, [&](int k, const std::vector<float> & rgba) {
    frames.push_back(RenderedImageRgb(rgba, rs.width, rs.height, s.outputs.turntable));
    // The frames' objectSpan, lowest and highest: how full the turn keeps the frame.
    const double span = ObjectSpan(rgba, rs.width, rs.height);
    spanLow = std::min(spanLow, span);
    spanHigh = std::max(spanHigh, span);
    if (s.outputs.turntableFrames)
    {
      WriteRenderedImage(rgba, rs.width, rs.height, AnimationFramePath(s.outputs.turntable, k));
      run.Written(AnimationFramePath(s.outputs.turntable, k));
    }
  });
  // One turn in 3 s (36 frames at 12 a second), no slower than 4 frames a second.
  WriteAnimatedGif(frames, rs.width, rs.height, std::clamp(s.turntable / 3, 4, 25), s.outputs.turntable);
  run.Written(s.outputs.turntable);
  run.Result("turntableFrames", std::to_string(s.turntable));
  run.Result("turntableObjectSpan", FormatNumber(spanLow) + ".." + FormatNumber(spanHigh));
  run.Result("turntableSeconds",
             FormatNumber(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()));
}

/** What the renderer is given besides the scene's volumes; it keeps pointers to them, so they outlive it. */
struct RenderInputs
{
  std::vector<std::uint8_t> focus; ///< the focus of the measures and of the cutaway
  RGBVolumeType::Pointer    focusColours;
  VolumeType::Pointer       normalizedImportance, opacityFactor, colourOffset;
  double                    offsetScale = 0.0;
};

/** Every volume effect of the scene set on `renderer`, the derived volumes kept in `in`. */
void
SetEffects(const Scene & s, const SceneData & d, VolumeRenderer & renderer, RenderInputs & in)
{
  const std::size_t voxels = VolumeGeometry::FromImage(d.volume.GetPointer()).VoxelCount();
  renderer.SetVolume(d.volume);
  renderer.SetClassification(d.classification);
  if (!d.perSlot.empty())
    renderer.SetSlots(&d.slots, d.perSlot);
  // The focus and the object of the measures (and of the cutaway).
  in.focus = FocusMap(s, d);
  if (!in.focus.empty())
    renderer.SetFocusMask(&in.focus);
  if (d.background)
    renderer.SetObjectMask(&d.background->object);
  if (s.maskFocus && s.focusColors)
  {
    // Thesis fig. 8.7: the focus segments in their own colours, the context a grey ramp of its intensity.
    const float * v = d.volume->GetBufferPointer();
    const auto [lo, hi] = std::minmax_element(v, v + voxels);
    in.focusColours = FocusColorModulation(d.volume,
                                           d.labels,
                                           FocusSegmentColors(d.table, d.selection, true),
                                           IntensityAxis::Uniform(*lo, *hi > *lo ? *hi : *lo + 1.0, 256));
    renderer.SetColorModulation(in.focusColours);
  }
  if (d.gradient)
    renderer.SetGradient(d.gradient);
  if (d.ambient)
    renderer.SetAmbientVolume(d.ambient);
  if (d.importance && (s.importance.opacity || s.importance.stipple))
    in.normalizedImportance = NormalizedAbsolute(d.importance);
  in.opacityFactor = OpacityFactor(s, d, in.normalizedImportance);
  if (in.opacityFactor)
    renderer.SetOpacityModulation(in.opacityFactor);
  if (s.importance.color != Scene::Importance::Color::None)
  {
    // ΔD in units of the volume's intensity range, so λ means the same on CT and MR (the thesis' volumes are
    // normalised to [0, 1]).
    const float * v = d.volume->GetBufferPointer();
    const auto [lo, hi] = std::minmax_element(v, v + voxels);
    const double range = *hi - *lo;
    in.offsetScale = range > 0.0 ? s.importance.lambda / range : 0.0;
    in.colourOffset = s.importance.color == Scene::Importance::Color::Absolute
                        ? MapVolume(d.importance, [](float x) { return std::abs(x); })
                        : d.importance;
    renderer.SetColorOffset(in.colourOffset);
  }
  if (s.importance.stipple)
    renderer.SetStippleVolume(in.normalizedImportance);
}

/** The render settings of the scene; the effects' brightness chosen from the data is reported. */
RenderSettings
SceneRenderSettings(const Scene & s, const SceneData & d, const TransferFunction & tf, bool shade,
                    const RenderInputs & in, StageRunner & run)
{
  RenderSettings rs;
  rs.width = s.width;
  rs.height = s.height;
  rs.sampleDistance = s.sampleDistance;
  rs.blend = s.blend;
  rs.depthCue = s.depthCue;
  rs.shade = shade; // the renderer turns shading off for ambient light alone
  rs.ambientMode = s.ambientMode;
  rs.ambientWeight = s.ambientWeight;
  rs.ambientLow = s.ambientLow;
  rs.ambientHigh = s.ambientHigh;
  rs.colorOffsetScale = in.offsetScale;
  rs.stippleThreshold = s.importance.stippleThreshold;
  rs.stippleDensity = s.importance.stippleDensity;
  // The effects' brightness from the data (obscuraExposure.h), on the exposed surface of what the render shows.
  if ((s.ambientHighFromSurface && d.ambient) || (s.importance.stippleCoverage > 0.0 && in.normalizedImportance))
  {
    const std::vector<std::uint8_t> surface =
      ExposedSurface(VolumeGeometry::FromImage(d.volume.GetPointer()), ShownVoxels(d));
    if (s.ambientHighFromSurface && d.ambient)
    {
      rs.ambientHigh = ObscuranceHighFromSurface(d.ambient->GetBufferPointer(), surface);
      run.Result("ambientHigh", FormatNumber(rs.ambientHigh));
    }
    if (s.importance.stippleCoverage > 0.0 && in.normalizedImportance)
    {
      rs.stippleDensity = StippleDensityForCoverage(
        in.normalizedImportance->GetBufferPointer(), surface, rs.stippleThreshold, s.importance.stippleCoverage);
      run.Result("stippleDensity", FormatNumber(rs.stippleDensity));
    }
  }
  rs.stippleSeed = s.importance.stippleSeed;
  const auto & light = tf.GetLighting();
  rs.ambient = light.ambient;
  rs.diffuse = light.diffuse;
  rs.specular = light.specular;
  rs.specularPower = light.specularPower;
  rs.background = s.background;
  // The cutaway lets the named focus through: the mask's segments, the designed function's focus slots, or the
  // focus intensities.
  if (!in.focus.empty() && s.focusContext == Scene::FocusContext::Cutaway)
  {
    rs.focusContext = RenderSettings::FocusContext::Cutaway;
    rs.contextOpacity = s.contextOpacity;
  }
  return rs;
}

/** Depth cueing over the shown object's depths along the view rather than the whole volume's sphere, so the cue runs
 * from the object's front to its back; a turntable's frames share the box's bounding sphere, which holds the object
 * from every direction and keeps each frame's cue the same. */
void
CueDepthsOnObject(const Scene & s, const SceneData & d, const glm::dvec3 & viewDirection, RenderSettings & rs)
{
  if (!(s.depthCue > 0.0))
    return;
  const PhysicalBox box = MaskBounds(VolumeGeometry::FromImage(d.volume.GetPointer()), ShownVoxels(d));
  if (box.Empty())
    return;
  const glm::dvec3 f = glm::normalize(viewDirection);
  rs.depthCentre = box.Centre();
  rs.depthRadius = 0.0;
  for (int i = 0; i < 8; ++i)
  {
    const glm::dvec3 r = box.Corner(i) - rs.depthCentre;
    rs.depthRadius = std::max(rs.depthRadius, s.turntable > 0 ? glm::length(r) : std::abs(glm::dot(r, f)));
  }
}

/** The scene's camera (SceneCamera), tightened on what the renderer draws when framed on the object. */
Camera
FramedCamera(const Scene & s, const SceneData & d, const VolumeRenderer & renderer, const RenderSettings & rs,
             const glm::dvec3 & viewDirection, StageRunner & run)
{
  bool         onObject = false;
  const Camera camera =
    SceneCamera(s, d, VolumeGeometry::FromImage(d.volume.GetPointer()), viewDirection, run, onObject);
  if (!onObject)
    return camera;
  // The voxel framing bounds every sample a shown voxel can reach; a translucent object draws less.
  const Camera tight = TightenedOnDrawing(renderer, camera, rs, s.zoom);
  const double halfBefore = camera.parallel ? camera.parallelScale : std::tan(0.5 * camera.viewAngle * M_PI / 180.0);
  const double halfAfter = tight.parallel ? tight.parallelScale : std::tan(0.5 * tight.viewAngle * M_PI / 180.0);
  run.Result("framingTightened", FormatNumber(halfBefore / halfAfter));
  return tight;
}

/** The image-space focus measures of a composited render, each beside its denominator: a 0 over no pixel is
 * "undefined", not "hidden" (obscuraFocusMeasures.h). */
void
ReportFocusMeasures(const FocusMeasures & measures, StageRunner & run)
{
  if (measures.HasFocus())
  {
    run.Result("focusCoverage", FormatNumber(measures.focusCoverage));
    run.Result("focusImageShare", FormatNumber(measures.focusImageShare));
    run.Result("focusPixels", std::to_string(measures.focusPixels));
  }
  if (measures.HasContext())
    run.Result("contextCoverage", FormatNumber(measures.contextCoverage));
  if (measures.HasOutside())
    run.Result("fogLevel", FormatNumber(measures.fogLevel));
}
} // namespace

void
RenderSceneImage(const Scene & s, const SceneData & d, const TransferFunction & tf, bool shade,
                 const glm::dvec3 & viewDirection, const DeviceChoice & device, StageRunner & run)
{
  VolumeRenderer renderer;
  renderer.SetDevice(device); // the turntable's frames too
  RenderInputs inputs;
  SetEffects(s, d, renderer, inputs);
  RenderSettings rs = SceneRenderSettings(s, d, tf, shade, inputs, run);
  CueDepthsOnObject(s, d, viewDirection, rs);
  const Camera             camera = FramedCamera(s, d, renderer, rs, viewDirection, run);
  FocusMeasures            measures;
  const bool               measure = s.blend == BlendMode::Composite;
  const std::vector<float> rgba = renderer.Render(camera, rs, measure ? &measures : nullptr);
  run.Device(device.label);
  run.Result("renderSamples", std::to_string(renderer.LastSampleCount()));
  if (measure)
    ReportFocusMeasures(measures, run);
  for (const auto & [k, v] : PictureMeasures(rgba, rs.width, rs.height, measure ? &measures : nullptr, rs.background))
    run.Result(k, v);
  WriteRenderedImage(rgba, rs.width, rs.height, s.outputs.image);
  run.Written(s.outputs.image);
  if (!s.outputs.coverageMap.empty())
  {
    WriteRenderedImage(measures.coverageMap, rs.width, rs.height, s.outputs.coverageMap);
    run.Written(s.outputs.coverageMap);
  }
  if (s.turntable > 0)
    RenderSceneTurntable(s, d, VolumeGeometry::FromImage(d.volume.GetPointer()), renderer, rs, viewDirection, run);
}
} // namespace obscura
