// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief Vectors of the separable and volumetric-AO kernels: a 20-slice crop of CT_AVM at half resolution (the
 * spatial importance R = 10, box minimum and maximum, box moments, four volumetric-AO settings, R = 5..10), with the
 * production filters' outputs on them; the ch2better slab for the size-scaled timings. 10.7 MiB of its own. */
#include "itkBoxMeanVarianceImageFilter.h"
#include "itkBoxMinimumMaximumImageFilter.h"
#include "itkSpatialImportanceImageFilter.h"
#include "itkVolumetricAmbientOcclusionImageFilter.h"
#include "obscuraDeviceVectors.h"

namespace obscura::device
{
namespace
{
std::size_t
Voxels(const VolumeType * v)
{
  return v->GetLargestPossibleRegion().GetNumberOfPixels();
}

void
MakeSeparableVectors(VectorSources & sources, VectorWriter & out)
{
  const VolumeType::Pointer ct = sources.CtHalf();
  const std::string         slab = out.SharedVolume("ch2-slab", sources.Ch2Slab());

  auto region = ct->GetLargestPossibleRegion();
  region.SetIndex(2, 28);
  region.SetSize(2, 20);
  const VolumeType::Pointer crop = Crop(ct, region);
  out.Volume("sep-ct-crop", crop);

  // The spatial importance (the clamped Gaussian minus the input), R = 10 as in the thesis' table 7.1, on
  // the crop: its 20 slices are narrower than the window, so the clamped ends are exercised on every line (and the
  // reference costs a quarter of the half volume's under the 60 MiB budget).
  {
    using Filter = itk::SpatialImportanceImageFilter<VolumeType>;
    VolumeType::Pointer      delta;
    const double             ms = MedianMilliseconds([&] {
      auto f = Filter::New();
      f->SetInput(crop);
      f->SetRadius(10);
      f->Update();
      delta = f->GetOutput();
    });
    const std::vector<float> half = separable::GaussianHalfKernel(10);
    out.Floats("sep-gaussian-taps-10", half.data(), half.size());
    out.Floats("sep-importance-10", delta->GetBufferPointer(), Voxels(delta));
    out.Case("spatial-importance",
             { { "input", "sep-ct-crop" },
               { "slab", slab },
               { "radius", "10" },
               { "taps", "sep-gaussian-taps-10" },
               { "reference", "sep-importance-10" },
               { "cpu_ms", Exact(ms) } });
  }

  {
    using Filter = itk::BoxMinimumMaximumImageFilter<VolumeType>;
    Filter::Pointer f;
    const double    ms = MedianMilliseconds([&] {
      f = Filter::New();
      f->SetInput(crop);
      f->SetRadius(5);
      f->Update();
    });
    out.Floats("sep-min-5", f->GetMinimumOutput()->GetBufferPointer(), Voxels(crop));
    out.Floats("sep-max-5", f->GetMaximumOutput()->GetBufferPointer(), Voxels(crop));
    out.Case("box-min-max",
             { { "input", "sep-ct-crop" },
               { "radius", "5" },
               { "minimum", "sep-min-5" },
               { "maximum", "sep-max-5" },
               { "cpu_ms", Exact(ms) } });
  }
  {
    using Filter = itk::BoxMeanVarianceImageFilter<VolumeType>;
    Filter::Pointer f;
    const double    ms = MedianMilliseconds([&] {
      f = Filter::New();
      f->SetInput(crop);
      f->SetRadius(7);
      f->Update();
    });
    out.Floats("sep-mean-7", f->GetMeanOutput()->GetBufferPointer(), Voxels(crop));
    out.Floats("sep-variance-7", f->GetVarianceOutput()->GetBufferPointer(), Voxels(crop));
    out.Case("box-mean-variance",
             { { "input", "sep-ct-crop" },
               { "radius", "7" },
               { "mean", "sep-mean-7" },
               { "variance", "sep-variance-7" },
               { "cpu_ms", Exact(ms) } });
  }

  // The volumetric AO (ch. 6): each method once, the tie mass at the input's minimum (CT air), one tangent sphere.
  using AO = itk::VolumetricAmbientOcclusionImageFilter<VolumeType>;
  struct Setting
  {
    const char * name;
    AO::Method   method;
    unsigned     radius;
    bool         tangent, approximateErf;
    const char * methodName;
  };
  const Setting settings[] = { { "ao-cdf", AO::Method::CDFReconstruction, 10, false, true, "cdf" },
                               { "ao-gaussian", AO::Method::GaussianCDF, 6, false, true, "gaussian" },
                               { "ao-chebyshev", AO::Method::Chebyshev, 5, false, true, "chebyshev" },
                               { "ao-tangent", AO::Method::GaussianCDF, 8, true, false, "gaussian" } };
  for (const Setting & s : settings)
  {
    AO::Pointer       f;
    const double      ms = MedianMilliseconds([&] {
      f = AO::New();
      f->SetInput(crop);
      f->SetRadius(s.radius);
      f->SetMethod(s.method);
      f->SetApproximateErf(s.approximateErf);
      f->SetNeighbourhood(s.tangent ? AO::Neighbourhood::Tangent : AO::Neighbourhood::Centred);
      f->Update();
    });
    const std::string reference = std::string("sep-") + s.name;
    out.Floats(reference, f->GetOutput()->GetBufferPointer(), Voxels(crop));
    out.Case(s.name,
             { { "input", "sep-ct-crop" },
               { "slab", slab },
               { "method", s.methodName },
               { "radius", std::to_string(s.radius) },
               { "tangent", s.tangent ? "1" : "0" },
               { "erf", s.approximateErf ? "approx" : "exact" },
               { "tie_value", Exact(f->GetTieValueUsed()) },
               { "reference", reference },
               { "cpu_ms", Exact(ms) } });
  }
}
} // namespace
OBSCURA_DEVICE_VECTORS("separable", MakeSeparableVectors);
} // namespace obscura::device
