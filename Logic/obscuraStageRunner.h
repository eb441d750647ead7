// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraStageRunner_h
#define obscuraStageRunner_h
#include "obscuraCudaDevice.h"
#include "obscuraResults.h"
#include <nlohmann/json_fwd.hpp>
#include <functional>
#include <memory>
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
    std::string fallback = "";  ///< why its kernels gave way to the CPU (then `device` is "CPU"); empty: they did not
  };
  std::vector<Stage>       stages;
  NamedResults             results;
  std::vector<std::string> writtenFiles;
  std::string
  ToJson() const;
  /** The stages as the reports write them: name, computed, reason, seconds, device and, after a fallback, why. */
  nlohmann::json
  StagesJson() const;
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
  /** The run's record of fallbacks (DeviceChoice::fallbacks; null: none): a stage during which one is added
   * reports the CPU as its device, and the notices as its `fallback`. */
  void
  Fallbacks(std::shared_ptr<const DeviceFallbacks> fallbacks)
  {
    m_Fallbacks = std::move(fallbacks);
  }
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
  std::vector<PlannedStage>              m_Plan;
  StageReport &                          m_Report;
  StageProgress                          m_Progress;
  std::string                            m_RunningDevice;
  std::shared_ptr<const DeviceFallbacks> m_Fallbacks;
};
} // namespace obscura
#endif
