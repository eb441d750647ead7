// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief A downstream program built against an installed Obscura: one ITK filter checked against its definition,
 * and the host logic checked against the filter. Prints one line per check, then where it found the presets and the
 * colour maps; exits non-zero when a check fails.
 *
 * The volume is an impulse: 1 at the centre voxel of a 7^3 grid, 0 elsewhere. With radius R = 1 (sigma = R/3)
 * the kernel is w(0) = 1 / (1 + 2 exp(-4.5)), w(+-1) = exp(-4.5) w(0), so G*V is w(i) w(j) w(k) around the
 * centre, and Delta D = G*V - V (thesis eq. 7.1) is w(0)^3 - 1 at the centre and w(1) w(0)^2 beside it. */
#include "itkSpatialImportanceImageFilter.h"
#include "obscuraImageTypes.h"
#include "obscuraResources.h"
#include "obscuraTransferFunction.h"
#include "vtkObscuraLogic.h"

#include <vtkImageData.h>
#include <vtkNew.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>

namespace
{
int failures = 0;

void
Check(const char * what, double value, double expected, double tolerance)
{
  const bool ok = std::abs(value - expected) <= tolerance;
  std::printf("%s %s: %.9g (expected %.9g)\n", ok ? "ok" : "FAILED", what, value, expected);
  failures += ok ? 0 : 1;
}
} // namespace

int
main()
{
  try
  {
    constexpr int n = 7;
    constexpr int c = n / 2;
    auto          volume = obscura::VolumeType::New();
    volume->SetRegions(obscura::VolumeType::SizeType{ { n, n, n } });
    volume->Allocate();
    volume->FillBuffer(0.0f);
    volume->SetPixel({ { c, c, c } }, 1.0f);

    auto filter = itk::SpatialImportanceImageFilter<obscura::VolumeType>::New();
    filter->SetInput(volume);
    filter->SetRadius(1);
    filter->Update();
    const obscura::VolumeType * delta = filter->GetOutput();

    const double w0 = 1.0 / (1.0 + 2.0 * std::exp(-4.5));
    const double w1 = std::exp(-4.5) * w0;
    // Float accumulation of three passes: a few ulps of 1.
    Check("filter centre", delta->GetPixel({ { c, c, c } }), w0 * w0 * w0 - 1.0, 1e-6);
    Check("filter beside", delta->GetPixel({ { c + 1, c, c } }), w1 * w0 * w0, 1e-6);
    Check("filter corner", delta->GetPixel({ { c + 1, c + 1, c + 1 } }), w1 * w1 * w1, 1e-6);
    Check("filter outside the kernel", delta->GetPixel({ { c + 2, c, c } }), 0.0, 0.0);

    // The host logic on the same voxels as a vtkImageData: the same code, so the same floats.
    vtkNew<vtkImageData> image;
    image->SetDimensions(n, n, n);
    image->AllocateScalars(VTK_FLOAT, 1);
    auto * scalars = static_cast<float *>(image->GetScalarPointer());
    std::copy(volume->GetBufferPointer(), volume->GetBufferPointer() + n * n * n, scalars);
    vtkNew<vtkObscuraLogic> logic;
    logic->SetVolume(image);
    vtkSmartPointer<vtkImageData> hostDelta = logic->ComputeSpatialImportance(1);
    if (!hostDelta)
    {
      std::printf("FAILED host logic: no spatial importance\n");
      return 1;
    }
    const auto * host = static_cast<const float *>(hostDelta->GetScalarPointer());
    double       largest = 0.0;
    for (int i = 0; i < n * n * n; ++i)
      largest = std::max(largest, std::abs(double(host[i]) - double(delta->GetBufferPointer()[i])));
    Check("host logic against the filter, largest difference", largest, 0.0, 0.0);
    // Installed in <prefix>/bin, it reads the install's presets (the host logic starts with MR-Brain).
    std::printf("presets: %s\n", obscura::TransferFunction::PresetDirectory().c_str());
    std::printf("colour maps: %s\n", obscura::ResourceDirectory("ColorMaps").c_str());
  }
  catch (const std::exception & e)
  {
    std::printf("FAILED: %s\n", e.what());
    return 1;
  }
  return failures == 0 ? 0 : 1;
}
