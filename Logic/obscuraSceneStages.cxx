// SPDX-License-Identifier: BSD-3-Clause
// The stage graph of a scene: what each stage consumes and produces, from which the planner follows.
#include "obscuraSceneRun.h"

namespace obscura
{
namespace
{
/** Whether the render takes the full gradient: shading (never for ambient lighting alone) or gradient opacity. */
bool
RenderTakesGradient(const Scene & s, bool tfUsesGradient)
{
  return s.blend == BlendMode::Composite &&
         ((s.shading.value_or(false) && s.ambientMode != Scene::AmbientMode::Only) || tfUsesGradient);
}

/** What the render stage consumes: the volume and its classification, and the input of each effect asked for. */
std::vector<SceneArtefact>
RenderConsumes(const Scene & s, bool tfUsesGradient)
{
  using A = SceneArtefact;
  std::vector<A> render{ A::Volume, A::Classification };
  auto           takes = [&](bool used, A a) {
    if (used)
      render.push_back(a);
  };
  takes(s.maskFocus, A::Mask);
  takes(!s.slotMap.empty(), A::SlotMap);
  // The fog measure of a composited image, and the framing on the object.
  takes(s.blend == BlendMode::Composite || s.framing == Scene::Framing::Object, A::Background);
  takes(!s.ambientVolume.empty(), A::AmbientVolume);
  takes(!s.opacityModulationVolume.empty(), A::OpacityModulation);
  takes(s.importance.Used(), A::ImportanceVolume);
  takes(!s.saliencyVolume.empty(), A::SaliencyVolume);
  takes(RenderTakesGradient(s, tfUsesGradient), A::Gradient);
  takes(s.turntable > 0 && s.turntableStart == Scene::TurntableStart::Best, A::BestView);
  return render;
}

/** What the visibility pass consumes: the mask for segment visibility, and the gradient magnitude for gradient
 * opacity, which it takes only when the render does not compute the full gradient anyway. */
std::vector<SceneArtefact>
VisibilityConsumes(const Scene & s, bool tfUsesGradient)
{
  using A = SceneArtefact;
  std::vector<A> visibility{ A::Volume, A::Classification };
  if (s.outputs.segmentVisibility)
    visibility.push_back(A::Mask);
  if (tfUsesGradient && !(!s.outputs.image.empty() && RenderTakesGradient(s, tfUsesGradient)))
    visibility.push_back(A::GradientMagnitude);
  return visibility;
}
} // namespace

StageGraph<SceneArtefact>
DeclareSceneStages(const Scene & s, bool tfUsesGradient, SceneRun * run)
{
  using A = SceneArtefact;
  StageGraph<A> g;
  auto          add =
    [&](const char * name, std::vector<A> in, A out, const char * why, const char * whyNot, void (SceneRun::*body)()) {
      std::function<void()> bound;
      if (run)
        bound = [run, body] { (run->*body)(); };
      g.Add({ name, std::move(in), { out }, why, whyNot, std::move(bound) });
    };
  add("read volume", {}, A::Volume, "every output needs the volume", "", &SceneRun::ReadVolume);
  add("classify",
      { A::Volume },
      A::Classification,
      "sample the transfer function for the volume's range",
      "no render and no visibility",
      &SceneRun::Classify);
  add("read mask",
      { A::Volume },
      A::Mask,
      "mask focus or segment visibility",
      "no output or effect uses a mask",
      &SceneRun::ReadMask);
  add("read slot map",
      { A::Volume },
      A::SlotMap,
      "the designed transfer function's slot per voxel",
      "no slot map given",
      &SceneRun::ReadSlotMap);
  add("detect background",
      { A::Volume },
      A::Background,
      "framing on the object and the fog measure",
      "no composited render",
      &SceneRun::DetectBackground);
  add("read ambient volume",
      { A::Volume },
      A::AmbientVolume,
      "ambient term of the render",
      "no ambient effect requested",
      &SceneRun::ReadAmbient);
  add("read opacity modulation",
      { A::Volume },
      A::OpacityModulation,
      "per-voxel opacity factor of the render",
      "no opacity modulation requested",
      &SceneRun::ReadOpacityModulation);
  add("read importance volume",
      { A::Volume },
      A::ImportanceVolume,
      "spatial-importance colour, opacity or stippling",
      "no spatial-importance effect requested",
      &SceneRun::ReadImportance);
  add("read saliency volume",
      { A::Volume },
      A::SaliencyVolume,
      "saliency opacity modulation",
      "no saliency effect requested",
      &SceneRun::ReadSaliency);
  add("gradient",
      { A::Volume },
      A::Gradient,
      "shading or gradient opacity of the render",
      "unshaded render with a 1D transfer function, or no render",
      &SceneRun::Gradient);
  add("gradient magnitude",
      { A::Volume },
      A::GradientMagnitude,
      "gradient opacity of the visibility pass",
      "not needed",
      &SceneRun::GradientMagnitude);
  add("best view",
      { A::Volume, A::Classification },
      A::BestView,
      "the turntable starts from the best view",
      "no turntable, or it starts from the scene's view",
      &SceneRun::BestView);
  add("visibility pass",
      VisibilityConsumes(s, tfUsesGradient),
      A::Visibility,
      "visibility volume or segment visibility requested",
      "no visibility output",
      &SceneRun::Visibility);
  add("render",
      RenderConsumes(s, tfUsesGradient),
      A::Image,
      "image output requested",
      "no image output",
      &SceneRun::Render);
  add("viewpoint sphere",
      { A::Volume },
      A::ViewpointSphere,
      "viewpoint sphere output requested",
      "no sphere output",
      &SceneRun::WriteSphere);
  return g;
}

StageGraph<SceneArtefact>
SceneStageGraph(const Scene & scene, bool transferFunctionUsesGradient)
{
  return DeclareSceneStages(scene, transferFunctionUsesGradient, nullptr);
}

std::vector<SceneArtefact>
SceneRequests(const Scene & s)
{
  std::vector<SceneArtefact> requested{ SceneArtefact::Volume };
  if (!s.outputs.image.empty())
    requested.push_back(SceneArtefact::Image);
  if (!s.outputs.visibility.empty() || s.outputs.segmentVisibility)
    requested.push_back(SceneArtefact::Visibility);
  if (!s.outputs.viewpointSphere.empty())
    requested.push_back(SceneArtefact::ViewpointSphere);
  return requested;
}

std::vector<PlannedStage>
PlanScene(const Scene & scene, bool transferFunctionUsesGradient)
{
  return SceneStageGraph(scene, transferFunctionUsesGradient).Plan(SceneRequests(scene));
}
} // namespace obscura
