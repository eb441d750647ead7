// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraExplodedViewLogic_h
#define obscuraExplodedViewLogic_h
#include "obscuraEntropyRate.h"
#include "obscuraEnumNames.h"
#include "obscuraFocusMeasures.h"
#include "obscuraFraming.h"
#include "obscuraSlabPartition.h"
#include "obscuraResults.h"
#include "obscuraSegmentation.h"
#include "obscuraTransferFunction.h"
#include <vtkSmartPointer.h>
#include <functional>
#include <string>
#include <utility>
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
template <>
struct EnumNames<SlabStrategy>
{
  static constexpr EnumName<SlabStrategy> entries[] = { { SlabStrategy::TopDown, "top-down" },
                                                        { SlabStrategy::BottomUp, "bottom-up" } };
};
/** ParseEnum<SlabStrategy>(text, origin, "strategy") and NameOf(strategy), for the session reader. */
SlabStrategy
ParseSlabStrategy(const std::string & text, const std::string & origin);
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
  /** With a mask: the factor on the context's opacity in the focus render, in (0, 1]; 0 chooses it (see
   * RenderExplodedFocus()). */
  double      contextOpacity = 0.0;
  glm::dvec3  background{ 0.0 }; ///< the render's background colour
  std::string slabTable, planes, render, viewpointTable, viewpointSphere;
  std::string coverageMap; ///< with a mask and a render: the focus measures' coverage map (PNG)
  /** The entropy-rate counting's device (default the CPU): dense block spaces (N^L up to 2^22, the thesis' 32^3)
   * run the CUDA probe, larger ones the CPU. */
  DeviceChoice device;
};

/** \brief The in-memory result: the entropy rate of every viewpoint and the slab table along the best one. */
struct ExplodedView
{
  EntropyRateEstimator::SphereRates rates;
  SlabTable                         table;
  std::uint64_t                     countedVoxels = 0; ///< voxels that entered the slab histograms
};
/** Most structured view and slab partition of a volume (optionally restricted to the selected labels), with the
 * job's strategy, slab count, threshold, viewpoints, entropy-rate parameters and gap; paths in it are ignored.
 *
 * With labels the slabs open the focus: the grid covers the selected voxels' region (ResampleAlongAxis()) and every
 * inner cutting plane is a crossing boundary (CrossingBoundaries()), a plane with focus voxels on both faces, so
 * each cut face shows a section of the focus; the outer slabs stay open and hold the rest of the volume. Top-down
 * makes its cuts of largest gain among those planes; bottom-up first merges the slabs on the two sides of a gap in
 * the focus. A focus of fewer slices than slabs gives fewer slabs (one slice: one slab, no plane). */

ExplodedView
ComputeExplodedView(const VolumeType * volume, const LabelMapType * labels,
                    const std::vector<unsigned short> & selection, const ExplodedViewJob & settings);

/** The focus map of the focus measures: 1 where a voxel's label is in `selection`, else 0 (buffer order). */
std::vector<std::uint8_t>
SelectedVoxels(const LabelMapType * labels, const std::vector<unsigned short> & selection);

/** The box an exploded view occupies: `box` swept along the table's axis by its smallest and largest translation
 * (every slab moves by one in between, so the box of the moved slabs lies inside). */
PhysicalBox
ExplodedBounds(const PhysicalBox & box, const SlabTable & table);

/** \brief The direction (towards the camera) a focus exploded view is seen from: `side` made perpendicular to the
 * axis, tilted by `elevation` degrees towards +axis, so the upper cut face of every slab faces the camera across
 * the gap above it. A side along the axis (or zero) is replaced by the axis frame's u. */
glm::dvec3
ExplodedViewDirection(const glm::dvec3 & axis, const glm::dvec3 & side, double elevation);

/** Elevation (degrees) of the focus exploded view above the cutting planes: oblique enough to see into the gaps,
 * low enough that the slabs above do not hide the faces below (at the default gap). */
constexpr double kExplodedElevation = 30.0;
/** The focus coverage the automatic context opacity aims at: the focus shows on at least half its pixels. */
constexpr double kExplodedCoverageTarget = 0.5;
/** Factors the automatic context opacity tries: 1, 1/4, ..., 4^-(steps - 1). */
constexpr int kExplodedContextSteps = 8;

/** \brief The context in front of the focus: 1 on every voxel that is not focus and that a parallel `camera`
 * (width x height pixels, as VolumeRenderer casts them) sees in front of a focus voxel, in the exploded geometry of
 * `slabs` (a voxel is drawn moved by its slab's translation; no planes: not exploded).
 *
 * Image-space, as importance-driven volume rendering (Viola et al. 2004, cited in thesis ch. 2) finds what occludes
 * the important object: every focus voxel is splatted, at its moved centre, over the pixels within its cell's
 * half diagonal, keeping per pixel the farthest focus depth; a context voxel is in front when its moved centre
 * projects onto a pixel whose focus depth lies beyond its own depth. Each voxel is decided on its own, so the map
 * is the same for any thread count. The farthest focus depth is the one compared, so context between two parts of
 * the focus along a ray (a section on each of two slabs) counts as in front too. Throws obscura::Error for a
 * perspective camera, a bad image size or a focus map of the wrong size. */
std::vector<std::uint8_t>
ContextInFrontOfFocus(const VolumeGeometry & geometry, const std::vector<std::uint8_t> & focus, const SlabTable & slabs,
                      const Camera & camera, int width, int height);

/** \brief An opacity modulation (VolumeRenderer::SetOpacityModulation()): `factor` on the voxels `thinned` marks
 * (one byte per voxel, buffer order), 1 elsewhere. Throws obscura::Error for a factor outside (0, 1] or a map of the
 * wrong size. */
VolumeType::Pointer
ContextOpacityModulation(const VolumeType * volume, const std::vector<std::uint8_t> & thinned, double factor);

/** The image size the automatic context opacity is searched on: half the width and height (at least 1). */
std::pair<int, int>
ExplodedSearchGrid(int width, int height);

/** \brief A focus exploded render and its measures. */
struct ExplodedFocusRender
{
  std::vector<float> image; ///< RGBA, row 0 at the top
  FocusMeasures      measures;
  Camera             camera;
  double             contextOpacity = 1.0; ///< the factor used
  int                renders = 0;          ///< renders made, the search's included
};

/** \brief Renders the exploded view of a masked volume with its focus in colour (thesis fig. 8.7 on the cut faces).
 *
 * Colours: WhiteColors(tf) with FocusColorModulation(): each focus segment in its colour from `table`
 * (FocusSegmentColors(), distinct), the rest a grey ramp of its intensity. Measures: the focus map is the selected
 * voxels, the object map DetectBackground()'s object. Framing: FramingCamera() on the box of the object's visible
 * voxels swept by the slabs' translations (ExplodedBounds()), from ExplodedViewDirection() with the side from the
 * object's centre towards the focus' centre (where the least context lies in front of it) at kExplodedElevation.
 * Context opacity: the factor scales the opacity of the context in front of the focus only
 * (ContextInFrontOfFocus()), so the brain around and behind it keeps its opacity and shape; `contextOpacity` in
 * (0, 1] is used as given, 0 tries 1, 1/4, 1/16, ..., 4^-7 and keeps the first whose focusCoverage reaches
 * kExplodedCoverageTarget (the cut faces alone first; the last factor when none does), so the context is thinned
 * only as much as the focus needs. The search renders on ExplodedSearchGrid() (a quarter of the pixels); the factor
 * found is then rendered at full size, and while that image falls short the next factors are tried at full size, so
 * the returned measures (of the returned image) reach the target whenever a factor does. Unshaded, as the plain
 * exploded render. `objectMap`: the volume's object (obscuraBackground.h) when the caller has it; else detected. */
ExplodedFocusRender
RenderExplodedFocus(const VolumeType * volume, const LabelMapType * labels,
                    const std::vector<unsigned short> & selection, const LabelTable & table,
                    const TransferFunction & tf, const SlabTable & slabs, int width, int height,
                    double contextOpacity = 0.0, const std::vector<std::uint8_t> * objectMap = nullptr,
                    const glm::dvec3 & background = glm::dvec3(0.0));

/** Runs the job (most structured view, slab partition, outputs written atomically; a failure removes what this
 * run wrote). Returns axis, bestViewpoint, entropyRate, slabCount (and viewpointsEvaluated, countedVoxels); with a
 * mask and a render also the focus measures focusCoverage, focusImageShare, contextCoverage, fogLevel and the
 * contextOpacity used. */
NamedResults
RunExplodedView(const ExplodedViewJob & job, const StageProgress & progress = {});
} // namespace obscura
#endif
