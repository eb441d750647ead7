#ifndef itkClampedGaussianImageFilter_hxx
#define itkClampedGaussianImageFilter_hxx
#include "itkClampedGaussianImageFilter.h"
#include "itkMultiThreaderBase.h"

namespace obscura
{
namespace separable
{
/** The three passes of ClampedGaussianImageFilter over a volume of \p size with the half kernels \p kx, \p ky,
 * \p kz (GaussianHalfKernel): out = G*in, or G*in - in when \p subtractInput (the spatial importance of eq. 7.1,
 * subtracted as each voxel's last pass writes it, which saves a pass over two volumes). \p out is allocated, of
 * the same size, and is the only volume written. */
template <class TIn, class TSize>
void
ClampedGaussianPasses(const TIn * in, const TSize & size, const std::vector<float> & kx, const std::vector<float> & ky,
                      const std::vector<float> & kz, float * out, itk::MultiThreaderBase * threader,
                      bool subtractInput)
{
  const std::size_t nx = size[0], ny = size[1], nz = size[2], slice = nx * ny;
  const std::size_t padding = kx.size() - 1;
  const bool lastPassXY = kz.size() == 1;
  // x then y on each slice, in thread-local buffers that stay in cache.
  threader->ParallelizeArray(
    0, nz,
    [&](itk::SizeValueType z) {
      thread_local std::vector<float> lines, padded;
      lines.resize(slice);
      padded.resize(nx + 2 * padding);
      for (std::size_t y = 0; y < ny; ++y)
        ConvolveLine(in + z * slice + y * nx, nx, kx, lines.data() + y * nx, padded.data());
      float * o = out + z * slice;
      ConvolveRows(lines.data(), nx, ny, nx, ky, o, nx);
      if (lastPassXY && subtractInput)
        for (std::size_t i = 0; i < slice; ++i)
          o[i] -= static_cast<float>(in[z * slice + i]);
    },
    nullptr);
  if (lastPassXY)
    return;
  // z in place, one y-row of the volume (nz rows of nx voxels) at a time.
  threader->ParallelizeArray(
    0, ny,
    [&](itk::SizeValueType y) {
      thread_local std::vector<float> column;
      column.resize(nz * nx);
      ConvolveRows(out + y * nx, slice, nz, nx, kz, column.data(), nx);
      for (std::size_t z = 0; z < nz; ++z)
      {
        const float * c = column.data() + z * nx;
        float * o = out + z * slice + y * nx;
        if (subtractInput)
        {
          const TIn * v = in + z * slice + y * nx;
          for (std::size_t x = 0; x < nx; ++x)
            o[x] = c[x] - static_cast<float>(v[x]);
        }
        else
          std::copy(c, c + nx, o);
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
ClampedGaussianImageFilter<TInputImage, TOutputImage>::GenerateData()
{
  const TInputImage * input = this->GetInput();
  TOutputImage * output = this->AllocateOutput(0);
  const RadiusType r = this->GetEffectiveRadius(input);
  using obscura::separable::GaussianHalfKernel;
  obscura::separable::ClampedGaussianPasses(input->GetBufferPointer(), input->GetLargestPossibleRegion().GetSize(),
                                            GaussianHalfKernel(r[0]), GaussianHalfKernel(r[1]),
                                            GaussianHalfKernel(r[2]), output->GetBufferPointer(),
                                            this->GetMultiThreader(), false);
}
} // namespace itk
#endif
