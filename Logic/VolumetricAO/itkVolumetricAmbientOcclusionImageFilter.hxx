#ifndef itkVolumetricAmbientOcclusionImageFilter_hxx
#define itkVolumetricAmbientOcclusionImageFilter_hxx
#include "itkVolumetricAmbientOcclusionImageFilter.h"
#include "obscuraSeparableFilterPasses.h"

namespace itk
{
template <typename TInputImage, typename TOutputImage>
void
VolumetricAmbientOcclusionImageFilter<TInputImage, TOutputImage>::GenerateData()
{
  const TInputImage * input = this->GetInput();
  const RadiusType    radius = this->GetEffectiveRadius(input);
  m_TieValueUsed = std::numeric_limits<double>::quiet_NaN();
  if (m_Method == Method::Exact)
    return ExactCount(radius);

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
  const bool     findMinimum = ties && std::isnan(m_TieValue);
  const unsigned loops =
    (findMinimum ? 1 : 0) + (ties ? 2 : 0) + (m_Method == Method::CDFReconstruction ? 2 : 0) + 2 + 1;
  unsigned done = 0;
  auto     share = [&](unsigned count) {
    const float start = float(done) / float(loops);
    done += count;
    return obscura::ProgressShare::New(this, start, float(done) / float(loops));
  };

  // The exact share of the box at the tie value: a box mean of its indicator, read on the fly.
  typename FloatImageType::Pointer tieShare;
  if (ties)
  {
    double b = m_TieValue;
    if (findMinimum)
    {
      std::vector<double> sliceMin(nz);
      obscura::ParallelizeArray(share(1), 0, nz, [&](SizeValueType z) {
        double v = std::numeric_limits<double>::infinity();
        for (std::size_t i = z * slice; i < (z + 1) * slice; ++i)
          v = std::min(v, static_cast<double>(in[i]));
        sliceMin[z] = v;
      });
      b = *std::min_element(sliceMin.begin(), sliceMin.end());
    }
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
  // BoxMeanVarianceImageFilter.
  typename FloatImageType::Pointer lo, hi;
  if (m_Method == Method::CDFReconstruction)
  {
    lo = newVolume();
    hi = newVolume();
    obscura::separable::BoxMinimumMaximumPasses(
      in, size, radius, lo->GetBufferPointer(), hi->GetBufferPointer(), share(2));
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
  obscura::ParallelizeArray(share(1), 0, nz, [&](SizeValueType z) {
    for (std::size_t i = z * slice; i < (z + 1) * slice; ++i)
    {
      const double     vp = static_cast<double>(in[i]);
      obscura::TieMass tie;
      if (tieFraction)
        tie = { b, static_cast<double>(tieFraction[i]) };
      double ao = 1.0;
      switch (method)
      {
        case Method::CDFReconstruction:
          ao = obscura::CdfReconstructionOcclusion(vp, vmin[i], vmax[i], m[i], tie);
          break;
        case Method::GaussianCDF:
          ao = obscura::GaussianOcclusion(vp, m[i], v2[i], approximate, tie);
          break;
        default:
          ao = obscura::ChebyshevOcclusion(vp, m[i], v2[i]);
      }
      m[i] = static_cast<float>(ao);
    }
  });
  this->GraftOutput(mean);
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
        out[(z * ny + y) * nx + x] = static_cast<float>(ExactOcclusionAt(input, offsets, x, y, z));
  });
}

template <typename TInputImage, typename TOutputImage>
void
VolumetricAmbientOcclusionImageFilter<TInputImage, TOutputImage>::PrintSelf(std::ostream & os, Indent indent) const
{
  Superclass::PrintSelf(os, indent);
  os << indent << "Method: " << m_Method << std::endl;
  os << indent << "ApproximateErf: " << m_ApproximateErf << std::endl;
  os << indent << "TieCorrection: " << m_TieCorrection << std::endl;
  os << indent << "TieValue: " << m_TieValue << std::endl;
  os << indent << "TieValueUsed: " << m_TieValueUsed << std::endl;
}
} // namespace itk
#endif
