#ifndef obscuraEmptySpaceMap_h
#define obscuraEmptySpaceMap_h
#include "obscuraClassification.h"
#include "obscuraImageTypes.h"
#include <glm/vec3.hpp>
#include <algorithm>
#include <cmath>
#include <limits>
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

  /** Step index of the first sample on the depth grid t = k * step that may lie beyond the block holding the
   * sample k of the index-space ray o + t d: lets a ray jump over an empty block in one step instead of testing
   * each of its samples. Samples before it all lie inside the block (a convex box), so none with opacity is missed;
   * the small backoff re-tests a sample that rounding may put on either side of the face. Always > k. */
  long NextSampleOutsideBlock(const glm::dvec3 & o, const glm::dvec3 & d, long k, double step) const
  {
    const double t = k * step;
    const glm::dvec3 ci = o + t * d;
    double exit = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a)
    {
      const int b = std::clamp(int(std::floor(ci[a] + 0.5)), 0, m_Size[a] - 1) / kBlock;
      if (d[a] > 0.0)
        exit = std::min(exit, ((b + 1) * kBlock - 0.5 - ci[a]) / d[a]);
      else if (d[a] < 0.0)
        exit = std::min(exit, (b * kBlock - 0.5 - ci[a]) / d[a]);
    }
    const double next = std::ceil((t + exit) / step - 1e-6);
    return next > double(k + 1) ? static_cast<long>(next) : k + 1;
  }

private:
  int m_Size[3] = { 0, 0, 0 };
  int m_Blocks[3] = { 0, 0, 0 };
  std::vector<float> m_Min, m_Max;
};
} // namespace obscura
#endif
