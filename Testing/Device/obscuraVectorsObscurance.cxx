// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief Vectors of the obscurance sweep: itk::VolumetricObscuranceImageFilter on CT_AVM at half resolution (162
 * directions, d_max 64, sqrt, the hemisphere) and, on a crop of it, opacity density with colour bleeding (42
 * directions, d_max 12, the exponential rho, a ramp classification), and the voxel saliency of the latter
 * (itk::ObscuranceSaliencyImageFilter, radius 2); the sphere's directions, the grid's matrices and the saliency's
 * regression pairs for the plain-array entries. */
#include "itkObscuranceSaliencyImageFilter.h"
#include "itkVolumetricObscuranceImageFilter.h"
#include "obscuraDeviceVectors.h"
#include "obscuraRayGeometry.h"
#include "obscuraViewpointSphere.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace obscura::device
{
namespace
{
using Filter = itk::VolumetricObscuranceImageFilter<VolumeType>;
using Saliency = itk::ObscuranceSaliencyImageFilter<VolumeType>;

std::string
Matrix(const glm::dmat3 & m, bool transpose)
{
  // Row-major: row r, column c is m[c][r] (glm is column-major); the transpose swaps them.
  std::ostringstream text;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      text << (r + c ? "," : "") << Exact(transpose ? m[r][c] : m[c][r]);
  return text.str();
}

/** The directions, the matrices and the d_max in mm the filter derives: the case's geometry keys. */
void
GeometryKeys(VectorWriter & out, const std::string & name, const VolumeType * volume, int directions, double dmax,
             std::map<std::string, std::string> & keys)
{
  const ViewpointSphere sphere(directions);
  std::vector<double>   omega;
  for (int d = 0; d < sphere.Size(); ++d)
    for (int c = 0; c < 3; ++c)
      omega.push_back(sphere.Direction(d)[c]);
  out.Doubles(name + "-omega", omega.data(), omega.size());
  const VolumeGeometry g = VolumeGeometry::FromImage(volume);
  keys["omega"] = name + "-omega";
  keys["directions"] = std::to_string(directions);
  keys["physical_to_index"] = Matrix(g.physicalToIndex, false);
  keys["to_physical"] = Matrix(g.physicalToIndex, true);
  keys["dmax_mm"] = Exact(dmax * std::min({ g.spacing.x, g.spacing.y, g.spacing.z }));
}

void
MakeObscuranceVectors(VectorSources & sources, VectorWriter & out)
{
  const VolumeType::Pointer ct = sources.CtHalf();
  {
    Filter::Pointer                    filter;
    const double                       ms = MedianMilliseconds([&] {
      filter = Filter::New();
      filter->SetInput(ct);
      filter->SetNumberOfDirections(162);
      filter->SetMaximumDistance(64.0);
      filter->Update();
    });
    std::map<std::string, std::string> keys{ { "input", out.SharedVolume("ct-half", ct) },
                                             { "reference", "obscurance-reference" },
                                             { "rho", "3" },
                                             { "hemisphere", "1" },
                                             { "cpu_ms", Exact(ms) },
                                             // The size-scaled timing tiles this volume (device only).
                                             { "tile", out.SharedVolume("ch2-slab", sources.Ch2Slab()) } };
    GeometryKeys(out, "obscurance", ct, 162, 64.0, keys);
    out.Floats(
      "obscurance-reference", filter->GetOutput()->GetBufferPointer(), ct->GetBufferedRegion().GetNumberOfPixels());
    const VolumeGeometry slab = VolumeGeometry::FromImage(sources.Ch2Slab().GetPointer());
    keys["tile_physical_to_index"] = Matrix(slab.physicalToIndex, false);
    keys["tile_to_physical"] = Matrix(slab.physicalToIndex, true);
    keys["tile_dmax_mm"] = Exact(64.0 * std::min({ slab.spacing.x, slab.spacing.y, slab.spacing.z }));
    out.Case("obscurance", keys);
  }
  {
    // A crop across the vessels and the skull: 64 x 64 x 24 voxels.
    auto region = ct->GetLargestPossibleRegion();
    region.SetIndex({ { 32, 28, 30 } });
    region.SetSize({ { 64, 64, 24 } });
    const VolumeType::Pointer crop = Crop(ct, region);
    const float *             v = crop->GetBufferPointer();
    const std::size_t         n = crop->GetBufferedRegion().GetNumberOfPixels();
    Classification            tf;
    tf.scalarMin = *std::min_element(v, v + n);
    tf.scalarMax = *std::max_element(v, v + n);
    for (int i = 0; i < 256; ++i)
    {
      const double t = i / 255.0;
      tf.opacity.push_back(float(std::clamp((t - 0.25) / 0.5, 0.0, 1.0)));
      tf.rgb.insert(tf.rgb.end(), { float(t), float(1.0 - t), float(0.25 + 0.5 * t) });
    }
    Filter::ColorType ambient;
    ambient[0] = 0.9f;
    ambient[1] = 0.8f;
    ambient[2] = 1.0f;
    Filter::Pointer filter;
    const double    ms = MedianMilliseconds([&] {
      filter = Filter::New();
      filter->SetInput(crop);
      filter->SetNumberOfDirections(42);
      filter->SetMaximumDistance(12.0);
      filter->SetRho(itk::ObscuranceEnums::Rho::Exponential);
      filter->SetDensity(itk::ObscuranceEnums::Density::Opacity);
      filter->SetClassification(tf);
      filter->SetColorBleeding(true);
      filter->SetAmbientColor(ambient);
      filter->Update();
    });
    out.Volume("obscurance-color-input", crop);
    out.Floats("obscurance-color-reference", filter->GetOutput()->GetBufferPointer(), n);
    out.Floats("obscurance-color-rgb-reference", filter->GetColorOutput()->GetBufferPointer()->GetDataPointer(), 3 * n);
    out.Floats("obscurance-color-opacity", tf.opacity.data(), tf.opacity.size());
    out.Floats("obscurance-color-table", tf.rgb.data(), tf.rgb.size());
    const auto                         indexer = tf.Indexer();
    std::map<std::string, std::string> keys{
      { "input", "obscurance-color-input" },
      { "reference", "obscurance-color-reference" },
      { "rgb_reference", "obscurance-color-rgb-reference" },
      { "opacity", "obscurance-color-opacity" },
      { "table", "obscurance-color-table" },
      { "table_size", std::to_string(tf.Size()) },
      { "indexer", Exact(indexer.minimum) + "," + Exact(indexer.scale) + "," + std::to_string(indexer.last) },
      { "ambient", Exact(ambient[0]) + "," + Exact(ambient[1]) + "," + Exact(ambient[2]) },
      { "rho", "2" },
      { "hemisphere", "1" },
      { "cpu_ms", Exact(ms) }
    };
    GeometryKeys(out, "obscurance-color", crop, 42, 12.0, keys);
    out.Case("obscurance-color", keys);

    // The voxel saliency of that obscurance (eq. 5.4, the default radius 2; CT_AVM halved is 1.44 x 1.44 x 2 mm, so
    // the box spans 2, 2 and 1 voxels each side).
    const VolumeType::Pointer o = filter->GetOutput();
    Saliency::Pointer         saliency;
    const double              saliencyMs = MedianMilliseconds([&] {
      saliency = Saliency::New();
      saliency->SetInput(o);
      saliency->Update();
    });
    std::vector<double>       pairs;
    for (const auto & p : saliency->GetPairs())
      pairs.insert(pairs.end(), { double(p.dx), double(p.dy), double(p.dz), p.cx, p.cy, p.cz });
    out.Doubles("obscurance-saliency-pairs", pairs.data(), pairs.size());
    out.Floats("obscurance-saliency-reference", saliency->GetOutput()->GetBufferPointer(), n);
    const auto radius = saliency->GetAxisRadius();
    out.Case(
      "obscurance-saliency",
      { { "input", "obscurance-color-input" }, // its grid; the values are the obscurance reference
        { "obscurance", "obscurance-color-reference" },
        { "reference", "obscurance-saliency-reference" },
        { "pairs", "obscurance-saliency-pairs" },
        { "pair_count", std::to_string(saliency->GetPairs().size()) },
        { "radius", std::to_string(radius[0]) + "," + std::to_string(radius[1]) + "," + std::to_string(radius[2]) },
        { "maximum_gradient", Exact(saliency->GetMaximumGradient()) },
        { "cpu_ms", Exact(saliencyMs) } });
  }
}
} // namespace
OBSCURA_DEVICE_VECTORS("obscurance", MakeObscuranceVectors);
} // namespace obscura::device
