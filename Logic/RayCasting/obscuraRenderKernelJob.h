// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraRenderKernelJob_h
#define obscuraRenderKernelJob_h
/** \file
 * \brief The render kernel's inputs as VolumeRenderer builds them from its volume, hooks and RenderSettings, with
 * the host buffers they point to. Private to the renderer's sources. */
#include "obscuraVolumeRenderer.h"
#include "obscuraRenderFrames.h"

namespace obscura
{
/** \brief One render's kernel inputs (cuda/kernels/obscuraRenderKernel.h) and the host buffers they point to: the
 * flattened classification tables (one per slot), the specular table and the empty space those tables leave.
 * \sa VolumeRenderer::PrepareKernelJob */
struct VolumeRenderer::KernelJob
{
  kernels::RenderVolume                   volume;
  kernels::RenderParameters               parameters;
  std::vector<kernels::RenderTable>       tables;
  std::vector<double>                     alpha, specular;
  std::vector<float>                      opacity, rgb, gradientOpacity;
  std::shared_ptr<const TransparentSpace> transparent;
};
} // namespace obscura
#endif
