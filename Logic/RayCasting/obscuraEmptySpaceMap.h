#ifndef obscuraEmptySpaceMap_h
#define obscuraEmptySpaceMap_h
#include "obscuraClassification.h"
#include "obscuraImageTypes.h"
#include <glm/vec3.hpp>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace itk
{
class ProcessObject;
}

namespace obscura
{
/** \brief Which 4^3 blocks of a volume a transfer function leaves completely transparent, and how far the
 * transparency around each extends, so rays leap over empty space.
 *
 * Build() records each block's value range, including a one-voxel border because a sample inside a block
 * interpolates voxels up to one beyond it. Classify() marks a block empty when the transfer function gives zero
 * opacity to every table entry in that range, then runs an exact chessboard distance transform over the block
 * grid (two chamfer passes): a block at distance d has only empty blocks within d - 1 blocks of it. A ray in
 * such a block may jump to where it leaves that (2d - 1)-block cube in one step. Skipped samples would have had
 * zero opacity, so no result changes. Building costs one pass over the volume; classifying is O(blocks). */
class EmptySpaceMap
{
public:
  static constexpr int kBlock = 4;

  /** Per block: 0 where the block may have opacity, else its chessboard distance (in blocks, capped at 255) to
   * the nearest such block. */
  using BlockDistances = std::vector<unsigned char>;

  /** `filter`, when given, lends its threader and number of work units (see obscuraFilterThreading.h). */
  void
  Build(const VolumeType * volume, const itk::ProcessObject * filter = nullptr);
  /** Distances for `alphaTable` (per-step opacities of `classification`'s scalar table). */
  BlockDistances
  Classify(const Classification & classification, const std::vector<double> & alphaTable) const;
  /** Distances with every block visible (blend modes that must see every sample). */
  BlockDistances
  AllVisible() const
  {
    return BlockDistances(m_Min.size(), 0);
  }

  /** \brief Per trilinear cell, whether a sample in it may have opacity: 1 when some table entry between its eight
   * corners' lowest and highest value (one entry wider each way, for the interpolation's rounding) has opacity.
   * A trilinear sample lies between its corners' values, so a sample in a 0 cell is transparent whatever its
   * weights and needs no interpolation: the finer test inside the blocks Distance() leaves, where most samples of a
   * thin structure (vessels, bone) are still transparent. Cell (x, y, z) is the stencil whose lower corner is that
   * voxel, clamped as TrilinearStencil clamps (CellOf); one byte per voxel in buffer order. */
  using CellMask = std::vector<std::uint8_t>;
  CellMask
  VisibleCells(const Classification::ScalarIndexer & index, const std::vector<double> & alphaTable) const;
  /** The cell (VisibleCells) of continuous index ci, which must lie in the sampled box [-0.5, n - 0.5]. */
  std::size_t
  CellOf(const glm::dvec3 & ci) const
  {
    std::size_t c[3];
    for (int a = 0; a < 3; ++a)
      c[a] = std::size_t(std::clamp(static_cast<int>(ci[a] + 1.0) - 1, 0, m_Size[a] - 1));
    return (c[2] * std::size_t(m_Size[1]) + c[1]) * std::size_t(m_Size[0]) + c[0];
  }

  /** Distance of the block holding continuous index ci (its nearest voxel's block: the trilinear stencil stays
   * within that block's one-voxel border); 0 means the sample may have opacity. */
  int
  Distance(const BlockDistances & distances, const glm::dvec3 & ci) const
  {
    int b[3];
    BlockOf(ci, b);
    return distances[(std::size_t(b[2]) * m_Blocks[1] + b[1]) * m_Blocks[0] + b[0]];
  }

  /** Step index of the first sample on the depth grid t = k * step that may lie outside the empty cube around
   * the block of sample k (distance `distance` >= 1) on the index-space ray o + t d. Samples before it all lie in
   * that cube (convex), so none with opacity is skipped; the small backoff re-tests a sample that rounding may
   * put on either side of a face. Always > k. */
  /** The one ray march of the visibility caster and the renderer: the samples of the ray o + t d (index space) on
   * the global depth grid t = k * step (so neighbouring rays sample the same planes), from k = ceil(tStart / step)
   * while k * step <= tExit, leaping over the empty cubes of `distances`. `sample(ci, k)` is called for every
   * other sample, ci its continuous index; the march stops when it returns false (early ray termination). */
  template <typename TSample>
  void
  MarchSamples(const BlockDistances & distances, const glm::dvec3 & o, const glm::dvec3 & d, double tStart,
               double tExit, double step, TSample && sample) const
  {
    for (long k = static_cast<long>(std::ceil(tStart / step)), next; k * step <= tExit; k = next)
    {
      next = k + 1;
      const glm::dvec3 ci = o + (k * step) * d;
      if (const int empty = Distance(distances, ci))
      {
        next = NextSampleOutsideEmptyCube(o, d, k, step, empty);
        continue;
      }
      if (!sample(ci, k))
        return;
    }
  }

  long
  NextSampleOutsideEmptyCube(const glm::dvec3 & o, const glm::dvec3 & d, long k, double step, int distance) const
  {
    const double     t = k * step;
    const glm::dvec3 ci = o + t * d;
    int              b[3];
    BlockOf(ci, b);
    const double grow = double(distance - 1) * kBlock;
    double       exit = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a)
    {
      if (d[a] > 0.0)
        exit = std::min(exit, ((b[a] + 1) * kBlock - 0.5 + grow - ci[a]) / d[a]);
      else if (d[a] < 0.0)
        exit = std::min(exit, (b[a] * kBlock - 0.5 - grow - ci[a]) / d[a]);
    }
    const double next = std::ceil((t + exit) / step - 1e-6);
    return next > double(k + 1) ? static_cast<long>(next) : k + 1;
  }
  std::size_t
  BlockCount() const
  {
    return m_Min.size();
  }

private:
  /** ci lies in the sampled box [-0.5, n - 0.5], so ci + 0.5 >= 0 and truncation rounds to the nearest voxel. */
  void
  BlockOf(const glm::dvec3 & ci, int b[3]) const
  {
    for (int a = 0; a < 3; ++a)
      b[a] = std::clamp(static_cast<int>(ci[a] + 0.5), 0, m_Size[a] - 1) / kBlock;
  }

  const float *      m_Values = nullptr;
  int                m_Size[3] = { 0, 0, 0 };
  int                m_Blocks[3] = { 0, 0, 0 };
  std::vector<float> m_Min, m_Max;
};
} // namespace obscura
#endif
