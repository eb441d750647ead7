// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraDicomGeometry.h"

#include "obscuraFilterThreading.h"

#include <algorithm>
#include <limits>

namespace obscura::dicom
{
namespace
{
/** One acquired slice sampled bilinearly along one output row: the row's in-plane offset from the slice is the
 * same for every voxel, so the slice's two rows around it, their weight and the voxels that fall inside are found
 * once. */
class SliceRowSampler
{
public:
  /** Row of \a stacked's slice \a k at row coordinate \a sv (pixels); the output voxel x sits at column
   * coordinate su0 + x. Positions are parsed from DS values and rebuilt in double, hence the tolerance. */
  SliceRowSampler(const VolumeType * stacked, itk::SizeValueType k, double su0, double sv, itk::SizeValueType xCount)
    : m_Width(stacked->GetBufferedRegion().GetSize()[0])
    , m_Su0(su0)
  {
    constexpr double eps = 1e-6;
    const auto       height = stacked->GetBufferedRegion().GetSize()[1];
    const double     lastColumn = static_cast<double>(m_Width - 1), lastRow = static_cast<double>(height - 1);
    if (sv < -eps || sv > lastRow + eps)
      return; // no voxel of the row is inside
    sv = std::clamp(sv, 0.0, lastRow);
    const auto j0 = std::min(static_cast<itk::SizeValueType>(std::floor(sv)), height > 1 ? height - 2 : 0);
    m_Fv = sv - static_cast<double>(j0);
    m_Row0 = stacked->GetBufferPointer() + (k * height + j0) * m_Width;
    m_Row1 = height > 1 ? m_Row0 + m_Width : m_Row0;
    const double first = std::ceil(-eps - su0), last = std::floor(lastColumn + eps - su0);
    m_Begin = static_cast<itk::SizeValueType>(std::clamp(first, 0.0, static_cast<double>(xCount)));
    m_End = static_cast<itk::SizeValueType>(std::clamp(last + 1.0, 0.0, static_cast<double>(xCount)));
  }

  /** Whether voxel x falls within the slice's pixel centres. */
  bool
  Inside(itk::SizeValueType x) const
  {
    return x >= m_Begin && x < m_End;
  }

  /** The bilinear value at voxel x, which must be Inside(). */
  double
  At(itk::SizeValueType x) const
  {
    const double su = std::clamp(m_Su0 + static_cast<double>(x), 0.0, static_cast<double>(m_Width - 1));
    const auto   i0 = std::min(static_cast<itk::SizeValueType>(std::floor(su)), m_Width > 1 ? m_Width - 2 : 0);
    const auto   i1 = m_Width > 1 ? i0 + 1 : i0;
    const double fu = su - static_cast<double>(i0);
    return (1.0 - m_Fv) * ((1.0 - fu) * m_Row0[i0] + fu * m_Row0[i1]) +
           m_Fv * ((1.0 - fu) * m_Row1[i0] + fu * m_Row1[i1]);
  }

private:
  itk::SizeValueType m_Width;
  double             m_Su0;
  double             m_Fv{ 0.0 };
  const float *      m_Row0{ nullptr };
  const float *      m_Row1{ nullptr };
  itk::SizeValueType m_Begin{ 0 }, m_End{ 0 };
};

} // namespace

VolumeType::Pointer
Regularise(const VolumeType * stacked, const SeriesGeometry & g)
{
  const auto   inSize = stacked->GetBufferedRegion().GetSize();
  const double sx = stacked->GetSpacing()[0], sy = stacked->GetSpacing()[1];
  const auto   count = g.positions.size();
  // The slices' origins in the (row, column, normal) frame.
  std::vector<double> u(count), v(count), t(count);
  for (std::size_t k = 0; k < count; ++k)
  {
    u[k] = Dot(g.positions[k], g.row);
    v[k] = Dot(g.positions[k], g.column);
    t[k] = Dot(g.positions[k], g.normal);
  }
  const double uMin = *std::min_element(u.begin(), u.end()), vMin = *std::min_element(v.begin(), v.end());
  const double uMax = *std::max_element(u.begin(), u.end()) + static_cast<double>(inSize[0] - 1) * sx;
  const double vMax = *std::max_element(v.begin(), v.end()) + static_cast<double>(inSize[1] - 1) * sy;
  // The fewest samples that reach the far edge; the 1e-6 keeps an exact multiple from gaining a voxel.
  auto samples = [](double extent, double spacing) {
    return static_cast<itk::SizeValueType>(std::ceil(extent / spacing - 1e-6)) + 1;
  };
  const VolumeType::SizeType size{
    { samples(uMax - uMin, sx), samples(vMax - vMin, sy), samples(t.back() - t.front(), g.sliceSpacing) }
  };

  auto                      out = VolumeType::New();
  VolumeType::PointType     origin;
  VolumeType::SpacingType   spacing;
  VolumeType::DirectionType direction;
  for (unsigned int i = 0; i < 3; ++i)
  {
    origin[i] = uMin * g.row[i] + vMin * g.column[i] + t.front() * g.normal[i];
    direction[i][0] = g.row[i];
    direction[i][1] = g.column[i];
    direction[i][2] = g.normal[i];
  }
  spacing[0] = sx;
  spacing[1] = sy;
  spacing[2] = g.sliceSpacing;
  out->SetRegions(size);
  out->SetOrigin(origin);
  out->SetSpacing(spacing);
  out->SetDirection(direction);
  out->Allocate();

  const float *    in = stacked->GetBufferPointer();
  const float      minimum = *std::min_element(in, in + stacked->GetBufferedRegion().GetNumberOfPixels());
  float *          voxels = out->GetBufferPointer();
  constexpr double kWeightTolerance = 1e-9; // changes a value by under a float's rounding
  const double     slabTolerance = kWeightTolerance * (t.back() - t.front());
  ParallelizeArray(nullptr, 0, size[2], [&](itk::SizeValueType z) {
    float *      plane = voxels + z * size[0] * size[1];
    const double tz = t.front() + static_cast<double>(z) * g.sliceSpacing;
    if (tz > t.back() + slabTolerance)
    {
      std::fill(plane, plane + size[0] * size[1], minimum);
      return;
    }
    // The acquired slices k and k + 1 around tz, and tz's weight w on k + 1.
    const auto above = std::upper_bound(t.begin(), t.end(), tz) - t.begin();
    const auto k = static_cast<std::size_t>(std::clamp<std::ptrdiff_t>(above - 1, 0, std::ptrdiff_t(count) - 2));
    // A plane on an acquired slice (up to the rounding of DS positions) takes that slice alone: its neighbour's
    // edge must not cut it.
    const double rawW = (tz - t[k]) / (t[k + 1] - t[k]);
    const double w = rawW < kWeightTolerance ? 0.0 : (rawW > 1.0 - kWeightTolerance ? 1.0 : rawW);
    const double su0Low = (uMin - u[k]) / sx, su0High = (uMin - u[k + 1]) / sx;
    for (itk::SizeValueType y = 0; y < size[1]; ++y)
    {
      const double          pv = vMin + static_cast<double>(y) * sy;
      const SliceRowSampler low(stacked, k, su0Low, (pv - v[k]) / sy, size[0]);
      const SliceRowSampler high(stacked, k + 1, su0High, (pv - v[k + 1]) / sy, size[0]);
      float *               row = plane + y * size[0];
      for (itk::SizeValueType x = 0; x < size[0]; ++x)
      {
        // A slice of weight 0 does not bound the slab.
        const bool inside = (w == 1.0 || low.Inside(x)) && (w == 0.0 || high.Inside(x));
        row[x] = !inside    ? minimum
                 : w == 0.0 ? static_cast<float>(low.At(x))
                 : w == 1.0 ? static_cast<float>(high.At(x))
                            : static_cast<float>((1.0 - w) * low.At(x) + w * high.At(x));
      }
    }
  });
  return out;
}
} // namespace obscura::dicom
