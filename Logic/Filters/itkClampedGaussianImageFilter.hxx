#ifndef itkClampedGaussianImageFilter_hxx
#define itkClampedGaussianImageFilter_hxx
#include "itkClampedGaussianImageFilter.h"
#include "itkMultiThreaderBase.h"

namespace itk
{
template <typename TInputImage, typename TOutputImage>
void
ClampedGaussianImageFilter<TInputImage, TOutputImage>::GenerateData()
{
  using namespace obscura::separable;
  const TInputImage * input = this->GetInput();
  TOutputImage * output = this->AllocateOutput(0);
  const RadiusType radius = this->GetEffectiveRadius(input);
  const auto size = input->GetLargestPossibleRegion().GetSize();
  const std::size_t nx = size[0], ny = size[1], nz = size[2], slice = nx * ny;
  const std::vector<float> kx = GaussianHalfKernel(radius[0]), ky = GaussianHalfKernel(radius[1]),
                           kz = GaussianHalfKernel(radius[2]);
  const auto * in = input->GetBufferPointer();
  float * out = output->GetBufferPointer();
  MultiThreaderBase * threader = this->GetMultiThreader();

  // x then y on each slice, in thread-local buffers that stay in cache.
  threader->ParallelizeArray(
    0, nz,
    [&](SizeValueType z) {
      thread_local std::vector<float> lines, padded;
      lines.resize(slice);
      padded.resize(nx + 2 * radius[0]);
      for (std::size_t y = 0; y < ny; ++y)
        ConvolveLine(in + z * slice + y * nx, nx, kx, lines.data() + y * nx, padded.data());
      ConvolveRows(lines.data(), nx, ny, nx, ky, out + z * slice, nx);
    },
    nullptr);
  if (radius[2] == 0)
    return;
  // z in place, one y-row of the volume (nz rows of nx voxels) at a time.
  threader->ParallelizeArray(
    0, ny,
    [&](SizeValueType y) {
      thread_local std::vector<float> column;
      column.resize(nz * nx);
      ConvolveRows(out + y * nx, slice, nz, nx, kz, column.data(), nx);
      for (std::size_t z = 0; z < nz; ++z)
        std::copy(column.data() + z * nx, column.data() + (z + 1) * nx, out + z * slice + y * nx);
    },
    nullptr);
}
} // namespace itk
#endif
