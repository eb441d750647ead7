// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraTransferFunctionDesignLogic_h
#define obscuraTransferFunctionDesignLogic_h
#include "obscuraCudaDevice.h"
#include "obscuraFilterDevice.h"
#include "obscuraBackground.h"
#include "obscuraResults.h"
#include "obscuraSegmentation.h"
#include "obscuraTransferFunction.h"
#include "obscuraTransferFunctionOptimizer.h"
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace obscura
{
/** The importance of one segment (a name or label value of the mask; "*": every voxel outside the listed ones). */
struct SegmentImportance
{
  std::string segment;
  double      weight = 1.0;
};
/** The importance of intensity ranges: bin centres in [low, high] get the weight of the first range holding them,
 * the other bins `rest`. */
struct IntensityImportance
{
  struct Range
  {
    double low = 0.0, high = 0.0, weight = 1.0;
  };
  std::vector<Range> ranges;
  double             rest = 1.0;
};

/** The segment importance as a user writes it, "Hippocampus_L=1,Hippocampus_R=1,*=0.2" (names or values; weight 1
 * if none); throws obscura::Error naming `origin` for a weight that is not a number >= 0. */
std::vector<SegmentImportance>
ParseSegmentImportance(const std::string & text, const std::string & origin);
/** The intensity importance as a user writes it, "lo:hi=w,...,*=w"; throws obscura::Error naming `origin`. */
IntensityImportance
ParseIntensityImportance(const std::string & text, const std::string & origin);

/** \brief One automatic transfer-function design (thesis ch. 8, M. Ruiz 2011) as a host asks for it. Lengths in mm.
 * \sa CheckDesignJob, PrepareDesign, RunTransferFunctionDesign */
struct TransferFunctionDesignJob
{
  std::string               volume, series, output;
  std::vector<TargetFactor> target{
    TargetFactor::Occurrence
  };                ///< product of factors (ParseTarget: "occurrence*gradient")
  std::string mask; ///< label map or .seg.nrrd
  std::vector<SegmentImportance>
                      segments; ///< per listed segment of the mask, and "*" for the rest (ParseSegmentImportance)
  IntensityImportance intensityImportance; ///< per intensity range (ParseIntensityImportance)
  DivergenceKind      divergence = DivergenceKind::Global;
  int                 viewpoint = 0; ///< for viewpoint (VID)
  GradientModel       gradient =
    GradientModel::Thesis; ///< thesis (eqs. 8.16-8.26) or exact (occlusion included, one more cast)
  double      beta = 0.0;
  int         viewpoints = 6;   ///< 6, 12, 20, 42, 162, 642
  int         bins = 0;         ///< 0: the data's own levels if at most 4096 (else 256); 2D: 0 means 256
  int         gradientBins = 0; ///< > 1: 2D bins intensity x gradient magnitude
  double      threshold = 0.001;
  int         maxIterations = 100;
  std::string initialTransferFunction; ///< .vp.json or preset; empty: the linear ramp
  std::string color; ///< colour from this preset or .vp.json; empty: focus+context colours with a mask, else the
                     ///< appearance's (initial, else `appearance`) or grey
  /** Preset or .vp.json whose shading, lighting, interpolation and gradient opacity (and colour, see `color`) the
   * written function keeps when neither initialTransferFunction nor color is given (the scene's preset); it is
   * also the render the opacity scale is made as legible as (LegibleOpacityScale). */
  std::string appearance;
  std::string report;          ///< folder for CSV and plots
  std::string augmentedVolume; ///< with a mask: the volume with the slot offset added (what the TF maps)
  std::string slotMap;         ///< with a mask: label map of slots, 0 context, s the s-th listed segment
  double      raySpacing = 0.0, sampleDistance = 0.0; ///< mm; 0: the smallest voxel spacing
  /** The background (see BackgroundBins): unset detects it (DetectBackground), a range is the user's override
   * (ParseIntensityRange: "lo:hi", or "none", the empty range, for no background). */
  std::optional<IntensityRange> background;
  /** The focus' share of the target in (0, 1), solved for (see FocusWeight); unset keeps the importances. */
  std::optional<double> focusShare;
  /** k of ScaleOpacities on the written opacities: 0 chooses it (LegibleOpacityScale, with an appearance), 1 writes
   * the design as optimised (the legibility scale can cost the focus most of its share: see focusShareScaled). */
  double opacityScale = 0.0;
  /** Where the per-bin casts run (`--device`): the CPU blocks, or the bin visibility kernel (coverage and occlusion
   * within its fixed-point bound of the CPU's; the design may then stop an iteration apart). */
  DeviceChoice device;
};

/** \brief A prepared design problem (thesis sec. 8.4.1): volume, bins, slots, target and the objective, for the
 * module, tests and benchmarks. Slot 0 is the context (`*`), slot s > 0 the s-th listed segment.
 * \sa PrepareDesign, OptimiseDesign */
struct TransferFunctionDesign
{
  VolumeType::Pointer         volume, gradient;
  std::vector<std::uint8_t>   slots;
  std::vector<std::string>    slotNames{ "*" };
  std::vector<double>         slotImportance{ 1.0 };
  double                      minimum = 0.0, maximum = 1.0;
  bool                        ownLevels = false; ///< bins are the data's own intensity levels
  BinLayout                   layout;
  BinStatistics               stats;
  std::vector<double>         importance, target;
  Background                  background; ///< the object map and the background range (job.background)
  std::vector<std::uint8_t>   pinned;     ///< per bin: 1 = background, zero importance and opacity throughout
  std::vector<std::uint8_t>   sampled;    ///< per bin: 1 = a sample of the viewpoints falls in it (else no target)
  std::vector<std::uint8_t>   focus;      ///< per bin: 1 = focus (FocusBins); empty without a focus
  std::vector<unsigned short> selection;  ///< the label of slot s > 0 is selection[s - 1]
  LabelTable                  table;      ///< the mask's table (segment colours)
  double                      focusWeight = 1.0; ///< w_f / w_c solved for job.focusShare (1 when not asked)
  BinVisibilityRayCaster      caster;
  TransferFunctionObjective   objective;
  std::vector<glm::dvec3>     directions;
  /// volume, gradient and slots on the device for every cast of the design (the caster's device context)
  DeviceKeep keptVolume, keptGradient, keptSlots;

  TransferFunctionDesign() = default;
  TransferFunctionDesign(const TransferFunctionDesign &) = delete;
  TransferFunctionDesign &
  operator=(const TransferFunctionDesign &) = delete;
};

/** \brief The background bins (the background is not a tissue): 1 for each bin of the context slot
 * (slot 0) whose intensity centre lies in `background`, or whose interval holds all of it (a range narrower than
 * a bin, such as air at one value in coarse bins), else 0 (none for an empty range).
 *
 * The rule of a design: these bins get zero importance (no target mass, whatever the target's factors), start at
 * zero opacity and are pinned there by the optimiser (TransferFunctionOptimizer::Options::pinned), so the written
 * function gives them 0 and the final distribution p gives them exactly 0. Bins are pinned by intensity, not by
 * voxel: a transfer function cannot tell the air around the head from dark voxels of the same value inside it,
 * which are therefore transparent too. Focus slots (s > 0) are never pinned: a segment's own voxels are what the
 * user asked to see, whatever their value. */
std::vector<std::uint8_t>
BackgroundBins(const BinLayout & layout, const IntensityRange & background);

/** \brief The focus bins: with a mask, every bin of a listed segment with importance > 0 (slots s > 0); without
 * one, the bins whose intensity centre lies in an intensity-importance range weighted above the rest. Empty when
 * there is no focus (no mask and no range above the rest). */
std::vector<std::uint8_t>
FocusBins(const BinLayout & layout, const std::vector<double> & slotImportance, const IntensityImportance & intensity);

/** Smallest focus (in voxels) a focus share is solved for: 3x3x3, the smallest block with a voxel whose every
 * trilinear sample has it as nearest voxel; a smaller focus is sampled only in mixture with its context. */
constexpr double kMinimumFocusVoxels = 27.0;

/** \brief The focus-share solve: the ratio w_f / w_c = s C / ((1 - s) F) of the weight of the
 * focus bins to that of the context bins that gives the focus the share `share` of all target mass, F and C being
 * the target masses of focus and context before it. One common factor per group keeps the target's shape within
 * the focus and within the context: explicit importances (--segments Name=w) keep their ratios, and focusShare
 * rescales their common factor. Throws obscura::Error("focusShare", ...) for a share outside (0, 1) (1 leaves
 * the context no target mass, so it would vanish; 0 the focus), or F or C not > 0. */
double
FocusWeight(double focusMass, double contextMass, double share);

/** Share of a distribution (target q or visibility p) on the bins where `bins` is 1. */
double
BinShare(const std::vector<std::uint8_t> & bins, const std::vector<double> & p);

/** Opacities of a k times longer unit step: 1 - (1 - alpha)^k (the opacity correction), 0 kept at 0 and capped at
 * kMaximumOpacity; k = 1 returns alpha as it is. */
std::vector<double>
ScaleOpacities(const std::vector<double> & alpha, double k);

/** Top of the default linear ramp, per sample step: transparent enough (100 samples of the brightest tissue keep
 * 0.95^100 = 0.6% of the light) that deep structures start visible. Neither gradient can uncover a structure
 * that starts hidden: its visibility p_b, and so its pull on D, is multiplicative in p_b and vanishes with it. */
constexpr double kRampMaximumOpacity = 0.05;
/** Viewpoint sets: 6 (the axes), 20 (icosahedron face centres), 12, 42, 162, 642 (subdivided icosahedron). */
std::vector<glm::dvec3>
DesignViewpoints(int count);
/** Throws obscura::Error naming the parameter for a job number out of its range (beta, threshold, iterations,
 * bins, viewpoint, spacings, focus share, opacity scale) or segment importance without a mask: the checks that
 * need no volume, run first by PrepareDesign and RunTransferFunctionDesign. */
void
CheckDesignJob(const TransferFunctionDesignJob & job);
/** Loads and prepares everything but the optimisation (thesis sec. 8.4.1) (the volume is read unless `volume` is given;
 * the mask is read from job.mask unless `segmentation` is given, job.mask then only naming it in messages). The
 * importance is 0 on the background bins (BackgroundBins) and on bins no sample of the viewpoints falls in (at this ray
 * spacing and sample distance they can never be seen, like an empty bin); the focus share, if asked, is solved
 * on what remains. */
std::unique_ptr<TransferFunctionDesign>
PrepareDesign(const TransferFunctionDesignJob & job, VolumeType::Pointer volume = nullptr,
              const Segmentation * segmentation = nullptr);
/** Per-step opacity per bin from a transfer function (scalar x gradient opacity at the bin centres, corrected from
 * its unit distance to the sample distance), or the linear ramp 0..kRampMaximumOpacity over the intensity range
 * when `tf` is null. */
std::vector<double>
InitialOpacities(const TransferFunctionDesign & d, const TransferFunction * tf);
/** The volume property for an opacity vector (`colour` gives everything else: colours, shading, lighting,
 * interpolation and, for 1D bins, gradient opacity): one scalar-opacity point per bin centre (on the augmented axis
 * with slots), unit distance = sample distance; 2D bins are written as the best separable scalar x gradient opacity. */
TransferFunction
DesignedTransferFunction(const TransferFunctionDesign & d, const std::vector<double> & alpha,
                         const TransferFunction & colour);
/** \brief An optimised design: the starting opacities, the optimiser's result and the transfer function it gives. */
struct DesignResult
{
  std::vector<double>               alpha0;
  TransferFunctionOptimizer::Result result;
  TransferFunction                  transferFunction;
};
/** Optimises a prepared design from `initial` (null: the linear ramp) with the job's threshold and iteration cap,
 * the background bins starting at 0 and pinned there; `colour` gives the written function's colours. */
DesignResult
OptimiseDesign(TransferFunctionDesign & d, const TransferFunctionDesignJob & job, const TransferFunction * initial,
               const TransferFunction & colour, const StageProgress & progress = {});
/** With a mask: the volume the designed transfer function maps (value + slot x intensity span, thesis sec. 8.4.1.2). */
VolumeType::Pointer
AugmentedVolume(const TransferFunctionDesign & d);
/** The function a design writes for opacities `alpha`: DesignedTransferFunction on `appearance`, with a mask and
 * `focusColours` the focus+context colours of fig. 8.7 (FocusContextColors: each focus segment the colour of its
 * label table entry, distinct; the context a grey ramp). */
TransferFunction
WrittenTransferFunction(const TransferFunctionDesign & d, const std::vector<double> & alpha,
                        const TransferFunction & appearance, bool focusColours);
/** Slot per voxel (0 context, s the s-th listed segment) on the volume's grid, for a renderer that classifies per
 * slot; null without a mask. */
LabelMapType::Pointer
SlotMap(const TransferFunctionDesign & d);

/** Mean luminance over the object the opacity scale asks the design's render to reach, as a fraction of the
 * appearance's render: the acceptance bar (0.7, see the README) with a margin for other image sizes and views. */
constexpr double kLegibleLuminanceRatio = 0.75;
/** Largest opacity scale searched. */
constexpr double kMaximumOpacityScale = 256.0;
/** \brief The overall opacity level of a design. \sa LegibleOpacityScale */
struct OpacityScale
{
  double scale = 1.0;           ///< k of ScaleOpacities
  double luminance = 0.0;       ///< mean Rec. 709 luminance of the design's render over the object's silhouette
  double presetLuminance = 0.0; ///< the same for the appearance's render of the plain volume
  int    renders = 0;
};
/** \brief The smallest opacity scale k >= 1 (ScaleOpacities) whose render is as legible as the appearance's.
 *
 * Both are rendered shaded as their functions say, 128 x 128, parallel, framed on the object (the background
 * detection's object map) from `direction`, with the plain volume's gradient: the appearance on the plain volume,
 * the design on the augmented volume with a mask (segment borders mix slots there, harmless for a mean). The
 * luminance is averaged over the object's silhouette (FocusMeasures' coverage map: the pixels whose ray crosses
 * an object voxel). k = 1 when the design's render already reaches kLegibleLuminanceRatio of the appearance's;
 * else k doubles until it does (at most kMaximumOpacityScale), then a bisection on log k narrows it to 5%. */
OpacityScale
LegibleOpacityScale(const TransferFunctionDesign & d, const std::vector<double> & alpha,
                    const TransferFunction & appearance, bool focusColours, const glm::dvec3 & direction);

/** Share of the visibility distribution p per slot. */
std::vector<double>
SlotShares(const TransferFunctionDesign & d, const std::vector<double> & p);

/** What a run returns: the scalar results and the series a report plots (Widgets draws them). */
struct TransferFunctionDesignOutcome
{
  NamedResults                                      results;
  std::vector<TransferFunctionOptimizer::Iteration> history;
  std::vector<double>                               target, initial, final;
};
/** Runs the job (progress gets a stage name and the fraction done within it): optimises, writes the volume property
 * (and the report, the augmented volume) atomically. The report folder gets objective.csv, distributions.csv,
 * segments.csv and opacities.csv. Results: divergence, initialDivergence, objective, iterations, converged, stopReason,
 * bins, visibleEnergyFraction, seconds and, with a mask, segmentVisibilityShare, initialSegmentVisibilityShare,
 * segmentVoxelShare (all listed segments together); backgroundRange ("lo:hi" or "none"), backgroundVoxelShare (the
 * voxels in the pinned bins); with a focus focusShareTarget, initialFocusShare, focusShareReached (of the final p)
 * and focusShareAsked with job.focusShare; opacityScale and, with an appearance (initial, color or appearance),
 * luminance and presetLuminance; finalDivergenceScaled and, with a focus, focusShareScaled: the divergence and the
 * focus' share at the written, scaled opacities (the scale trades the design's distribution for legibility). */
TransferFunctionDesignOutcome
RunTransferFunctionDesign(const TransferFunctionDesignJob & job, const StageProgress & progress = {});
} // namespace obscura
#endif
