// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraSessionRun_h
#define obscuraSessionRun_h
#include "obscuraSession.h"
#include "obscuraClassification.h"
#include "obscuraFilterDevice.h"
#include "obscuraSliceImage.h"
#include "obscuraImageTypes.h"
#include "obscuraVolumeIO.h"
#include <cstddef>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace obscura
{
class SessionRun;

/** \brief The stages of a session (SessionStageGraph), their bodies the members of `run` when given;
 * `studyStages`, when given, receives the number of stages before the renders.
 * \sa SessionRun */
StageGraph<SessionArtefact>
DeclareSessionStages(const Session & session, SessionRun * run, std::size_t * studyStages = nullptr);

/** The output a render's effect shows (its ambient, saliency or importance volume, the designed function, the
 * exploded view), or none for the effects of the volume alone (shaded, maskFocus). */
std::optional<SessionOutput>
EffectInput(RenderEffect effect);

/** A number for a caption: 4 significant digits (report.json and the results keep the full value). */
std::string
Brief(double v);
/** A render's name as a result key's suffix: results are identifiers. */
std::string
ResultId(std::string name);
/** A render's image-space focus measures (obscuraFocusMeasures.h) for its caption; "-" where one is undefined. */
std::string
MeasuresInWords(const std::map<std::string, std::string> & measured, bool focus);
/// What every render's picture is measured by (fog, and PictureMeasures), reported per render.
extern const std::set<std::string> kPictureMeasures;

/** \class SessionRun
 * \brief One session run: the output folder and its guard, its graph and runner, what the stages computed for the
 * later ones, and the report. Each stage's body is one member function.
 * \sa RunSession */
class SessionRun
{
public:
  SessionRun(const Session & s, const std::string & dir, const StageProgress & progress);

  /** Runs the stages of the study (before the renders), reports the view the renders use, then the renders. */
  void
  Run();
  /** Calls `finish` (the report pages, each registered with the guard), then keeps the run's outputs. */
  SessionReport
  Finish(const SessionFinish & finish);

  void
  ReadInputs();
  /** The channel's outputs and viewpoint measures, and from the same casts the focus segments' own best view
   * (minimum VMI over their voxels), added to the viewpoint table. */
  void
  VisibilityChannel();
  void
  Obscurances();
  void
  VolumetricAO();
  void
  SpatialImportance();
  void
  DesignTransferFunction();
  void
  ExplodedView();
  void
  Render(const Session::Render & r);

private:
  /** The run's device (Session::device resolved once); a stage with a kernel passes it to its filter and names it
   * with m_Run.Device(). */
  const DeviceChoice &
  Device() const
  {
    return m_Device;
  }
  /** Whether the plan computes `output` (asked for, or shown by a render). */
  bool
  Needed(SessionOutput output) const
  {
    return m_Needed.count(SessionArtefact::Of(output)) > 0;
  }
  /** The "auto" settings from the study's data (StudyDefaults), each choice and its override in the report. */
  void
  ChooseDefaults(const Background & background);
  /** The view direction every render uses (the best view when the viewpoint measures ran), as a result. */
  void
  ReportViewDirection();
  /** The scene of a render, and its caption. */
  Scene
  RenderScene(const Session::Render & r, bool focused, std::string & caption);
  /** The render settings of an effect (and its caption). */
  void
  ApplyEffect(RenderEffect effect, Scene & scene, std::string & caption) const;
  void
  ApplyImportance(RenderEffect effect, Scene & scene, std::string & caption) const;
  /** The render's turntable (Session::Render::turntable) at half its size. */
  void
  RenderTurntable(const Session::Render & r, const Scene & scene);
  /** Registers `file` in the output directory as an output of this run; returns its path. */
  std::string
  Output(const std::string & file);
  /** Writes a volume, remembers it for the renders, and adds its mid-slice figure. */
  std::string
  WriteVolume(const VolumeType * v, const std::string & file, const std::string & title, const std::string & caption);

  Session                     m_Session; // its "auto" settings resolved by ReadInputs()
  const std::string           m_Dir;
  SessionReport               m_Report;
  std::size_t                 m_StudyStages = 0;
  StageGraph<SessionArtefact> m_Graph;
  std::set<SessionArtefact>   m_Needed;
  StageRunner                 m_Run;
  DeviceChoice                m_Device;
  std::vector<std::string>    m_Inputs;
  // Folders the run makes go too when it fails, innermost first, after the guard has removed their files (the
  // guard is declared later, so it is destroyed first).
  struct FolderCleanup
  {
    std::vector<std::string> folders;
    bool                     keep = false;
    ~FolderCleanup();
  } m_Cleanup;
  OutputGuard         m_Guard;
  SceneCache          m_Cache; // every volume the renders read, by the path it is written to, and the gradient
  VolumeType::Pointer m_Volume;
  DeviceKeep          m_KeptVolume; // m_Volume on the device for every stage and render
  Classification      m_Classification;
  const ColorMap      m_Viridis = ColorMap::Load("viridis");
  glm::dvec3 m_ViewDirection{ 0.55, -0.45, 0.7 }; // the camera direction unless the session or the best view gives one
  std::optional<glm::dvec3>            m_FocusViewDirection; // the focus renders' view: the focus' best (min VMI)
  LabelMapType::Pointer                m_Labels;             // the session's mask on the volume's grid, read once
  std::vector<unsigned short>          m_Selection;          // its focus segments' labels
  std::map<SessionOutput, std::string> m_Written;            // output -> path
  std::string                          m_DesignedTF, m_DesignedSlots, m_DesignCaption;
  std::string           m_ChosenTransferFunction; ///< what "auto" chose, for captions (the file it wrote is no name)
  SessionReport::Figure m_ExplodedFigure;         // shown with the renders, in the order the session lists them
};
} // namespace obscura
#endif
