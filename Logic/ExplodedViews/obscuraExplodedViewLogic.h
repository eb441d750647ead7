#ifndef obscuraExplodedViewLogic_h
#define obscuraExplodedViewLogic_h
#include "obscuraEntropyRate.h"
#include "obscuraSlabPartition.h"
#include "obscuraResults.h"
#include <vtkSmartPointer.h>
#include <functional>
#include <string>
#include <vector>

class vtkPlane;
class vtkPolyData;
class vtkTransform;

namespace obscura
{
/** How the slabs are found: cutting top-down at the largest information gain, or merging bottom-up the slices of
 * largest normalised mutual information (thesis sec. 4.3). */
enum class SlabStrategy
{
  TopDown,
  BottomUp
};
/** The strategy as a user writes it: top-down | bottom-up; throws obscura::Error naming `origin`. */
SlabStrategy
ParseSlabStrategy(const std::string & text, const std::string & origin);
/** The name ParseSlabStrategy reads ("top-down", "bottom-up"). */
std::string
SlabStrategyName(SlabStrategy strategy);

/** \brief The slabs of an exploded view (thesis ch. 4) in physical terms: what a host needs to cut and move.
 * Offsets are mm along `axis` from the volume centre; slab i spans [start[i], end[i]). */
struct SlabTable
{
  glm::dvec3                 axis{ 0, 0, 1 };
  glm::dvec3                 centre{ 0.0 }; ///< the volume centre the offsets are measured from
  SlabStrategy               strategy = SlabStrategy::TopDown;
  std::vector<double>        start, end; ///< offsets of each slab's faces
  std::vector<int>           firstSlice, sliceCount;
  std::vector<std::uint64_t> voxels;        ///< counted (masked) voxels per slab
  std::vector<double>        translation;   ///< displacement along the axis in the exploded view (mm)
  std::vector<double>        boundaryScore; ///< per inner plane: gain (top-down) or NMI (bottom-up)
  int
  Slabs() const
  {
    return static_cast<int>(start.size());
  }
  /** The inner cutting planes (offsets), ascending. */
  std::vector<double>
  Planes() const
  {
    return std::vector<double>(start.begin() + 1, start.end());
  }
};

/** Builds the table from a partition of a grid; slab k is displaced by gap * (k - (K - 1) / 2), so the explosion
 * keeps its centre. */
SlabTable
MakeSlabTable(const SlabGrid & grid, const SlabPartition & partition, SlabStrategy strategy, double gap);

/** One vtkPlane per inner cutting plane (origin on the axis through the volume centre, normal = axis). */
std::vector<vtkSmartPointer<vtkPlane>>
CuttingPlanes(const SlabTable & table);
/** One vtkTransform per slab: the translation that explodes it. */
std::vector<vtkSmartPointer<vtkTransform>>
SlabTransforms(const SlabTable & table);
/** The inner cutting planes as square quads of side `size` mm (centred on the axis), with cell data "Boundary"
 * (index), "Offset" (mm) and "Score" (gain or NMI). */
vtkSmartPointer<vtkPolyData>
CuttingPlanesToPolyData(const SlabTable & table, double size);

/** \brief One exploded-view run as a host asks for it. */
struct ExplodedViewJob
{
  std::string           volume, series, mask, labels;
  SlabStrategy          strategy = SlabStrategy::TopDown;
  int                   slabs = 4;
  double                threshold = 0.0; ///< top-down: minimum gain of a cut; bottom-up: minimum NMI of a merge
  int                   viewpoints = 42;
  EntropyRateParameters entropy;
  double      gap = 0.0; ///< mm between displaced slabs in the render; 0: a tenth of the volume's bounding radius
  std::string transferFunction = "MR-Brain";
  int         width = 512, height = 512;
  std::string slabTable, planes, render, viewpointTable, viewpointSphere;
};

/** \brief The in-memory result: the entropy rate of every viewpoint and the slab table along the best one. */
struct ExplodedView
{
  EntropyRateEstimator::SphereRates rates;
  SlabTable                         table;
  std::uint64_t                     countedVoxels = 0; ///< voxels that entered the slab histograms
};
/** Most structured view and slab partition of a volume (optionally restricted to the selected labels), with the
 * job's strategy, slab count, threshold, viewpoints, entropy-rate parameters and gap; paths in it are ignored. */
ExplodedView
ComputeExplodedView(const VolumeType * volume, const LabelMapType * labels,
                    const std::vector<unsigned short> & selection, const ExplodedViewJob & settings);

/** Runs the job (most structured view, slab partition, outputs written atomically; a failure removes what this
 * run wrote). Returns axis, bestViewpoint, entropyRate, slabCount (and viewpointsEvaluated, countedVoxels). */
NamedResults
RunExplodedView(const ExplodedViewJob & job, const StageProgress & progress = {});
} // namespace obscura
#endif
