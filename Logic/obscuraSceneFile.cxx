// SPDX-License-Identifier: BSD-3-Clause
// A scene's checks and its JSON file: every choice becomes its enum here, where the file enters.
#include "obscuraFilterDevice.h"
#include "obscuraScene.h"
#include "obscuraError.h"
#include "obscuraInputs.h"
#include "obscuraJsonInputs.h"
#include "obscuraViewpointSphere.h"
#include <nlohmann/json.hpp>
#include <algorithm>
#include <cmath>

namespace obscura
{
using json = nlohmann::json;

namespace
{
/** The camera, image and effect settings of Scene::Validate. */
void
ValidateView(const Scene & s, const std::string & origin)
{
  if (s.volume.empty())
    throw Error(origin, "no input volume given");
  if (!s.direction && !ViewpointSphere::IsValidCount(s.viewpoints))
    throw Error(origin, "viewpoints must be 12, 42, 162, 642 or 2562, not " + std::to_string(s.viewpoints));
  if (!s.direction && (s.viewpoint < 0 || s.viewpoint >= s.viewpoints))
    throw Error(origin,
                "viewpoint " + std::to_string(s.viewpoint) + " is outside 0.." + std::to_string(s.viewpoints - 1));
  if (s.direction && !(std::abs(s.direction->x) + std::abs(s.direction->y) + std::abs(s.direction->z) > 0.0))
    throw Error(origin, "the view direction is the zero vector");
  if (s.width <= 0 || s.height <= 0 || s.width > 16384 || s.height > 16384)
    throw Error(origin,
                "image size " + std::to_string(s.width) + "x" + std::to_string(s.height) + " is not in 1..16384");
  if (s.sampleDistance < 0.0 || s.raySpacing < 0.0)
    throw Error(origin, "sample distance and ray spacing must not be negative");
  if ((s.maskFocus || s.outputs.segmentVisibility) && s.mask.empty())
    throw Error(origin, "the mask focus effect and segment visibility need a mask");
  if (s.contextOpacity < 0.0 || s.contextOpacity > 1.0)
    throw Error(origin, "contextOpacity must be in [0, 1]");
  if (!(s.depthCue >= 0.0 && s.depthCue <= 1.0))
    throw Error(origin, "depthCue must be in [0, 1] (0: off)");
  if (s.depthCue > 0.0 && s.blend == BlendMode::MaximumIntensity)
    throw Error(origin, "depthCue darkens composited samples; a maximum-intensity projection has none");
}
} // namespace

void
Scene::Validate(const std::string & origin) const
{
  ValidateView(*this, origin);
  if (!(0.0 <= ambientLow && ambientLow <= ambientHigh && ambientHigh <= 1.0))
    throw Error(origin, "ambientLow and ambientHigh must satisfy 0 <= low <= high <= 1");
  if (ambientHighFromSurface && ambientLow != 0.0)
    throw Error(origin, "ambientHigh auto needs ambientLow 0");
  if (!(importance.stippleCoverage >= 0.0 && importance.stippleCoverage < 1.0))
    throw Error(origin, "stipple coverage must be in (0, 1), or 0 for the density as given");
  if (importance.Used() && importance.volume.empty())
    throw Error(origin, "the spatial-importance effects need an importance volume");
  if (importance.stippleDensity < 0.0)
    throw Error(origin, "the stipple density factor must not be negative");
  if (saliencyThreshold < 0.0 || saliencyThreshold > 1.0 || saliencyGain < 0.0)
    throw Error(origin, "saliency threshold must be in [0, 1] and its gain not negative");
  if (ambientWeight < 0.0 || ambientWeight > 1.0)
    throw Error(origin, "ambientWeight must be in [0, 1]");
  if (!(zoom > 0.0 && zoom <= 100.0))
    throw Error(origin, "zoom must be in (0, 100]");
  if (!focusRanges.empty())
    FocusRanges(focusRanges, origin);
  if (blend == BlendMode::MaximumIntensity && (!outputs.coverageMap.empty()))
    throw Error(origin, "the coverage map measures a composited image, not a maximum-intensity projection");
  if (!outputs.coverageMap.empty() && outputs.image.empty())
    throw Error(origin, "the coverage map needs an image output");
  if (turntable != 0 && (turntable < 2 || turntable > 360))
    throw Error(origin, "turntable frames must be 0 (none) or 2..360, not " + std::to_string(turntable));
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

namespace
{
/** The enum named by `key` of `j` when present (else `value` unchanged); a bad name is one line naming the file
 * and `option`. */
template <class E>
void
ReadEnum(const json & j, const char * key, const std::string & path, const std::string & option, E & value)
{
  if (j.contains(key))
    value = ParseEnum<E>(j[key].get<std::string>(), path, option);
}

/** "camera", "mask", the focus and background entries, "render" and "effects". */
void
ReadView(const json & j, const std::string & path, const std::string & base, Scene & s)
{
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
    ReadEnum(c, "projection", path, "projection", s.projection);
    ReadEnum(c, "framing", path, "framing", s.framing);
    s.zoom = c.value("zoom", s.zoom);
    s.turntable = c.value("turntable", s.turntable);
    ReadEnum(c, "turntableStart", path, "turntableStart", s.turntableStart);
  }
  if (j.contains("mask"))
  {
    ReadEnum(j["mask"], "focusContext", path, "focusContext", s.focusContext);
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
    ReadImageEntries(j["render"], path, s);
    s.sampleDistance = j["render"].value("sampleDistance", s.sampleDistance);
    s.depthCue = j["render"].value("depthCue", s.depthCue);
  }
  for (const std::string & e : j.value("effects", std::vector<std::string>{}))
    switch (ParseEnum<Scene::Effect>(e, path, "effects"))
    {
      case Scene::Effect::Shading:
        s.shading = true;
        break;
      case Scene::Effect::NoShading:
        s.shading = false;
        break;
      case Scene::Effect::Mip:
        s.blend = BlendMode::MaximumIntensity;
        break;
      case Scene::Effect::MaskFocus:
        s.maskFocus = true;
        break;
    }
}

/** The ambient, opacity-modulation, importance and saliency entries. */
void
ReadIllustration(const json & j, const std::string & path, const std::string & base, Scene & s)
{
  if (j.contains("ambientVolume"))
    s.ambientVolume = ResolvePath(base, j["ambientVolume"].get<std::string>());
  ReadEnum(j, "ambientMode", path, "ambientMode", s.ambientMode);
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
    ReadEnum(im, "color", path, "importance color", i.color);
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
}

/** The "outputs" object, relative paths resolved against `outBase`. */
void
ReadOutputs(const json & o, const std::string & outBase, Scene::Outputs & outputs)
{
  auto out = [&](const char * key) {
    return o.contains(key) ? ResolvePath(outBase, o[key].get<std::string>()) : std::string();
  };
  outputs.image = out("image");
  outputs.visibility = out("visibility");
  outputs.viewpointSphere = out("viewpointSphere");
  outputs.transferFunction = out("transferFunction");
  outputs.report = out("report");
  outputs.coverageMap = out("coverageMap");
  outputs.turntable = out("turntable");
  outputs.turntableFrames = o.value("turntableFrames", false);
  outputs.segmentVisibility = o.value("segmentVisibility", false);
}
} // namespace

Scene
ReadScene(const std::string & path, const std::string & outputDirectory)
{
  const json        j = ReadJsonFile(path, "scene file");
  const std::string base = FolderOf(path);
  Scene             s;
  try
  {
    ReadStudyEntries(j, base, s);
    ReadView(j, path, base, s);
    ReadIllustration(j, path, base, s);
    s.raySpacing = j.value("raySpacing", s.raySpacing);
    if (j.contains("device"))
      s.device = ParseComputeDevice(j["device"].get<std::string>(), "device");
    if (j.contains("outputs"))
      ReadOutputs(j["outputs"], outputDirectory.empty() ? base : outputDirectory, s.outputs);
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
} // namespace obscura
