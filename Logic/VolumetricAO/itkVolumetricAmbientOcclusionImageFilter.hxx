#ifndef itkVolumetricAmbientOcclusionImageFilter_hxx
#define itkVolumetricAmbientOcclusionImageFilter_hxx
#include "itkVolumetricAmbientOcclusionImageFilter.h"
#include "itkBoxMeanVarianceImageFilter.h"
#include "itkBoxMinimumMaximumImageFilter.h"
#include "itkMultiThreaderBase.h"

namespace itk
{
template <typename TInputImage, typename TOutputImage>
void
VolumetricAmbientOcclusionImageFilter<TInputImage, TOutputImage>::GenerateData()
{
  const TInputImage * input = this->GetInput();
  const RadiusType radius = this->GetEffectiveRadius(input);
  m_TieValueUsed = std::numeric_limits<double>::quiet_NaN();
  if (m_Method == Method::Exact)
    return ExactCount(radius);

  const auto size = input->GetLargestPossibleRegion().GetSize();
  const std::size_t nx = size[0], ny = size[1], nz = size[2], slice = nx * ny;
  const auto * in = input->GetBufferPointer();
  MultiThreaderBase * threader = this->GetMultiThreader();
  const unsigned int workUnits = this->GetNumberOfWorkUnits();

  // The exact share of the box at the tie value: a box mean of its indicator, read on the fly.
  typename FloatImageType::Pointer tieShare;
  const bool ties = m_TieCorrection && m_Method != Method::Chebyshev;
  if (ties)
  {
    double b = m_TieValue;
    if (std::isnan(b))
    {
      std::vector<double> sliceMin(nz);
      threader->ParallelizeArray(
        0, nz,
        [&](SizeValueType z) {
          double v = std::numeric_limits<double>::infinity();
          for (std::size_t i = z * slice; i < (z + 1) * slice; ++i)
            v = std::min(v, static_cast<double>(in[i]));
          sliceMin[z] = v;
        },
        nullptr);
      b = *std::min_element(sliceMin.begin(), sliceMin.end());
    }
    m_TieValueUsed = b;
    tieShare = FloatImageType::New();
    tieShare->CopyInformation(input);
    tieShare->SetRegions(input->GetLargestPossibleRegion());
    tieShare->Allocate();
    obscura::AdviseHugePages(tieShare->GetBufferPointer(), slice * nz * sizeof(float));
    obscura::separable::BoxMomentPasses(
      [in, b](std::size_t i) { return static_cast<double>(in[i]) == b ? 1.0 : 0.0; }, size, radius,
      tieShare->GetBufferPointer(), nullptr, threader);
  }
  typename FloatImageType::Pointer lo, hi;
  if (m_Method == Method::CDFReconstruction)
  {
    auto minmax = BoxMinimumMaximumImageFilter<TInputImage, FloatImageType>::New();
    minmax->SetInput(input);
    minmax->SetRadius(radius);
    minmax->SetNumberOfWorkUnits(workUnits);
    minmax->Update();
    lo = minmax->GetMinimumOutput();
    hi = minmax->GetMaximumOutput();
    lo->DisconnectPipeline();
    hi->DisconnectPipeline();
  }
  auto moments = BoxMeanVarianceImageFilter<TInputImage, FloatImageType>::New();
  moments->SetInput(input);
  moments->SetRadius(radius);
  moments->SetComputeVariance(m_Method != Method::CDFReconstruction);
  moments->SetNumberOfWorkUnits(workUnits);
  moments->Update();
  typename FloatImageType::Pointer mean = moments->GetMeanOutput(), variance;
  mean->DisconnectPipeline();
  if (m_Method != Method::CDFReconstruction)
  {
    variance = moments->GetVarianceOutput();
    variance->DisconnectPipeline();
  }
  moments = nullptr;

  // The estimate overwrites the mean, voxel by voxel.
  float * m = mean->GetBufferPointer();
  const float * v2 = variance ? variance->GetBufferPointer() : nullptr;
  const float * vmin = lo ? lo->GetBufferPointer() : nullptr;
  const float * vmax = hi ? hi->GetBufferPointer() : nullptr;
  const float * share = tieShare ? tieShare->GetBufferPointer() : nullptr;
  const Method method = m_Method;
  const bool approximate = m_ApproximateErf;
  const double b = m_TieValueUsed;
  threader->ParallelizeArray(
    0, nz,
    [&](SizeValueType z) {
      for (std::size_t i = z * slice; i < (z + 1) * slice; ++i)
      {
        const double vp = static_cast<double>(in[i]);
        obscura::TieMass tie;
        if (share)
          tie = { b, static_cast<double>(share[i]) };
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
    },
    nullptr);
  this->GraftOutput(mean);
}

template <typename TInputImage, typename TOutputImage>
std::vector<std::array<long, 3>>
VolumetricAmbientOcclusionImageFilter<TInputImage, TOutputImage>::SphereOffsets(const RadiusType & radius)
{
  std::vector<std::array<long, 3>> offsets;
  const long rx = radius[0], ry = radius[1], rz = radius[2];
  auto term = [](long d, long r) { return r == 0 ? 0.0 : double(d) * d / (double(r) * r); };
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
  const auto size = input->GetLargestPossibleRegion().GetSize();
  const long nx = size[0], ny = size[1], nz = size[2];
  const auto * in = input->GetBufferPointer();
  const auto vp = in[(z * ny + y) * nx + x];
  std::size_t inside = 0, unoccluded = 0;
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
  const TInputImage * input = this->GetInput();
  float * out = this->AllocateOutput(0)->GetBufferPointer();
  const auto size = input->GetLargestPossibleRegion().GetSize();
  const long nx = size[0], ny = size[1];
  const std::vector<std::array<long, 3>> offsets = SphereOffsets(radius);
  this->GetMultiThreader()->ParallelizeArray(
    0, size[2],
    [&](SizeValueType zu) {
      const long z = static_cast<long>(zu);
      for (long y = 0; y < ny; ++y)
        for (long x = 0; x < nx; ++x)
          out[(z * ny + y) * nx + x] = static_cast<float>(ExactOcclusionAt(input, offsets, x, y, z));
    },
    nullptr);
}

template <typename TInputImage, typename TOutputImage>
void
VolumetricAmbientOcclusionImageFilter<TInputImage, TOutputImage>::PrintSelf(std::ostream & os, Indent indent) const
{
  Superclass::PrintSelf(os, indent);
  static const char * names[] = { "CDFReconstruction", "GaussianCDF", "Chebyshev", "Exact" };
  os << indent << "Method: " << names[static_cast<int>(m_Method)] << std::endl;
  os << indent << "ApproximateErf: " << m_ApproximateErf << std::endl;
  os << indent << "TieCorrection: " << m_TieCorrection << std::endl;
  os << indent << "TieValue: " << m_TieValue << std::endl;
  os << indent << "TieValueUsed: " << m_TieValueUsed << std::endl;
}
} // namespace itk
#endif
