// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraSliceImage_h
#define obscuraSliceImage_h
#include "obscuraImageTypes.h"
#include <glm/vec3.hpp>
#include <string>
#include <vector>

namespace obscura
{
/** \brief A colour map read from Resources/ColorMaps/<name>.csv (value,r,g,b rows, values 0..1 increasing),
 * linearly interpolated. */
class ColorMap
{
public:
  static ColorMap
  Load(const std::string & name);
  glm::dvec3
  At(double t) const; ///< t clamped to [0, 1]
  /** A CSS linear-gradient (left to right) of the map, for a colour bar in a report. */
  std::string
  CssGradient() const;
  const std::string &
  Name() const
  {
    return m_Name;
  }

private:
  std::string             m_Name;
  std::vector<double>     m_Values;
  std::vector<glm::dvec3> m_Colors;
};

/** \brief The value range a figure's colour bar shows. */
struct ValueRange
{
  double minimum = 0.0, maximum = 0.0;
};

/** \brief Writes the three mid-slices of a volume (axial, coronal, sagittal, side by side; square pixels at the
 * smallest spacing, nearest voxel; superior up) as a PNG coloured by `map` over the volume's range, and returns
 * that range for the colour bar. NaNs are drawn black. Written atomically. */
ValueRange
WriteMidSlices(const VolumeType * volume, const ColorMap & map, const std::string & path);
/** The same for an RGB volume (colour bleeding, colour AO), drawn in its own colours (clamped to [0, 1]). */
void
WriteMidSlices(const RGBVolumeType * volume, const std::string & path);
} // namespace obscura
#endif
