#ifndef obscuraTransferFunctionDesignLogic_h
#define obscuraTransferFunctionDesignLogic_h
#include "obscuraResults.h"
#include "obscuraSegmentation.h"
#include "obscuraTransferFunction.h"
#include "obscuraTransferFunctionOptimizer.h"
#include <functional>
#include <memory>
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

/** The divergence as a user writes it: global | viewpoint | euclidean; throws obscura::Error naming `origin`. */
DivergenceKind
ParseDivergence(const std::string & text, const std::string & origin);
/** The gradient model as a user writes it: thesis | exact; throws obscura::Error naming `origin`. */
GradientModel
ParseGradientModel(const std::string & text, const std::string & origin);

/** \brief One automatic transfer-function design (thesis ch. 8) as a host asks for it. */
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
  std::string color;                   ///< colour from this preset or .vp.json; empty: the initial one or grey
  std::string report;                  ///< folder for CSV and plots
  std::string augmentedVolume;         ///< with a mask: the volume with the slot offset added (what the TF maps)
  double      raySpacing = 0.0, sampleDistance = 0.0; ///< mm; 0: the smallest voxel spacing
};

/** \brief A prepared design problem: volume, bins, slots, target and the objective, for the module, tests and
 * benchmarks. Slot 0 is the context (`*`), slot s > 0 the s-th listed segment. */
struct TransferFunctionDesign
{
  VolumeType::Pointer       volume, gradient;
  std::vector<std::uint8_t> slots;
  std::vector<std::string>  slotNames{ "*" };
  std::vector<double>       slotImportance{ 1.0 };
  double                    minimum = 0.0, maximum = 1.0;
  bool                      ownLevels = false; ///< bins are the data's own intensity levels
  BinLayout                 layout;
  BinStatistics             stats;
  std::vector<double>       importance, target;
  BinVisibilityRayCaster    caster;
  TransferFunctionObjective objective;
  std::vector<glm::dvec3>   directions;

  TransferFunctionDesign() = default;
  TransferFunctionDesign(const TransferFunctionDesign &) = delete;
  TransferFunctionDesign &
  operator=(const TransferFunctionDesign &) = delete;
};

/** Top of the default linear ramp, per sample step: transparent enough (100 samples of the brightest tissue keep
 * 0.95^100 = 0.6% of the light) that deep structures start visible. Neither gradient can uncover a structure
 * that starts hidden: its visibility p_b, and so its pull on D, is multiplicative in p_b and vanishes with it. */
constexpr double kRampMaximumOpacity = 0.05;
/** Viewpoint sets: 6 (the axes), 20 (icosahedron face centres), 12, 42, 162, 642 (subdivided icosahedron). */
std::vector<glm::dvec3>
DesignViewpoints(int count);
/** Loads and prepares everything but the optimisation (the volume is read unless `volume` is given; the mask is
 * read from job.mask unless `segmentation` is given, job.mask then only naming it in messages). */
std::unique_ptr<TransferFunctionDesign>
PrepareDesign(const TransferFunctionDesignJob & job, VolumeType::Pointer volume = nullptr,
              const Segmentation * segmentation = nullptr);
/** Per-step opacity per bin from a transfer function (scalar x gradient opacity at the bin centres, corrected from
 * its unit distance to the sample distance), or the linear ramp 0..kRampMaximumOpacity over the intensity range
 * when `tf` is null. */
std::vector<double>
InitialOpacities(const TransferFunctionDesign & d, const TransferFunction * tf);
/** The volume property for an opacity vector: one scalar-opacity point per bin centre (on the augmented axis with
 * slots), unit distance = sample distance; 2D bins are written as the best separable scalar x gradient opacity. */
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
/** Optimises a prepared design from `initial` (null: the linear ramp) with the job's threshold and iteration cap;
 * `colour` gives the written function's colours. */
DesignResult
OptimiseDesign(TransferFunctionDesign & d, const TransferFunctionDesignJob & job, const TransferFunction * initial,
               const TransferFunction & colour, const StageProgress & progress = {});
/** With a mask: the volume the designed transfer function maps (value + slot x intensity span, thesis sec. 8.4.1.2). */
VolumeType::Pointer
AugmentedVolume(const TransferFunctionDesign & d);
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
 * segmentVoxelShare (all listed segments together). */
TransferFunctionDesignOutcome
RunTransferFunctionDesign(const TransferFunctionDesignJob & job, const StageProgress & progress = {});
} // namespace obscura
#endif
