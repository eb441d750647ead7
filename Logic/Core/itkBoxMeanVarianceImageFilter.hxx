#ifndef itkBoxMeanVarianceImageFilter_hxx
#define itkBoxMeanVarianceImageFilter_hxx
#include "itkBoxMeanVarianceImageFilter.h"
#include "itkMultiThreaderBase.h"

namespace obscura
{
namespace separable
{
/** The passes of BoxMeanVarianceImageFilter over a volume of \p size whose voxel i has the value value(i)
 * (double): the box mean into \p meanOut and, when \p varOut is not null, the box variance into it. */
template <class Value, class TRadius, class TSize>
void
BoxMomentPasses(Value && value, const TSize & size, const TRadius & r, float * meanOut, float * varOut,
                itk::MultiThreaderBase * threader)
{
  const bool variance = varOut != nullptr;
  const std::size_t nx = size[0], ny = size[1], nz = size[2], slice = nx * ny;
  std::vector<double> countX(nx), countY(ny), countZ(nz);
  for (std::size_t i = 0; i < nx; ++i)
    countX[i] = static_cast<double>(WindowCount(i, nx, r[0]));
  for (std::size_t i = 0; i < ny; ++i)
    countY[i] = static_cast<double>(WindowCount(i, ny, r[1]));
  for (std::size_t i = 0; i < nz; ++i)
    countZ[i] = static_cast<double>(WindowCount(i, nz, r[2]));

  // Pass 1, per slice: xy-box sums of d = v - slice mean and d^2 in double.
  threader->ParallelizeArray(
    0, nz,
    [&](itk::SizeValueType z) {
      thread_local std::vector<double> s1, s2, block1, block2;
      thread_local WindowScratch<double> scratch;
      s1.resize(slice);
      block1.resize(nx * kLineBlock);
      if (variance)
      {
        s2.resize(slice);
        block2.resize(nx * kLineBlock);
      }
      const std::size_t first = z * slice;
      double total = 0.0;
      for (std::size_t i = 0; i < slice; ++i)
        total += value(first + i);
      const double reference = total / static_cast<double>(slice);
      // x lines eight at a time, interleaved.
      for (std::size_t y0 = 0; y0 < ny; y0 += kLineBlock)
      {
        const std::size_t count = LinesInBlock(y0, ny);
        const std::size_t row0 = first + y0 * nx;
        auto shifted = [&](std::size_t j, std::size_t x) { return value(row0 + j * nx + x) - reference; };
        GatherLineBlock(nx, count, shifted, block1.data());
        WindowReduceRows<SumOp, kLineBlock>(block1.data(), kLineBlock, nx, kLineBlock, r[0], block1.data(),
                                            kLineBlock, scratch);
        ScatterLineBlock(block1.data(), nx, count, s1.data() + y0 * nx, nx);
        if (variance)
        {
          GatherLineBlock(nx, count, [&](std::size_t j, std::size_t x) { const double d = shifted(j, x); return d * d; },
                          block2.data());
          WindowReduceRows<SumOp, kLineBlock>(block2.data(), kLineBlock, nx, kLineBlock, r[0], block2.data(),
                                              kLineBlock, scratch);
          ScatterLineBlock(block2.data(), nx, count, s2.data() + y0 * nx, nx);
        }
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
          meanOut[first + i] = static_cast<float>(reference + m - value(first + i));
          if (variance)
            varOut[z * slice + i] = static_cast<float>(std::max(0.0, s2[i] / n - m * m));
        }
    },
    nullptr);

  // Pass 2, per y-row, in blocks of x so that the columns being combined stay in cache: combine the xy-boxes
  // along z in double, shifted by each column's mean.
  constexpr std::size_t kBlock = 32;
  threader->ParallelizeArray(
    0, ny,
    [&](itk::SizeValueType y) {
      thread_local std::vector<double> b, c, a, reference;
      thread_local WindowScratch<double> scratch;
      for (std::size_t x0 = 0; x0 < nx; x0 += kBlock)
      {
        const std::size_t w = std::min(kBlock, nx - x0);
        b.resize(nz * w);
        reference.assign(w, 0.0);
        if (variance)
        {
          a.resize(nz * w);
          c.resize(nz * w);
        }
        for (std::size_t z = 0; z < nz; ++z)
        {
          const std::size_t o = z * slice + y * nx + x0;
          for (std::size_t x = 0; x < w; ++x)
          {
            b[z * w + x] = value(o + x) + static_cast<double>(meanOut[o + x]);
            reference[x] += b[z * w + x];
            if (variance)
              a[z * w + x] = varOut[o + x];
          }
        }
        for (std::size_t x = 0; x < w; ++x)
          reference[x] /= static_cast<double>(nz);
        for (std::size_t z = 0; z < nz; ++z)
          for (std::size_t x = 0; x < w; ++x)
          {
            const double d = b[z * w + x] - reference[x];
            b[z * w + x] = d;
            if (variance)
              c[z * w + x] = d * d;
          }
        WindowReduceRows<SumOp>(b.data(), w, nz, w, r[2], b.data(), w, scratch);
        if (variance)
        {
          WindowReduceRows<SumOp>(a.data(), w, nz, w, r[2], a.data(), w, scratch);
          WindowReduceRows<SumOp>(c.data(), w, nz, w, r[2], c.data(), w, scratch);
        }
        for (std::size_t z = 0; z < nz; ++z)
        {
          const std::size_t o = z * slice + y * nx + x0;
          const double n = countZ[z];
          for (std::size_t x = 0; x < w; ++x)
          {
            const double m = b[z * w + x] / n;
            meanOut[o + x] = static_cast<float>(reference[x] + m);
            if (variance)
              varOut[o + x] = static_cast<float>(std::max(0.0, a[z * w + x] / n + (c[z * w + x] / n - m * m)));
          }
        }
      }
    },
    nullptr);
}
} // namespace separable
} // namespace obscura

namespace itk
{
template <typename TInputImage, typename TOutputImage>
void
BoxMeanVarianceImageFilter<TInputImage, TOutputImage>::GenerateData()
{
  const TInputImage * input = this->GetInput();
  float * meanOut = this->AllocateOutput(0)->GetBufferPointer();
  float * varOut = nullptr;
  if (m_ComputeVariance)
    varOut = this->AllocateOutput(1)->GetBufferPointer();
  else // an empty output rather than a stale one
  {
    this->GetOutput(1)->SetBufferedRegion(typename TOutputImage::RegionType());
    this->GetOutput(1)->Allocate();
  }
  const auto * in = input->GetBufferPointer();
  obscura::separable::BoxMomentPasses([in](std::size_t i) { return static_cast<double>(in[i]); },
                                      input->GetLargestPossibleRegion().GetSize(), this->GetEffectiveRadius(input),
                                      meanOut, varOut, this->GetMultiThreader());
}
} // namespace itk
#endif
