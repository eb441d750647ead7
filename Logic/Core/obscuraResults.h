// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraResults_h
#define obscuraResults_h
#include "itkCommand.h"
#include "itkProcessObject.h"
#include <functional>
#include <iomanip>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace obscura
{
/** Scalar results of a computation, name = value, in the order they were computed. */
using NamedResults = std::vector<std::pair<std::string, std::string>>;
/** Progress of a computation, the one progress type of the logic: `stage` names what runs now and `fraction` in
 * [0, 1] is the part of that stage done (0 when it starts, not the part of the whole run). A run of several stages
 * (a scene, a session) reports each stage it runs once, with 0, when the stage starts; a chapter's computation
 * reports its own stages, with fractions as its filters progress. */
using StageProgress = std::function<void(const std::string & stage, double fraction)>;

/** A number as a return parameter: 17 significant digits, so it reads back to the same double. */
inline std::string
FormatNumber(double value)
{
  std::ostringstream s;
  s << std::setprecision(17) << value;
  return s.str();
}

/** Reports `f` of `stage` when there is a listener. */
inline void
Report(const StageProgress & progress, const std::string & stage, double f)
{
  if (progress)
    progress(stage, f);
}

/** Forwards an ITK filter's progress events to a stage. */
inline void
Observe(itk::ProcessObject * filter, const StageProgress & progress, const std::string & stage)
{
  if (progress)
    filter->AddObserver(itk::ProgressEvent(), [filter, progress, stage](const itk::EventObject &) {
      progress(stage, filter->GetProgress());
    });
}

/** A radius per axis as a return parameter: "rx,ry,rz". */
template <typename TSize>
std::string
FormatRadius(const TSize & r)
{
  return std::to_string(r[0]) + "," + std::to_string(r[1]) + "," + std::to_string(r[2]);
}
} // namespace obscura
#endif
