#include "obscuraScene.h"
#include "obscuraCudaDevice.h"
#include "obscuraError.h"
#include "obscuraInputs.h"
#include "obscuraJsonInputs.h"
#include "obscuraOpacityModulation.h"
#include "obscuraRenderedImage.h"
#include "obscuraSegmentation.h"
#include "obscuraTransferFunction.h"
#include "obscuraVTKConversions.h"
#include "obscuraViewpointSphere.h"
#include "obscuraVisibilityRayCaster.h"
#include "obscuraVolumeIO.h"
#include "obscuraVolumeRenderer.h"
#include "itkGradientImageFilter.h"
#include "itkGradientMagnitudeImageFilter.h"
#include <nlohmann/json.hpp>
#include <vtkPolyData.h>
#include <vtkXMLPolyDataWriter.h>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>

namespace obscura
{
using json = nlohmann::json;

namespace
{

} // namespace

void Scene::Validate(const std::string & origin) const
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
}

Scene ReadScene(const std::string & path, const std::string & outputDirectory)
{
  const json j = ReadJsonFile(path, "scene file");
  const std::string base = FolderOf(path);
  Scene s;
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
    s.ambientHigh = j.value("ambientHigh", s.ambientHigh);
    if (j.contains("importance"))
    {
      const json & im = j["importance"];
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
    if (j.contains("outputs"))
    {
      const json & o = j["outputs"];
      const std::string outBase = outputDirectory.empty() ? base : outputDirectory;
      auto out = [&](const char * key) { return o.contains(key) ? ResolvePath(outBase, o[key].get<std::string>()) : std::string(); };
      s.outputs.image = out("image");
      s.outputs.visibility = out("visibility");
      s.outputs.viewpointSphere = out("viewpointSphere");
      s.outputs.transferFunction = out("transferFunction");
      s.outputs.report = out("report");
      s.outputs.segmentVisibility = o.value("segmentVisibility", false);
    }
  }
  catch (const json::exception & e)
  {
    throw Error(path, std::string("bad scene entry (") + e.what() + ")");
  }
  s.Validate(path);
  return s;
}

std::vector<PlannedStage> PlanScene(const Scene & s, bool tfUsesGradient)
{
  const bool render = !s.outputs.image.empty();
  const bool shading = render && !s.mip && s.shading.value_or(false) && s.ambientMode != "only";
  const bool visibility = !s.outputs.visibility.empty() || s.outputs.segmentVisibility;
  const bool mask = (render && s.maskFocus) || s.outputs.segmentVisibility;
  const bool gradientVector = shading || (render && !s.mip && tfUsesGradient);
  const bool gradientMagnitude = visibility && tfUsesGradient && !gradientVector;
  auto stage = [](const char * name, bool run, const char * why, const char * whyNot) {
    return PlannedStage{ name, run, run ? why : whyNot };
  };
  return {
    stage("read volume", true, "every output needs the volume", ""),
    stage("classify", render || visibility, "sample the transfer function for the volume's range", "no render and no visibility"),
    stage("read mask", mask, "mask focus or segment visibility", "no output or effect uses a mask"),
    stage("read ambient volume", render && !s.ambientVolume.empty(), "ambient term of the render",
          "no ambient effect requested"),
    stage("read opacity modulation", render && !s.opacityModulationVolume.empty(), "per-voxel opacity factor of the render",
          "no opacity modulation requested"),
    stage("read importance volume", render && s.importance.Used(), "spatial-importance colour, opacity or stippling",
          "no spatial-importance effect requested"),
    stage("read saliency volume", render && !s.saliencyVolume.empty(), "saliency opacity modulation",
          "no saliency effect requested"),
    stage("gradient", gradientVector, "shading or gradient opacity of the render", "unshaded render with a 1D transfer function, or no render"),
    stage("gradient magnitude", gradientMagnitude, "gradient opacity of the visibility pass", "not needed"),
    stage("visibility pass", visibility, "visibility volume or segment visibility requested", "no visibility output"),
    stage("render", render, "image output requested", "no image output"),
    stage("viewpoint sphere", !s.outputs.viewpointSphere.empty(), "viewpoint sphere output requested", "no sphere output"),
  };
}

std::string SceneReport::ToJson() const
{
  json j;
  j["stages"] = json::array();
  for (const Stage & st : stages)
    j["stages"].push_back({ { "name", st.name }, { "computed", st.run }, { "reason", st.reason }, { "seconds", st.seconds } });
  j["results"] = json::object();
  for (const auto & [k, v] : results)
    j["results"][k] = v;
  j["files"] = writtenFiles;
  return j.dump(2);
}

SceneReport RunScene(const Scene & s, const SceneProgress & progress, SceneCache * cache)
{
  s.Validate("scene " + s.name);
  OutputGuard guard;
  for (const std::string * o : { &s.outputs.image, &s.outputs.visibility, &s.outputs.viewpointSphere,
                                 &s.outputs.transferFunction, &s.outputs.report })
    if (!o->empty())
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
      EnsureNotAnInput(*o, inputs);
      guard.Add(*o);
    }

  const TransferFunction tf = LoadTransferFunction(s.transferFunction);
  Scene scene = s;
  if (!scene.shading)
    scene.shading = tf.GetShade();
  const std::vector<PlannedStage> plan = PlanScene(scene, tf.UsesGradient());
  SceneReport report;
  std::size_t done = 0;
  auto run = [&](const std::string & name, const std::function<void()> & body) {
    auto it = std::find_if(plan.begin(), plan.end(), [&](const PlannedStage & p) { return p.name == name; });
    SceneReport::Stage st{ it->name, it->run, it->reason, 0.0 };
    if (it->run)
    {
      if (progress)
        progress(name, double(done) / plan.size());
      const auto t0 = std::chrono::steady_clock::now();
      body();
      st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }
    ++done;
    report.stages.push_back(st);
  };

  VolumeType::Pointer volume;
  Classification classification;
  LabelMapType::Pointer labels;
  std::vector<unsigned short> selection;
  VolumeType::Pointer ambient, gradientMagnitude;
  GradientImageType::Pointer gradient;
  auto cached = [&](const std::string & path) -> VolumeType::Pointer {
    if (cache)
      if (auto it = cache->volumes.find(path); it != cache->volumes.end())
        return it->second;
    return nullptr;
  };
  run("read volume", [&] {
    volume = cached(s.volume);
    if (!volume)
      volume = ReadVolume(s.volume, s.series);
  });
  const VolumeGeometry geometry = VolumeGeometry::FromImage(volume.GetPointer());
  const ViewpointSphere sphere(ViewpointSphere::IsValidCount(s.viewpoints) ? s.viewpoints : 42);
  const glm::dvec3 viewDirection = s.direction ? *s.direction : sphere.Direction(s.viewpoint);

  run("classify", [&] { classification = ClassifyVolume(tf, volume, s.transferFunction, s.volume); });
  run("read mask", [&] { labels = LoadMask(s.mask, s.segments, volume, selection); });
  auto readOnGrid = [&](const std::string & path) {
    VolumeType::Pointer v = cached(path);
    if (!v)
      v = ReadVolume(path);
    if (v->GetLargestPossibleRegion() != volume->GetLargestPossibleRegion())
      throw Error(path, "is not on the volume's voxel grid");
    return v;
  };
  run("read ambient volume", [&] { ambient = readOnGrid(s.ambientVolume); });
  VolumeType::Pointer opacityModulation;
  run("read opacity modulation", [&] { opacityModulation = readOnGrid(s.opacityModulationVolume); });
  VolumeType::Pointer importance, saliency;
  run("read importance volume", [&] { importance = readOnGrid(s.importance.volume); });
  run("read saliency volume", [&] { saliency = readOnGrid(s.saliencyVolume); });
  run("gradient", [&] {
    if (cache)
      if (auto it = cache->gradients.find(s.volume); it != cache->gradients.end())
      {
        gradient = it->second;
        return;
      }
    auto filter = itk::GradientImageFilter<VolumeType, float, float, GradientImageType>::New();
    filter->SetInput(volume);
    filter->Update();
    gradient = filter->GetOutput();
    if (cache)
      cache->gradients[s.volume] = gradient;
  });
  run("gradient magnitude", [&] {
    auto filter = itk::GradientMagnitudeImageFilter<VolumeType, VolumeType>::New();
    filter->SetInput(volume);
    filter->Update();
    gradientMagnitude = filter->GetOutput();
  });
  run("visibility pass", [&] {
    VisibilityRayCaster caster;
    caster.SetVolume(volume);
    caster.SetClassification(classification);
    caster.SetRaySpacing(s.raySpacing);
    caster.SetSampleDistance(s.sampleDistance);
    if (gradientMagnitude)
      caster.SetGradientMagnitude(gradientMagnitude);
    VisibilityRequest request;
    std::vector<std::uint8_t> segmentSlots;
    request.voxelVisibility = !s.outputs.visibility.empty();
    request.binVisibility = s.outputs.segmentVisibility;
    if (request.binVisibility)
    {
      // Two slots, inside the selected segments or not, one intensity bin each.
      BinLayout layout = BinLayout::Uniform(0.0, 1.0, 1);
      layout.slotCount = 2;
      std::vector<bool> selected(65536, false);
      for (unsigned short l : selection)
        selected[l] = true;
      const unsigned short * label = labels->GetBufferPointer();
      segmentSlots.resize(labels->GetLargestPossibleRegion().GetNumberOfPixels());
      for (std::size_t v = 0; v < segmentSlots.size(); ++v)
        segmentSlots[v] = selected[label[v]] ? 1 : 0;
      caster.SetBinLayout(layout);
      caster.SetSlots(&segmentSlots);
    }
    const VisibilityResult r = caster.Cast(viewDirection, request);
    report.results.emplace_back("visibleEnergy", FormatNumber(r.totalEnergy));
    report.results.emplace_back("visibilitySamples", std::to_string(r.samples));
    if (request.binVisibility)
      report.results.emplace_back("segmentVisibilityFraction",
                                  FormatNumber(r.totalEnergy > 0.0 ? r.binVisibility[1] / r.totalEnergy : 0.0));
    if (request.voxelVisibility)
    {
      auto out = AllocateLike<AccumulatorImageType>(volume.GetPointer());
      std::copy(r.voxelVisibility.begin(), r.voxelVisibility.end(), out->GetBufferPointer());
      WriteImage(out.GetPointer(), s.outputs.visibility);
      report.writtenFiles.push_back(s.outputs.visibility);
    }
  });
  run("render", [&] {
    VolumeRenderer renderer;
    renderer.SetVolume(volume);
    renderer.SetClassification(classification);
    if (gradient)
      renderer.SetGradient(gradient);
    if (ambient)
      renderer.SetAmbientVolume(ambient);
    // Every opacity factor the scene asks for (mask focus, a factor volume, eq. 7.5, saliency), multiplied.
    std::vector<VolumeType::Pointer> factors;
    if (s.maskFocus)
    {
      std::vector<bool> selected(65536, false);
      for (unsigned short l : selection)
        selected[l] = true;
      auto focus = AllocateLike<VolumeType>(volume.GetPointer());
      const unsigned short * lp = labels->GetBufferPointer();
      float * fp = focus->GetBufferPointer();
      for (std::size_t i = 0; i < geometry.VoxelCount(); ++i)
        fp[i] = selected[lp[i]] ? 1.0f : static_cast<float>(s.contextOpacity);
      factors.push_back(focus);
    }
    if (opacityModulation)
      factors.push_back(opacityModulation);
    VolumeType::Pointer normalizedImportance;
    if (importance && (s.importance.opacity || s.importance.stipple))
      normalizedImportance = NormalizedAbsolute(importance);
    if (s.importance.opacity)
    {
      const Scene::Importance & im = s.importance;
      factors.push_back(MapVolume(normalizedImportance, [&im](float x) { return ThresholdedOpacityFactor(x, im.tl, im.th, im.kl, im.kh); }));
    }
    if (saliency)
      factors.push_back(MapVolume(saliency, [&s](float x) { return SaliencyOpacityFactor(x, s.saliencyThreshold, s.saliencyGain); }));
    VolumeType::Pointer opacityFactor;
    if (!factors.empty())
    {
      opacityFactor = factors.size() == 1 ? factors[0] : MapVolume(factors[0], [](float x) { return x; });
      float * out = opacityFactor->GetBufferPointer();
      for (std::size_t f = 1; f < factors.size(); ++f)
      {
        const float * m = factors[f]->GetBufferPointer();
        for (std::size_t i = 0; i < geometry.VoxelCount(); ++i)
          out[i] *= m[i];
      }
      renderer.SetOpacityModulation(opacityFactor);
    }
    VolumeType::Pointer colourOffset;
    double offsetScale = 0.0;
    if (s.importance.color != "none")
    {
      // ΔD in units of the volume's intensity range, so λ means the same on CT and MR (the thesis' volumes are
      // normalised to [0, 1]).
      const float * v = volume->GetBufferPointer();
      const auto [lo, hi] = std::minmax_element(v, v + geometry.VoxelCount());
      const double range = *hi - *lo;
      offsetScale = range > 0.0 ? s.importance.lambda / range : 0.0;
      colourOffset = s.importance.color == "absolute" ? MapVolume(importance, [](float x) { return std::abs(x); }) : importance;
      renderer.SetColorOffset(colourOffset);
    }
    if (s.importance.stipple)
      renderer.SetStippleVolume(normalizedImportance);
    RenderSettings rs;
    rs.width = s.width;
    rs.height = s.height;
    rs.sampleDistance = s.sampleDistance;
    rs.blend = s.mip ? BlendMode::MaximumIntensity : BlendMode::Composite;
    rs.shade = scene.shading.value_or(false) && s.ambientMode != "only";
    rs.ambientMode = s.ambientMode == "additive"     ? RenderSettings::AmbientMode::Additive
                     : s.ambientMode == "obscurance" ? RenderSettings::AmbientMode::Multiply
                                                     : RenderSettings::AmbientMode::Scale;
    rs.ambientWeight = s.ambientWeight;
    rs.ambientLow = s.ambientLow;
    rs.ambientHigh = s.ambientHigh;
    rs.colorOffsetScale = offsetScale;
    rs.stippleThreshold = s.importance.stippleThreshold;
    rs.stippleDensity = s.importance.stippleDensity;
    rs.stippleSeed = s.importance.stippleSeed;
    const auto & light = tf.GetLighting();
    rs.ambient = light.ambient;
    rs.diffuse = light.diffuse;
    rs.specular = light.specular;
    rs.specularPower = light.specularPower;
    rs.background = s.background;
    const Camera camera = Camera::LookingAt(geometry, viewDirection, !s.perspective);
    const std::vector<float> rgba = renderer.Render(camera, rs);
    report.results.emplace_back("renderSamples", std::to_string(renderer.LastSampleCount()));
    WriteRenderedImage(rgba, rs.width, rs.height, s.outputs.image);
    report.writtenFiles.push_back(s.outputs.image);
  });
  run("viewpoint sphere", [&] {
    std::vector<double> selected(sphere.Size(), 0.0);
    selected[sphere.Nearest(viewDirection)] = 1.0;
    auto poly = ViewpointSphereToPolyData(sphere, { { "SelectedViewpoint", selected } }, geometry.radius, geometry.centre);
    WriteFileAtomically(s.outputs.viewpointSphere, [&](const std::string & tmp) {
      vtkNew<vtkXMLPolyDataWriter> writer;
      writer->SetFileName(tmp.c_str());
      writer->SetInputData(poly);
      return writer->Write() == 1;
    });
    report.writtenFiles.push_back(s.outputs.viewpointSphere);
  });
  if (!s.outputs.transferFunction.empty())
  {
    tf.WriteVolumePropertyJson(s.outputs.transferFunction);
    report.writtenFiles.push_back(s.outputs.transferFunction);
  }
  // The one-line notice of the CPU fallback: no stage has a GPU kernel yet, and none ever needs a GPU.
  std::string cudaReason;
  report.results.emplace_back("computeDevice", CudaDeviceAvailable(cudaReason) ? std::string("CPU (CUDA device present, no "
                                                                                             "kernel for these stages)")
                                                                               : "CPU: " + cudaReason);
  report.results.emplace_back("viewDirection", FormatNumber(viewDirection.x) + "," + FormatNumber(viewDirection.y) + "," +
                                                 FormatNumber(viewDirection.z));
  if (!s.outputs.report.empty())
  {
    const std::string text = report.ToJson();
    WriteFileAtomically(s.outputs.report, [&](const std::string & tmp) {
      std::ofstream out(tmp);
      out << text << "\n";
      return bool(out.flush());
    });
    report.writtenFiles.push_back(s.outputs.report);
  }
  guard.Commit();
  return report;
}
} // namespace obscura
