// SPDX-License-Identifier: BSD-3-Clause
// Small synthetic volumes for tests: closed forms need simple, fully known data.
#pragma once
#include "obscuraClassification.h"
#include "obscuraImageTypes.h"
#include <functional>

namespace obscura_test
{
/** A float volume of the given size and spacing (origin 0, identity direction), filled by f(x, y, z). */
inline obscura::VolumeType::Pointer
MakeVolume(int nx, int ny, int nz, double spacing, const std::function<float(int, int, int)> & f)
{
  auto                          image = obscura::VolumeType::New();
  obscura::VolumeType::SizeType size = {
    { static_cast<itk::SizeValueType>(nx), static_cast<itk::SizeValueType>(ny), static_cast<itk::SizeValueType>(nz) }
  };
  image->SetRegions(size);
  obscura::VolumeType::SpacingType sp;
  sp.Fill(spacing);
  image->SetSpacing(sp);
  image->Allocate();
  float * p = image->GetBufferPointer();
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x)
        *p++ = f(x, y, z);
  return image;
}

/** A classification over [lo, hi] with n entries: opacity(s) and a constant colour. */
inline obscura::Classification
MakeClassification(double lo, double hi, int n, const std::function<float(double)> & opacity, float r = 1.f,
                   float g = 1.f, float b = 1.f)
{
  obscura::Classification c;
  c.scalarMin = lo;
  c.scalarMax = hi;
  c.opacity.resize(n);
  c.rgb.resize(3 * n);
  for (int i = 0; i < n; ++i)
  {
    c.opacity[i] = opacity(lo + (hi - lo) * i / (n - 1));
    c.rgb[3 * i] = r;
    c.rgb[3 * i + 1] = g;
    c.rgb[3 * i + 2] = b;
  }
  return c;
}
} // namespace obscura_test
