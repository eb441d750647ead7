// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraStageGraph_h
#define obscuraStageGraph_h
#include "obscuraError.h"
#include "obscuraStageRunner.h"
#include <algorithm>
#include <cstddef>
#include <functional>
#include <set>
#include <string>
#include <vector>

namespace obscura
{
/** \brief One step of a scene or a session: the artefacts it consumes and produces, the report's reasons for
 * running it or leaving it out, and its body.
 * \sa StageGraph */
template <class TArtefact>
struct Stage
{
  std::string            name;
  std::vector<TArtefact> consumes; ///< what must be computed first, each produced by an earlier stage
  std::vector<TArtefact> produces; ///< a stage producing nothing is never run (a setting left out, with whyNot)
  std::string            why;      ///< the reason reported when it runs
  std::string            whyNot;   ///< the reason reported when it is left out
  std::function<void()>  body;     ///< what it computes; a graph that is only planned has none
};

/** \class StageGraph
 * \brief The stages of a run in their order of execution, and the planner derived from them.
 *
 * The plan walks back from the requested artefacts: an artefact is needed when it is requested or consumed by a
 * stage that runs, and a stage runs when it produces a needed artefact; nothing else runs. Every artefact has one
 * producer, declared before its consumers, so the order of declaration is an order of execution (and the order of
 * the report). A scene or session declares its graph from its settings: which inputs a stage consumes depends on
 * the effects asked for. `TArtefact` is any type with operator< and a free ArtefactName() (found by argument-
 * dependent lookup) that names it in messages.
 * \sa StageRunner, SceneStageGraph, SessionStageGraph */
template <class TArtefact>
class StageGraph
{
public:
  /** Appends `stage`; throws obscura::Error when its name is taken, when an artefact it produces already has a
   * producer, or when it consumes one no earlier stage produces. */
  void
  Add(Stage<TArtefact> stage)
  {
    for (const Stage<TArtefact> & earlier : m_Stages)
      if (earlier.name == stage.name)
        throw Error("stage " + stage.name, "is declared twice");
    for (const TArtefact & a : stage.consumes)
      if (!m_Produced.count(a))
        throw Error("stage " + stage.name, "consumes " + ArtefactName(a) + ", which no earlier stage produces");
    for (const TArtefact & a : stage.produces)
      if (m_Produced.count(a))
        throw Error("stage " + stage.name, "produces " + ArtefactName(a) + ", which an earlier stage produces");
    m_Produced.insert(stage.produces.begin(), stage.produces.end());
    m_Stages.push_back(std::move(stage));
  }

  const std::vector<Stage<TArtefact>> &
  Stages() const
  {
    return m_Stages;
  }

  /** The artefacts `requested` needs: the requested ones and, walking back, what each stage that produces a needed
   * artefact consumes. */
  std::set<TArtefact>
  Needed(const std::vector<TArtefact> & requested) const
  {
    std::set<TArtefact> needed(requested.begin(), requested.end());
    // Every consumer follows its producers, so one backward pass sees each stage after all that consume from it.
    for (auto stage = m_Stages.rbegin(); stage != m_Stages.rend(); ++stage)
      if (Produces(*stage, needed))
        needed.insert(stage->consumes.begin(), stage->consumes.end());
    return needed;
  }

  /** Every stage in order, run when it produces an artefact that `requested` needs, with its reason. */
  std::vector<PlannedStage>
  Plan(const std::vector<TArtefact> & requested) const
  {
    const std::set<TArtefact> needed = Needed(requested);
    std::vector<PlannedStage> plan;
    for (const Stage<TArtefact> & stage : m_Stages)
      plan.push_back(PlanStage(stage.name, Produces(stage, needed), stage.why, stage.whyNot));
    return plan;
  }

  /** Sets the body of the stage `name`; throws obscura::Error for a name the graph lacks. */
  void
  Bind(const std::string & name, std::function<void()> body)
  {
    const auto it =
      std::find_if(m_Stages.begin(), m_Stages.end(), [&](const Stage<TArtefact> & s) { return s.name == name; });
    if (it == m_Stages.end())
      throw Error("stage " + name, "is not a stage of the graph");
    it->body = std::move(body);
  }

  /** Runs the stages [begin, end) of the graph through `runner` (whose plan is this graph's): a stage the plan
   * runs calls its body (an error when it has none), one it leaves out is only reported. */
  void
  Run(StageRunner & runner, std::size_t begin, std::size_t end) const
  {
    for (std::size_t i = begin; i < std::min(end, m_Stages.size()); ++i)
    {
      const Stage<TArtefact> & stage = m_Stages[i];
      runner.Run(stage.name, [&] {
        if (!stage.body)
          throw Error("stage " + stage.name, "runs but has no body");
        stage.body();
      });
    }
  }
  void
  Run(StageRunner & runner) const
  {
    Run(runner, 0, m_Stages.size());
  }

private:
  static bool
  Produces(const Stage<TArtefact> & stage, const std::set<TArtefact> & needed)
  {
    return std::any_of(
      stage.produces.begin(), stage.produces.end(), [&](const TArtefact & a) { return needed.count(a) > 0; });
  }

  std::vector<Stage<TArtefact>> m_Stages;
  std::set<TArtefact>           m_Produced;
};
} // namespace obscura
#endif
