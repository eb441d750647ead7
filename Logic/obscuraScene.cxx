// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraScene.h"
#include "obscuraFilterDevice.h"
#include "obscuraSceneRun.h"
#include "obscuraAnimatedImage.h"
#include "obscuraCudaDevice.h"
#include "obscuraError.h"
#include "obscuraFilterDevice.h"
#include "obscuraFocusContextColors.h"
#include "obscuraInputs.h"
#include "obscuraSlotClassification.h"
#include "obscuraVTKConversions.h"
#include "obscuraViewpointSphere.h"
#include "obscuraVisibilityChannelLogic.h"
#include "obscuraVisibilityRayCaster.h"
#include "obscuraVolumeIO.h"
#include "itkCentralDifferenceGradientImageFilter.h"
#include "itkGradientMagnitudeImageFilter.h"
#include <vtkPolyData.h>
#include <algorithm>
#include <array>
#include <cmath>

namespace obscura
{
namespace
{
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

/** The best view of the sphere of kTurntableBestViewpoints (the lowest VMI, the lowest index on ties) from casts
 * at a ray spacing of two voxels. */
glm::dvec3
BestTurntableView(const SceneData & d, const DeviceChoice & device, StageRunner & run)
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

} // namespace

std::string
SceneCache::BackgroundKey(const std::string & volume, const std::optional<IntensityRange> & range)
{
  return volume + "|" + (range ? FormatNumber(range->lo) + ":" + FormatNumber(range->hi) : std::string("auto"));
}


SceneRun::SceneRun(const Scene & scene, const TransferFunction & tf, bool shade, const DeviceChoice & device,
                   SceneCache * cache, SceneReport & report, const StageProgress & progress)
  : m_Scene(scene)
  , m_TransferFunction(tf)
  , m_Shade(shade)
  , m_Device(device)
  , m_Cache(cache)
  , m_Graph(DeclareSceneStages(
      [&] {
        Scene planned = scene; // planned with the shading resolved
        planned.shading = shade;
        return planned;
      }(),
      tf.UsesGradient(), this))
  , m_Run(m_Graph.Plan(SceneRequests(scene)), report, progress)
{
  m_Run.Fallbacks(device.fallbacks);
}

VolumeType::Pointer
SceneRun::Cached(const std::string & path) const
{
  if (m_Cache)
    if (auto it = m_Cache->volumes.find(path); it != m_Cache->volumes.end())
      return it->second;
  return nullptr;
}

VolumeType::Pointer
SceneRun::ReadOnGrid(const std::string & path) const
{
  VolumeType::Pointer v = Cached(path);
  if (!v)
    v = obscura::ReadVolume(path);
  if (v->GetLargestPossibleRegion() != m_Data.volume->GetLargestPossibleRegion())
    throw Error(path, "is not on the volume's voxel grid");
  return v;
}

void
SceneRun::ReadVolume()
{
  const Scene & s = m_Scene;
  m_Data.volume = Cached(s.volume);
  if (!m_Data.volume)
    m_Data.volume = obscura::ReadVolume(s.volume, s.series);
  m_KeptVolume.Keep(m_Device, m_Data.volume.GetPointer());
  const ViewpointSphere sphere(ViewpointSphere::IsValidCount(s.viewpoints) ? s.viewpoints : 42);
  m_ViewDirection = s.direction ? *s.direction : sphere.Direction(s.viewpoint);
}

void
SceneRun::Classify()
{
  const Scene & s = m_Scene;
  // Focus colours come from the colour modulation volume, on a white colour function.
  const bool white = s.maskFocus && s.focusColors && !s.outputs.image.empty();
  m_Data.classification = ClassifyVolume(
    white ? WhiteColors(m_TransferFunction) : m_TransferFunction, m_Data.volume, s.transferFunction, s.volume);
}

void
SceneRun::ReadMask()
{
  m_Data.labels = LoadMask(m_Scene.mask, m_Scene.segments, m_Data.volume, m_Data.selection, &m_Data.table);
}

void
SceneRun::ReadSlotMap()
{
  ReadSlots(m_Scene, m_TransferFunction, m_Data);
}

void
SceneRun::DetectBackground()
{
  const Scene &     s = m_Scene;
  SceneData &       d = m_Data;
  const std::string key = SceneCache::BackgroundKey(s.volume, s.backgroundRange);
  if (m_Cache)
    if (auto it = m_Cache->backgrounds.find(key); it != m_Cache->backgrounds.end())
      d.background = it->second;
  if (!d.background)
    d.background = std::make_shared<const Background>(
      s.backgroundRange ? BackgroundFromRange(d.volume, *s.backgroundRange) : obscura::DetectBackground(d.volume));
  if (m_Cache)
    m_Cache->backgrounds[key] = d.background;
  if (d.labels) // the mask must belong to this volume
    CheckMaskInObject(d.labels, d.selection, d.background->object, s.mask, s.volume);
  const IntensityRange & r = d.background->range;
  m_Run.Result("backgroundRange", r.Empty() ? std::string("none") : FormatNumber(r.lo) + ":" + FormatNumber(r.hi));
  m_Run.Result("backgroundVoxelShare", FormatNumber(d.background->BackgroundFraction()));
}

void
SceneRun::ReadAmbient()
{
  m_Data.ambient = ReadOnGrid(m_Scene.ambientVolume);
}

void
SceneRun::ReadOpacityModulation()
{
  m_Data.opacityModulation = ReadOnGrid(m_Scene.opacityModulationVolume);
}

void
SceneRun::ReadImportance()
{
  m_Data.importance = ReadOnGrid(m_Scene.importance.volume);
}

void
SceneRun::ReadSaliency()
{
  m_Data.saliency = ReadOnGrid(m_Scene.saliencyVolume);
}

void
SceneRun::Gradient()
{
  const std::string & volume = m_Scene.volume;
  if (m_Cache)
    if (auto it = m_Cache->gradients.find(volume); it != m_Cache->gradients.end())
    {
      m_Data.gradient = it->second;
      return;
    }
  auto filter = itk::CentralDifferenceGradientImageFilter<VolumeType, GradientImageType>::New();
  filter->SetInput(m_Data.volume);
  filter->SetDevice(m_Device);
  filter->Update();
  m_Data.gradient = filter->GetOutput();
  m_Run.Device(m_Device.label);
  if (m_Cache)
    m_Cache->gradients[volume] = m_Data.gradient;
}

void
SceneRun::GradientMagnitude()
{
  auto filter = itk::GradientMagnitudeImageFilter<VolumeType, VolumeType>::New();
  filter->SetInput(m_Data.volume);
  filter->Update();
  m_Data.gradientMagnitude = filter->GetOutput();
}

void
SceneRun::BestView()
{
  m_ViewDirection = BestTurntableView(m_Data, m_Device, m_Run);
}

void
SceneRun::Visibility()
{
  CastVisibility(m_Scene, m_Data, m_ViewDirection, m_Device, m_Run);
}

void
SceneRun::Render()
{
  RenderSceneImage(m_Scene, m_Data, m_TransferFunction, m_Shade, m_ViewDirection, m_Device, m_Run);
}

void
SceneRun::WriteSphere()
{
  const ViewpointSphere sphere(ViewpointSphere::IsValidCount(m_Scene.viewpoints) ? m_Scene.viewpoints : 42);
  const VolumeGeometry  geometry = VolumeGeometry::FromImage(m_Data.volume.GetPointer());
  std::vector<double>   selected(sphere.Size(), 0.0);
  selected[sphere.Nearest(m_ViewDirection)] = 1.0;
  WritePolyDataAtomically(
    ViewpointSphereToPolyData(sphere, { { "SelectedViewpoint", selected } }, geometry.radius, geometry.centre),
    m_Scene.outputs.viewpointSphere);
  m_Run.Written(m_Scene.outputs.viewpointSphere);
}

namespace
{
/** The outputs of `s`, each registered with `guard` (none may replace an input). */
void
GuardOutputs(const Scene & s, OutputGuard & guard)
{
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
}
} // namespace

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
  device.context = cache && cache->deviceContext && device.kernels ? cache->deviceContext : DeviceContextFor(device);
  OutputGuard guard;
  GuardOutputs(s, guard);

  const TransferFunction tf = LoadTransferFunction(s.transferFunction);
  SceneReport            report;
  SceneRun               scene(s, tf, s.shading.value_or(tf.GetShade()), device, cache, report, progress);
  scene.Run();
  StageRunner & run = scene.Stages();
  if (!s.outputs.transferFunction.empty())
  {
    tf.WriteVolumePropertyJson(s.outputs.transferFunction);
    run.Written(s.outputs.transferFunction);
  }
  // The device choice of the run (each stage's own device is in the report's stages), with auto's fallback reason.
  run.Result("computeDevice", DeviceSummary(device));
  if (device.context && !(cache && cache->deviceContext))
    run.Result("deviceUploads", DeviceUploadsInWords(*device.context));
  const glm::dvec3 & view = scene.ViewDirection();
  run.Result("viewDirection", FormatNumber(view.x) + "," + FormatNumber(view.y) + "," + FormatNumber(view.z));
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
