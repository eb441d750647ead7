// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraVolumeRenderer_h
#define obscuraVolumeRenderer_h
#include "obscuraAmbientMode.h"
#include "obscuraClassification.h"
#include "obscuraCudaDevice.h"
#include "obscuraEmptySpaceMap.h"
#include "obscuraFocusMeasures.h"
#include "obscuraImageTypes.h"
#include "obscuraRayGeometry.h"
#include "itkCovariantVector.h"
#include <cstdint>
#include <functional>
#include <memory>
#include <utility>
#include <vector>

namespace obscura::kernels
{
struct RenderVolume;
struct RenderParameters;
struct RenderCamera;
} // namespace obscura::kernels

namespace obscura
{
using GradientImageType = itk::Image<itk::CovariantVector<float, 3>, 3>;

/** \brief A camera in physical (LPS) space with VTK's conventions (vtkCamera): parallelScale is half the view's
 * height in mm, viewAngle the vertical angle in degrees. */
struct Camera
{
  glm::dvec3 position{ 0, 0, 1 }, focalPoint{ 0 }, viewUp{ 0, 0, 1 };
  bool       parallel = true;
  double     parallelScale = 100.0;
  double     viewAngle = 30.0;

  /** A camera on the viewpoint sphere: looking at the volume centre from `direction`, far enough for the
   * bounding sphere to fill the view. viewUp is the sphere frame's w axis, or patient superior when usable. */
  static Camera
  LookingAt(const VolumeGeometry & geometry, const glm::dvec3 & direction, bool parallel);
};

enum class BlendMode
{
  Composite,
  MaximumIntensity
};

/** \brief Everything about how an image is made, apart from the volume and the camera. */
struct RenderSettings
{
  int        width = 512, height = 512;
  double     sampleDistance = 0.0; ///< mm; 0 means half the smallest voxel spacing
  BlendMode  blend = BlendMode::Composite;
  bool       shade = true; ///< Blinn-Phong on gradient normals (needs a gradient volume)
  double     ambient = 0.1, diffuse = 0.7, specular = 0.2, specularPower = 10.0; ///< Slicer's defaults
  glm::dvec3 background{ 0.0 };
  double     earlyTermination = 0.01; ///< stop a ray once its transparency is below this (thesis: 0.99 opacity)
  /** How an ambient volume A (ambient occlusion, obscurance) enters the image (kernels::AmbientMode's equations);
   * Only renders unshaded, whatever `shade` says. Unshaded images always use A k_i C (eq. 3.6). */
  using AmbientMode = kernels::AmbientMode;
  AmbientMode ambientMode = AmbientMode::Scale;
  double      ambientWeight = 0.5;
  double      ambientIntensity = 1.0;
  /** The thesis' low/high remapping of obscurance (sec. 5.5.1): A < low becomes 0, A > high becomes 1, values in
   * between keep their own value. low = 0, high = 1 leaves A as it is; low = high makes it binary. */
  double ambientLow = 0.0, ambientHigh = 1.0;

  /** Colour modulation by an offset volume D (thesis eqs. 7.3–7.4): every channel of the lit sample colour gets
   * + colorOffsetScale * D (clamped at 0). D is ΔD, or |ΔD|, in whatever unit the caller chose. */
  double colorOffsetScale = 0.0;

  /** Stippling (thesis eq. 7.6) on a normalised importance volume n in [0, 1]: a sample is white when n >= t or
   * f n >= r, black otherwise, where r in [0, 1) is a per-sample random number drawn from (seed, pixel, sample
   * index) by a counter-based generator, so the image is the same on every run and for any thread count. */
  double        stippleThreshold = 1.0, stippleDensity = 1.0;
  std::uint64_t stippleSeed = 1;

  /** Focus+context with a focus map (VolumeRenderer::SetFocusMask), composite blending only; Off renders as
   * without it. Uniform (every context voxel's opacity times a constant, today's mask focus) stays the caller's
   * opacity-modulation volume. Cutaway (importance-driven and view-dependent: Viola et al. 2004, Bruckner et al.
   * 2006) thins the context only where it hides the focus: on a pixel whose ray reaches the focus, the context in
   * front of the depth where the ray first samples it may accumulate at most contextOpacity (the sample crossing
   * that limit is thinned to it, the later ones in front vanish), so the context's first surfaces stay as a faint
   * shape cue over the focus. A sample is thinned by its context share 1 - kernels::FocusShare(w), w the focus
   * map interpolated trilinearly, so the cut's border is the map's smooth half-way surface. Outside the focus'
   * silhouette the limit rises smoothly to 1 over cutawayMargin, at the nearest silhouette pixel's depth
   * (FocusCutaway); context behind the focus and beyond the margin is left as it is, bit for bit.
   *
   * Chosen on ch2bet + AAL hippocampi (MR-Brain, white colours with FocusColorModulation, shaded, 256 x 256, framed
   * on the object; ObscuraFocusCutawayRealDataTest with OBSCURA_CUTAWAY_TABLE=1), focusCoverage over the six axis
   * views (min..max; contextCoverage 0.88..0.91 and fogLevel 0 in every row; the bar: >= 0.8, >= 0.5,
   * < 0.01):
   *   no focus+context                 0.000..0.003
   *   uniform 0.15                     0.000..0.033
   *   cutaway contextOpacity 0         0.907..0.949   (margin 0.02, 0.05, 0.1 alike: the margin is a look only)
   *   cutaway contextOpacity 0.15      0.885..0.925   (the default: a ghost of the cortex over the focus)
   *   cutaway contextOpacity 0.3       0.855..0.885
   * A margin of 0.02 leaves a hard rim, 0.1 a wide pale halo; 0.05 reads as a cut. */
  enum class FocusContext
  {
    Off,
    Cutaway
  };
  FocusContext focusContext = FocusContext::Off;
  double       contextOpacity = 0.15; ///< Cutaway: the most opacity the context in front of the focus keeps, [0, 1]
  double       cutawayMargin = 0.05;  ///< Cutaway: the funnel's width, a fraction of the image's smaller side, >= 0
  /** Depth cueing (kernels::DepthCue), composite blending only: a sample's colour darkens linearly with its view
   * depth, by up to depthCue at the far end of the cued depths; in [0, 1], 0 (the default) off. */
  double depthCue = 0.0;
  /** The cued depths (mm): from depthCentre's view depth - depthRadius to + depthRadius (a scene gives the shown
   * object's, so the cue runs from its front to its back); depthRadius 0: the volume's bounding sphere. */
  glm::dvec3 depthCentre{ 0.0 };
  double     depthRadius = 0.0;
};

/** \brief Direct volume rendering by ray casting (thesis sec. 2.3, eqs. 2.4–2.5).
 *
 * Front-to-back compositing of post-classified trilinear samples with early ray termination, Blinn-Phong shading
 * on gradient normals with a headlight, maximum-intensity projection, and the per-voxel hooks the illumination
 * chapters plug into: an ambient term that scales the ambient coefficient (ambient occlusion, obscurances), an
 * opacity multiplier and an RGB colour multiplier; per-slot classification of segments (SetSlots) and the cutaway
 * focus+context mode (RenderSettings::focusContext). Empty space is skipped with a block grid of value ranges that
 * the transfer function maps to zero opacity. Pixels are independent, so the image is the same for any number of
 * threads. The output is premultiplied RGBA composited over the background (alpha = 1 - transparency). */
class VolumeRenderer
{
public:
  void
  SetVolume(const VolumeType * volume);
  /** Needed when shading or when the transfer function has gradient opacity. */
  void
  SetGradient(const GradientImageType * gradient)
  {
    m_Gradient = gradient;
  }
  void
  SetClassification(const Classification & c);
  void
  SetAmbientVolume(const VolumeType * v)
  {
    m_Ambient = v;
  }
  void
  SetOpacityModulation(const VolumeType * v)
  {
    m_OpacityModulation = v;
  }
  void
  SetColorModulation(const RGBVolumeType * v)
  {
    m_ColorModulation = v;
  }
  /** Per-voxel colour offset D of RenderSettings::colorOffsetScale (eqs. 7.3–7.4). */
  void
  SetColorOffset(const VolumeType * v)
  {
    m_ColorOffset = v;
  }
  /** Normalised importance that drives stippling (eq. 7.6); when set, samples are drawn white or black. */
  void
  SetStippleVolume(const VolumeType * v)
  {
    m_Stipple = v;
  }

  /** Exploded view (thesis figs. 4.4-4.5): slab k lies between planes[k-1] and planes[k] (offsets in mm along
   * `axis` from the volume centre, ascending; slab 0 and the last are open) and is drawn displaced by
   * translations[k] mm along the axis (planes.size() + 1 of them, non-decreasing so slabs never overlap). A ray
   * visits the displaced slabs front to back and samples the volume at x - t_k axis inside slab k only. Empty
   * planes switch it off (the default): rendering is then exactly the plain path. Throws obscura::Error on sizes
   * that do not match, planes out of order or decreasing translations. */
  void
  SetExplosion(const glm::dvec3 & axis, const std::vector<double> & planes, const std::vector<double> & translations);

  /** The focus map and the object map of the focus measures (obscuraFocusMeasures.h): one byte per voxel of the
   * volume's grid in buffer order, non-zero inside (the object: voxels that are not background). Null clears a
   * map. Read by a Render that asks for measures, and the focus map by RenderSettings::FocusContext::Cutaway; the
   * vectors must outlive it. */
  void
  SetFocusMask(const std::vector<std::uint8_t> * mask)
  {
    m_FocusMask = mask;
  }
  void
  SetObjectMask(const std::vector<std::uint8_t> * mask)
  {
    m_ObjectMask = mask;
  }

  /** Per-slot classification (segment-wise transfer functions, thesis sec. 8.4.1.2, without the augmented
   * volume's border shells): `slots` holds one byte per voxel in buffer order (0 the context, s > 0 the s-th focus
   * segment) and a sample is classified by perSlot[s], s the slot of its nearest voxel (NearestVoxel(), the
   * visibility casters' rule), its intensity still interpolated from the plain volume. Gradient opacity, shading
   * and every other hook are unchanged; empty space is skipped only where every slot's classification is
   * transparent. Replaces SetClassification's while set; null clears it. The vector must outlive the renders.
   * Throws obscura::Error when no volume is set, the size is not the voxel count, perSlot has no entry for the
   * largest slot value or a classification is empty. */
  void
  SetSlots(const std::vector<std::uint8_t> * slots, std::vector<Classification> perSlot);

  /** Renders into rgba (width * height * 4 floats, row 0 at the top). */
  std::vector<float>
  Render(const Camera & camera, const RenderSettings & settings) const;
  /** Render(camera, settings) and, when `measures` is not null, the image-space focus measures of that very image
   * (FocusMeasures), exploded views included. The image is bit-identical to Render(camera, settings); with a null
   * `measures` nothing more is computed. Measures need composite blending (throws obscura::Error for MIP). */
  std::vector<float>
  Render(const Camera & camera, const RenderSettings & settings, FocusMeasures * measures) const;
  /** Renders one image per camera, in order, each to `frame(k, rgba)`: the images Render(cameras[k], settings) gives.
   * With a device (SetDevice), the volume, its hooks and the tables are uploaded once for all of them (a turntable). */
  void
  RenderSequence(const std::vector<Camera> & cameras, const RenderSettings & settings,
                 const std::function<void(int k, const std::vector<float> & rgba)> & frame) const;

  /** \brief Where Render runs. Every path runs the one render kernel (cuda/kernels/obscuraRenderKernel.h): on the
   * CPU threads (the default; ThreaderExecutor), or, when `device.kernels`, on the GPU or through the CPU-emulated
   * launch, which give the CPU's image bit for bit (on the GPU except with an opacity-modulation volume, whose
   * per-sample expm1/log1p are CUDA's: the kernel check states the bound), focus measures and sample count. The
   * cutaway's funnel (FocusCutaway::Build, a sequential distance transform) and the measures' silhouettes
   * (MaskSilhouette) and reduction are computed on the CPU. */
  void
  SetDevice(const DeviceChoice & device)
  {
    m_Device = device;
  }
  const DeviceChoice &
  GetDevice() const
  {
    return m_Device;
  }
  /** What ran the last render: GetDevice(), or the CPU with the one-line notice of why its kernel gave way. */
  const DeviceChoice &
  GetDeviceUsed() const
  {
    return m_DeviceUsed;
  }
  /** The render kernel's inputs for (camera, settings), as the device path builds them (whatever SetDevice holds):
   * calls `use` with views into buffers that live for the call, the cutaway's per-pixel limit and depth (null
   * without it) and the focus entry depths they were made from (FocusEntryKernel; null without it). What the kernel
   * check's test vectors record. */
  using KernelInspector =
    std::function<void(const kernels::RenderVolume &, const kernels::RenderParameters &, const kernels::RenderCamera &,
                       const double * cutLimit, const double * cutDepth, const double * entryDepths)>;
  void
  KernelInputs(const Camera & camera, const RenderSettings & settings, const KernelInspector & use) const;

  /** Samples taken by the last Render (for reports and benchmarks). */
  std::size_t
  LastSampleCount() const
  {
    return m_LastSamples;
  }

private:
  /** Render's work for a sequence of cameras (the inputs prepared once) on the render kernel, through the CPU
   * threads (ThreaderExecutor) or the device's launch; with `inspect`, hands over the kernel's inputs for cameras[0]
   * instead of rendering. */
  void
  RenderFrames(const std::vector<Camera> & cameras, const RenderSettings & settings, FocusMeasures * measures,
               const std::function<void(int, std::vector<float> &&)> & frame, const KernelInspector * inspect) const;
  /** The kernel's inputs for `settings` (obscuraRenderKernelJob.h); throws obscura::Error for inputs it cannot
   * render. */
  struct KernelJob;
  void
  PrepareKernelJob(const RenderSettings & settings, bool measures, KernelJob & job) const;
  /** Throws obscura::Error for a missing volume or transfer function, a stale slot or focus map, a bad size. */
  void
  CheckRenderInputs(const RenderSettings & settings) const;
  /** The classification tables (one per slot) for samples `step` apart, and the empty space they leave. */
  void
  AddKernelTables(double step, bool composite, KernelJob & job) const;
  /** The focus map's voxel box in continuous index space, a hair wider (lower corner, upper corner); empty (lower
   * above upper) without a focus voxel. */
  void
  FocusBox(double box[6]) const;
  /** What a classification leaves transparent: EmptySpaceMap's block distances and visible cells. */
  struct TransparentSpace
  {
    EmptySpaceMap::BlockDistances blocks;
    EmptySpaceMap::CellMask       cells;
  };
  struct TableLookup
  {
    const Classification *        cls;
    const std::vector<double> *   alpha; ///< per-step opacities
    Classification::ScalarIndexer index;
  };
  /** The TransparentSpace of every slot's table, united; cached, since a turntable's frames and a framing preview
   * share the classification of the image they lead to. */
  struct TransparentCache;
  std::shared_ptr<const TransparentSpace>
                                    Transparent(const std::vector<TableLookup> & tables) const;
  std::shared_ptr<TransparentCache> m_TransparentCache;

  glm::dvec3                        m_ExplosionAxis{ 0.0 };
  std::vector<double>               m_ExplosionPlanes, m_ExplosionTranslations;
  const VolumeType *                m_Volume = nullptr;
  const GradientImageType *         m_Gradient = nullptr;
  const VolumeType *                m_Ambient = nullptr;
  const VolumeType *                m_OpacityModulation = nullptr;
  const RGBVolumeType *             m_ColorModulation = nullptr;
  const VolumeType *                m_ColorOffset = nullptr;
  const VolumeType *                m_Stipple = nullptr;
  const std::vector<std::uint8_t> * m_FocusMask = nullptr;
  const std::vector<std::uint8_t> * m_ObjectMask = nullptr;
  const std::vector<std::uint8_t> * m_Slots = nullptr;
  std::vector<Classification>       m_SlotClassifications;
  VolumeGeometry                    m_Geometry;
  Classification                    m_Classification;
  EmptySpaceMap                     m_EmptySpace;
  DeviceChoice                      m_Device;
  mutable DeviceChoice              m_DeviceUsed;
  mutable std::size_t               m_LastSamples = 0;
};
} // namespace obscura
#endif
