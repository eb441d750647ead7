// SPDX-License-Identifier: BSD-3-Clause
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
WalkCells(const glm::dvec3 & o, const glm::dvec3 & d, double tA, double tB, int h, const int start[3], const int lo[3],
          const int hi[3], TVisit && visit)
{
  int    c[3], stepA[3];
  double tNext[3], inverse[3];
  auto   boundary = [&](int a) { return ((stepA[a] > 0 ? c[a] + 1 : c[a]) * h - 0.5 - o[a]) * inverse[a]; };
  for (int a = 0; a < 3; ++a)
  {
    c[a] = start[a];
    stepA[a] = d[a] > 0.0 ? 1 : d[a] < 0.0 ? -1 : 0;
    inverse[a] = stepA[a] ? 1.0 / d[a] : 0.0;
    tNext[a] = stepA[a] ? boundary(a) : std::numeric_limits<double>::infinity();
  }
  double t = tA;
  for (;;)
  {
    const int    a = tNext[0] <= tNext[1] ? (tNext[0] <= tNext[2] ? 0 : 2) : (tNext[1] <= tNext[2] ? 1 : 2);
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
/** Voxel boxes as { x0, y0, z0, x1, y1, z1 }, empty when x1 < x0. */
void
EmptyBox(int b[6])
{
  b[0] = b[1] = b[2] = std::numeric_limits<int>::max();
  b[3] = b[4] = b[5] = -1;
}
void
ExtendBox(int b[6], int x, int y, int z)
{
  const int p[3] = { x, y, z };
  for (int a = 0; a < 3; ++a)
  {
    b[a] = std::min(b[a], p[a]);
    b[3 + a] = std::max(b[3 + a], p[a]);
  }
}
} // namespace

FocusMeasures
ReduceFocusMeasures(const std::vector<FocusPixel> & pixels, int width, int height)
{
  if (width <= 0 || height <= 0 || pixels.size() != std::size_t(width) * std::size_t(height))
    throw Error("focus measures",
                std::to_string(pixels.size()) + " pixels for a " + std::to_string(width) + " x " +
                  std::to_string(height) + " image");
  FocusMeasures m;
  m.width = width;
  m.height = height;
  m.coverageMap.assign(pixels.size() * 4, 1.0f);
  // One pass in pixel order: the sums are the same whatever thread produced the pixels.
  for (std::size_t i = 0; i < pixels.size(); ++i)
  {
    const FocusPixel & p = pixels[i];
    float *            rgb = &m.coverageMap[4 * i];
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
  // One slab of blocks per work item: disjoint writes, the same map for any thread count. Each block's bits are
  // the OR of its voxels' bytes, taken branch-free a block row at a time.
  itk::MultiThreaderBase::New()->ParallelizeArray(
    0,
    m_Blocks[2],
    [&](itk::SizeValueType bz) {
      for (int z = int(bz) * kBlock; z < std::min(n[2], int(bz + 1) * kBlock); ++z)
        for (int y = 0; y < n[1]; ++y)
        {
          const std::size_t row = (std::size_t(z) * n[1] + y) * n[0];
          std::uint8_t *    bits = &m_BlockBits[(std::size_t(bz) * m_Blocks[1] + y / kBlock) * m_Blocks[0]];
          for (int bx = 0; bx < m_Blocks[0]; ++bx)
          {
            std::uint8_t f = 0, ob = m_Object ? 0 : 1;
            for (int x = bx * kBlock; x < std::min(n[0], (bx + 1) * kBlock); ++x)
            {
              f |= m_Focus ? m_Focus[row + x] : 0;
              ob |= m_Object ? m_Object[row + x] : 0;
            }
            bits[bx] |= (ob ? FocusPixel::kObject : 0) | (f ? FocusPixel::kFocus | FocusPixel::kObject : 0);
          }
        }
    },
    nullptr);
  // Superblock bits: the OR of their blocks'.
  for (int a = 0; a < 3; ++a)
    m_Supers[a] = (m_Blocks[a] + kSuper - 1) / kSuper;
  m_SuperBits.assign(std::size_t(m_Supers[0]) * m_Supers[1] * m_Supers[2], 0);
  for (int bz = 0, j = 0; bz < m_Blocks[2]; ++bz)
    for (int by = 0; by < m_Blocks[1]; ++by)
      for (int bx = 0; bx < m_Blocks[0]; ++bx, ++j)
        m_SuperBits[(std::size_t(bz / kSuper) * m_Supers[1] + by / kSuper) * m_Supers[0] + bx / kSuper] |=
          m_BlockBits[j];
  // The maps' boxes, to whole blocks (a walk clipped to them misses nothing).
  EmptyBox(m_FocusBox);
  EmptyBox(m_ObjectBox);
  std::size_t i = 0;
  for (int bz = 0; bz < m_Blocks[2]; ++bz)
    for (int by = 0; by < m_Blocks[1]; ++by)
      for (int bx = 0; bx < m_Blocks[0]; ++bx, ++i)
      {
        const int lo[3] = { bx * kBlock, by * kBlock, bz * kBlock };
        const int hi[3] = { std::min(n[0], lo[0] + kBlock) - 1,
                            std::min(n[1], lo[1] + kBlock) - 1,
                            std::min(n[2], lo[2] + kBlock) - 1 };
        if (m_BlockBits[i] & FocusPixel::kFocus)
        {
          ExtendBox(m_FocusBox, lo[0], lo[1], lo[2]);
          ExtendBox(m_FocusBox, hi[0], hi[1], hi[2]);
        }
        if (m_BlockBits[i] & FocusPixel::kObject)
        {
          ExtendBox(m_ObjectBox, lo[0], lo[1], lo[2]);
          ExtendBox(m_ObjectBox, hi[0], hi[1], hi[2]);
        }
      }
}

std::uint8_t
MaskSilhouette::Trace(const glm::dvec3 & o, const glm::dvec3 & d, double tA, double tB, std::uint8_t found) const
{
  if (!(tA <= tB))
    return found;
  // The focus first, within its own box (most rays miss a small focus's box and cost nothing more); finding it
  // finds the object too. Then the object, within its box, up to its first voxel.
  if (m_Focus && !(found & FocusPixel::kFocus))
    found = Walk(o, d, tA, tB, FocusPixel::kFocus, m_FocusBox, found);
  if (!(found & FocusPixel::kObject))
    found = Walk(o, d, tA, tB, FocusPixel::kObject, m_ObjectBox, found);
  return found;
}

std::uint8_t
MaskSilhouette::Walk(const glm::dvec3 & o, const glm::dvec3 & d, double tA, double tB, std::uint8_t goal,
                     const int box[6], std::uint8_t found) const
{
  // Clip to the cells of the map's voxel box: outside it the walk can find nothing.
  if (box[3] < box[0])
    return found;
  const double cellsLo[3] = { box[0] - 0.5, box[1] - 0.5, box[2] - 0.5 };
  const double cellsHi[3] = { box[3] + 0.5, box[4] + 0.5, box[5] + 0.5 };
  if (!kernels::ClipRayToBox(glm::value_ptr(o), glm::value_ptr(d), cellsLo, cellsHi, 0.0, tA, tB))
    return found;
  // Three levels: superblocks of kSuper^3 blocks, blocks, voxels; each level descends only where its bits hold
  // the goal, from where the ray enters the cell (a point on a face, whose nearest voxel may round into the
  // neighbouring cell: clamped to the cell's range).
  const std::size_t sy = std::size_t(m_Size[0]), sz = sy * m_Size[1];
  auto              voxels = [&](const int b[3], double t0) {
    int              lo[3], hi[3], start[3];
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
      return !(found & goal);
    });
    return !(found & goal);
  };
  auto blocks = [&](const int sb[3], double t0) {
    int              lo[3], hi[3], start[3];
    const glm::dvec3 q = o + t0 * d;
    for (int a = 0; a < 3; ++a)
    {
      lo[a] = std::max(sb[a] * kSuper, box[a] / kBlock);
      hi[a] = std::min(sb[a] * kSuper + kSuper - 1, box[3 + a] / kBlock);
      start[a] = std::clamp(VoxelOf(q[a], m_Size[a]) / kBlock, lo[a], hi[a]);
    }
    WalkCells(o, d, t0, tB, kBlock, start, lo, hi, [&](const int b[3], double t1, double) {
      if (!(m_BlockBits[(std::size_t(b[2]) * m_Blocks[1] + b[1]) * m_Blocks[0] + b[0]] & goal))
        return true; // nothing of the map in this block: leap over it
      return voxels(b, t1);
    });
    return !(found & goal);
  };
  const glm::dvec3 p = o + tA * d;
  int              start[3], lo[3], hi[3];
  for (int a = 0; a < 3; ++a)
  {
    lo[a] = box[a] / (kBlock * kSuper);
    hi[a] = box[3 + a] / (kBlock * kSuper);
    start[a] = std::clamp(VoxelOf(p[a], m_Size[a]) / (kBlock * kSuper), lo[a], hi[a]);
  }
  WalkCells(o, d, tA, tB, kBlock * kSuper, start, lo, hi, [&](const int sb[3], double t0, double) {
    if (!(m_SuperBits[(std::size_t(sb[2]) * m_Supers[1] + sb[1]) * m_Supers[0] + sb[0]] & goal))
      return true; // nothing of the map in this superblock
    return blocks(sb, t0);
  });
  return found;
}
std::vector<std::uint8_t>
ObjectSilhouette(const FocusMeasures & m)
{
  std::vector<std::uint8_t> silhouette(m.coverageMap.size() / 4);
  for (std::size_t i = 0; i < silhouette.size(); ++i)
    silhouette[i] = m.coverageMap[4 * i] > 0.0f || m.coverageMap[4 * i + 1] > 0.0f;
  return silhouette;
}

namespace
{
/// Rec. 709 luminance of a linear RGB colour.
double
Luminance(double r, double g, double b)
{
  return 0.2126 * r + 0.7152 * g + 0.0722 * b;
}
} // namespace

double
MeanLuminance(const std::vector<float> & rgba, const std::vector<std::uint8_t> & pixels)
{
  double      sum = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < pixels.size(); ++i)
    if (pixels[i])
    {
      sum += Luminance(rgba[4 * i], rgba[4 * i + 1], rgba[4 * i + 2]);
      ++n;
    }
  return n ? sum / double(n) : 0.0;
}

double
ShownLuminance(const std::vector<float> & rgba, const std::vector<std::uint8_t> & pixels, const glm::dvec3 & background)
{
  if (rgba.size() != 4 * pixels.size())
    throw Error("shown luminance", "the pixel set does not match the image");
  const double bgLuminance = Luminance(background.r, background.g, background.b);
  double       sum = 0.0, opacity = 0.0;
  for (std::size_t i = 0; i < pixels.size(); ++i)
    if (pixels[i])
    {
      const double alpha = rgba[4 * i + 3];
      // Luminance is linear in the colour, so the background's share comes off the pixel's luminance directly.
      sum += Luminance(rgba[4 * i], rgba[4 * i + 1], rgba[4 * i + 2]) - (1.0 - alpha) * bgLuminance;
      opacity += alpha;
    }
  return opacity > 0.0 ? std::max(0.0, sum / opacity) : 0.0;
}

double
MeanOpacity(const std::vector<float> & rgba, const std::vector<std::uint8_t> & pixels)
{
  if (rgba.size() != 4 * pixels.size())
    throw Error("mean opacity", "the pixel set does not match the image");
  double      sum = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < pixels.size(); ++i)
    if (pixels[i])
    {
      sum += rgba[4 * i + 3];
      ++n;
    }
  return n ? sum / double(n) : 0.0;
}
} // namespace obscura
