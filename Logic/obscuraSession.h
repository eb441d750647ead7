// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraSession_h
#define obscuraSession_h
#include "obscuraScene.h"
#include "obscuraExplodedViewLogic.h"
#include "obscuraTransferFunctionDesignLogic.h"
#include "obscuraObscuranceLogic.h"
#include "obscuraVolumetricAOLogic.h"
#include <glm/vec3.hpp>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace obscura
{
/** What a session computes besides its renders (Session::outputs); the names are the session file's. */
enum class SessionOutput
{
  VomiAO,
  ViewpointMeasures,
  Obscurance,
  ColorBleeding,
  Saliency,
  VolumetricAO,
  AOGradient,
  SpatialImportance,
  DesignedTransferFunction,
  ExplodedView
};
template <>
struct EnumNames<SessionOutput>
{
  static constexpr EnumName<SessionOutput> entries[] = { { SessionOutput::VomiAO, "vomiAO" },
                                                         { SessionOutput::ViewpointMeasures, "viewpointMeasures" },
                                                         { SessionOutput::Obscurance, "obscurance" },
                                                         { SessionOutput::ColorBleeding, "colorBleeding" },
                                                         { SessionOutput::Saliency, "saliency" },
                                                         { SessionOutput::VolumetricAO, "volumetricAO" },
                                                         { SessionOutput::AOGradient, "aoGradient" },
                                                         { SessionOutput::SpatialImportance, "spatialImportance" },
                                                         { SessionOutput::DesignedTransferFunction,
                                                           "designedTransferFunction" },
                                                         { SessionOutput::ExplodedView, "explodedView" } };
};

/** The effect of a session render (Session::Render); the names are the session file's. */
enum class RenderEffect
{
  Shaded,
  MaskFocus,
  VomiAO,
  Obscurance,
  Saliency,
  VolumetricAO,
  AOGradient,
  ImportanceColor,
  ImportanceOpacity,
  Stipple,
  StippleOpacity,
  DesignedTF,
  Exploded
};
template <>
struct EnumNames<RenderEffect>
{
  static constexpr EnumName<RenderEffect> entries[] = { { RenderEffect::Shaded, "shaded" },
                                                        { RenderEffect::MaskFocus, "maskFocus" },
                                                        { RenderEffect::VomiAO, "vomiAO" },
                                                        { RenderEffect::Obscurance, "obscurance" },
                                                        { RenderEffect::Saliency, "saliency" },
                                                        { RenderEffect::VolumetricAO, "volumetricAO" },
                                                        { RenderEffect::AOGradient, "aoGradient" },
                                                        { RenderEffect::ImportanceColor, "importanceColor" },
                                                        { RenderEffect::ImportanceOpacity, "importanceOpacity" },
                                                        { RenderEffect::Stipple, "stipple" },
                                                        { RenderEffect::StippleOpacity, "stippleOpacity" },
                                                        { RenderEffect::DesignedTF, "designedTF" },
                                                        { RenderEffect::Exploded, "exploded" } };
};

/** \brief A study session: one volume (and atlas), the thesis' techniques a user wants to see, and the renders that
 * show them. What `./obscura demo` runs.
 *
 * Computations are implied by what is asked: a render effect or an output needs it, or it is left out (and the
 * report says why). Outputs (names): vomiAO, viewpointMeasures (VE/VMI/INF per viewpoint: the best view then
 * places every render's camera), obscurance, colorBleeding, saliency, volumetricAO, aoGradient, spatialImportance,
 * designedTransferFunction, explodedView.
 * Render effects: shaded, maskFocus, vomiAO (eq. 3.7), obscurance (eq. 5.5), saliency (sec. 5.5.2), volumetricAO,
 * aoGradient (sec. 6.4.2), importanceColor (eq. 7.4), importanceOpacity (eq. 7.5), stipple (eq. 7.6),
 * stippleOpacity (fig. 7.9), designedTF (the designed transfer function, ch. 8), exploded (ch. 4). */
struct Session
{
  std::string name = "session";
  /** transferFunction "auto": chosen from the data (ChooseStudyDefaults, obscuraStudyDefaults.h), written beside
   * the outputs as study-transfer-function.vp.json. */
  std::string               volume, series, mask, segments, transferFunction = "MR-Brain";
  std::string               modality; ///< DICOM's Modality for the "auto" choice (a DICOM study's own when empty)
  double                    contextOpacity = 0.2;
  Scene::FocusContext       focusContext = Scene::FocusContext::Cutaway; ///< maskFocus renders (Scene)
  int                       viewpoints = 42;
  double                    raySpacing = 0.0;             ///< visibility rays, mm; 0: the smallest spacing
  ComputeDevice             device = ComputeDevice::Auto; ///< where the stages with a CUDA kernel run (Scene::device)
  int                       width = 512, height = 512;
  glm::dvec3                background{ 0.08, 0.08, 0.1 };
  std::optional<glm::dvec3> direction; ///< camera direction when no best view is computed
  struct
  {
    int                       directions = 42;
    double                    dmax = 32.0; ///< voxels; 0: from the object's size in mm (StudyDefaults)
    itk::ObscuranceEnums::Rho rho = itk::ObscuranceEnums::Rho::SquareRoot;
    /** The obscurance render's remap high (sec. 5.5.1, low 0): obscurances above it light fully; 0: the lower quartile
     * of the exposed surface (ObscuranceHighFromSurface), 1: eq. 5.5 as printed. */
    double high = 0.0;
  } obscurance;
  struct
  {
    itk::VolumetricAmbientOcclusionEnums::Method method = itk::VolumetricAmbientOcclusionEnums::Method::GaussianCDF;
    unsigned int                                 radius = 10; ///< voxels; 0: from the object's size in mm
  } volumetricAO;
  struct
  {
    unsigned int radius = 10; ///< voxels; 0: from the object's size in mm
    double       lambda = 10.0;
    /** Eq. 7.6's stipple density f (threshold t = 1); 0: the f that makes 40% of the exposed surface's samples white
     * (StippleDensityForCoverage), 1: the thesis' figures. */
    double stippleDensity = 0.0;
  } spatialImportance;
  /** Transfer-function design (ch. 8): importance per segment; empty: each focus segment 1, the rest 0.2. */
  struct
  {
    std::vector<SegmentImportance> segments;
    std::vector<TargetFactor>      target{ TargetFactor::Occurrence };
    int                            viewpoints = 6;
    double                         threshold = 0.001, raySpacing = 0.0;
    int                            maxIterations = 50;
    /** The share of all visibility the target gives the focus segments (their importances solved for it); unset:
     * the importances as given (focus 1, the rest 0.2 by default). */
    std::optional<double> focusShare;
  } design;
  /** Exploded view of the focus segments (ch. 4). */
  struct
  {
    SlabStrategy strategy = SlabStrategy::TopDown;
    int          slabs = 6, viewpoints = 42;
  } exploded;
  std::vector<SessionOutput> outputs;
  struct Render
  {
    std::string  name;
    RenderEffect effect = RenderEffect::Shaded;
    int          turntable = 0;  ///< frames of a turntable of this render (Scene::turntable); 0: none
    double       depthCue = 0.0; ///< depth cueing of this render (Scene::depthCue); 0: none
  };
  std::vector<Render> renders;
  /** Renders and settings this study cannot have (e.g. mask renders without a mask), each with the reason the
   * report gives; filled by StudySession(). */
  struct LeftOut
  {
    std::string name, reason;
  };
  std::vector<LeftOut> leftOut;

  /** Throws obscura::Error naming `origin` for unknown outputs or effects and inconsistent settings. */
  void
  Validate(const std::string & origin) const;
};

/** Reads a session JSON; relative inputs are resolved against its folder. */
Session
ReadSession(const std::string & path);

/** \brief The session on a user's own study: `volume` (a file or DICOM study; `series` picks one) replaces the
 * session's data, not only its volume. The session's mask is an atlas of its own volume, so it goes too unless
 * `mask` names the study's own (with `segments`); without a mask the renders that need one (maskFocus) are left
 * out and the design has no focus share, each with its reason in Session::leftOut. The name says whose study it
 * is. The transfer function (unless `transferFunction` names one) and the filters' radii are chosen from the
 * study's data ("auto", 0), since the session's were chosen for its own volume. */
Session
StudySession(Session session, const std::string & volume, const std::string & series, const std::string & mask,
             const std::string & segments, const std::string & transferFunction = "");

/** \brief What the stages of a session consume and produce (StageGraph's artefacts): the volume (read with its
 * mask and classification), each of the outputs, and each render by its name.
 * \sa SessionStageGraph */
struct SessionArtefact
{
  enum class Kind
  {
    Volume,
    Output,
    Render
  };
  Kind          kind = Kind::Volume;
  SessionOutput output = SessionOutput::VomiAO; ///< Kind::Output: which
  std::string   render;                         ///< Kind::Render: the render's name

  static SessionArtefact
  Volume()
  {
    return {};
  }
  static SessionArtefact
  Of(SessionOutput o)
  {
    return { Kind::Output, o, "" };
  }
  static SessionArtefact
  RenderNamed(const std::string & name)
  {
    return { Kind::Render, SessionOutput::VomiAO, name };
  }
  bool
  operator<(const SessionArtefact & other) const;
  bool
  operator==(const SessionArtefact & other) const;
};
std::string
ArtefactName(const SessionArtefact & a);

/** \brief The stages of a session: read volume, one stage per chapter (producing its outputs), one per render
 * (consuming what its effect shows) and, never run, the renders and settings the study cannot have
 * (Session::leftOut). The stages have no bodies (RunSession gives them theirs).
 * \sa PlanSession, StageGraph */
StageGraph<SessionArtefact>
SessionStageGraph(const Session & session);

/** The artefacts a session asks for: the volume, its outputs and its renders. */
std::vector<SessionArtefact>
SessionRequests(const Session & session);

/** \brief The session's planner: the stages of SessionStageGraph, each run only when an output or render asked
 * for needs it, with why it runs or is left out. */
std::vector<PlannedStage>
PlanSession(const Session & session);

/** \brief What a session produced, for the report: the stages with their times, scalar results, files, and the
 * figures and tables to show. */
struct SessionReport
{
  SceneReport run;
  struct Figure
  {
    std::string title, file, kind; ///< kind: render | slices | rgbSlices
    std::string caption;
    double      minimum = 0.0, maximum = 0.0; ///< colour bar range (slices)
    std::string colorBar;                     ///< CSS gradient of the colour map (slices)
    std::string coverageMap;                  ///< the focus measures' map beside a focus render (PNG)
    std::string measures;                     ///< the image-space focus measures in words
  };
  std::vector<Figure> figures;
  /** The renders' turntables: the animated GIF and its frames (PNG), for the report's frame slider. */
  struct Turntable
  {
    std::string              title, animation;
    std::vector<std::string> frames;
  };
  std::vector<Turntable> turntables;
  struct ViewpointTable
  {
    std::vector<glm::dvec3>          directions;
    std::vector<std::string>         names;       ///< measure names
    std::vector<std::vector<double>> values;      ///< per measure, per viewpoint
    std::vector<int>                 best;        ///< per measure, the best viewpoint
    int                              chosen = -1; ///< the viewpoint the renders used
    int focusChosen = -1; ///< the viewpoint the focus renders used (the "VMI (focus)" measure's best)
  } viewpoints;
  /** The transfer-function design's series (figs. 8.3 and 8.4), when it ran. */
  struct Design
  {
    std::vector<double>      iteration, objective, divergence;
    std::vector<double>      target, initial, final; ///< per bin
    std::vector<std::string> segmentShares;          ///< "name: initial -> final" visibility shares
  } design;
  /** Tables to show (e.g. the slab table): a title, a header and rows of text. */
  struct Table
  {
    std::string                           title, file;
    std::vector<std::string>              header;
    std::vector<std::vector<std::string>> rows;
  };
  std::vector<Table> tables;
  /** Sentences on what was chosen for the user and how to override it (the defaults from the study's data). */
  std::vector<std::string> notes;
};

/** \brief Runs a session into `outputDirectory` (created if needed): computes what its renders and outputs need,
 * writes the volumes (NRRD), tables (CSV), the viewpoint sphere (.vtp), mid-slice figures and renders (PNG), then
 * calls `finish` (the report pages). A failure anywhere removes everything this run wrote. */
/** Called once everything is computed, before the run's outputs are kept: `output(name)` registers a further file
 * in the output directory (a report page) so that a failure while writing it removes the whole run's outputs. */
using SessionFinish =
  std::function<void(const SessionReport & report, const std::function<std::string(const std::string &)> & output)>;
SessionReport
RunSession(const Session & session, const std::string & outputDirectory, const StageProgress & progress = {},
           const SessionFinish & finish = {});
} // namespace obscura
#endif
