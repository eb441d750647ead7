#ifndef itkBoxMinimumMaximumImageFilter_hxx
#define itkBoxMinimumMaximumImageFilter_hxx
#include "itkBoxMinimumMaximumImageFilter.h"
#include "itkMultiThreaderBase.h"

namespace itk
{
template <typename TInputImage, typename TOutputImage>
void
BoxMinimumMaximumImageFilter<TInputImage, TOutputImage>::GenerateData()
{
  using namespace obscura::separable;
  const TInputImage * input = this->GetInput();
  float * lo = this->AllocateOutput(0)->GetBufferPointer();
  float * hi = this->AllocateOutput(1)->GetBufferPointer();
  const RadiusType r = this->GetEffectiveRadius(input);
  const auto size = input->GetLargestPossibleRegion().GetSize();
  const std::size_t nx = size[0], ny = size[1], nz = size[2], slice = nx * ny;
  const auto * in = input->GetBufferPointer();
  MultiThreaderBase * threader = this->GetMultiThreader();

  // x lines then y rows of each slice; the x results go straight into the outputs, then y runs in place there.
  threader->ParallelizeArray(
    0, nz,
    [&](SizeValueType z) {
      thread_local std::vector<float> line;
      thread_local WindowScratch<float> scratch;
      line.resize(nx);
      float * smin = lo + z * slice;
      float * smax = hi + z * slice;
      for (std::size_t y = 0; y < ny; ++y)
      {
        const auto * src = in + z * slice + y * nx;
        for (std::size_t x = 0; x < nx; ++x)
          line[x] = static_cast<float>(src[x]);
        WindowReduceRows<MinOp>(line.data(), 1, nx, 1, r[0], smin + y * nx, 1, scratch);
        WindowReduceRows<MaxOp>(line.data(), 1, nx, 1, r[0], smax + y * nx, 1, scratch);
      }
      WindowReduceRows<MinOp>(smin, nx, ny, nx, r[1], smin, nx, scratch);
      WindowReduceRows<MaxOp>(smax, nx, ny, nx, r[1], smax, nx, scratch);
    },
    nullptr);
  if (r[2] == 0)
    return;
  threader->ParallelizeArray(
    0, ny,
    [&](SizeValueType y) {
      thread_local WindowScratch<float> scratch;
      WindowReduceRows<MinOp>(lo + y * nx, slice, nz, nx, r[2], lo + y * nx, slice, scratch);
      WindowReduceRows<MaxOp>(hi + y * nx, slice, nz, nx, r[2], hi + y * nx, slice, scratch);
    },
    nullptr);
}
} // namespace itk
#endif
