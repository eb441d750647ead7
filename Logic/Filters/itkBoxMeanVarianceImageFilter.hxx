#ifndef itkBoxMeanVarianceImageFilter_hxx
#define itkBoxMeanVarianceImageFilter_hxx
#include "itkBoxMeanVarianceImageFilter.h"
#include "itkMultiThreaderBase.h"

namespace itk
{
template <typename TInputImage, typename TOutputImage>
void
BoxMeanVarianceImageFilter<TInputImage, TOutputImage>::GenerateData()
{
  using namespace obscura::separable;
  const TInputImage * input = this->GetInput();
  const bool variance = m_ComputeVariance;
  float * meanOut = this->AllocateOutput(0)->GetBufferPointer();
  float * varOut = nullptr;
  if (variance)
    varOut = this->AllocateOutput(1)->GetBufferPointer();
  else // an empty output rather than a stale one
  {
    this->GetOutput(1)->SetBufferedRegion(typename TOutputImage::RegionType());
    this->GetOutput(1)->Allocate();
  }
  const RadiusType r = this->GetEffectiveRadius(input);
  const auto size = input->GetLargestPossibleRegion().GetSize();
  const std::size_t nx = size[0], ny = size[1], nz = size[2], slice = nx * ny;
  const auto * in = input->GetBufferPointer();
  std::vector<double> countX(nx), countY(ny), countZ(nz);
  for (std::size_t i = 0; i < nx; ++i)
    countX[i] = static_cast<double>(WindowCount(i, nx, r[0]));
  for (std::size_t i = 0; i < ny; ++i)
    countY[i] = static_cast<double>(WindowCount(i, ny, r[1]));
  for (std::size_t i = 0; i < nz; ++i)
    countZ[i] = static_cast<double>(WindowCount(i, nz, r[2]));
  MultiThreaderBase * threader = this->GetMultiThreader();

  // Pass 1, per slice: xy-box sums of d = v - slice mean and d^2 in double.
  threader->ParallelizeArray(
    0, nz,
    [&](SizeValueType z) {
      thread_local std::vector<double> s1, s2, line1, line2;
      thread_local WindowScratch<double> scratch;
      s1.resize(slice);
      line1.resize(nx);
      if (variance)
      {
        s2.resize(slice);
        line2.resize(nx);
      }
      const auto * src = in + z * slice;
      double total = 0.0;
      for (std::size_t i = 0; i < slice; ++i)
        total += static_cast<double>(src[i]);
      const double reference = total / static_cast<double>(slice);
      for (std::size_t y = 0; y < ny; ++y)
      {
        for (std::size_t x = 0; x < nx; ++x)
        {
          const double d = static_cast<double>(src[y * nx + x]) - reference;
          line1[x] = d;
          if (variance)
            line2[x] = d * d;
        }
        WindowReduceRows<SumOp>(line1.data(), 1, nx, 1, r[0], s1.data() + y * nx, 1, scratch);
        if (variance)
          WindowReduceRows<SumOp>(line2.data(), 1, nx, 1, r[0], s2.data() + y * nx, 1, scratch);
      }
      WindowReduceRows<SumOp>(s1.data(), nx, ny, nx, r[1], s1.data(), nx, scratch);
      if (variance)
        WindowReduceRows<SumOp>(s2.data(), nx, ny, nx, r[1], s2.data(), nx, scratch);
      for (std::size_t y = 0; y < ny; ++y)
        for (std::size_t x = 0; x < nx; ++x)
        {
          const std::size_t i = y * nx + x;
          const double n = countX[x] * countY[y];
          const double m = s1[i] / n; // mean of d
          meanOut[z * slice + i] = static_cast<float>(reference + m - static_cast<double>(src[i]));
          if (variance)
            varOut[z * slice + i] = static_cast<float>(std::max(0.0, s2[i] / n - m * m));
        }
    },
    nullptr);

  // Pass 2, per y-row: combine the xy-boxes along z in double, shifted by each column's mean.
  threader->ParallelizeArray(
    0, ny,
    [&](SizeValueType y) {
      thread_local std::vector<double> b, c, a, reference;
      thread_local WindowScratch<double> scratch;
      b.resize(nz * nx);
      reference.assign(nx, 0.0);
      if (variance)
      {
        a.resize(nz * nx);
        c.resize(nz * nx);
      }
      for (std::size_t z = 0; z < nz; ++z)
      {
        const std::size_t o = z * slice + y * nx;
        for (std::size_t x = 0; x < nx; ++x)
        {
          b[z * nx + x] = static_cast<double>(in[o + x]) + static_cast<double>(meanOut[o + x]);
          reference[x] += b[z * nx + x];
          if (variance)
            a[z * nx + x] = varOut[o + x];
        }
      }
      for (std::size_t x = 0; x < nx; ++x)
        reference[x] /= static_cast<double>(nz);
      for (std::size_t z = 0; z < nz; ++z)
        for (std::size_t x = 0; x < nx; ++x)
        {
          const double d = b[z * nx + x] - reference[x];
          b[z * nx + x] = d;
          if (variance)
            c[z * nx + x] = d * d;
        }
      WindowReduceRows<SumOp>(b.data(), nx, nz, nx, r[2], b.data(), nx, scratch);
      if (variance)
      {
        WindowReduceRows<SumOp>(a.data(), nx, nz, nx, r[2], a.data(), nx, scratch);
        WindowReduceRows<SumOp>(c.data(), nx, nz, nx, r[2], c.data(), nx, scratch);
      }
      for (std::size_t z = 0; z < nz; ++z)
      {
        const std::size_t o = z * slice + y * nx;
        const double n = countZ[z];
        for (std::size_t x = 0; x < nx; ++x)
        {
          const double m = b[z * nx + x] / n;
          meanOut[o + x] = static_cast<float>(reference[x] + m);
          if (variance)
            varOut[o + x] = static_cast<float>(std::max(0.0, a[z * nx + x] / n + (c[z * nx + x] / n - m * m)));
        }
      }
    },
    nullptr);
}
} // namespace itk
#endif
