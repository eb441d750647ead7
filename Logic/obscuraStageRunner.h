// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraStageRunner_h
#define obscuraStageRunner_h
#include "obscuraResults.h"
#include <functional>
#include <string>
#include <vector>

namespace obscura
{
/** \brief One step of a plan: whether it runs, and why. */
struct PlannedStage
{
  std::string name;
  bool        run = false;
  std::string reason; ///< what needs it, or why it is left out
};

/** A plan entry: `name` runs when `run`, for the reason `why`, else it is left out because `whyNot`. */
PlannedStage
PlanStage(const std::string & name, bool run, const std::string & why, const std::string & whyNot);

/** \brief What a run (a scene or a session) computed and how long each stage took, plus its scalar results and
 * the files it wrote. */
struct StageReport
{
  struct Stage
  {
    std::string name;
    bool        run = false;
    std::string reason;
    double      seconds = 0.0;
    std::string device = "CPU"; ///< what ran it: "CPU", or a CUDA label (DeviceChoice::label) set by Device()
  };
  std::vector<Stage>       stages;
  NamedResults             results;
  std::vector<std::string> writtenFiles;
  std::string
  ToJson() const;
};

/** \class StageRunner
 * \brief Executes a plan's stages, the one runner of scenes and sessions: a planned stage runs its body, timed,
 * after reporting (name, 0) to the progress listener; a stage left out only records why. Either way the stage is
 * appended to the report, in the order the stages are run (which is the plan's order). Results and written files
 * are collected in the same report. */
class StageRunner
{
public:
  StageRunner(std::vector<PlannedStage> plan, StageReport & report, StageProgress progress = {});

  /** Runs the planned stage `name` (throws obscura::Error for a name the plan lacks). */
  void
  Run(const std::string & name, const std::function<void()> & body);
  /** Records, from inside a running stage's body, the device that ran it (DeviceChoice::label); default "CPU". */
  void
  Device(const std::string & label);
  /** Appends a scalar result. */
  void
  Result(const std::string & name, const std::string & value);
  /** Records a file the run wrote. */
  void
  Written(const std::string & path);

  const std::vector<PlannedStage> &
  Plan() const
  {
    return m_Plan;
  }
  StageReport &
  Report()
  {
    return m_Report;
  }

private:
  std::vector<PlannedStage> m_Plan;
  StageReport &             m_Report;
  StageProgress             m_Progress;
  std::string               m_RunningDevice;
};
} // namespace obscura
#endif
