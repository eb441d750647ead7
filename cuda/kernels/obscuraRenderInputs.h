// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraRenderInputs_h
#define obscuraRenderInputs_h
/** \file
 * \brief The render kernel's small input types (obscuraRenderKernel.h): a classification's place in the flattened
 * tables, the grid, the camera, an exploded view's slabs and the sample loop's vector. */
#include "obscuraKernelLaunch.h"

/** The per-sample work inlined into the march on the host: GCC otherwise calls the sample function and the
 * classification once per sample, which costs the CPU path about a third of its time. nvcc inlines device code by
 * itself. */
#if defined(__GNUC__) && !defined(__CUDACC__)
#  define OBSCURA_RENDER_INLINE __attribute__((always_inline))
#else
#  define OBSCURA_RENDER_INLINE
#endif
/** The sample loop's function with everything it calls inlined on the host (the effect hooks, the stencil), as the
 * renderer's own CPU loop had it written out. */
#if defined(__GNUC__) && !defined(__CUDACC__)
#  define OBSCURA_RENDER_FLATTEN __attribute__((flatten))
#else
#  define OBSCURA_RENDER_FLATTEN
#endif

namespace obscura::kernels
{
/** One classification (a slot's, or the only one) in the flattened tables. */
struct RenderTable
{
  double minimum = 0.0, scale = 1.0; ///< Classification::ScalarIndexer
  int    last = 0;
  double scalarMin = 0.0, scalarMax = 1.0; ///< Classification::ScalarIndex (MIP's final lookup)
  int    first = 0;                        ///< entry 0 in alpha / opacity / rgb (rgb: 3 * first)
  double unitDistance = 1.0;
  int    gradientFirst = 0, gradientCount = 0; ///< gradient opacity entries; 0: none
  double gradientMax = 1.0;
};

/** The volume's grid as the renderer's geometry holds it (VolumeGeometry), with the empty-space block grid. */
struct RenderGrid
{
  int    size[3] = { 1, 1, 1 };
  double origin[3] = { 0, 0, 0 };
  double physicalToIndex[9] = { 1, 0, 0, 0, 1, 0, 0, 0, 1 }; ///< glm's column-major order: [3 * column + row]
  int    blocks[3] = { 1, 1, 1 };                            ///< EmptySpaceMap's 4^3 blocks per axis
};

/** A camera's frame as the renderer computes it on the host (normalised forward, right, up; half extents). */
struct RenderCamera
{
  double position[3] = { 0, 0, 1 }, forward[3] = { 0, 0, -1 }, right[3] = { 1, 0, 0 }, up[3] = { 0, 1, 0 };
  double halfW = 1.0, halfH = 1.0;
  bool   parallel = true;
};

/** A vector of the sample loop (glm's dvec3 arithmetic written out component-wise). */
struct RenderV3
{
  double x, y, z;
};

/** An exploded view (VolumeRenderer::SetExplosion): slab k lies between planes[k - 1] and planes[k] (mm along the
 * unit `axis` from `centre`, ascending; the first and last slabs open) and is drawn displaced by translations[k] mm
 * along the axis. `slabs` is planes + 1, or 0 for no explosion. */
struct RenderExplosion
{
  int            slabs = 0;
  double         axis[3] = { 0, 0, 1 }, centre[3] = { 0, 0, 0 };
  const double * planes = nullptr;       ///< slabs - 1
  const double * translations = nullptr; ///< slabs
};

/** Entries of the specular table over N.L in [0, 1] (kSpecularEntries + 2 values, the last for interpolation). */
constexpr int kSpecularEntries = 1024;
} // namespace obscura::kernels
#endif
