// SPDX-License-Identifier: BSD-3-Clause
#ifndef itkCentralDifferenceGradientImageFilter_hxx
#define itkCentralDifferenceGradientImageFilter_hxx
#include "itkCentralDifferenceGradientImageFilter.h"
#include "obscuraGradient.h"
#include "obscuraHugePageAllocator.h"

#include <algorithm>
#include <type_traits>

namespace itk
{
template <typename TInputImage, typename TOutputImage>
void
CentralDifferenceGradientImageFilter<TInputImage, TOutputImage>::GenerateInputRequestedRegion()
{
  Superclass::GenerateInputRequestedRegion();
  auto * input = const_cast<TInputImage *>(this->GetInput());
  if (!input)
    return;
  typename TInputImage::RegionType region = this->GetOutput()->GetRequestedRegion();
  region.PadByRadius(1);
  region.Crop(input->GetLargestPossibleRegion());
  input->SetRequestedRegion(region);
}

template <typename TInputImage, typename TOutputImage>
void
CentralDifferenceGradientImageFilter<TInputImage, TOutputImage>::BeforeThreadedGenerateData()
{
  // The output is allocated but untouched: first-touch faults in 2 MiB pages instead of 4 KiB ones (a CT's
  // 110 MiB of gradients otherwise cost about as much in page faults as in arithmetic).
  TOutputImage * output = this->GetOutput();
  obscura::AdviseHugePages(output->GetBufferPointer(),
                           output->GetBufferedRegion().GetNumberOfPixels() * sizeof(typename TOutputImage::PixelType));
}

template <typename TInputImage, typename TOutputImage>
void
CentralDifferenceGradientImageFilter<TInputImage, TOutputImage>::GenerateData()
{
  const TInputImage * input = this->GetInput();
  TOutputImage *      output = this->GetOutput();
  // The kernel takes whole images; a streamed piece goes through the threads.
  const bool whole = input->GetBufferedRegion() == input->GetLargestPossibleRegion() &&
                     output->GetRequestedRegion() == output->GetLargestPossibleRegion();
  auto onKernels = [&] {
    this->AllocateOutputs();
    obscura::kernels::GradientGrid grid;
    obscura::CopyGridInto(input, grid);
    obscura::kernels::CentralDifferenceGradient(obscura::KernelBackendOf(m_Device),
                                                grid,
                                                input->GetBufferPointer(),
                                                output->GetBufferPointer()->GetDataPointer());
  };
  m_DeviceUsed = obscura::RunKernelsOrCpu(
    whole ? m_Device : obscura::CpuChoice(m_Device), "gradient", onKernels, [&] { Superclass::GenerateData(); });
}

template <typename TInputImage, typename TOutputImage>
void
CentralDifferenceGradientImageFilter<TInputImage, TOutputImage>::DynamicThreadedGenerateData(
  const OutputImageRegionType & outputRegionForThread)
{
  const TInputImage * input = this->GetInput();
  TOutputImage *      output = this->GetOutput();

  // GradientImageFilter's coefficients (an itk::Image refuses zero spacing): DerivativeOperator's (-0.5, 0, 0.5) scaled
  // in double, stored as float.
  double minus[3], plus[3];
  for (unsigned int a = 0; a < 3; ++a)
  {
    const double scale = 1.0 / input->GetSpacing()[a];
    minus[a] = static_cast<float>(-0.5f * scale);
    plus[a] = static_cast<float>(0.5f * scale);
  }
  const auto & direction = input->GetDirection();
  bool         identity = true;
  for (unsigned int i = 0; i < 3; ++i)
    for (unsigned int j = 0; j < 3; ++j)
      identity &= direction[i][j] == (i == j ? 1.0 : 0.0);

  // Neighbours are clamped to the image (zero-flux Neumann) and addressed in the input's buffer.
  const auto    whole = input->GetLargestPossibleRegion();
  const auto    buffered = input->GetBufferedRegion();
  const float * buffer = input->GetBufferPointer();
  const auto    bufferStart = buffered.GetIndex();
  const auto    bufferSize = buffered.GetSize();
  const auto    lo = whole.GetIndex();
  const auto    hi = whole.GetUpperIndex();
  auto          address = [&](IndexValueType x, IndexValueType y, IndexValueType z) {
    return buffer + (x - bufferStart[0]) +
           static_cast<OffsetValueType>(bufferSize[0]) *
             ((y - bufferStart[1]) + static_cast<OffsetValueType>(bufferSize[1]) * (z - bufferStart[2]));
  };

  const auto           start = outputRegionForThread.GetIndex();
  const auto           size = outputRegionForThread.GetSize();
  const IndexValueType x0 = start[0], x1 = start[0] + static_cast<IndexValueType>(size[0]) - 1;
  // One instantiation per case, so the voxel loop carries no test of the direction.
  auto run = [&](auto identityDirection) {
    constexpr bool identity = decltype(identityDirection)::value;
    for (IndexValueType z = start[2]; z < start[2] + static_cast<IndexValueType>(size[2]); ++z)
      for (IndexValueType y = start[1]; y < start[1] + static_cast<IndexValueType>(size[1]); ++y)
      {
        const float * row = address(0, y, z);
        const float * yMinus = address(0, std::max(y - 1, lo[1]), z);
        const float * yPlus = address(0, std::min(y + 1, hi[1]), z);
        const float * zMinus = address(0, y, std::max(z - 1, lo[2]));
        const float * zPlus = address(0, y, std::min(z + 1, hi[2]));
        auto *        out = &output->GetPixel({ { x0, y, z } });
        for (IndexValueType x = x0; x <= x1; ++x, ++out)
        {
          const IndexValueType xm = x > lo[0] ? x - 1 : x, xp = x < hi[0] ? x + 1 : x;
          // NeighborhoodInnerProduct's order: from +0, the lower neighbour's term first (the centre's zero
          // coefficient adds a signed zero, which changes nothing after that first term).
          double gx = 0.0, gy = 0.0, gz = 0.0;
          gx += minus[0] * row[xm];
          gx += plus[0] * row[xp];
          gy += minus[1] * yMinus[x];
          gy += plus[1] * yPlus[x];
          gz += minus[2] * zMinus[x];
          gz += plus[2] * zPlus[x];
          const float g[3] = { static_cast<float>(gx), static_cast<float>(gy), static_cast<float>(gz) };
          if constexpr (identity) // the rotation below by the identity gives g back, but from +0: a difference of
          {                       // denormals rounded to -0 becomes +0 (a non-finite g is kept to its component)
            (*out)[0] = g[0] + 0.0f;
            (*out)[1] = g[1] + 0.0f;
            (*out)[2] = g[2] + 0.0f;
          }
          else
            for (unsigned int i = 0; i < 3; ++i)
            {
              double sum = 0.0;
              for (unsigned int j = 0; j < 3; ++j)
                sum += direction[i][j] * g[j];
              (*out)[i] = static_cast<float>(sum);
            }
        }
      }
  };
  if (identity)
    run(std::true_type());
  else
    run(std::false_type());
}
} // namespace itk
#endif
