// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraStageRunner.h"
#include "obscuraError.h"
#include <nlohmann/json.hpp>
#include <algorithm>
#include <chrono>

namespace obscura
{
PlannedStage
PlanStage(const std::string & name, bool run, const std::string & why, const std::string & whyNot)
{
  return PlannedStage{ name, run, run ? why : whyNot };
}

nlohmann::json
StageReport::StagesJson() const
{
  using json = nlohmann::json;
  json stagesJson = json::array();
  for (const Stage & st : stages)
  {
    stagesJson.push_back({ { "name", st.name },
                           { "computed", st.run },
                           { "reason", st.reason },
                           { "seconds", st.seconds },
                           { "device", st.run ? st.device : std::string() } });
    if (!st.fallback.empty())
      stagesJson.back()["fallback"] = st.fallback;
  }
  return stagesJson;
}

std::string
StageReport::ToJson() const
{
  using json = nlohmann::json;
  json j;
  j["stages"] = StagesJson();
  j["results"] = json::object();
  for (const auto & [k, v] : results)
    j["results"][k] = v;
  j["files"] = writtenFiles;
  return j.dump(2);
}

StageRunner::StageRunner(std::vector<PlannedStage> plan, StageReport & report, StageProgress progress)
  : m_Plan(std::move(plan))
  , m_Report(report)
  , m_Progress(std::move(progress))
{}

void
StageRunner::Run(const std::string & name, const std::function<void()> & body)
{
  const auto it = std::find_if(m_Plan.begin(), m_Plan.end(), [&](const PlannedStage & p) { return p.name == name; });
  if (it == m_Plan.end())
    throw Error(name, "is not a stage of the plan");
  StageReport::Stage st{ it->name, it->run, it->reason, 0.0 };
  if (it->run)
  {
    obscura::Report(m_Progress, name, 0.0);
    m_RunningDevice = st.device;
    const std::size_t before = m_Fallbacks ? m_Fallbacks->Notices().size() : 0;
    const auto        t0 = std::chrono::steady_clock::now();
    body();
    st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    st.device = m_RunningDevice;
    const std::vector<std::string> notices = m_Fallbacks ? m_Fallbacks->Notices() : std::vector<std::string>();
    for (std::size_t i = before; i < notices.size(); ++i)
      if (st.fallback.find(notices[i]) == std::string::npos) // a notice repeated by each viewpoint: once
        st.fallback += (st.fallback.empty() ? "" : "; ") + notices[i];
    if (!st.fallback.empty())
      st.device = CpuLabel();
  }
  m_Report.stages.push_back(st);
}

void
StageRunner::Device(const std::string & label)
{
  m_RunningDevice = label;
}

void
StageRunner::Result(const std::string & name, const std::string & value)
{
  m_Report.results.emplace_back(name, value);
}

void
StageRunner::Written(const std::string & path)
{
  m_Report.writtenFiles.push_back(path);
}
} // namespace obscura
