// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraEmptySpaceMap_h
#define obscuraEmptySpaceMap_h
#include "obscuraClassification.h"
#include "obscuraImageTypes.h"
#include "obscuraEmptySpaceMarch.h"
#include "obscuraTrilinearStencil.h"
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
  static constexpr int kBlock = kernels::EmptySpaceMarch::kBlock;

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
    return kernels::TrilinearStencil::LowerCorner(ci.x, ci.y, ci.z, m_Size);
  }

  /** Distance of the block holding continuous index ci (its nearest voxel's block: the trilinear stencil stays
   * within that block's one-voxel border); 0 means the sample may have opacity. */
  int
  Distance(const BlockDistances & distances, const glm::dvec3 & ci) const
  {
    const double c[3] = { ci.x, ci.y, ci.z };
    return Marcher(distances).Distance(c);
  }

  /** The one ray march of the visibility caster and the renderer (kernels::EmptySpaceMarch, the kernels' too): the
   * samples of the ray o + t d (index space) on the global depth grid t = k * step (so neighbouring rays sample the
   * same planes), from k = ceil(tStart / step) while k * step <= tExit, leaping over the empty cubes of
   * `distances`. `sample(ci, k)` is called for every other sample, ci its continuous index; the march stops when it
   * returns false (early ray termination). */
  template <typename TSample>
  void
  MarchSamples(const BlockDistances & distances, const glm::dvec3 & o, const glm::dvec3 & d, double tStart,
               double tExit, double step, TSample && sample) const
  {
    const double oo[3] = { o.x, o.y, o.z }, dd[3] = { d.x, d.y, d.z };
    Marcher(distances).March(oo, dd, tStart, tExit, step, [&](const double c[3], long long k) {
      return sample(glm::dvec3(c[0], c[1], c[2]), long(k));
    });
  }
  /** The march over `distances` on this map's grid, as the kernels take it. */
  kernels::EmptySpaceMarch
  Marcher(const BlockDistances & distances) const
  {
    kernels::EmptySpaceMarch m;
    m.distances = distances.data();
    for (int a = 0; a < 3; ++a)
    {
      m.size[a] = m_Size[a];
      m.blocks[a] = m_Blocks[a];
    }
    return m;
  }
  std::size_t
  BlockCount() const
  {
    return m_Min.size();
  }

private:
  const float *      m_Values = nullptr;
  int                m_Size[3] = { 0, 0, 0 };
  int                m_Blocks[3] = { 0, 0, 0 };
  std::vector<float> m_Min, m_Max;
};
} // namespace obscura
#endif
