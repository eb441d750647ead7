// SPDX-License-Identifier: BSD-3-Clause
#ifndef itkVolumetricAmbientOcclusionImageFilter_hxx
#define itkVolumetricAmbientOcclusionImageFilter_hxx
#include "itkVolumetricAmbientOcclusionImageFilter.h"
#include "obscuraAmbientOcclusion.h"
#include "obscuraSeparableFilterPasses.h"

namespace itk
{
template <typename TInputImage, typename TOutputImage>
void
VolumetricAmbientOcclusionImageFilter<TInputImage, TOutputImage>::GenerateData()
{
  const TInputImage * input = this->GetInput();
  const RadiusType    sphereRadius = this->GetEffectiveRadius(input);
  const bool          tangent = m_Neighbourhood == Neighbourhood::Tangent;
  m_TieValueUsed = std::numeric_limits<double>::quiet_NaN();
  if (m_Method == Method::Exact)
    return ExactCount(sphereRadius);
  if (this->UseKernels())
    return KernelEstimate(sphereRadius);
  // The box that bounds the sphere: radius R around p, or R/2 around the tangent sphere's centre.
  RadiusType radius = sphereRadius;
  if (tangent)
    for (unsigned int d = 0; d < 3; ++d)
      radius[d] = static_cast<SizeValueType>(std::lround(sphereRadius[d] / 2.0));

  const auto        size = input->GetLargestPossibleRegion().GetSize();
  const std::size_t nx = size[0], ny = size[1], nz = size[2], slice = nx * ny;
  const auto *      in = input->GetBufferPointer();
  auto              newVolume = [&]() {
    typename FloatImageType::Pointer v = FloatImageType::New();
    v->CopyInformation(input);
    v->SetRegions(input->GetLargestPossibleRegion());
    v->Allocate();
    obscura::AdviseHugePages(v->GetBufferPointer(), slice * nz * sizeof(float));
    return v;
  };

  // Each parallel loop is an equal share of the progress: the minimum (when the tie value is the input's), the two
  // passes of each box statistic, the estimate.
  const bool     ties = m_TieCorrection && m_Method != Method::Chebyshev;
  const bool     moments = m_Method != Method::CDFReconstruction;
  const bool     findExtent = (ties && std::isnan(m_TieValue)) || moments;
  const unsigned loops =
    (findExtent ? 1 : 0) + (ties ? 2 : 0) + (m_Method == Method::CDFReconstruction ? 2 : 0) + 2 + 1;
  unsigned done = 0;
  auto     share = [&](unsigned count) {
    const float start = float(done) / float(loops);
    done += count;
    return obscura::ProgressShare::New(this, start, float(done) / float(loops));
  };

  // The input's minimum (the default tie value) and largest magnitude (the scale of the moments' rounding).
  double minimum = 0.0, magnitude = 0.0;
  if (findExtent)
  {
    std::vector<double> sliceMin(nz), sliceMagnitude(nz);
    obscura::ParallelizeArray(share(1), 0, nz, [&](SizeValueType z) {
      double lo = std::numeric_limits<double>::infinity(), big = 0.0;
      for (std::size_t i = z * slice; i < (z + 1) * slice; ++i)
      {
        lo = std::min(lo, static_cast<double>(in[i]));
        big = std::max(big, std::abs(static_cast<double>(in[i])));
      }
      sliceMin[z] = lo;
      sliceMagnitude[z] = big;
    });
    minimum = *std::min_element(sliceMin.begin(), sliceMin.end());
    magnitude = *std::max_element(sliceMagnitude.begin(), sliceMagnitude.end());
  }
  // The exact share of the box at the tie value: a box mean of its indicator, read on the fly.
  typename FloatImageType::Pointer tieShare;
  if (ties)
  {
    const double b = std::isnan(m_TieValue) ? minimum : m_TieValue;
    m_TieValueUsed = b;
    tieShare = newVolume();
    obscura::separable::BoxMomentPasses([in, b](std::size_t i) { return static_cast<double>(in[i]) == b ? 1.0 : 0.0; },
                                        size,
                                        radius,
                                        tieShare->GetBufferPointer(),
                                        nullptr,
                                        share(2));
  }
  // The box statistics the method needs, by the passes of BoxMinimumMaximumImageFilter and
  // BoxMeanVarianceImageFilter; with the tie mass the minimum and maximum are the rest's, without the tied voxels.
  typename FloatImageType::Pointer lo, hi;
  if (m_Method == Method::CDFReconstruction)
  {
    lo = newVolume();
    hi = newVolume();
    obscura::separable::BoxMinimumMaximumPasses(in,
                                                size,
                                                radius,
                                                lo->GetBufferPointer(),
                                                hi->GetBufferPointer(),
                                                share(2),
                                                ties ? m_TieValueUsed : std::numeric_limits<double>::quiet_NaN());
  }
  typename FloatImageType::Pointer mean = newVolume(), variance;
  if (m_Method != Method::CDFReconstruction)
    variance = newVolume();
  obscura::separable::BoxMomentPasses([in](std::size_t i) { return static_cast<double>(in[i]); },
                                      size,
                                      radius,
                                      mean->GetBufferPointer(),
                                      variance ? variance->GetBufferPointer() : nullptr,
                                      share(2));

  // The estimate overwrites the mean, voxel by voxel.
  float *       m = mean->GetBufferPointer();
  const float * v2 = variance ? variance->GetBufferPointer() : nullptr;
  const float * vmin = lo ? lo->GetBufferPointer() : nullptr;
  const float * vmax = hi ? hi->GetBufferPointer() : nullptr;
  const float * tieFraction = tieShare ? tieShare->GetBufferPointer() : nullptr;
  const Method  method = m_Method;
  const bool    approximate = m_ApproximateErf;
  const double  b = m_TieValueUsed;
  // A box whose variance is below the rounding of its passes (1e-7 of the data's magnitude, squared) is flat, and
  // when its mean is v_p's value within that rounding, the mean is v_p. Without this a flat box's mean a rounding
  // below v_p makes Chebyshev and the Gaussian read a step (0.4 instead of 1 in ch2bet's background).
  const double rounding = 1e-7 * magnitude, flatVariance = rounding * rounding;
  // With the tangent sphere a voxel reads the statistics at another voxel: the estimate goes to a volume of its own.
  typename FloatImageType::Pointer estimate = tangent ? newVolume() : mean;
  float *                          e = estimate->GetBufferPointer();
  const long                       n[3] = { long(nx), long(ny), long(nz) };
  obscura::ParallelizeArray(share(1), 0, nz, [&](SizeValueType z) {
    for (std::size_t i = z * slice; i < (z + 1) * slice; ++i)
    {
      std::size_t j = i; // where the box statistics are read
      if (tangent)
      {
        const long       p[3] = { long(i % nx), long(i / nx % ny), long(z) };
        const CentreType c = TangentCentre(input, sphereRadius, p[0], p[1], p[2]);
        long             q[3];
        for (int d = 0; d < 3; ++d)
          q[d] = obscura::kernels::NearestIndex(c[d], n[d]);
        j = (std::size_t(q[2]) * ny + std::size_t(q[1])) * nx + std::size_t(q[0]);
      }
      const double     vp = static_cast<double>(in[i]);
      obscura::TieMass tie;
      if (tieFraction)
        tie = { b, static_cast<double>(tieFraction[j]) };
      if (tieFraction && vmin)
      {
        tie.restMinimum = vmin[j];
        tie.restMaximum = vmax[j];
      }
      double ao = 1.0;
      if (method == Method::CDFReconstruction)
        ao = obscura::CdfReconstructionOcclusion(vp, vmin[j], vmax[j], m[j], tie);
      else
      {
        const bool   flat = v2[j] <= flatVariance;
        const double boxMean = flat && std::abs(m[j] - vp) <= rounding ? vp : m[j];
        const double boxVariance = flat ? 0.0 : v2[j];
        ao = method == Method::GaussianCDF ? obscura::GaussianOcclusion(vp, boxMean, boxVariance, approximate, tie)
                                           : obscura::ChebyshevOcclusion(vp, boxMean, boxVariance);
      }
      e[i] = static_cast<float>(ao);
    }
  });
  this->GraftOutput(estimate);
}

template <typename TInputImage, typename TOutputImage>
void
VolumetricAmbientOcclusionImageFilter<TInputImage, TOutputImage>::KernelEstimate(const RadiusType & sphereRadius)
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
  m_TieValueUsed = obscura::kernels::VolumetricAmbientOcclusion(obscura::KernelBackendOf(this->GetDevice()),
                                                                this->KernelExtent(input),
                                                                this->KernelInput(input, copy),
                                                                p,
                                                                this->AllocateOutput(0)->GetBufferPointer());
}

template <typename TInputImage, typename TOutputImage>
std::vector<std::array<long, 3>>
VolumetricAmbientOcclusionImageFilter<TInputImage, TOutputImage>::SphereOffsets(const RadiusType & radius)
{
  std::vector<std::array<long, 3>> offsets;
  const long                       rx = radius[0], ry = radius[1], rz = radius[2];
  auto                             term = [](long d, long r) { return r == 0 ? 0.0 : double(d) * d / (double(r) * r); };
  for (long dz = -rz; dz <= rz; ++dz)
    for (long dy = -ry; dy <= ry; ++dy)
      for (long dx = -rx; dx <= rx; ++dx)
        if (term(dx, rx) + term(dy, ry) + term(dz, rz) <= 1.0 + 1e-12)
          offsets.push_back({ dx, dy, dz });
  return offsets;
}

template <typename TInputImage, typename TOutputImage>
double
VolumetricAmbientOcclusionImageFilter<TInputImage, TOutputImage>::ExactOcclusionAt(
  const TInputImage * input, const std::vector<std::array<long, 3>> & offsets, long x, long y, long z)
{
  const auto   size = input->GetLargestPossibleRegion().GetSize();
  const long   nx = size[0], ny = size[1], nz = size[2];
  const auto * in = input->GetBufferPointer();
  const auto   vp = in[(z * ny + y) * nx + x];
  std::size_t  inside = 0, unoccluded = 0;
  for (const auto & o : offsets)
  {
    const long qx = x + o[0], qy = y + o[1], qz = z + o[2];
    if (qx < 0 || qy < 0 || qz < 0 || qx >= nx || qy >= ny || qz >= nz)
      continue;
    ++inside;
    unoccluded += in[(qz * ny + qy) * nx + qx] <= vp;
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
  const TInputImage *                    input = this->GetInput();
  float *                                out = this->AllocateOutput(0)->GetBufferPointer();
  const auto                             size = input->GetLargestPossibleRegion().GetSize();
  const long                             nx = size[0], ny = size[1];
  const std::vector<std::array<long, 3>> offsets = SphereOffsets(radius);
  obscura::ParallelizeArray(this, 0, size[2], [&](SizeValueType zu) {
    const long z = static_cast<long>(zu);
    for (long y = 0; y < ny; ++y)
      for (long x = 0; x < nx; ++x)
        out[(z * ny + y) * nx + x] =
          static_cast<float>(m_Neighbourhood == Neighbourhood::Tangent ? ExactTangentOcclusionAt(input, radius, x, y, z)
                                                                       : ExactOcclusionAt(input, offsets, x, y, z));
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
