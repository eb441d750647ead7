// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraDicomGeometry_h
#define obscuraDicomGeometry_h
/** \file
 * \brief The slice geometry of a DICOM series (obscuraDicomStudy.h): the validated stack, and its resampling onto a
 * regular grid when the slices are tilted or unevenly spaced. Positions and spacings in mm, patient LPS. */
#include "obscuraImageTypes.h"

#include <array>
#include <cmath>
#include <string>
#include <vector>

namespace obscura::dicom
{
using Vec3 = std::array<double, 3>;

inline double
Dot(const Vec3 & a, const Vec3 & b)
{
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

inline Vec3
Cross(const Vec3 & a, const Vec3 & b)
{
  return { a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0] };
}

inline Vec3
Normalized(const Vec3 & v)
{
  const double n = std::sqrt(Dot(v, v));
  return { v[0] / n, v[1] / n, v[2] / n };
}

/** A validated series: files and positions sorted along the normal, cosines, gaps and whether it is regular. */
struct SeriesGeometry
{
  std::vector<std::string> sortedFiles;
  std::vector<Vec3>        positions; ///< ImagePositionPatient of sortedFiles
  Vec3                     row, column, normal;
  double                   sliceSpacing; ///< the median gap
  double                   gapMin, gapMax, tiltDegrees, largestDisplacement;
  bool                     regular; ///< the slices stacked as they are form the volume
};

/** Resamples the acquired slices (\a stacked, one slice per index k in g's order) onto the regular grid that
 * ReadDicomSeries() documents. Every voxel is computed on its own, so the result does not depend on threads. */
VolumeType::Pointer
Regularise(const VolumeType * stacked, const SeriesGeometry & g);
} // namespace obscura::dicom
#endif
