// SPDX-License-Identifier: BSD-3-Clause
#ifndef itkVolumetricAmbientOcclusionImageFilter_hxx
#define itkVolumetricAmbientOcclusionImageFilter_hxx
#include "itkVolumetricAmbientOcclusionImageFilter.h"
#include "obscuraAmbientOcclusion.h"
#include "obscuraMagnitudeScale.h"
#include "obscuraThreaderExecutor.h"
#include <algorithm>

namespace itk
{
template <typename TInputImage, typename TOutputImage>
void
VolumetricAmbientOcclusionImageFilter<TInputImage, TOutputImage>::GenerateData()
{
  const RadiusType sphereRadius = this->GetEffectiveRadius(this->GetInput());
  m_TieValueUsed = std::numeric_limits<double>::quiet_NaN();
  if (m_Method == Method::Exact)
  {
    this->RanOnCpu();
    return ExactCount(sphereRadius);
  }
  BoxEstimate(sphereRadius);
}

template <typename TInputImage, typename TOutputImage>
void
VolumetricAmbientOcclusionImageFilter<TInputImage, TOutputImage>::BoxEstimate(const RadiusType & sphereRadius)
{
  const TInputImage *                          input = this->GetInput();
  obscura::kernels::AmbientOcclusionParameters p;
  p.method = m_Method; // never Exact here: GenerateData counts it on the threads
  this->KernelRadius(sphereRadius, p.radius);
  p.tangent = m_Neighbourhood == Neighbourhood::Tangent;
  for (unsigned int d = 0; d < 3; ++d)
    p.spacing[d] = input->GetSpacing()[d];
  p.approximateErf = m_ApproximateErf;
  p.tieCorrection = m_TieCorrection;
  p.tieValue = m_TieValue;
  std::vector<float> copy;
  const auto         extent = this->KernelExtent(input);
  const float *      volume = this->KernelInput(input, copy);
  // Beyond 2^61 the box moments overflow float, below 2^-64 they underflow: the estimate then runs on the volume
  // (and the tie value) scaled by a power of two (MagnitudeScale), which every estimator's ratio keeps exactly.
  const std::size_t  n = extent.Count();
  const double       scale = obscura::MagnitudeScale(volume, n, 61);
  std::vector<float> scaled;
  if (scale != 1.0)
  {
    volume = obscura::ScaledCopy(volume, n, scale, scaled);
    p.tieValue *= scale;
  }
  float * out = this->AllocateOutput(0)->GetBufferPointer();
  auto    onKernels = [&] {
    m_TieValueUsed =
      obscura::kernels::VolumetricAmbientOcclusion(obscura::KernelBackendOf(this->GetDevice()), extent, volume, p, out);
  };
  this->RunOnDevice("volumetric ambient occlusion", onKernels, [&] {
    obscura::ThreaderExecutor ex(this);
    ex.ShareProgress(0.0f, 1.0f, obscura::kernels::AmbientOcclusionPlan(p).Launches());
    m_TieValueUsed = obscura::kernels::RunVolumetricAmbientOcclusion(ex, extent, volume, p, out);
  });
  m_TieValueUsed /= scale;
}

template <typename TInputImage, typename TOutputImage>
auto
VolumetricAmbientOcclusionImageFilter<TInputImage, TOutputImage>::SphereRows(const RadiusType & radius)
  -> std::vector<SphereRow>
{
  std::vector<SphereRow> rows;
  const long             rx = radius[0], ry = radius[1], rz = radius[2];
  auto                   term = [](long d, long r) { return r == 0 ? 0.0 : double(d) * d / (double(r) * r); };
  for (long dz = -rz; dz <= rz; ++dz)
    for (long dy = -ry; dy <= ry; ++dy)
    {
      long first = 1; // the ellipsoid's row is the interval [first, -first] (convex and symmetric in dx)
      for (long dx = 0; dx <= rx && term(dx, rx) + term(dy, ry) + term(dz, rz) <= 1.0 + 1e-12; ++dx)
        first = -dx;
      if (first <= 0)
        rows.push_back({ first, dy, dz, 1 - 2 * first });
    }
  return rows;
}

template <typename TInputImage, typename TOutputImage>
double
VolumetricAmbientOcclusionImageFilter<TInputImage, TOutputImage>::ExactOcclusionAt(const TInputImage *            input,
                                                                                   const std::vector<SphereRow> & rows,
                                                                                   long x, long y, long z)
{
  const auto   size = input->GetLargestPossibleRegion().GetSize();
  const long   nx = size[0], ny = size[1], nz = size[2];
  const auto * in = input->GetBufferPointer();
  const auto   vp = in[(z * ny + y) * nx + x];
  std::size_t  inside = 0, unoccluded = 0;
  for (const SphereRow & r : rows)
  {
    const long qy = y + r.dy, qz = z + r.dz;
    const long first = std::max(x + r.dx, 0L), last = std::min(x + r.dx + r.count, nx);
    if (qy < 0 || qz < 0 || qy >= ny || qz >= nz || first >= last)
      continue;
    const auto * row = in + (qz * ny + qy) * nx; // each row clipped once, counted over contiguous memory
    inside += static_cast<std::size_t>(last - first);
    for (long qx = first; qx < last; ++qx)
      unoccluded += row[qx] <= vp;
  }
  return double(unoccluded) / double(inside);
}

template <typename TInputImage, typename TOutputImage>
auto
VolumetricAmbientOcclusionImageFilter<TInputImage, TOutputImage>::TangentCentre(const TInputImage * input,
                                                                                const RadiusType & radius, long x,
                                                                                long y, long z) -> CentreType
{
  const auto   size = input->GetLargestPossibleRegion().GetSize();
  const auto   spacing = input->GetSpacing();
  const long   n[3] = { long(size[0]), long(size[1]), long(size[2]) };
  const long   p[3] = { x, y, z };
  const double mm[3] = { spacing[0], spacing[1], spacing[2] };
  const double r[3] = { double(radius[0]), double(radius[1]), double(radius[2]) };
  CentreType   c;
  obscura::kernels::TangentSphereCentre(input->GetBufferPointer(), n, mm, r, p, c.data());
  return c;
}

template <typename TInputImage, typename TOutputImage>
double
VolumetricAmbientOcclusionImageFilter<TInputImage, TOutputImage>::ExactTangentOcclusionAt(const TInputImage * input,
                                                                                          const RadiusType &  radius,
                                                                                          long x, long y, long z)
{
  const auto       size = input->GetLargestPossibleRegion().GetSize();
  const long       n[3] = { long(size[0]), long(size[1]), long(size[2]) };
  const auto *     in = input->GetBufferPointer();
  const auto       vp = in[(z * n[1] + y) * n[0] + x];
  const CentreType c = TangentCentre(input, radius, x, y, z);
  long             lo[3], hi[3];
  double           a[3];
  for (int d = 0; d < 3; ++d)
  {
    a[d] = double(radius[d]) / 2.0;
    lo[d] = std::max(long(std::floor(c[d] - a[d])), 0L);
    hi[d] = std::min(long(std::ceil(c[d] + a[d])), n[d] - 1);
  }
  // An axis of radius 0 keeps its centre's index only; p itself lies on the sphere (tolerance for its rounding).
  auto term = [&](int d, long q) {
    if (a[d] == 0.0)
      return q == std::lround(c[d]) ? 0.0 : 2.0;
    const double t = (double(q) - c[d]) / a[d];
    return t * t;
  };
  std::size_t inside = 0, unoccluded = 0;
  for (long qz = lo[2]; qz <= hi[2]; ++qz)
    for (long qy = lo[1]; qy <= hi[1]; ++qy)
      for (long qx = lo[0]; qx <= hi[0]; ++qx)
        if (term(0, qx) + term(1, qy) + term(2, qz) <= 1.0 + 1e-9)
        {
          ++inside;
          unoccluded += in[(qz * n[1] + qy) * n[0] + qx] <= vp;
        }
  return inside ? double(unoccluded) / double(inside) : 1.0;
}

template <typename TInputImage, typename TOutputImage>
void
VolumetricAmbientOcclusionImageFilter<TInputImage, TOutputImage>::ExactCount(const RadiusType & radius)
{
  const TInputImage * input = this->GetInput();
  float *             out = this->AllocateOutput(0)->GetBufferPointer();
  const auto          size = input->GetLargestPossibleRegion().GetSize();
  const long          nx = size[0], ny = size[1];
  const auto          rows = SphereRows(radius);
  obscura::ParallelizeArray(this, 0, size[2], [&](SizeValueType zu) {
    const long z = static_cast<long>(zu);
    for (long y = 0; y < ny; ++y)
      for (long x = 0; x < nx; ++x)
        out[(z * ny + y) * nx + x] =
          static_cast<float>(m_Neighbourhood == Neighbourhood::Tangent ? ExactTangentOcclusionAt(input, radius, x, y, z)
                                                                       : ExactOcclusionAt(input, rows, x, y, z));
  });
}

template <typename TInputImage, typename TOutputImage>
void
VolumetricAmbientOcclusionImageFilter<TInputImage, TOutputImage>::PrintSelf(std::ostream & os, Indent indent) const
{
  Superclass::PrintSelf(os, indent);
  os << indent << "Method: " << m_Method << std::endl;
  os << indent << "Neighbourhood: " << m_Neighbourhood << std::endl;
  os << indent << "ApproximateErf: " << m_ApproximateErf << std::endl;
  os << indent << "TieCorrection: " << m_TieCorrection << std::endl;
  os << indent << "TieValue: " << m_TieValue << std::endl;
  os << indent << "TieValueUsed: " << m_TieValueUsed << std::endl;
}
} // namespace itk
#endif
