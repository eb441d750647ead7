#ifndef itkVolumetricObscuranceImageFilter_hxx
#define itkVolumetricObscuranceImageFilter_hxx
#include "itkVolumetricObscuranceImageFilter.h"
#include "itkMultiThreaderBase.h"
#include "obscuraError.h"
#include "obscuraRayGeometry.h"
#include "obscuraViewpointSphere.h"
#include "obscuraVoxelLines.h"
#include <algorithm>
#include <cmath>
#include <vector>

namespace itk
{
template <typename TInputImage, typename TOutputImage>
VolumetricObscuranceImageFilter<TInputImage, TOutputImage>::VolumetricObscuranceImageFilter()
{
  m_AmbientColor.Fill(1.0f);
  this->SetNumberOfRequiredInputs(1);
  this->SetNumberOfRequiredOutputs(1);
  this->SetNthOutput(1, this->MakeOutput(1));
}

template <typename TInputImage, typename TOutputImage>
DataObject::Pointer
VolumetricObscuranceImageFilter<TInputImage, TOutputImage>::MakeOutput(DataObjectPointerArraySizeType idx)
{
  if (idx == 1)
    return ColorImageType::New().GetPointer();
  return Superclass::MakeOutput(idx);
}

template <typename TInputImage, typename TOutputImage>
auto
VolumetricObscuranceImageFilter<TInputImage, TOutputImage>::GetColorOutput() -> ColorImageType *
{
  return dynamic_cast<ColorImageType *>(this->ProcessObject::GetOutput(1));
}

template <typename TInputImage, typename TOutputImage>
double
VolumetricObscuranceImageFilter<TInputImage, TOutputImage>::Rho(RhoEnum rho, double x)
{
  switch (rho)
  {
    case RhoEnum::AllOrNothing:
      return 0.0;
    case RhoEnum::Linear:
      return x;
    case RhoEnum::Exponential:
      return -std::expm1(-x);
    default:
      return std::sqrt(x);
  }
}

template <typename TInputImage, typename TOutputImage>
auto
VolumetricObscuranceImageFilter<TInputImage, TOutputImage>::MakeDistanceTable(const obscura::VoxelLines & lines,
                                                                               const glm::dvec3 & spacing,
                                                                               double dmax, RhoEnum rhoFunction,
                                                                               uint32_t scale) -> DistanceTable
{
  const int steps = lines.Steps();
  const glm::dvec3 stepMM = lines.Step() * spacing;
  DistanceTable t;
  t.stepLength = std::sqrt(stepMM.x * stepMM.x + stepMM.y * stepMM.y + stepMM.z * stepMM.z);
  t.rho.assign(steps + 1, 1.0);
  t.rhoQ.assign(steps + 1, scale);
  t.within.assign(steps + 1, 0);
  for (int k = 1; k <= steps; ++k)
  {
    const double d = k * t.stepLength;
    if (d <= dmax)
    {
      t.within[k] = 1;
      t.rho[k] = Rho(rhoFunction, d / dmax);
      t.rhoQ[k] = Quantize(t.rho[k], scale);
    }
  }
  return t;
}

template <typename TInputImage, typename TOutputImage>
void
VolumetricObscuranceImageFilter<TInputImage, TOutputImage>::GenerateInputRequestedRegion()
{
  Superclass::GenerateInputRequestedRegion();
  if (auto * input = const_cast<TInputImage *>(this->GetInput()))
    input->SetRequestedRegionToLargestPossibleRegion();
}

template <typename TInputImage, typename TOutputImage>
void
VolumetricObscuranceImageFilter<TInputImage, TOutputImage>::EnlargeOutputRequestedRegion(DataObject * output)
{
  Superclass::EnlargeOutputRequestedRegion(output);
  output->SetRequestedRegionToLargestPossibleRegion();
}

template <typename TInputImage, typename TOutputImage>
void
VolumetricObscuranceImageFilter<TInputImage, TOutputImage>::VerifyPreconditions() ITKv5_CONST
{
  Superclass::VerifyPreconditions();
  if (!obscura::ViewpointSphere::IsValidCount(int(m_NumberOfDirections)))
    itkExceptionMacro("NumberOfDirections must be 12, 42, 162, 642 or 2562, not " << m_NumberOfDirections);
  if (!(m_MaximumDistance > 0.0) || !std::isfinite(m_MaximumDistance))
    itkExceptionMacro("MaximumDistance must be positive and finite, not " << m_MaximumDistance);
  if ((m_ColorBleeding || m_Density == DensityEnum::Opacity) && m_Classification.Size() < 2)
    itkExceptionMacro("colour bleeding and opacity density need a classification (transfer function)");
}

template <typename TInputImage, typename TOutputImage>
void
VolumetricObscuranceImageFilter<TInputImage, TOutputImage>::GenerateData()
{
  const TInputImage * input = this->GetInput();
  TOutputImage * output = this->GetOutput();
  output->SetBufferedRegion(output->GetRequestedRegion());
  output->Allocate();
  ColorImageType * colorOutput = this->GetColorOutput();
  const bool color = m_ColorBleeding;
  if (color)
  {
    colorOutput->CopyInformation(output);
    colorOutput->SetRegions(output->GetLargestPossibleRegion());
    colorOutput->Allocate();
  }

  const obscura::VolumeGeometry geometry = obscura::VolumeGeometry::FromImage(input);
  const std::array<int, 3> size{ geometry.size[0], geometry.size[1], geometry.size[2] };
  const std::size_t voxels = std::size_t(size[0]) * size[1] * size[2];
  const float * intensity = input->GetBufferPointer();

  // The density the occlusion test compares: the voxels themselves or their classified opacity.
  std::vector<float> opacityDensity;
  const float * density = intensity;
  const auto indexer = m_Classification.Size() >= 2 ? m_Classification.Indexer()
                                                     : obscura::Classification::ScalarIndexer{ 0.0, 0.0, 0 };
  if (m_Density == DensityEnum::Opacity)
  {
    opacityDensity.resize(voxels);
    for (std::size_t i = 0; i < voxels; ++i)
      opacityDensity[i] = m_Classification.opacity[indexer(intensity[i])];
    density = opacityDensity.data();
  }

  const uint32_t scale = FixedPointScale(m_NumberOfDirections);
  std::vector<uint32_t> sum(voxels, 0u);
  std::vector<uint32_t> colorSum(color ? 3 * voxels : 0, 0u);
  uint32_t ambientQ[3];
  for (int c = 0; c < 3; ++c)
    ambientQ[c] = Quantize(std::clamp(double(m_AmbientColor[c]), 0.0, 1.0), scale);
  const float * rgb = m_Classification.rgb.data();

  const double minSpacing = std::min({ geometry.spacing.x, geometry.spacing.y, geometry.spacing.z });
  const double dmax = m_MaximumDistance * minSpacing; // mm
  const obscura::ViewpointSphere sphere{ int(m_NumberOfDirections) };
  MultiThreaderBase * threader = this->GetMultiThreader();

  for (int dir = 0; dir < sphere.Size(); ++dir)
  {
    const obscura::VoxelLines lines(size, geometry.physicalToIndex * sphere.Direction(dir));
    const int steps = lines.Steps();
    const DistanceTable table = MakeDistanceTable(lines, geometry.spacing, dmax, m_Rho, scale);
    const double * rho = table.rho.data();
    const uint32_t * rhoQ = table.rhoQ.data();
    const char * within = table.within.data();

    // Chunks of consecutive lines; lines never share a voxel, so chunks write disjoint voxels.
    const std::size_t lineCount = lines.LineCount();
    const std::size_t chunkSize = 256;
    const std::size_t chunks = (lineCount + chunkSize - 1) / chunkSize;
    const std::ptrdiff_t * offsets = lines.StepOffsets().data();
    threader->ParallelizeArray(
      0, chunks,
      [&](SizeValueType chunk) {
        std::vector<int> stackStep(steps);
        std::vector<float> stackDensity(steps);
        std::vector<std::ptrdiff_t> stackVoxel(steps);
        const std::size_t last = std::min(lineCount, (chunk + 1) * chunkSize);
        for (std::size_t l = chunk * chunkSize; l < last; ++l)
        {
          const obscura::VoxelLines::Line line = lines.GetLine(l);
          int top = 0;
          for (int s = line.begin; s < line.end; ++s)
          {
            const std::ptrdiff_t voxel = line.base + offsets[s];
            const float dv = density[voxel];
            if (top > 0 && dv > stackDensity[top - 1])
            {
              // This voxel is the nearest occluder of every stacked voxel of lower density.
              const float * occluderColor = color ? rgb + 3 * indexer(intensity[voxel]) : nullptr;
              do
              {
                --top;
                const int k = s - stackStep[top];
                const std::ptrdiff_t p = stackVoxel[top];
                sum[p] += rhoQ[k];
                if (color)
                {
                  uint32_t * cs = &colorSum[3 * p];
                  if (!within[k])
                    for (int c = 0; c < 3; ++c)
                      cs[c] += ambientQ[c]; // beyond d_max: unoccluded
                  else
                    for (int c = 0; c < 3; ++c)
                      cs[c] += Quantize(double(occluderColor[c]) * rho[k], scale);
                }
              } while (top > 0 && dv > stackDensity[top - 1]);
            }
            stackStep[top] = s;
            stackDensity[top] = dv;
            stackVoxel[top] = voxel;
            ++top;
          }
          // Left on the stack: nothing denser ahead, unoccluded.
          for (int i = 0; i < top; ++i)
          {
            const std::ptrdiff_t p = stackVoxel[i];
            sum[p] += scale;
            if (color)
              for (int c = 0; c < 3; ++c)
                colorSum[3 * p + c] += ambientQ[c];
          }
        }
      },
      nullptr);
    this->UpdateProgress(float(dir + 1) / float(sphere.Size()));
  }

  const double total = double(scale) * m_NumberOfDirections;
  auto * out = output->GetBufferPointer();
  for (std::size_t i = 0; i < voxels; ++i)
    out[i] = static_cast<typename TOutputImage::PixelType>(sum[i] / total);
  if (color)
  {
    ColorType * cout = colorOutput->GetBufferPointer();
    for (std::size_t i = 0; i < voxels; ++i)
      for (int c = 0; c < 3; ++c)
        cout[i][c] = float(colorSum[3 * i + c] / total);
  }
}

template <typename TInputImage, typename TOutputImage>
void
VolumetricObscuranceImageFilter<TInputImage, TOutputImage>::PrintSelf(std::ostream & os, Indent indent) const
{
  Superclass::PrintSelf(os, indent);
  os << indent << "NumberOfDirections: " << m_NumberOfDirections << std::endl;
  os << indent << "MaximumDistance: " << m_MaximumDistance << std::endl;
  os << indent << "Rho: " << m_Rho << std::endl;
  os << indent << "Density: " << m_Density << std::endl;
  os << indent << "ColorBleeding: " << m_ColorBleeding << std::endl;
  os << indent << "AmbientColor: " << m_AmbientColor << std::endl;
  os << indent << "TransferFunctionEntries: " << m_Classification.Size() << std::endl;
}
} // namespace itk
#endif
