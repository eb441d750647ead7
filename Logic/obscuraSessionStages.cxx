// SPDX-License-Identifier: BSD-3-Clause
// The stage graph of a session: what each stage consumes and produces, from which the planner follows.
#include "obscuraSessionRun.h"
#include <tuple>

namespace obscura
{
bool
SessionArtefact::operator<(const SessionArtefact & other) const
{
  return std::tie(kind, output, render) < std::tie(other.kind, other.output, other.render);
}

bool
SessionArtefact::operator==(const SessionArtefact & other) const
{
  return kind == other.kind && output == other.output && render == other.render;
}

std::string
ArtefactName(const SessionArtefact & a)
{
  switch (a.kind)
  {
    case SessionArtefact::Kind::Output:
      return NameOf(a.output);
    case SessionArtefact::Kind::Render:
      return "render " + a.render;
    case SessionArtefact::Kind::Volume:
      break;
  }
  return "volume";
}

std::optional<SessionOutput>
EffectInput(RenderEffect effect)
{
  switch (effect)
  {
    case RenderEffect::VomiAO:
      return SessionOutput::VomiAO;
    case RenderEffect::Obscurance:
      return SessionOutput::Obscurance;
    case RenderEffect::Saliency:
      return SessionOutput::Saliency;
    case RenderEffect::VolumetricAO:
      return SessionOutput::VolumetricAO;
    case RenderEffect::AOGradient:
      return SessionOutput::AOGradient;
    case RenderEffect::ImportanceColor:
    case RenderEffect::ImportanceOpacity:
    case RenderEffect::Stipple:
    case RenderEffect::StippleOpacity:
      return SessionOutput::SpatialImportance;
    case RenderEffect::DesignedTF:
      return SessionOutput::DesignedTransferFunction;
    case RenderEffect::Exploded:
      return SessionOutput::ExplodedView;
    case RenderEffect::Shaded:
    case RenderEffect::MaskFocus:
      break;
  }
  return std::nullopt;
}

StageGraph<SessionArtefact>
DeclareSessionStages(const Session & s, SessionRun * run, std::size_t * studyStages)
{
  using A = SessionArtefact;
  using O = SessionOutput;
  StageGraph<A> g;
  auto          bind = [run](void (SessionRun::*body)()) -> std::function<void()> {
    if (!run)
      return {};
    return [run, body] { (run->*body)(); };
  };
  auto chapter =
    [&](const char * name, std::vector<O> outputs, const char * why, const char * whyNot, void (SessionRun::*body)()) {
      std::vector<A> produces;
      for (O o : outputs)
        produces.push_back(A::Of(o));
      g.Add({ name, { A::Volume() }, produces, why, whyNot, bind(body) });
    };
  g.Add({ "read volume", {}, { A::Volume() }, "everything needs it", "", bind(&SessionRun::ReadInputs) });
  chapter("visibility channel",
          { O::VomiAO, O::ViewpointMeasures },
          "VOMI ambient occlusion or the best view is asked for",
          "no VOMI output, effect or best view asked for",
          &SessionRun::VisibilityChannel);
  chapter("obscurances",
          { O::Obscurance, O::Saliency, O::ColorBleeding },
          "an obscurance output or effect",
          "no obscurance output or effect",
          &SessionRun::Obscurances);
  chapter("volumetric AO",
          { O::VolumetricAO, O::AOGradient },
          "a volumetric AO output or effect",
          "no volumetric AO output or effect",
          &SessionRun::VolumetricAO);
  chapter("spatial importance",
          { O::SpatialImportance },
          "a spatial-importance output or effect",
          "no spatial-importance output or effect",
          &SessionRun::SpatialImportance);
  chapter("transfer function design",
          { O::DesignedTransferFunction },
          "the designed transfer function is asked for or rendered",
          "no designed transfer function asked for",
          &SessionRun::DesignTransferFunction);
  chapter("exploded view",
          { O::ExplodedView },
          "an exploded view is asked for or rendered",
          "no exploded view asked for",
          &SessionRun::ExplodedView);
  if (studyStages)
    *studyStages = g.Stages().size();
  for (const Session::Render & r : s.renders)
  {
    std::vector<A> consumes{ A::Volume() };
    if (const std::optional<O> input = EffectInput(r.effect))
      consumes.push_back(A::Of(*input));
    std::function<void()> body;
    if (run)
      body = [run, r] { run->Render(r); };
    g.Add(
      { "render " + r.name,
        consumes,
        { A::RenderNamed(r.name) },
        r.effect == RenderEffect::Exploded ? "requested render (drawn by the exploded-view stage)" : "requested render",
        "",
        body });
  }
  for (const Session::LeftOut & l : s.leftOut)
    g.Add({ l.name, {}, {}, "", l.reason, {} }); // produces nothing: reported as left out, with its reason
  return g;
}

StageGraph<SessionArtefact>
SessionStageGraph(const Session & session)
{
  return DeclareSessionStages(session, nullptr);
}

std::vector<SessionArtefact>
SessionRequests(const Session & s)
{
  std::vector<SessionArtefact> requested{ SessionArtefact::Volume() };
  for (SessionOutput o : s.outputs)
    requested.push_back(SessionArtefact::Of(o));
  for (const Session::Render & r : s.renders)
    requested.push_back(SessionArtefact::RenderNamed(r.name));
  return requested;
}

std::vector<PlannedStage>
PlanSession(const Session & session)
{
  return SessionStageGraph(session).Plan(SessionRequests(session));
}
} // namespace obscura
