// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraRayGeometry_h
#define obscuraRayGeometry_h
#include "obscuraImageTypes.h"
#include "obscuraRayPrimitives.h"
#include "obscuraTrilinearStencil.h"
#include <glm/gtc/type_ptr.hpp>
#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace obscura
{
/** \brief Where a volume sits in physical space, in the form the ray engines need.
 *
 * Samples live in continuous index space. A voxel is a cell of extent 1 around its centre, so the sampled domain
 * is [-0.5, n - 0.5] on every axis and interpolation clamps to the edge voxels there: the rendered extent equals
 * the image's physical extent and a one-voxel-thick volume is still seen. */
struct VolumeGeometry
{
  int        size[3] = { 0, 0, 0 };
  glm::dvec3 origin{ 0.0 };
  glm::dmat3 indexToPhysical{ 1.0 }; ///< direction * diag(spacing); columns are the index axes
  glm::dmat3 physicalToIndex{ 1.0 };
  glm::dvec3 spacing{ 1.0 };
  glm::dvec3 centre{ 0.0 }; ///< physical centre of the sampled box
  double     radius = 0.0;  ///< radius of the sphere bounding the sampled box (mm)

  template <class TImage>
  static VolumeGeometry
  FromImage(const TImage * image)
  {
    VolumeGeometry g;
    const auto &   region = image->GetLargestPossibleRegion();
    glm::dmat3     direction(1.0);
    for (int c = 0; c < 3; ++c)
    {
      g.size[c] = static_cast<int>(region.GetSize()[c]);
      g.origin[c] = image->GetOrigin()[c];
      g.spacing[c] = image->GetSpacing()[c];
      for (int r = 0; r < 3; ++r)
        direction[c][r] = image->GetDirection()[r][c]; // glm is column-major: [column][row]
    }
    g.indexToPhysical = direction * glm::dmat3(g.spacing.x, 0, 0, 0, g.spacing.y, 0, 0, 0, g.spacing.z);
    g.physicalToIndex = glm::inverse(g.indexToPhysical);
    const glm::dvec3 mid(0.5 * (g.size[0] - 1), 0.5 * (g.size[1] - 1), 0.5 * (g.size[2] - 1));
    g.centre = g.IndexToPhysical(mid);
    // The half diagonal is the same for every corner of a parallelepiped only when axes are orthogonal; take
    // the largest corner distance so the sphere always bounds the box.
    double r2 = 0.0;
    for (int sx = -1; sx <= 1; sx += 2)
      for (int sy = -1; sy <= 1; sy += 2)
        for (int sz = -1; sz <= 1; sz += 2)
        {
          const glm::dvec3 corner =
            g.indexToPhysical * glm::dvec3(sx * 0.5 * g.size[0], sy * 0.5 * g.size[1], sz * 0.5 * g.size[2]);
          r2 = std::max(r2, corner.x * corner.x + corner.y * corner.y + corner.z * corner.z);
        }
    g.radius = std::sqrt(r2);
    return g;
  }

  glm::dvec3
  IndexToPhysical(const glm::dvec3 & index) const
  {
    return origin + indexToPhysical * index;
  }
  glm::dvec3
  PhysicalToIndex(const glm::dvec3 & p) const
  {
    return physicalToIndex * (p - origin);
  }
  double
  MinSpacing() const
  {
    return std::min(spacing.x, std::min(spacing.y, spacing.z));
  }
  double
  MaxSpacing() const
  {
    return std::max(spacing.x, std::max(spacing.y, spacing.z));
  }
  std::size_t
  VoxelCount() const
  {
    return std::size_t(size[0]) * size[1] * size[2];
  }

  /** The index-space origin of ray (i, j) of a disc of parallel rays `raySpacing` mm apart around `front`, spanned
   * by u and w, `half` mm from its centre to its edge (the kernels' DiscRayOrigin). */
  glm::dvec3
  DiscRayOrigin(const glm::dvec3 & front, const glm::dvec3 & u, const glm::dvec3 & w, double raySpacing, double half,
                int i, int j) const
  {
    glm::dvec3 o;
    kernels::DiscRayOrigin(glm::value_ptr(front),
                           glm::value_ptr(u),
                           glm::value_ptr(w),
                           glm::value_ptr(physicalToIndex),
                           glm::value_ptr(origin),
                           raySpacing,
                           half,
                           i,
                           j,
                           glm::value_ptr(o));
    return o;
  }
  /** Clips the index-space ray o + t d to the sampled box; returns false when it misses (the kernels'
   * ClipRayToSampledBox). */
  bool
  ClipRay(const glm::dvec3 & o, const glm::dvec3 & d, double & tEnter, double & tExit) const
  {
    return kernels::ClipRayToSampledBox(size, glm::value_ptr(o), glm::value_ptr(d), tEnter, tExit);
  }
};

/** \brief Trilinear interpolation weights and the 8 neighbouring voxel offsets of a continuous index, with indices
 * clamped to the volume (edge voxels extend to the sampled box's faces): the kernels' stencil
 * (cuda/kernels/obscuraTrilinearStencil.h), taking glm's vectors. Shared by sampling and splatting, on the CPU and
 * in the kernels, so all use exactly the same weights. */
struct TrilinearStencil : kernels::TrilinearStencil
{
  using kernels::TrilinearStencil::Set;
  /** ci must lie in the sampled box [-0.5, n - 0.5] (the engines clip rays to it). */
  void
  Set(const glm::dvec3 & ci, const int size[3])
  {
    Set(ci.x, ci.y, ci.z, size);
  }
};

/** \brief Orthonormal frame of a viewing direction: rays travel along -view; u and w span the image plane.
 * The choice of u is deterministic (from the world axis least aligned with the view). */
struct ViewFrame
{
  glm::dvec3 view, u, w;
  explicit ViewFrame(const glm::dvec3 & viewDirection);
};
} // namespace obscura
#endif
