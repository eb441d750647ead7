// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraSlabPartition_h
#define obscuraSlabPartition_h
#include "obscuraImageTypes.h"
#include "obscuraRayGeometry.h"
#include <cstdint>
#include <vector>

namespace obscura
{
/** \brief A volume (or a masked region of it) resampled on a grid aligned with an axis and quantised to N bins:
 * the slices that slab partitioning works on (thesis sec. 4.5).
 *
 * Slice k is the plane at offset Offset(k) mm along the axis from the volume centre; its pixels are a square grid
 * of `spacing` on the frame (u, w) of the axis. The grid is centred on the region (the volume's box, or the box of
 * the masked voxels) and covers it, so for an axis along a volume axis the grid points are the voxel centres and
 * the resampled slices are the volume's own slices. A pixel is `Excluded()` when its point lies outside the volume
 * or, with a mask, when its nearest voxel is not selected: excluded pixels enter no histogram. */
struct SlabGrid
{
  glm::dvec3 axis{ 0, 0, 1 }, u{ 1, 0, 0 }, w{ 0, 1, 0 };
  glm::dvec3 volumeCentre{ 0.0 };
  double     spacing = 1.0;
  double     firstOffset = 0.0; ///< offset of slice 0's centre along the axis from the volume centre (mm)
  int        nu = 0, nw = 0, slices = 0, bins = 0;
  double     intensityMin = 0.0, intensityMax = 0.0;
  std::vector<std::uint8_t> symbols; ///< slices * nu * nw, u fastest; Excluded() marks pixels that do not count

  std::uint8_t
  Excluded() const
  {
    return static_cast<std::uint8_t>(bins);
  }
  std::size_t
  PixelsPerSlice() const
  {
    return std::size_t(nu) * nw;
  }
  const std::uint8_t *
  Slice(int k) const
  {
    return symbols.data() + std::size_t(k) * PixelsPerSlice();
  }
  double
  Offset(int k) const
  {
    return firstOffset + k * spacing;
  }
  /** The plane between slices k - 1 and k (k = 0: the grid's lower face). */
  double
  BoundaryOffset(int k) const
  {
    return firstOffset + (k - 0.5) * spacing;
  }
};

/** \brief Resamples along `axis` (trilinear, obscuraRayGeometry's stencil) and quantises to `bins` in [2, 255] over
 * the intensity range of the counted voxels. spacing 0 means the smallest voxel spacing. With `labels` (on the
 * volume's grid) only voxels whose label is selected count (empty selection: every non-zero label). Slices run in
 * parallel; each pixel is computed on its own, so the grid is the same for any thread count. Throws
 * obscura::Error for a bad bin count or a mask that selects nothing. */
SlabGrid
ResampleAlongAxis(const VolumeType * volume, const glm::dvec3 & axis, int bins, double spacing = 0.0,
                  const LabelMapType * labels = nullptr, const std::vector<unsigned short> & selection = {});

/** Per-slice intensity histograms (bins counts per slice, counted pixels only). */
std::vector<std::uint64_t>
SliceHistograms(const SlabGrid & grid);

/** JS(pi1, pi2; p1, p2) = H(pi1 p1 + pi2 p2) - pi1 H(p1) - pi2 H(p2) (eq. 4.5) for two histograms of counts, with
 * the weights pi_i = |h_i| / (|h1| + |h2|). 0 when either is empty. */
double
JensenShannonOfCounts(const std::uint64_t * h1, const std::uint64_t * h2, int bins);
/** delta I = ((v1 + v2) / vT) JS(v1/(v1+v2), v2/(v1+v2); p1, p2) (eq. 4.6), v_i the counts of h_i. */
double
InformationGain(const std::uint64_t * h1, const std::uint64_t * h2, int bins, std::uint64_t total);
/** NMI = I(X;Y) / H(X,Y) (eq. 4.8) of a bins x bins joint histogram (row x, column y). Defined cases: an empty
 * histogram gives 0 (nothing is shared); H(X,Y) = 0, i.e. both slabs hold one value each, gives 1 (each determines
 * the other). The result is clamped to [0, 1] against rounding. */
template <class T>
double
NormalizedMutualInformation(const T * joint, int bins);

/** \brief A partition of the slices into slabs: slab i is [starts[i], starts[i+1]) (the last ends at the grid's
 * slice count). score[i] belongs to the boundary before slab i + 1: the information gain of that cut (top-down) or
 * the NMI of the two slabs it separates (bottom-up). order[i] is the step at which that boundary appeared (top
 * down) or the number of merges it survived (bottom up: all the same). */
struct SlabPartition
{
  std::vector<int>    starts;
  std::vector<double> score;
  std::vector<int>    order;
  std::uint64_t       counted = 0;        ///< voxels that entered the histograms
  std::size_t         histogramBytes = 0; ///< memory of the joint histograms and their per-row buffers (bottom-up)
  int
  Slabs() const
  {
    return static_cast<int>(starts.size());
  }
};

/** \brief The boundaries that cut through the counted region: entry k (of slices + 1) is true when slices k - 1 and
 * k both hold counted pixels, so a plane there has the region on both of its faces. Entries 0 and `slices` (the
 * grid's outer faces) and the boundaries next to an empty slice (beyond the region, or in a gap between two parts
 * of it, as between the left and right hippocampus) are false. */
std::vector<bool>
CrossingBoundaries(const SlabGrid & grid);

/** \brief Top-down partitioning (sec. 4.5.1): from one slab, repeatedly make the cut of largest information gain
 * (eq. 4.6) over all slabs, until `slabs` slabs or no cut gains more than `minGain`. Slice histograms are summed by
 * prefix sums, so each candidate cut costs O(N). Ties go to the lowest slice. `histograms` is SliceHistograms().
 * `cuttable` (empty: every boundary) restricts the cuts to the boundaries k it marks true (a cut before slice k,
 * CrossingBoundaries()); with fewer allowed cuts than slabs - 1 the partition has fewer slabs. Throws
 * obscura::Error when `cuttable` is not empty and its size is not the slice count + 1. */
SlabPartition
TopDownPartition(const std::vector<std::uint64_t> & histograms, int bins, int slabs, double minGain = 0.0,
                 const std::vector<bool> & cuttable = {});

/** \brief Bottom-up grouping (sec. 4.5.2): from single slices (those with counted pixels), repeatedly merge the
 * adjacent pair of highest NMI (eq. 4.8) while more than `slabs` remain and that NMI exceeds `threshold`. The joint
 * histogram of two slabs pairs every slice of one with every slice of the other at corresponding pixels, so it is
 * the sum of slice-pair histograms and J(A u B, C) = J(A, C) + J(B, C). Only adjacent slabs' histograms are kept; a
 * merge counts the slice pairs that have just become neighbours (J(P, B) and J(A, C)), so each slice pair is counted
 * at most once and memory is O(slabs N^2). Counts are integers, summed in a fixed order: the result is the same for
 * any thread count. Ties go to the lowest slice. Empty slices (no counted pixel) join the slab before them (or
 * after, at the start). With `crossingOnly`, every boundary is a crossing one (CrossingBoundaries()): slabs on the
 * two sides of a run of empty slices are merged first, whatever their NMI, the slab count or the threshold, so no
 * plane falls in a gap of the region. */
SlabPartition
BottomUpGrouping(const SlabGrid & grid, int slabs, double threshold = 0.0, bool crossingOnly = false);
} // namespace obscura
#endif
