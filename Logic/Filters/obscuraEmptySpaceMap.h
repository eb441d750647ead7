#ifndef obscuraEmptySpaceMap_h
#define obscuraEmptySpaceMap_h
#include "obscuraClassification.h"
#include "obscuraImageTypes.h"
#include <glm/vec3.hpp>
#include <algorithm>
#include <cmath>
#include <vector>

namespace obscura
{
/** \brief Which 8^3 blocks of a volume a transfer function leaves completely transparent.
 *
 * Build() records each block's value range, including a one-voxel border because a sample inside a block
 * interpolates voxels up to one beyond it. Classify() then marks a block empty when the transfer function gives
 * zero opacity to every table entry in that range, so skipping its samples changes no result: the ray engines
 * skip them without interpolating. Building costs one pass over the volume; classifying is O(blocks). */
class EmptySpaceMap
{
public:
  static constexpr int kBlock = 8;

  using BlockFlags = std::vector<unsigned char>;

  void Build(const VolumeType * volume);
  /** One flag per block: 1 where `alphaTable` (per-step opacities of `classification`'s scalar table) gives any
   * opacity to the block's value range. */
  BlockFlags Classify(const Classification & classification, const std::vector<double> & alphaTable) const;

  /** Whether the block holding continuous index ci may have any opacity (its nearest voxel's block: the
   * trilinear stencil stays within that block's one-voxel border). */
  bool Visible(const BlockFlags & flags, const glm::dvec3 & ci) const
  {
    const int bx = std::clamp(int(std::floor(ci.x + 0.5)), 0, m_Size[0] - 1) / kBlock;
    const int by = std::clamp(int(std::floor(ci.y + 0.5)), 0, m_Size[1] - 1) / kBlock;
    const int bz = std::clamp(int(std::floor(ci.z + 0.5)), 0, m_Size[2] - 1) / kBlock;
    return flags[(std::size_t(bz) * m_Blocks[1] + by) * m_Blocks[0] + bx] != 0;
  }
  std::size_t BlockCount() const { return m_Min.size(); }

private:
  int m_Size[3] = { 0, 0, 0 };
  int m_Blocks[3] = { 0, 0, 0 };
  std::vector<float> m_Min, m_Max;
};
} // namespace obscura
#endif
