// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraProgress_h
#define obscuraProgress_h
#include "itkCommand.h"
#include "itkProcessObject.h"

#include <chrono>
#include <mutex>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

namespace obscura
{
/** \class ProgressReporter
 * \brief Reports a command-line module's progress the way an Execution-Model host (3D Slicer) reads it, and
 * records how long each stage took.
 *
 * A run is a sequence of named stages. Each stage writes, on the host stream (stdout),
 * \code
 * <filter-start><filter-name>NAME</filter-name><filter-comment>COMMENT</filter-comment></filter-start>
 * <filter-progress>0.42</filter-progress>
 * <filter-end><filter-name>NAME</filter-name><filter-time>SECONDS</filter-time></filter-end>
 * \endcode
 * one flushed line each. Progress values are clamped to [0,1], never go back within a stage, and are written in
 * 1% steps only, so a voxel loop that calls Update() millions of times writes at most 100 lines; with
 * SetMinimumInterval() fewer still. For a person at a terminal the module draws a one-line bar instead
 * (SetStreams()): '\r'-redrawn, every stage on the same line, erased by Finish().
 *
 * Update() may be called from any thread (ITK filters report progress from their worker threads). */
class ProgressReporter
{
public:
  /** (stage name, wall seconds), in the order the stages ran. */
  using StageTimeList = std::vector<std::pair<std::string, double>>;

  /** \param hostStream where the Execution-Model lines go (stdout for a module).
   * \param terminalBar where the human bar goes, or nullptr for none. */
  explicit ProgressReporter(std::ostream & hostStream, std::ostream * terminalBar = nullptr);

  /** Where the lines go from now on: the Execution-Model lines to \p hostStream, the bar to \p terminalBar
   * (nullptr: nowhere). A module chooses once it knows whether a host or a person reads it. */
  void
  SetStreams(std::ostream * hostStream, std::ostream * terminalBar);
  /** Writes a stage's progress lines at most every \p seconds (its first one and the final 1.00 always), so that a
   * stage of milliseconds does not flood a host's log with 100 lines. 0 (the default): every 1% step. */
  void
  SetMinimumInterval(double seconds);

  /** Starts a stage, ending the running one first. \p name is short (it becomes a key of StageTimes()). */
  void
  Start(const std::string & name, const std::string & comment = std::string());
  /** Sets the running stage's completed fraction; ignored when no stage runs. Thread-safe. */
  void
  Update(double fraction);
  /** Ends the running stage (progress 1, its filter-end line, its time recorded); does nothing when none runs. */
  void
  End();
  /** Ends the running stage and erases the bar, so that what the run prints next starts a clean line. */
  void
  Finish();

  /** Stops the running stage because the run failed: no filter-end (the stage did not finish) and no time
   * recorded; the terminal bar's line is closed so that the error message starts a line of its own. */
  void
  Abort();

  /** The stages ended so far and their wall times. */
  StageTimeList
  StageTimes() const;

private:
  using Clock = std::chrono::steady_clock;
  void
  EndLocked();
  void
  DrawBar(int percent);

  std::ostream *     m_Host;
  std::ostream *     m_Bar;
  mutable std::mutex m_Mutex;
  Clock::duration    m_MinimumInterval{ 0 };
  bool               m_Running = false;
  bool               m_BarShown = false; // the bar's line holds something to erase
  std::string        m_Name;
  Clock::time_point  m_StartTime;
  Clock::time_point  m_LastLine;        // when the running stage's last progress line was written
  int                m_Percent = 0;     // the running stage's percentage (never goes back)
  int                m_HostPercent = 0; // the last one written to the host stream
  StageTimeList      m_StageTimes;
};

/** \class ProgressCommand
 * \brief Forwards an ITK ProcessObject's ProgressEvent to a ProgressReporter, mapped onto the sub-range [a,b] of the
 * running stage, so a stage made of several filters still reports one monotone progress. */
class ProgressCommand : public itk::Command
{
public:
  ITK_DISALLOW_COPY_AND_MOVE(ProgressCommand);
  using Self = ProgressCommand;
  using Superclass = itk::Command;
  using Pointer = itk::SmartPointer<Self>;
  itkNewMacro(Self);
  itkTypeMacro(ProgressCommand, Command);

  /** The reporter must outlive the observed filter's execution. */
  void
  SetReporter(ProgressReporter * reporter, double a = 0.0, double b = 1.0);

  void
  Execute(itk::Object * caller, const itk::EventObject & event) override;
  void
  Execute(const itk::Object * caller, const itk::EventObject & event) override;

protected:
  ProgressCommand() = default;
  ~ProgressCommand() override = default;

private:
  ProgressReporter * m_Reporter = nullptr;
  double             m_A = 0.0;
  double             m_B = 1.0;
};

/** Observes \p filter's progress, reported on \p reporter within [a,b]; returns the observer tag. */
unsigned long
ObserveProgress(itk::ProcessObject * filter, ProgressReporter & reporter, double a = 0.0, double b = 1.0);
} // namespace obscura
#endif
