// SPDX-License-Identifier: BSD-3-Clause
#ifndef itkVolumetricObscuranceImageFilter_hxx
#define itkVolumetricObscuranceImageFilter_hxx
#include "itkVolumetricObscuranceImageFilter.h"
#include "obscuraError.h"
#include "obscuraFilterThreading.h"
#include "obscuraHugePageAllocator.h"
#include "obscuraRayGeometry.h"
#include "obscuraViewpointSphere.h"
#include "obscuraVoxelLines.h"
#include "obscuraObscurance.h"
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
  return obscura::kernels::ObscuranceRhoValue(rho, x);
}

template <typename TInputImage, typename TOutputImage>
auto
VolumetricObscuranceImageFilter<TInputImage, TOutputImage>::MakeDistanceTable(const obscura::VoxelLines & lines,
                                                                              const glm::dvec3 & spacing, double dmax,
                                                                              RhoEnum rhoFunction, uint32_t scale)
  -> DistanceTable
{
  const double                                mm[3] = { spacing.x, spacing.y, spacing.z };
  const obscura::kernels::ObscuranceDistances distances(lines.Set(), mm, dmax, rhoFunction, scale);
  DistanceTable                               t;
  t.stepLength = distances.stepLength;
  t.rho = distances.rho;
  t.rhoQ = distances.rhoQ;
  t.within.assign(distances.rho.size(), 0);
  for (int k = 1; k <= distances.reach; ++k)
    t.within[k] = 1;
  return t;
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
  TOutputImage *      output = this->GetOutput();
  output->SetBufferedRegion(output->GetRequestedRegion());
  output->Allocate();
  ColorImageType * colorOutput = this->GetColorOutput();
  const bool       color = m_ColorBleeding;
  if (color)
  {
    colorOutput->CopyInformation(output);
    colorOutput->SetRegions(output->GetLargestPossibleRegion());
    colorOutput->Allocate();
  }

  if (m_Device.kernels)
  {
    this->GenerateDataWithKernels();
    return;
  }
  const obscura::VolumeGeometry geometry = obscura::VolumeGeometry::FromImage(input);
  const std::array<int, 3>      size{ geometry.size[0], geometry.size[1], geometry.size[2] };
  const std::size_t             voxels = std::size_t(size[0]) * size[1] * size[2];
  const float *                 intensity = input->GetBufferPointer();

  // Density, obscurance sum and normal side by side: a line step touches one cache line instead of three, which
  // matters because steps along the major axis jump whole rows or planes (the sweep is bound by those misses).
  const auto indexer =
    m_Classification.Size() >= 2 ? m_Classification.Indexer() : obscura::Classification::ScalarIndexer{ 0.0, 0.0, 0 };
  const uint32_t scale = FixedPointScale(m_NumberOfDirections);
  struct alignas(16) Cell
  {
    float      density;
    uint32_t   sum;
    NormalType normal;
  };
  // Huge pages: a step along z jumps a whole plane, and 4 KiB pages would make nearly every step a TLB miss.
  std::vector<Cell, obscura::HugePageAllocator<Cell>> cells(voxels);
  for (std::size_t i = 0; i < voxels; ++i)
    cells[i] = { m_Density == DensityEnum::Opacity ? m_Classification.opacity[indexer(intensity[i])] : intensity[i],
                 0u,
                 NormalType{ 0, 0, 0 } };
  if (m_Domain == DomainEnum::Hemisphere)
  {
    // Each plane writes only its own normals and reads only densities: any partition gives the same bits.
    const std::ptrdiff_t sy = size[0], sz = std::ptrdiff_t(size[0]) * size[1];
    const glm::dmat3     toPhysical = glm::transpose(geometry.physicalToIndex); // index gradient -> physical
    obscura::ParallelizeArray(obscura::ProgressShare::New(this, 0.0f, 0.0f), 0, size[2], [&](SizeValueType z) {
      for (int y = 0; y < size[1]; ++y)
        for (int x = 0; x < size[0]; ++x)
        {
          const int            at[3] = { x, y, int(z) };
          const std::ptrdiff_t stride[3] = { 1, sy, sz };
          const std::ptrdiff_t centre = x + y * sy + std::ptrdiff_t(z) * sz;
          glm::dvec3           g(0.0);
          for (int a = 0; a < 3; ++a)
          {
            // Central difference, one-sided at the border, 0 across a one-voxel axis.
            const bool lo = at[a] > 0, hi = at[a] + 1 < size[a];
            if (lo || hi)
              g[a] = (double(cells[centre + (hi ? stride[a] : 0)].density) -
                      double(cells[centre - (lo ? stride[a] : 0)].density)) /
                     double(int(lo) + int(hi));
          }
          const glm::dvec3 physical = toPhysical * g;
          const double     length = std::sqrt(glm::dot(physical, physical));
          if (length > 0.0)
            for (int a = 0; a < 3; ++a)
              cells[centre].normal[a] = int16_t(std::lround(-physical[a] / length * 32767.0));
        }
    });
  }

  const obscura::ViewpointSphere sphere{ int(m_NumberOfDirections) };
  uint32_t                       ambientQ[3];
  for (int c = 0; c < 3; ++c)
    ambientQ[c] = Quantize(std::clamp(double(m_AmbientColor[c]), 0.0, 1.0), scale);
  const float * rgb = m_Classification.rgb.data();
  // Sums start as if no direction were occluded (the sum of the rounded weights, which is also the denominator);
  // an occluded direction then subtracts what it loses.
  std::vector<uint32_t, obscura::HugePageAllocator<uint32_t>> denominator(voxels);
  std::vector<uint32_t, obscura::HugePageAllocator<uint32_t>> colorSum(color ? 3 * voxels : 0);
  const double ambient[3] = { std::clamp(double(m_AmbientColor[0]), 0.0, 1.0),
                              std::clamp(double(m_AmbientColor[1]), 0.0, 1.0),
                              std::clamp(double(m_AmbientColor[2]), 0.0, 1.0) };
  obscura::ParallelizeArray(
    obscura::ProgressShare::New(this, 0.0f, 0.0f), 0, (voxels + 4095) / 4096, [&](SizeValueType block) {
      for (std::size_t i = block * 4096; i < std::min(voxels, (block + 1) * 4096); ++i)
      {
        const NormalType & n = cells[i].normal;
        uint32_t           d = 0, cs[3] = { 0, 0, 0 };
        if (n[0] == 0 && n[1] == 0 && n[2] == 0)
        {
          d = scale * m_NumberOfDirections;
          for (int c = 0; c < 3; ++c)
            cs[c] = ambientQ[c] * m_NumberOfDirections;
        }
        else
          for (int dir = 0; dir < sphere.Size(); ++dir)
          {
            const double w = NormalWeight(n, sphere.Direction(dir));
            d += Quantize(w, scale);
            if (color)
              for (int c = 0; c < 3; ++c)
                cs[c] += Quantize(w * ambient[c], scale);
          }
        cells[i].sum = d;
        denominator[i] = d;
        if (color)
          for (int c = 0; c < 3; ++c)
            colorSum[3 * i + c] = cs[c];
      }
    });

  const double minSpacing = std::min({ geometry.spacing.x, geometry.spacing.y, geometry.spacing.z });
  const double dmax = m_MaximumDistance * minSpacing; // mm

  for (int dir = 0; dir < sphere.Size(); ++dir)
  {
    const glm::dvec3          omega = sphere.Direction(dir);
    const obscura::VoxelLines lines(size, geometry.physicalToIndex * omega);
    const int                 steps = lines.Steps();
    const DistanceTable       table = MakeDistanceTable(lines, geometry.spacing, dmax, m_Rho, scale);
    const double *            rho = table.rho.data();
    const uint32_t *          rhoQ = table.rhoQ.data();
    // Farthest occluder that counts, in steps (within[] is monotone).
    int reach = 0;
    while (reach < steps && table.within[reach + 1])
      ++reach;

    // Chunks of consecutive lines; lines never share a voxel, so chunks write disjoint voxels.
    const std::size_t      lineCount = lines.LineCount();
    const std::size_t      chunkSize = 256;
    const std::size_t      chunks = (lineCount + chunkSize - 1) / chunkSize;
    const std::ptrdiff_t * offsets = lines.StepOffsets().data();
    obscura::ParallelizeArray(
      obscura::ProgressShare::New(this, float(dir) / float(sphere.Size()), float(dir + 1) / float(sphere.Size())),
      0,
      chunks,
      [&](SizeValueType chunk) {
        std::vector<int>            stackStep(steps);
        std::vector<float>          stackDensity(steps), lineDensity(steps);
        std::vector<std::ptrdiff_t> lineVoxel(steps);
        const std::size_t           last = std::min(lineCount, (chunk + 1) * chunkSize);
        obscura::VoxelLines::Line   next = lines.GetLine(chunk * chunkSize);
        for (std::size_t l = chunk * chunkSize; l < last; ++l)
        {
          const obscura::VoxelLines::Line line = next;
          const int                       length = line.end - line.begin;
          if (l + 1 < last)
            next = lines.GetLine(l + 1);
          else
            next.begin = next.end = 0;
          // The next line's cells are fetched while this line's stack runs (one prefetch per step), so that its
          // gather finds them in the cache: the stack is bound by branches, the gather by memory latency.
          const std::ptrdiff_t * nextOffsets = offsets + next.begin;
          const int              nextLength = next.end - next.begin;
          // Gather the line's densities first: a loop without data-dependent branches keeps many cache misses in
          // flight (steps along the major axis jump whole rows or planes), where the stack loop below would wait
          // for each one behind its mispredicted pops. The stack then works on cache-resident copies, and the
          // sums it updates are in the cache lines this gather just loaded.
          for (int i = 0; i < length; ++i)
          {
            const std::ptrdiff_t voxel = line.base + offsets[line.begin + i];
            lineVoxel[i] = voxel;
            lineDensity[i] = cells[voxel].density;
          }
          // Live stack entries are [bottom, top), positions i along the line: an entry more than d_max behind the
          // current voxel can only be occluded beyond d_max, i.e. it stays unoccluded, which the initial sums
          // already count.
          int bottom = 0, top = 0;
          for (int i = 0; i < length; ++i)
          {
            if (i < nextLength)
              __builtin_prefetch(&cells[next.base + nextOffsets[i]], 1);
            const float dv = lineDensity[i];
            while (bottom < top && stackStep[bottom] < i - reach)
              ++bottom;
            if (top > bottom && dv > stackDensity[top - 1])
            {
              // This voxel is the nearest occluder of every stacked voxel of lower density.
              const float * occluderColor = color ? rgb + 3 * indexer(intensity[lineVoxel[i]]) : nullptr;
              do
              {
                --top;
                const int            k = i - stackStep[top];
                const std::ptrdiff_t p = lineVoxel[stackStep[top]];
                const NormalType &   n = cells[p].normal;
                if (n[0] == 0 && n[1] == 0 && n[2] == 0)
                {
                  cells[p].sum -= scale - rhoQ[k];
                  if (color)
                  {
                    // Modular uint32 arithmetic: the final sums are exact whatever the sign of each change.
                    uint32_t * cs = &colorSum[3 * p];
                    for (int c = 0; c < 3; ++c)
                      cs[c] += Quantize(double(occluderColor[c]) * rho[k], scale) - ambientQ[c];
                  }
                }
                else
                {
                  const double w = NormalWeight(n, omega);
                  if (w > 0.0) // the closed hemisphere contributes nothing, occluded or not
                  {
                    cells[p].sum -= Quantize(w, scale) - Quantize(w * rho[k], scale);
                    if (color)
                    {
                      uint32_t * cs = &colorSum[3 * p];
                      for (int c = 0; c < 3; ++c)
                        cs[c] +=
                          Quantize(w * double(occluderColor[c]) * rho[k], scale) - Quantize(w * ambient[c], scale);
                    }
                  }
                }
              } while (top > bottom && dv > stackDensity[top - 1]);
            }
            stackStep[top] = i;
            stackDensity[top] = dv;
            ++top;
          }
        }
      });
  }

  // A denominator of 0 (every weight rounded to 0, which the sphere's spread of directions rules out) would
  // leave the voxel unoccluded.
  auto * out = output->GetBufferPointer();
  for (std::size_t i = 0; i < voxels; ++i)
    out[i] = static_cast<typename TOutputImage::PixelType>(
      denominator[i] ? double(cells[i].sum) / double(denominator[i]) : 1.0);
  if (color)
  {
    ColorType * cout = colorOutput->GetBufferPointer();
    for (std::size_t i = 0; i < voxels; ++i)
      for (int c = 0; c < 3; ++c)
        cout[i][c] = float(denominator[i] ? double(colorSum[3 * i + c]) / double(denominator[i]) : ambient[c]);
  }
}

template <typename TInputImage, typename TOutputImage>
void
VolumetricObscuranceImageFilter<TInputImage, TOutputImage>::GenerateDataWithKernels()
{
  namespace k = obscura::kernels;
  const TInputImage *           input = this->GetInput();
  const obscura::VolumeGeometry geometry = obscura::VolumeGeometry::FromImage(input);
  k::ObscuranceGrid             grid;
  grid.extent = { geometry.size[0], geometry.size[1], geometry.size[2] };
  for (int r = 0; r < 3; ++r)
  {
    grid.spacing[r] = geometry.spacing[r];
    for (int c = 0; c < 3; ++c)
    {
      // glm is column-major: m[c][r] is row r, column c; toPhysical is the transpose of physicalToIndex.
      grid.physicalToIndex[3 * r + c] = geometry.physicalToIndex[c][r];
      grid.toPhysical[3 * r + c] = geometry.physicalToIndex[r][c];
    }
  }
  const obscura::ViewpointSphere sphere{ int(m_NumberOfDirections) };
  std::vector<double>            omega;
  for (int dir = 0; dir < sphere.Size(); ++dir)
    for (int c = 0; c < 3; ++c)
      omega.push_back(sphere.Direction(dir)[c]);
  k::ObscuranceParameters p;
  p.directions = sphere.Size();
  p.omega = omega.data();
  p.dmax = m_MaximumDistance * std::min({ geometry.spacing.x, geometry.spacing.y, geometry.spacing.z });
  p.rho = m_Rho;
  p.hemisphere = m_Domain == DomainEnum::Hemisphere;
  p.opacityDensity = m_Density == DensityEnum::Opacity;
  p.color = m_ColorBleeding;
  for (int c = 0; c < 3; ++c)
    p.ambient[c] = std::clamp(double(m_AmbientColor[c]), 0.0, 1.0);
  if (m_Classification.Size() >= 2)
  {
    const auto indexer = m_Classification.Indexer();
    p.indexer = { indexer.minimum, indexer.scale, indexer.last };
    p.opacity = m_Classification.opacity.data();
    p.rgb = m_Classification.rgb.data();
    p.tableSize = m_Classification.Size();
  }
  if (!k::ObscuranceFitsStack(grid, p))
    itkExceptionMacro("the CUDA obscurance sweep holds " << k::kObscuranceStack << " stack entries: MaximumDistance "
                                                         << m_MaximumDistance << " needs the CPU (--device cpu)");
  this->UpdateProgress(0.0f);
  k::Obscurance(obscura::KernelBackendOf(m_Device),
                grid,
                p,
                input->GetBufferPointer(),
                this->GetOutput()->GetBufferPointer(),
                m_ColorBleeding ? this->GetColorOutput()->GetBufferPointer()->GetDataPointer() : nullptr);
  this->UpdateProgress(1.0f);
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
  os << indent << "Domain: " << m_Domain << std::endl;
  os << indent << "ColorBleeding: " << m_ColorBleeding << std::endl;
  os << indent << "AmbientColor: " << m_AmbientColor << std::endl;
  os << indent << "TransferFunctionEntries: " << m_Classification.Size() << std::endl;
  os << indent << "Device: " << (m_Device.label.empty() ? obscura::CpuLabel() : m_Device.label) << std::endl;
}
} // namespace itk
#endif
