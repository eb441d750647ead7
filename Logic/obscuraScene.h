// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraScene_h
#define obscuraScene_h
#include "obscuraBackground.h"
#include "obscuraCudaDevice.h"
#include "obscuraEnumNames.h"
#include "obscuraOptionNames.h"
#include "obscuraStageGraph.h"
#include "obscuraVolumeRenderer.h"
#include <glm/vec3.hpp>
#include "itkCovariantVector.h"
#include "itkImage.h"
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace obscura
{
/// Viewpoints of the sphere a turntable's best view is chosen on (Scene::turntableStart).
constexpr int kTurntableBestViewpoints = 12;

/** \brief What a user asks for: inputs, transfer function, camera, the outputs wanted and the effects to render.
 *
 * A scene is plain data, read from JSON (ReadScene) or filled by a module's command line. Paths inside a scene
 * file are relative to the file's folder. Effects:
 *  - "shading": Blinn-Phong on gradient normals (default: the transfer function's own shade flag);
 *  - "mip": maximum-intensity projection instead of compositing;
 *  - "maskFocus": focus+context by the mask (needs a mask): the selected segments keep their opacity and show in
 *    their own colours over a greyscale context (thesis fig. 8.7, `focusColors`); the context is cut away where it
 *    hides them (`focusContext` "cutaway") or thinned everywhere by `contextOpacity` ("uniform");
 *  - an ambient volume (`ambientVolume`): per-voxel ambient term, e.g. an occlusion volume.
 * Framing: the camera looks at the box of the voxels the transfer function shows, background excluded, so the
 * object fills the image (`framing` "object", `zoom`); "volume" frames the volume's bounding sphere instead.
 * Every composited render reports the image-space focus measures (obscuraFocusMeasures.h): the focus is the
 * selected segments (maskFocus), the slots above 0 of a slot map, or the `focusRanges` intensities; the object is
 * what is not background (`backgroundRange`, detected when unset).
 * Outputs (each optional, a path): image (PNG), visibility (vis(z|v) volume from the camera's viewpoint),
 * viewpointSphere (.vtp), transferFunction (.vp.json as used), report (JSON of what was computed), coverageMap
 * (PNG of the focus measures: covered focus green, hidden focus red, context grey, fog blue). */
struct Scene
{
  /// How the focus of maskFocus or of a slot map lets the context through (see focusContext).
  enum class FocusContext
  {
    Cutaway,
    Uniform
  };
  /// What the camera frames (see framing).
  enum class Framing
  {
    Object,
    Volume
  };
  /// Where a turntable starts (see turntableStart).
  enum class TurntableStart
  {
    Best,
    View
  };
  /// How the ambient volume lights the image (see ambientMode).
  using AmbientMode = kernels::AmbientMode;
  enum class Projection
  {
    Parallel,
    Perspective
  };
  /// The entries of a scene file's "effects" list.
  enum class Effect
  {
    Shading,
    NoShading,
    Mip,
    MaskFocus
  };

  std::string name = "scene";
  std::string volume;   ///< volume file or DICOM study (directory or DICOMDIR)
  std::string series;   ///< DICOM series UID; empty picks the largest 3D series
  std::string mask;     ///< label map or .seg.nrrd, resampled onto the volume's grid
  std::string segments; ///< segment names or label values, comma separated; empty selects every label
  std::string transferFunction = "MR-Brain"; ///< preset name or .vp.json path

  int                       viewpoints = 42; ///< size of the viewpoint sphere the camera sits on
  int                       viewpoint = 0;   ///< index on that sphere
  std::optional<glm::dvec3> direction;       ///< overrides the sphere viewpoint
  Projection                projection = Projection::Parallel;

  int                 width = 512, height = 512;
  double              sampleDistance = 0.0; ///< mm; 0: half the smallest spacing
  glm::dvec3          background{ 0.0 };
  std::optional<bool> shading;                      ///< unset: the transfer function's shade flag
  BlendMode           blend = BlendMode::Composite; ///< the effect "mip": maximum-intensity projection
  /** Depth cueing (RenderSettings::depthCue), composited renders only: each sample's colour times 1 - depthCue z, z
   * its view depth in [0, 1] through the volume's bounding sphere; in [0, 1], 0 off. */
  double depthCue = 0.0;
  bool   maskFocus = false;
  double contextOpacity = 0.15;
  /** The focus of maskFocus or of a slot map: "cutaway" lets the context in front of the focus build up at most
   * contextOpacity on the focus' projected silhouette (rising to the full context over a margin around it) and keeps
   * it elsewhere (RenderSettings::FocusContext); "uniform" (maskFocus only) scales every context voxel's opacity. */
  FocusContext focusContext = FocusContext::Cutaway;
  bool         focusColors = true; ///< maskFocus: focus segments in their table colours, the context a grey ramp
  /** The focus when there is no mask: intensity ranges "lo:hi,lo:hi" (e.g. contrast-filled vessels). */
  std::string focusRanges;
  /** A slot per voxel (0 context, s > 0 the s-th segment of a designed transfer function): the transfer function is
   * then read on the augmented axis, slot s at value + s * span (thesis sec. 8.4.1.2), and each sample is
   * classified by its nearest voxel's slot, so segment borders do not mix slots. */
  std::string slotMap;
  Framing     framing = Framing::Object; ///< "object" or "volume"
  double      zoom = 1.0;                ///< > 1 magnifies the framed box
  /** Frames of a turntable (outputs.turntable): the camera turned about the patient's vertical (superior) axis
   * through the framed object, from the scene's view direction, one scale for every frame (a view within 30
   * degrees of that axis turns about the picture's vertical instead: it would only spin); 0: none, else 2..360. */
  int turntable = 0;
  /** Where the turntable starts: "best", the best view (the lowest viewpoint mutual information, thesis sec. 3.3,
   * over kTurntableBestViewpoints viewpoints at a ray spacing of two voxels; the still image is rendered from it
   * too), or "view", the scene's view direction (viewpoint or direction). */
  TurntableStart turntableStart = TurntableStart::Best;
  /** The background's intensity range (not a tissue: it is excluded from the object); unset: detected
   * (DetectBackground); an empty range: no background. */
  std::optional<IntensityRange> backgroundRange;
  std::string                   ambientVolume;
  /** How the ambient volume lights the image: "scale" (it scales the ambient coefficient), "additive" (thesis eq.
   * 3.7, weight ambientWeight) or "only" (eq. 3.6: ambient lighting alone, no diffuse or specular). */
  AmbientMode ambientMode = AmbientMode::Scale;
  double      ambientWeight = 0.5;
  /** Obscurance remap (thesis sec. 5.5.1): ambient values below low become 0, above high 1. "obscurance" is the
   * ambientMode of eq. 5.5: (k_d N.L C + k_s (N.H)^n) O. */
  double ambientLow = 0.0, ambientHigh = 1.0;
  /** ambientHigh "auto": the lower quartile of the ambient volume on the exposed surface of what the render shows
   * (ObscuranceHighFromSurface), reported as the result ambientHigh; needs ambientLow 0. */
  bool        ambientHighFromSurface = false;
  std::string opacityModulationVolume; ///< per-voxel opacity factor, e.g. VOMI focus+context (eq. 3.9)

  /** Spatial-importance effects (thesis ch. 7) on a ΔD volume (ObscuraSpatialImportance). colour: "none", "raw"
   * (I + λ ΔD, eq. 7.3) or "absolute" (I + λ |ΔD|, eq. 7.4), with ΔD in units of the volume's intensity range;
   * opacity: eq. 7.5 on |ΔD| normalised to [0, 1]; stipple: eq. 7.6 on the same normalised |ΔD|. */
  struct Importance
  {
    enum class Color
    {
      None,
      Raw,
      Absolute
    };
    std::string volume;
    Color       color = Color::None;
    double      lambda = 0.0;
    bool        opacity = false;
    double      tl = 1.0, th = 1.0, kl = 1.0, kh = 1.0;
    bool        stipple = false;
    double      stippleThreshold = 1.0, stippleDensity = 1.0;
    /** When in (0, 1): the density f is chosen so that this share of the exposed surface's samples is expected
     * white (StippleDensityForCoverage), reported as the result stippleDensity; 0: f is stippleDensity. */
    double             stippleCoverage = 0.0;
    unsigned long long stippleSeed = 1;
    bool
    Used() const
    {
      return color != Color::None || opacity || stipple;
    }
  } importance;

  /** Saliency opacity (thesis sec. 5.5.2; AO-gradient modulation, sec. 6.4.2): a saliency volume in [0, 1]
   * (obscurance saliency, or the AO gradient); voxels below threshold vanish, the most salient get gain. */
  std::string saliencyVolume;
  double      saliencyThreshold = 0.2, saliencyGain = 1.0;

  double raySpacing = 0.0; ///< visibility rays, mm; 0: the smallest spacing
  /** Where the stages with a CUDA kernel run (the scene's "device": auto, cpu or cuda); the report names the device
   * of every stage. */
  ComputeDevice device = ComputeDevice::Auto;

  struct Outputs
  {
    std::string image, visibility, viewpointSphere, transferFunction, report, coverageMap;
    bool        segmentVisibility = false; ///< report the share of visible energy inside the mask's segments
    std::string turntable;                 ///< animated GIF of the turntable (AnimationFramePath names its frames)
    bool        turntableFrames = false;   ///< also each frame as a PNG beside the GIF
  } outputs;

  /** Throws obscura::Error naming `origin` (the scene file or "command line") for an inconsistent scene. */
  void
  Validate(const std::string & origin) const;
};

template <>
struct EnumNames<Scene::FocusContext>
{
  static constexpr EnumName<Scene::FocusContext> entries[] = { { Scene::FocusContext::Cutaway, "cutaway" },
                                                               { Scene::FocusContext::Uniform, "uniform" } };
};
template <>
struct EnumNames<Scene::Framing>
{
  static constexpr EnumName<Scene::Framing> entries[] = { { Scene::Framing::Object, "object" },
                                                          { Scene::Framing::Volume, "volume" } };
};
template <>
struct EnumNames<Scene::TurntableStart>
{
  static constexpr EnumName<Scene::TurntableStart> entries[] = { { Scene::TurntableStart::Best, "best" },
                                                                 { Scene::TurntableStart::View, "view" } };
};
template <>
struct EnumNames<Scene::Projection>
{
  static constexpr EnumName<Scene::Projection> entries[] = { { Scene::Projection::Parallel, "parallel" },
                                                             { Scene::Projection::Perspective, "perspective" } };
};
template <>
struct EnumNames<Scene::Effect>
{
  static constexpr EnumName<Scene::Effect> entries[] = { { Scene::Effect::Shading, "shading" },
                                                         { Scene::Effect::NoShading, "noShading" },
                                                         { Scene::Effect::Mip, "mip" },
                                                         { Scene::Effect::MaskFocus, "maskFocus" } };
};
template <>
struct EnumNames<Scene::Importance::Color>
{
  static constexpr EnumName<Scene::Importance::Color> entries[] = { { Scene::Importance::Color::None, "none" },
                                                                    { Scene::Importance::Color::Raw, "raw" },
                                                                    { Scene::Importance::Color::Absolute,
                                                                      "absolute" } };
};

/** The focus intensity ranges as a user writes them, "lo:hi,lo:hi" (ParseIntensityRange each); throws
 * obscura::Error naming `origin` otherwise. */
std::vector<IntensityRange>
FocusRanges(const std::string & text, const std::string & origin);

/** Reads a scene JSON file. Relative input paths are resolved against its folder, relative output paths against
 * `outputDirectory` when given (so a built-in scene can write wherever the user runs it), else the same folder. */
Scene
ReadScene(const std::string & path, const std::string & outputDirectory = "");

/** \brief What the stages of a scene consume and produce (StageGraph's artefacts): the inputs read, what is derived
 * from them, and the outputs (Image, Visibility, ViewpointSphere).
 * \sa SceneStageGraph */
enum class SceneArtefact
{
  Volume,
  Classification,
  Mask,
  SlotMap,
  Background,
  AmbientVolume,
  OpacityModulation,
  ImportanceVolume,
  SaliencyVolume,
  Gradient,
  GradientMagnitude,
  BestView,
  Visibility,
  Image,
  ViewpointSphere
};
template <>
struct EnumNames<SceneArtefact>
{
  static constexpr EnumName<SceneArtefact> entries[] = { { SceneArtefact::Volume, "volume" },
                                                         { SceneArtefact::Classification, "classification" },
                                                         { SceneArtefact::Mask, "mask" },
                                                         { SceneArtefact::SlotMap, "slot map" },
                                                         { SceneArtefact::Background, "background" },
                                                         { SceneArtefact::AmbientVolume, "ambient volume" },
                                                         { SceneArtefact::OpacityModulation, "opacity modulation" },
                                                         { SceneArtefact::ImportanceVolume, "importance volume" },
                                                         { SceneArtefact::SaliencyVolume, "saliency volume" },
                                                         { SceneArtefact::Gradient, "gradient" },
                                                         { SceneArtefact::GradientMagnitude, "gradient magnitude" },
                                                         { SceneArtefact::BestView, "best view" },
                                                         { SceneArtefact::Visibility, "visibility" },
                                                         { SceneArtefact::Image, "image" },
                                                         { SceneArtefact::ViewpointSphere, "viewpoint sphere" } };
};
inline std::string
ArtefactName(SceneArtefact a)
{
  return NameOf(a);
}

/** \brief The stages of a scene, declared from its settings: what each consumes depends on the effects asked for
 * (the render consumes the mask only for maskFocus, the gradient only when it is shaded or the transfer function
 * has gradient opacity, ...). `transferFunctionUsesGradient`: the scene's function has gradient opacity. The
 * stages have no bodies (RunScene gives them theirs).
 * \sa PlanScene, StageGraph */
StageGraph<SceneArtefact>
SceneStageGraph(const Scene & scene, bool transferFunctionUsesGradient);

/** The artefacts a scene asks for: the volume (every run reads it) and each requested output's artefact. */
std::vector<SceneArtefact>
SceneRequests(const Scene & scene);

/** \brief The planner: the scene's stages (SceneStageGraph), each run only when a requested output needs it,
 * directly or through a stage that runs (no ambient volume read without the ambient effect, no gradients for an
 * unshaded scene with a 1D transfer function, no visibility pass without a visibility output, no mask without a
 * use). */
std::vector<PlannedStage>
PlanScene(const Scene & scene, bool transferFunctionUsesGradient);

/** What a scene run computed (stages, times, results, files). */
using SceneReport = StageReport;

/** What a caller already holds, to render many scenes of one study without reading or deriving it again: volumes
 * by the path a scene names them with, and gradients (filled by the first run that needs one). */
struct SceneCache
{
  std::map<std::string, itk::SmartPointer<itk::Image<float, 3>>> volumes;
  /** Gradients by volume path: the normals a scene of that volume is shaded with. */
  std::map<std::string, itk::SmartPointer<itk::Image<itk::CovariantVector<float, 3>, 3>>> gradients;
  /** Backgrounds by BackgroundKey(). */
  std::map<std::string, std::shared_ptr<const Background>> backgrounds;
  /** The device context of the session the scene belongs to (obscura::DeviceChoice::context): its inputs stay on
   * the device; none: the scene makes its own. */
  std::shared_ptr<kernels::DeviceContext> deviceContext;
  /** The volume path and the background range ("auto" when detected). */
  static std::string
  BackgroundKey(const std::string & volume, const std::optional<IntensityRange> & range);
};

/** \brief Runs a scene: executes the plan, writes the requested outputs (each atomically; a failure removes
 * what this run wrote) and returns the report. Volumes found in `cache` are taken from it instead of read. */
SceneReport
RunScene(const Scene & scene, const StageProgress & progress = {}, SceneCache * cache = nullptr);
} // namespace obscura
#endif
