// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraScene.h"
#include "obscuraCudaDevice.h"
#include "obscuraError.h"
#include "obscuraAnimatedImage.h"
#include "obscuraExplodedViewLogic.h" // SelectedVoxels, the focus map of a mask
#include "obscuraFocusContextColors.h"
#include "obscuraExposure.h"
#include "obscuraFraming.h"
#include "obscuraInputs.h"
#include "obscuraJsonInputs.h"
#include "obscuraOpacityModulation.h"
#include "obscuraRenderedImage.h"
#include "obscuraSegmentation.h"
#include "obscuraSlotClassification.h"
#include "obscuraTransferFunction.h"
#include "obscuraTurntable.h"
#include "obscuraVTKConversions.h"
#include "obscuraViewpointSphere.h"
#include "obscuraVisibilityChannelLogic.h"
#include "obscuraVisibilityRayCaster.h"
#include "obscuraVolumeIO.h"
#include "obscuraVolumeRenderer.h"
#include "itkCentralDifferenceGradientImageFilter.h"
#include "itkGradientMagnitudeImageFilter.h"
#include <nlohmann/json.hpp>
#include <vtkPolyData.h>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <limits>

namespace obscura
{
using json = nlohmann::json;

void
Scene::Validate(const std::string & origin) const
{
  if (volume.empty())
    throw Error(origin, "no input volume given");
  if (!direction && !ViewpointSphere::IsValidCount(viewpoints))
    throw Error(origin, "viewpoints must be 12, 42, 162, 642 or 2562, not " + std::to_string(viewpoints));
  if (!direction && (viewpoint < 0 || viewpoint >= viewpoints))
    throw Error(origin, "viewpoint " + std::to_string(viewpoint) + " is outside 0.." + std::to_string(viewpoints - 1));
  if (direction && !(std::abs(direction->x) + std::abs(direction->y) + std::abs(direction->z) > 0.0))
    throw Error(origin, "the view direction is the zero vector");
  if (width <= 0 || height <= 0 || width > 16384 || height > 16384)
    throw Error(origin, "image size " + std::to_string(width) + "x" + std::to_string(height) + " is not in 1..16384");
  if (sampleDistance < 0.0 || raySpacing < 0.0)
    throw Error(origin, "sample distance and ray spacing must not be negative");
  if ((maskFocus || outputs.segmentVisibility) && mask.empty())
    throw Error(origin, "the mask focus effect and segment visibility need a mask");
  if (contextOpacity < 0.0 || contextOpacity > 1.0)
    throw Error(origin, "contextOpacity must be in [0, 1]");
  if (ambientMode != "scale" && ambientMode != "additive" && ambientMode != "only" && ambientMode != "obscurance")
    throw Error(origin, "ambientMode must be scale, additive, only or obscurance, not '" + ambientMode + "'");
  if (!(0.0 <= ambientLow && ambientLow <= ambientHigh && ambientHigh <= 1.0))
    throw Error(origin, "ambientLow and ambientHigh must satisfy 0 <= low <= high <= 1");
  if (ambientHighFromSurface && ambientLow != 0.0)
    throw Error(origin, "ambientHigh auto needs ambientLow 0");
  if (!(importance.stippleCoverage >= 0.0 && importance.stippleCoverage < 1.0))
    throw Error(origin, "stipple coverage must be in (0, 1), or 0 for the density as given");
  if (importance.color != "none" && importance.color != "raw" && importance.color != "absolute")
    throw Error(origin, "importance colour must be none, raw or absolute, not '" + importance.color + "'");
  if (importance.Used() && importance.volume.empty())
    throw Error(origin, "the spatial-importance effects need an importance volume");
  if (importance.stippleDensity < 0.0)
    throw Error(origin, "the stipple density factor must not be negative");
  if (saliencyThreshold < 0.0 || saliencyThreshold > 1.0 || saliencyGain < 0.0)
    throw Error(origin, "saliency threshold must be in [0, 1] and its gain not negative");
  if (ambientWeight < 0.0 || ambientWeight > 1.0)
    throw Error(origin, "ambientWeight must be in [0, 1]");
  if (focusContext != "cutaway" && focusContext != "uniform")
    throw Error(origin, "focusContext must be cutaway or uniform, not '" + focusContext + "'");
  if (framing != "object" && framing != "volume")
    throw Error(origin, "framing must be object or volume, not '" + framing + "'");
  if (!(zoom > 0.0 && zoom <= 100.0))
    throw Error(origin, "zoom must be in (0, 100]");
  if (!focusRanges.empty())
    FocusRanges(focusRanges, origin);
  if (mip && (!outputs.coverageMap.empty()))
    throw Error(origin, "the coverage map measures a composited image, not a maximum-intensity projection");
  if (!outputs.coverageMap.empty() && outputs.image.empty())
    throw Error(origin, "the coverage map needs an image output");
  if (turntable != 0 && (turntable < 2 || turntable > 360))
    throw Error(origin, "turntable frames must be 0 (none) or 2..360, not " + std::to_string(turntable));
  if (turntableStart != "best" && turntableStart != "view")
    throw Error(origin, "turntableStart must be best or view, not '" + turntableStart + "'");
  if ((turntable != 0) != !outputs.turntable.empty() || (turntable != 0 && outputs.image.empty()))
    throw Error(origin, "a turntable needs its frame count, its animation output and an image output");
}

std::vector<IntensityRange>
FocusRanges(const std::string & text, const std::string & origin)
{
  std::vector<IntensityRange> ranges;
  std::size_t                 start = 0;
  while (start <= text.size())
  {
    const std::size_t    end = std::min(text.find(',', start), text.size());
    const IntensityRange r = ParseIntensityRange(text.substr(start, end - start), origin + ": focusRanges");
    if (r.Empty())
      throw Error(origin, "focusRanges: '" + text.substr(start, end - start) + "' is not lo:hi");
    ranges.push_back(r);
    start = end + 1;
  }
  return ranges;
}

Scene
ReadScene(const std::string & path, const std::string & outputDirectory)
{
  const json        j = ReadJsonFile(path, "scene file");
  const std::string base = FolderOf(path);
  Scene             s;
  try
  {
    ReadStudyEntries(j, base, s);
    if (j.contains("camera"))
    {
      const json & c = j["camera"];
      s.viewpoints = c.value("viewpoints", s.viewpoints);
      s.viewpoint = c.value("viewpoint", s.viewpoint);
      if (c.contains("direction"))
      {
        const auto d = JsonNumbers(c, "direction", 3, path);
        s.direction = glm::dvec3(d[0], d[1], d[2]);
      }
      s.perspective = c.value("projection", std::string("parallel")) == "perspective";
      s.framing = c.value("framing", s.framing);
      s.zoom = c.value("zoom", s.zoom);
      s.turntable = c.value("turntable", s.turntable);
      s.turntableStart = c.value("turntableStart", s.turntableStart);
    }
    if (j.contains("mask"))
    {
      s.focusContext = j["mask"].value("focusContext", s.focusContext);
      s.focusColors = j["mask"].value("focusColors", s.focusColors);
    }
    s.focusRanges = j.value("focusRanges", s.focusRanges);
    if (j.contains("slotMap"))
      s.slotMap = ResolvePath(base, j["slotMap"].get<std::string>());
    if (j.contains("backgroundRange"))
    {
      const std::string range = j["backgroundRange"].get<std::string>();
      if (range != "auto")
        s.backgroundRange = ParseIntensityRange(range, path + ": backgroundRange");
    }
    if (j.contains("render"))
    {
      const json & r = j["render"];
      ReadImageEntries(r, path, s);
      s.sampleDistance = r.value("sampleDistance", s.sampleDistance);
    }
    for (const std::string & e : j.value("effects", std::vector<std::string>{}))
    {
      if (e == "shading")
        s.shading = true;
      else if (e == "noShading")
        s.shading = false;
      else if (e == "mip")
        s.mip = true;
      else if (e == "maskFocus")
        s.maskFocus = true;
      else
        throw Error(path, "unknown effect '" + e + "' (shading, noShading, mip, maskFocus)");
    }
    if (j.contains("ambientVolume"))
      s.ambientVolume = ResolvePath(base, j["ambientVolume"].get<std::string>());
    s.ambientMode = j.value("ambientMode", s.ambientMode);
    s.ambientWeight = j.value("ambientWeight", s.ambientWeight);
    if (j.contains("opacityModulationVolume"))
      s.opacityModulationVolume = ResolvePath(base, j["opacityModulationVolume"].get<std::string>());
    s.ambientLow = j.value("ambientLow", s.ambientLow);
    if (j.contains("ambientHigh") && j["ambientHigh"].is_string())
    {
      if (j["ambientHigh"].get<std::string>() != "auto")
        throw Error(path, "ambientHigh must be a number or \"auto\"");
      s.ambientHighFromSurface = true;
    }
    else
      s.ambientHigh = j.value("ambientHigh", s.ambientHigh);
    if (j.contains("importance"))
    {
      const json &        im = j["importance"];
      Scene::Importance & i = s.importance;
      i.volume = ResolvePath(base, im.at("volume").get<std::string>());
      i.color = im.value("color", i.color);
      i.lambda = im.value("lambda", i.lambda);
      if (im.contains("opacity"))
      {
        const json & o = im["opacity"];
        i.opacity = true;
        i.tl = o.value("tl", i.tl);
        i.th = o.value("th", i.th);
        i.kl = o.value("kl", i.kl);
        i.kh = o.value("kh", i.kh);
      }
      if (im.contains("stipple"))
      {
        const json & st = im["stipple"];
        i.stipple = true;
        i.stippleThreshold = st.value("threshold", i.stippleThreshold);
        i.stippleDensity = st.value("density", i.stippleDensity);
        i.stippleCoverage = st.value("coverage", i.stippleCoverage);
        i.stippleSeed = st.value("seed", i.stippleSeed);
      }
    }
    if (j.contains("saliency"))
    {
      const json & sa = j["saliency"];
      s.saliencyVolume = ResolvePath(base, sa.at("volume").get<std::string>());
      s.saliencyThreshold = sa.value("threshold", s.saliencyThreshold);
      s.saliencyGain = sa.value("gain", s.saliencyGain);
    }
    s.raySpacing = j.value("raySpacing", s.raySpacing);
    if (j.contains("device"))
      s.device = ParseComputeDevice(j["device"].get<std::string>(), "device");
    if (j.contains("outputs"))
    {
      const json &      o = j["outputs"];
      const std::string outBase = outputDirectory.empty() ? base : outputDirectory;
      auto              out = [&](const char * key) {
        return o.contains(key) ? ResolvePath(outBase, o[key].get<std::string>()) : std::string();
      };
      s.outputs.image = out("image");
      s.outputs.visibility = out("visibility");
      s.outputs.viewpointSphere = out("viewpointSphere");
      s.outputs.transferFunction = out("transferFunction");
      s.outputs.report = out("report");
      s.outputs.coverageMap = out("coverageMap");
      s.outputs.turntable = out("turntable");
      s.outputs.turntableFrames = o.value("turntableFrames", false);
      s.outputs.segmentVisibility = o.value("segmentVisibility", false);
    }
  }
  catch (const json::exception & e)
  {
    throw Error(path, std::string("bad scene entry (") + e.what() + ")");
  }
  catch (const std::invalid_argument & e)
  {
    throw Error(path, e.what());
  }
  s.Validate(path);
  return s;
}

std::vector<PlannedStage>
PlanScene(const Scene & s, bool tfUsesGradient)
{
  const bool render = !s.outputs.image.empty();
  const bool shading = render && !s.mip && s.shading.value_or(false) && s.ambientMode != "only";
  const bool visibility = !s.outputs.visibility.empty() || s.outputs.segmentVisibility;
  const bool mask = (render && s.maskFocus) || s.outputs.segmentVisibility;
  const bool gradientVector = shading || (render && !s.mip && tfUsesGradient);
  const bool gradientMagnitude = visibility && tfUsesGradient && !gradientVector;
  const bool composite = render && !s.mip;
  return {
    PlanStage("read volume", true, "every output needs the volume", ""),
    PlanStage("classify",
              render || visibility,
              "sample the transfer function for the volume's range",
              "no render and no visibility"),
    PlanStage("read mask", mask, "mask focus or segment visibility", "no output or effect uses a mask"),
    PlanStage("read slot map",
              render && !s.slotMap.empty(),
              "the designed transfer function's slot per voxel",
              "no slot map given"),
    PlanStage("detect background",
              composite || (render && s.framing == "object"),
              "framing on the object and the fog measure",
              "no composited render"),
    PlanStage("read ambient volume",
              render && !s.ambientVolume.empty(),
              "ambient term of the render",
              "no ambient effect requested"),
    PlanStage("read opacity modulation",
              render && !s.opacityModulationVolume.empty(),
              "per-voxel opacity factor of the render",
              "no opacity modulation requested"),
    PlanStage("read importance volume",
              render && s.importance.Used(),
              "spatial-importance colour, opacity or stippling",
              "no spatial-importance effect requested"),
    PlanStage("read saliency volume",
              render && !s.saliencyVolume.empty(),
              "saliency opacity modulation",
              "no saliency effect requested"),
    PlanStage("gradient",
              gradientVector,
              "shading or gradient opacity of the render",
              "unshaded render with a 1D transfer function, or no render"),
    PlanStage("gradient magnitude", gradientMagnitude, "gradient opacity of the visibility pass", "not needed"),
    PlanStage("best view",
              render && s.turntable > 0 && s.turntableStart == "best",
              "the turntable starts from the best view",
              "no turntable, or it starts from the scene's view"),
    PlanStage(
      "visibility pass", visibility, "visibility volume or segment visibility requested", "no visibility output"),
    PlanStage("render", render, "image output requested", "no image output"),
    PlanStage(
      "viewpoint sphere", !s.outputs.viewpointSphere.empty(), "viewpoint sphere output requested", "no sphere output"),
  };
}

namespace
{
/** What a scene run reads and derives, stage by stage. */
struct SceneData
{
  VolumeType::Pointer               volume;
  Classification                    classification;
  LabelMapType::Pointer             labels;
  LabelTable                        table;
  std::vector<unsigned short>       selection;
  std::vector<std::uint8_t>         slots;   ///< the slot map, one byte per voxel
  std::vector<Classification>       perSlot; ///< with a slot map: each slot's classification of the plain volume
  std::shared_ptr<const Background> background;
  VolumeType::Pointer               ambient, gradientMagnitude, opacityModulation, importance, saliency;
  GradientImageType::Pointer        gradient;
};

/** Every path a scene reads, so that no output replaces one of them. */
std::vector<std::string>
SceneInputs(const Scene & s)
{
  std::vector<std::string> inputs{ s.volume };
  if (!s.mask.empty())
    inputs.push_back(s.mask);
  if (!s.ambientVolume.empty())
    inputs.push_back(s.ambientVolume);
  for (const std::string * extra : { &s.opacityModulationVolume, &s.importance.volume, &s.saliencyVolume })
    if (!extra->empty())
      inputs.push_back(*extra);
  if (!IsPresetName(s.transferFunction))
    inputs.push_back(s.transferFunction);
  if (!s.slotMap.empty())
    inputs.push_back(s.slotMap);
  return inputs;
}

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
  if (s.framing == "object")
  {
    const std::vector<std::uint8_t> shown = ShownVoxels(d);
    if (std::any_of(shown.begin(), shown.end(), [](std::uint8_t v) { return v != 0; }))
    {
      // A voxel's trilinear samples reach one voxel from its centre along each axis.
      run.Result("framing", "object");
      onObject = true;
      return FramingCameraOnVoxels(geometry, shown, direction, !s.perspective, aspect, s.zoom, 1.0);
    }
    run.Result("framing", "volume (nothing of the object is visible)");
  }
  else
    run.Result("framing", "volume");
  Camera camera = Camera::LookingAt(geometry, direction, !s.perspective);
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
  if (s.maskFocus && s.focusContext == "uniform")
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

/** The best view of the sphere of kTurntableBestViewpoints (the lowest VMI, the lowest index on ties) from casts
 * at a ray spacing of two voxels: on CT_AVM (CT-Angio) the same viewpoint as at the default spacing, for a third
 * of the time. */
glm::dvec3
BestView(const SceneData & d, const DeviceChoice & device, StageRunner & run)
{
  const ViewpointSphere     sphere(kTurntableBestViewpoints);
  VisibilityChannelSettings settings;
  settings.directions = sphere.Directions();
  settings.raySpacing = 2.0 * VolumeGeometry::FromImage(d.volume.GetPointer()).MinSpacing();
  settings.measures = true;
  settings.device = device;
  const ViewpointMeasures m = ComputeVisibilityChannel(d.volume, d.classification, nullptr, {}, settings).measures;
  run.Device(device.label);
  const std::vector<double> & vmi = m.mutualInformation;
  const int                   best = int(std::min_element(vmi.begin(), vmi.end()) - vmi.begin());
  run.Result("turntableStartViewpoint", std::to_string(best) + " of " + std::to_string(sphere.Size()));
  run.Result("turntableStartVMI", FormatNumber(vmi[best]));
  return sphere.Direction(best);
}

/** The visibility pass from the view direction: visible energy, and the voxel or segment visibility asked for. */
void
CastVisibility(const Scene & s, const SceneData & d, const glm::dvec3 & viewDirection, const DeviceChoice & device,
               StageRunner & run)
{
  VisibilityRayCaster caster;
  caster.SetDevice(device);
  caster.SetVolume(d.volume);
  caster.SetClassification(d.classification);
  caster.SetRaySpacing(s.raySpacing);
  caster.SetSampleDistance(s.sampleDistance);
  if (d.gradientMagnitude)
    caster.SetGradientMagnitude(d.gradientMagnitude);
  VisibilityRequest         request;
  std::vector<std::uint8_t> segmentSlots;
  request.voxelVisibility = !s.outputs.visibility.empty();
  request.binVisibility = s.outputs.segmentVisibility;
  if (request.binVisibility)
  {
    // Two slots, inside the selected segments or not, one intensity bin each.
    BinLayout layout = BinLayout::Uniform(0.0, 1.0, 1);
    layout.slotCount = 2;
    std::vector<bool> selected(65536, false);
    for (unsigned short l : d.selection)
      selected[l] = true;
    const unsigned short * label = d.labels->GetBufferPointer();
    segmentSlots.resize(d.labels->GetLargestPossibleRegion().GetNumberOfPixels());
    for (std::size_t v = 0; v < segmentSlots.size(); ++v)
      segmentSlots[v] = selected[label[v]] ? 1 : 0;
    caster.SetBinLayout(layout);
    caster.SetSlots(&segmentSlots);
  }
  const VisibilityResult r = caster.Cast(viewDirection, request);
  run.Device(device.label);
  run.Result("visibleEnergy", FormatNumber(r.totalEnergy));
  run.Result("visibilitySamples", std::to_string(r.samples));
  if (request.binVisibility)
    run.Result("segmentVisibilityFraction",
               FormatNumber(r.totalEnergy > 0.0 ? r.binVisibility[1] / r.totalEnergy : 0.0));
  if (request.voxelVisibility)
  {
    auto out = AllocateLike<AccumulatorImageType>(d.volume.GetPointer());
    std::copy(r.voxelVisibility.begin(), r.voxelVisibility.end(), out->GetBufferPointer());
    WriteImage(out.GetPointer(), s.outputs.visibility);
    run.Written(s.outputs.visibility);
  }
}

/** The slot map of a designed transfer function and each slot's classification of the plain volume. The slot
 * count is read off the function's effective range, [low, low + slots * span) with span the intensity span of the
 * volume (the design lays its bins over [min, max], or its own levels over [min - step / 2, max + step / 2]). */
void
ReadSlots(const Scene & s, const TransferFunction & tf, SceneData & d)
{
  const LabelMapType::Pointer map = ReadLabelMap(s.slotMap);
  if (map->GetLargestPossibleRegion() != d.volume->GetLargestPossibleRegion())
    throw Error(s.slotMap, "is not on the volume's voxel grid");
  const unsigned short * l = map->GetBufferPointer();
  const std::size_t      voxels = map->GetLargestPossibleRegion().GetNumberOfPixels();
  unsigned short         top = 0;
  for (std::size_t i = 0; i < voxels; ++i)
    top = std::max(top, l[i]);
  const float * v = d.volume->GetBufferPointer();
  const auto [lo, hi] = std::minmax_element(v, v + voxels);
  const std::array<double, 2> range = tf.GetEffectiveRange();
  const double                span = double(*hi) - double(*lo);
  const int                   slotCount = span > 0.0 ? int(std::floor((range[1] - range[0]) / span + 1e-9)) : 0;
  if (top > 255 || slotCount < 1 || top >= slotCount)
    throw Error(s.slotMap,
                "holds slot " + std::to_string(top) + " but the transfer function " + s.transferFunction + " has " +
                  std::to_string(std::max(slotCount, 0)) + " slots on its axis");
  d.slots.resize(voxels);
  for (std::size_t i = 0; i < voxels; ++i)
    d.slots[i] = static_cast<std::uint8_t>(l[i]);
  d.perSlot = SlotClassifications(tf, slotCount, range[0], (range[1] - range[0]) / slotCount, *lo, *hi);
}

/** The turntable of a render (obscuraTurntable.h) with the renderer as RenderImage set it up: one camera framing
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
    const Camera     look = Camera::LookingAt(geometry, viewDirection, !s.perspective);
    const glm::dvec3 view = glm::normalize(look.position - look.focalPoint);
    up = glm::normalize(look.viewUp - glm::dot(look.viewUp, view) * view);
  }
  run.Result("turntableAxis", FormatNumber(up.x) + "," + FormatNumber(up.y) + "," + FormatNumber(up.z));
  std::vector<std::uint8_t> object;
  if (s.framing == "object")
    object = ShownVoxels(d);
  if (std::none_of(object.begin(), object.end(), [](std::uint8_t v) { return v != 0; }))
    object.assign(geometry.VoxelCount(), 1);
  // A sample reaches one voxel from its centre (as SceneCamera's framing).
  const auto              sp = d.volume->GetSpacing();
  const TurntableCylinder cylinder = ObjectCylinder(geometry, object, up, std::max({ sp[0], sp[1], sp[2] }));
  const Camera            start = TightenedTurntable(
    renderer,
    TurntableCamera(geometry, cylinder, viewDirection, !s.perspective, double(s.width) / double(s.height), s.zoom),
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

/** The render: every effect of the scene on the renderer, then the image. `shade`: the scene's shading resolved
 * against the transfer function's flag. */
void
RenderImage(const Scene & s, const SceneData & d, const TransferFunction & tf, bool shade,
            const glm::dvec3 & viewDirection, const DeviceChoice & device, StageRunner & run)
{
  const VolumeGeometry geometry = VolumeGeometry::FromImage(d.volume.GetPointer());
  VolumeRenderer       renderer;
  renderer.SetDevice(device); // the turntable's frames too
  renderer.SetVolume(d.volume);
  renderer.SetClassification(d.classification);
  if (!d.perSlot.empty())
    renderer.SetSlots(&d.slots, d.perSlot);
  // The focus and the object of the measures (and of the cutaway); the renderer keeps pointers to both.
  const std::vector<std::uint8_t> focus = FocusMap(s, d);
  if (!focus.empty())
    renderer.SetFocusMask(&focus);
  if (d.background)
    renderer.SetObjectMask(&d.background->object);
  RGBVolumeType::Pointer focusColours;
  if (s.maskFocus && s.focusColors)
  {
    // Thesis fig. 8.7: the focus segments in their own colours, the context a grey ramp of its intensity.
    const float * v = d.volume->GetBufferPointer();
    const auto [lo, hi] = std::minmax_element(v, v + geometry.VoxelCount());
    focusColours = FocusColorModulation(d.volume,
                                        d.labels,
                                        FocusSegmentColors(d.table, d.selection, true),
                                        IntensityAxis::Uniform(*lo, *hi > *lo ? *hi : *lo + 1.0, 256));
    renderer.SetColorModulation(focusColours);
  }
  if (d.gradient)
    renderer.SetGradient(d.gradient);
  if (d.ambient)
    renderer.SetAmbientVolume(d.ambient);
  VolumeType::Pointer normalizedImportance;
  if (d.importance && (s.importance.opacity || s.importance.stipple))
    normalizedImportance = NormalizedAbsolute(d.importance);
  const VolumeType::Pointer opacityFactor = OpacityFactor(s, d, normalizedImportance); // the renderer keeps a pointer
  if (opacityFactor)
    renderer.SetOpacityModulation(opacityFactor);
  VolumeType::Pointer colourOffset;
  double              offsetScale = 0.0;
  if (s.importance.color != "none")
  {
    // ΔD in units of the volume's intensity range, so λ means the same on CT and MR (the thesis' volumes are
    // normalised to [0, 1]).
    const float * v = d.volume->GetBufferPointer();
    const auto [lo, hi] = std::minmax_element(v, v + geometry.VoxelCount());
    const double range = *hi - *lo;
    offsetScale = range > 0.0 ? s.importance.lambda / range : 0.0;
    colourOffset =
      s.importance.color == "absolute" ? MapVolume(d.importance, [](float x) { return std::abs(x); }) : d.importance;
    renderer.SetColorOffset(colourOffset);
  }
  if (s.importance.stipple)
    renderer.SetStippleVolume(normalizedImportance);
  RenderSettings rs;
  rs.width = s.width;
  rs.height = s.height;
  rs.sampleDistance = s.sampleDistance;
  rs.blend = s.mip ? BlendMode::MaximumIntensity : BlendMode::Composite;
  rs.shade = shade && s.ambientMode != "only";
  rs.ambientMode = s.ambientMode == "additive"     ? RenderSettings::AmbientMode::Additive
                   : s.ambientMode == "obscurance" ? RenderSettings::AmbientMode::Multiply
                                                   : RenderSettings::AmbientMode::Scale;
  rs.ambientWeight = s.ambientWeight;
  rs.ambientLow = s.ambientLow;
  rs.ambientHigh = s.ambientHigh;
  rs.colorOffsetScale = offsetScale;
  rs.stippleThreshold = s.importance.stippleThreshold;
  rs.stippleDensity = s.importance.stippleDensity;
  // The effects' brightness from the data (obscuraExposure.h), on the exposed surface of what the render shows.
  if ((s.ambientHighFromSurface && d.ambient) || (s.importance.stippleCoverage > 0.0 && normalizedImportance))
  {
    const std::vector<std::uint8_t> surface = ExposedSurface(geometry, ShownVoxels(d));
    if (s.ambientHighFromSurface && d.ambient)
    {
      rs.ambientHigh = ObscuranceHighFromSurface(d.ambient->GetBufferPointer(), surface);
      run.Result("ambientHigh", FormatNumber(rs.ambientHigh));
    }
    if (s.importance.stippleCoverage > 0.0 && normalizedImportance)
    {
      rs.stippleDensity = StippleDensityForCoverage(
        normalizedImportance->GetBufferPointer(), surface, rs.stippleThreshold, s.importance.stippleCoverage);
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
  if (!focus.empty() && s.focusContext == "cutaway")
  {
    rs.focusContext = RenderSettings::FocusContext::Cutaway;
    rs.contextOpacity = s.contextOpacity;
  }
  bool   onObject = false;
  Camera camera = SceneCamera(s, d, geometry, viewDirection, run, onObject);
  if (onObject)
  {
    // The voxel framing bounds every sample a shown voxel can reach; a translucent object draws less.
    const Camera tight = TightenedOnDrawing(renderer, camera, rs, s.zoom);
    const double halfBefore = camera.parallel ? camera.parallelScale : std::tan(0.5 * camera.viewAngle * M_PI / 180.0);
    const double halfAfter = tight.parallel ? tight.parallelScale : std::tan(0.5 * tight.viewAngle * M_PI / 180.0);
    run.Result("framingTightened", FormatNumber(halfBefore / halfAfter));
    camera = tight;
  }
  FocusMeasures            measures;
  const bool               measure = !s.mip;
  const std::vector<float> rgba = renderer.Render(camera, rs, measure ? &measures : nullptr);
  run.Device(device.label);
  run.Result("renderSamples", std::to_string(renderer.LastSampleCount()));
  if (measure)
  {
    // Each measure beside its denominator: a 0 over no pixel is "undefined", not "hidden" (obscuraFocusMeasures.h).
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
    RenderSceneTurntable(s, d, geometry, renderer, rs, viewDirection, run);
}
} // namespace

std::string
SceneCache::BackgroundKey(const std::string & volume, const std::optional<IntensityRange> & range)
{
  return volume + "|" + (range ? FormatNumber(range->lo) + ":" + FormatNumber(range->hi) : std::string("auto"));
}

SceneReport
RunScene(const Scene & s, const StageProgress & progress, SceneCache * cache)
{
  s.Validate("scene " + s.name);
  DeviceChoice device;
  try
  {
    device = ResolveComputeDevice(s.device);
  }
  catch (const std::runtime_error & e)
  {
    throw Error("scene " + s.name, e.what());
  }
  OutputGuard guard;
  for (const std::string * o : { &s.outputs.image,
                                 &s.outputs.visibility,
                                 &s.outputs.viewpointSphere,
                                 &s.outputs.transferFunction,
                                 &s.outputs.report,
                                 &s.outputs.coverageMap,
                                 &s.outputs.turntable })
    if (!o->empty())
    {
      EnsureNotAnInput(*o, SceneInputs(s));
      guard.Add(*o);
    }
  for (int k = 0; s.outputs.turntableFrames && k < s.turntable; ++k)
    guard.Add(AnimationFramePath(s.outputs.turntable, k));

  const TransferFunction tf = LoadTransferFunction(s.transferFunction);
  const bool             shade = s.shading.value_or(tf.GetShade());
  Scene                  planned = s;
  planned.shading = shade;
  SceneReport report;
  StageRunner run(PlanScene(planned, tf.UsesGradient()), report, progress);

  SceneData d;
  auto      cached = [&](const std::string & path) -> VolumeType::Pointer {
    if (cache)
      if (auto it = cache->volumes.find(path); it != cache->volumes.end())
        return it->second;
    return nullptr;
  };
  auto readOnGrid = [&](const std::string & path) {
    VolumeType::Pointer v = cached(path);
    if (!v)
      v = ReadVolume(path);
    if (v->GetLargestPossibleRegion() != d.volume->GetLargestPossibleRegion())
      throw Error(path, "is not on the volume's voxel grid");
    return v;
  };
  run.Run("read volume", [&] {
    d.volume = cached(s.volume);
    if (!d.volume)
      d.volume = ReadVolume(s.volume, s.series);
  });
  const VolumeGeometry  geometry = VolumeGeometry::FromImage(d.volume.GetPointer());
  const ViewpointSphere sphere(ViewpointSphere::IsValidCount(s.viewpoints) ? s.viewpoints : 42);
  glm::dvec3            viewDirection = s.direction ? *s.direction : sphere.Direction(s.viewpoint);

  run.Run("classify", [&] {
    // Focus colours come from the colour modulation volume, on a white colour function.
    const bool white = s.maskFocus && s.focusColors && !s.outputs.image.empty();
    d.classification = ClassifyVolume(white ? WhiteColors(tf) : tf, d.volume, s.transferFunction, s.volume);
  });
  run.Run("read mask", [&] { d.labels = LoadMask(s.mask, s.segments, d.volume, d.selection, &d.table); });
  run.Run("read slot map", [&] { ReadSlots(s, tf, d); });
  run.Run("detect background", [&] {
    const std::string key = SceneCache::BackgroundKey(s.volume, s.backgroundRange);
    if (cache)
      if (auto it = cache->backgrounds.find(key); it != cache->backgrounds.end())
        d.background = it->second;
    if (!d.background)
      d.background = std::make_shared<const Background>(
        s.backgroundRange ? BackgroundFromRange(d.volume, *s.backgroundRange) : DetectBackground(d.volume));
    if (cache)
      cache->backgrounds[key] = d.background;
    if (d.labels) // the mask must belong to this volume
      CheckMaskInObject(d.labels, d.selection, d.background->object, s.mask, s.volume);
    const IntensityRange & r = d.background->range;
    run.Result("backgroundRange", r.Empty() ? std::string("none") : FormatNumber(r.lo) + ":" + FormatNumber(r.hi));
    run.Result("backgroundVoxelShare", FormatNumber(d.background->BackgroundFraction()));
  });
  run.Run("read ambient volume", [&] { d.ambient = readOnGrid(s.ambientVolume); });
  run.Run("read opacity modulation", [&] { d.opacityModulation = readOnGrid(s.opacityModulationVolume); });
  run.Run("read importance volume", [&] { d.importance = readOnGrid(s.importance.volume); });
  run.Run("read saliency volume", [&] { d.saliency = readOnGrid(s.saliencyVolume); });
  run.Run("gradient", [&] {
    if (cache)
      if (auto it = cache->gradients.find(s.volume); it != cache->gradients.end())
      {
        d.gradient = it->second;
        return;
      }
    auto filter = itk::CentralDifferenceGradientImageFilter<VolumeType, GradientImageType>::New();
    filter->SetInput(d.volume);
    filter->SetDevice(device);
    filter->Update();
    d.gradient = filter->GetOutput();
    run.Device(device.label);
    if (cache)
      cache->gradients[s.volume] = d.gradient;
  });
  run.Run("gradient magnitude", [&] {
    auto filter = itk::GradientMagnitudeImageFilter<VolumeType, VolumeType>::New();
    filter->SetInput(d.volume);
    filter->Update();
    d.gradientMagnitude = filter->GetOutput();
  });
  run.Run("best view", [&] { viewDirection = BestView(d, device, run); });
  run.Run("visibility pass", [&] { CastVisibility(s, d, viewDirection, device, run); });
  run.Run("render", [&] { RenderImage(s, d, tf, shade, viewDirection, device, run); });
  run.Run("viewpoint sphere", [&] {
    std::vector<double> selected(sphere.Size(), 0.0);
    selected[sphere.Nearest(viewDirection)] = 1.0;
    WritePolyDataAtomically(
      ViewpointSphereToPolyData(sphere, { { "SelectedViewpoint", selected } }, geometry.radius, geometry.centre),
      s.outputs.viewpointSphere);
    run.Written(s.outputs.viewpointSphere);
  });
  if (!s.outputs.transferFunction.empty())
  {
    tf.WriteVolumePropertyJson(s.outputs.transferFunction);
    run.Written(s.outputs.transferFunction);
  }
  // The device choice of the run (each stage's own device is in the report's stages), with auto's fallback reason.
  run.Result("computeDevice", device.notice.empty() ? device.label : device.label + " (" + device.notice + ")");
  run.Result("viewDirection",
             FormatNumber(viewDirection.x) + "," + FormatNumber(viewDirection.y) + "," + FormatNumber(viewDirection.z));
  if (!s.outputs.report.empty())
  {
    const std::string text = report.ToJson();
    WriteTextAtomically(s.outputs.report, [&](std::ostream & out) { out << text << "\n"; });
    run.Written(s.outputs.report);
  }
  guard.Commit();
  return report;
}
} // namespace obscura
