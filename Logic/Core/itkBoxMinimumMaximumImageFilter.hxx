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

  // x lines, eight at a time (interleaved), then y rows of each slice; the x results go straight into the
  // outputs, then y runs in place there.
  threader->ParallelizeArray(
    0, nz,
    [&](SizeValueType z) {
      thread_local std::vector<float> block, blockMin, blockMax;
      thread_local WindowScratch<float> scratch;
      block.resize(nx * kLineBlock);
      blockMin.resize(nx * kLineBlock);
      blockMax.resize(nx * kLineBlock);
      float * smin = lo + z * slice;
      float * smax = hi + z * slice;
      for (std::size_t y0 = 0; y0 < ny; y0 += kLineBlock)
      {
        const std::size_t count = LinesInBlock(y0, ny);
        const auto * src = in + z * slice + y0 * nx;
        GatherLineBlock(nx, count, [&](std::size_t j, std::size_t x) { return static_cast<float>(src[j * nx + x]); },
                        block.data());
        WindowReduceRows<MinOp, kLineBlock>(block.data(), kLineBlock, nx, kLineBlock, r[0], blockMin.data(),
                                            kLineBlock, scratch);
        WindowReduceRows<MaxOp, kLineBlock>(block.data(), kLineBlock, nx, kLineBlock, r[0], blockMax.data(),
                                            kLineBlock, scratch);
        ScatterLineBlock(blockMin.data(), nx, count, smin + y0 * nx, nx);
        ScatterLineBlock(blockMax.data(), nx, count, smax + y0 * nx, nx);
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
