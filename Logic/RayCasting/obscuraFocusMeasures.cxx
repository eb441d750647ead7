#include "obscuraFocusMeasures.h"
#include "obscuraError.h"
#include "itkMultiThreaderBase.h"
#include <algorithm>
#include <limits>
#include <string>

namespace obscura
{
namespace
{
/** The voxel holding continuous index x on an axis of n voxels: the nearest one, ties (x exactly halfway) to the
 * lower, as the trilinear stencil's largest weight picks it; clamped to the volume. */
int
VoxelOf(double x, int n)
{
  const int lo = static_cast<int>(x + 1.0) - 1; // floor for x > -1, as TrilinearStencil computes it
  const int v = x - lo > 0.5 ? lo + 1 : lo;
  return std::clamp(v, 0, n - 1);
}

/** Amanatides and Woo's traversal of the cells of h voxels that the segment o + t d, t in [tA, tB], crosses, cell c
 * covering (c h - 1/2, (c + 1) h - 1/2] on each axis, from cell `start` and within cells [lo, hi]. visit(cell, t0,
 * t1) returns false to stop. */
template <class TVisit>
void
WalkCells(const glm::dvec3 & o, const glm::dvec3 & d, double tA, double tB, int h, const int start[3],
          const int lo[3], const int hi[3], TVisit && visit)
{
  int c[3], stepA[3];
  double tNext[3];
  auto boundary = [&](int a) { return ((stepA[a] > 0 ? c[a] + 1 : c[a]) * h - 0.5 - o[a]) / d[a]; };
  for (int a = 0; a < 3; ++a)
  {
    c[a] = start[a];
    stepA[a] = d[a] > 0.0 ? 1 : d[a] < 0.0 ? -1 : 0;
    tNext[a] = stepA[a] ? boundary(a) : std::numeric_limits<double>::infinity();
  }
  double t = tA;
  for (;;)
  {
    const int a = tNext[0] <= tNext[1] ? (tNext[0] <= tNext[2] ? 0 : 2) : (tNext[1] <= tNext[2] ? 1 : 2);
    const double tOut = std::min(tNext[a], tB);
    if (!visit(c, t, tOut) || tNext[a] >= tB)
      return;
    c[a] += stepA[a];
    if (c[a] < lo[a] || c[a] > hi[a])
      return;
    t = tNext[a];
    tNext[a] = boundary(a);
  }
}
} // namespace

FocusMeasures
ReduceFocusMeasures(const std::vector<FocusPixel> & pixels, int width, int height)
{
  if (width <= 0 || height <= 0 || pixels.size() != std::size_t(width) * std::size_t(height))
    throw Error("focus measures", std::to_string(pixels.size()) + " pixels for a " + std::to_string(width) + " x " +
                                    std::to_string(height) + " image");
  FocusMeasures m;
  m.width = width;
  m.height = height;
  m.coverageMap.assign(pixels.size() * 4, 1.0f);
  // One pass in pixel order: the sums are the same whatever thread produced the pixels.
  for (std::size_t i = 0; i < pixels.size(); ++i)
  {
    const FocusPixel & p = pixels[i];
    float * rgb = &m.coverageMap[4 * i];
    m.focusOpacity += p.focus;
    m.totalOpacity += p.total;
    if (p.silhouette & FocusPixel::kFocus)
    {
      ++m.focusPixels;
      const bool covered = p.focus > 0.0 && p.focus >= FocusMeasures::kCoveredShare * p.total;
      m.coveredPixels += covered;
      rgb[0] = covered ? 0.0f : 1.0f;
      rgb[1] = covered ? 1.0f : 0.0f;
      rgb[2] = 0.0f;
    }
    else if (p.silhouette & FocusPixel::kObject)
    {
      ++m.contextPixels;
      const bool kept = p.total >= FocusMeasures::kContextKept;
      m.keptContextPixels += kept;
      rgb[0] = rgb[1] = rgb[2] = kept ? 0.6f : 0.25f;
    }
    else
    {
      ++m.outsidePixels;
      m.outsideOpacity += p.total;
      rgb[0] = rgb[1] = 0.0f;
      rgb[2] = static_cast<float>(p.total);
    }
  }
  // A zero denominator gives 0 (see the header); the counts say which.
  m.focusCoverage = m.focusPixels ? double(m.coveredPixels) / double(m.focusPixels) : 0.0;
  m.focusImageShare = m.totalOpacity > 0.0 ? m.focusOpacity / m.totalOpacity : 0.0;
  m.contextCoverage = m.contextPixels ? double(m.keptContextPixels) / double(m.contextPixels) : 0.0;
  m.fogLevel = m.outsidePixels ? m.outsideOpacity / double(m.outsidePixels) : 0.0;
  return m;
}

void
MaskSilhouette::Build(const VolumeGeometry & g, const std::vector<std::uint8_t> * focus,
                      const std::vector<std::uint8_t> * object)
{
  const std::size_t count = g.VoxelCount();
  if (focus && focus->size() != count)
    throw Error("focus map", std::to_string(focus->size()) + " voxels for a volume of " + std::to_string(count));
  if (object && object->size() != count)
    throw Error("object map", std::to_string(object->size()) + " voxels for a volume of " + std::to_string(count));
  for (int a = 0; a < 3; ++a)
  {
    m_Size[a] = g.size[a];
    m_Blocks[a] = (g.size[a] + kBlock - 1) / kBlock;
  }
  m_Focus = focus ? focus->data() : nullptr;
  m_Object = object ? object->data() : nullptr;
  m_BlockBits.assign(std::size_t(m_Blocks[0]) * m_Blocks[1] * m_Blocks[2], 0);
  const int * n = m_Size;
  // One slab of blocks per work item: disjoint writes, the same map for any thread count.
  itk::MultiThreaderBase::New()->ParallelizeArray(
    0, m_Blocks[2],
    [&](itk::SizeValueType bz) {
      for (int z = int(bz) * kBlock; z < std::min(n[2], int(bz + 1) * kBlock); ++z)
        for (int y = 0; y < n[1]; ++y)
        {
          const std::size_t row = (std::size_t(z) * n[1] + y) * n[0];
          std::uint8_t * bits = &m_BlockBits[(std::size_t(bz) * m_Blocks[1] + y / kBlock) * m_Blocks[0]];
          for (int x = 0; x < n[0]; ++x)
          {
            std::uint8_t b = (!m_Object || m_Object[row + x]) ? FocusPixel::kObject : 0;
            if (m_Focus && m_Focus[row + x])
              b |= FocusPixel::kFocus | FocusPixel::kObject;
            bits[x / kBlock] |= b;
          }
        }
    },
    nullptr);
}

std::uint8_t
MaskSilhouette::Trace(const glm::dvec3 & o, const glm::dvec3 & d, double tA, double tB, std::uint8_t found) const
{
  // Without a focus map only the object can be found.
  const std::uint8_t goal = m_Focus ? (FocusPixel::kFocus | FocusPixel::kObject) : FocusPixel::kObject;
  if ((found & goal) == goal || !(tA <= tB))
    return found;
  const glm::dvec3 p = o + tA * d;
  int voxel[3], block[3];
  for (int a = 0; a < 3; ++a)
  {
    voxel[a] = VoxelOf(p[a], m_Size[a]);
    block[a] = voxel[a] / kBlock;
  }
  const int blockLo[3] = { 0, 0, 0 };
  const int blockHi[3] = { m_Blocks[0] - 1, m_Blocks[1] - 1, m_Blocks[2] - 1 };
  const std::size_t sy = std::size_t(m_Size[0]), sz = sy * m_Size[1];
  WalkCells(o, d, tA, tB, kBlock, block, blockLo, blockHi, [&](const int b[3], double t0, double) {
    const std::uint8_t bits = m_BlockBits[(std::size_t(b[2]) * m_Blocks[1] + b[1]) * m_Blocks[0] + b[0]];
    if (!(bits & goal & ~found))
      return true; // nothing new in this block: leap over it
    // The voxels of this block the ray crosses, from where it enters the block; the block's range bounds the walk
    // (the entry point lies on a face, so its nearest voxel may round to the neighbouring block: clamp it).
    int lo[3], hi[3], start[3];
    const glm::dvec3 q = o + t0 * d;
    for (int a = 0; a < 3; ++a)
    {
      lo[a] = b[a] * kBlock;
      hi[a] = std::min(lo[a] + kBlock, m_Size[a]) - 1;
      start[a] = std::clamp(VoxelOf(q[a], m_Size[a]), lo[a], hi[a]);
    }
    WalkCells(o, d, t0, tB, 1, start, lo, hi, [&](const int v[3], double, double) {
      const std::size_t i = std::size_t(v[2]) * sz + std::size_t(v[1]) * sy + std::size_t(v[0]);
      if (!m_Object || m_Object[i])
        found |= FocusPixel::kObject;
      if (m_Focus && m_Focus[i])
        found |= FocusPixel::kFocus | FocusPixel::kObject;
      return (found & bits & goal) != (bits & goal); // this block has nothing more to give once its bits are found
    });
    return (found & goal) != goal;
  });
  return found;
}
} // namespace obscura
