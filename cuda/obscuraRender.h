// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraRender_h
#define obscuraRender_h
/** \file
 * \brief Plain-array entry point of the render kernel (kernels/obscuraRenderKernel.h). */
#include "obscuraKernelBackend.h"
#include "obscuraRenderFrames.h"

#include <functional>

namespace obscura::kernels
{
/** Renders `frames` images of `volume` (host memory, uploaded once for all of them): before frame k,
 * `prepare(k, frame)` sets its camera and the host buffers its outputs go to; with parameters.cutaway,
 * `cut(k, entryDepths, frame)` is then given the frame's focus entry depths (FocusEntryKernel, width * height) and
 * sets frame.cutLimit and cutDepth; after the frame, `done(k, frame)` sees the outputs filled. timing->kernelMs sums
 * the frames' launches. */
void
RenderFrames(Backend backend, const RenderVolume & volume, const RenderParameters & parameters, int frames,
             const std::function<void(int, RenderFrame &)> &                 prepare,
             const std::function<void(int, const double *, RenderFrame &)> & cut,
             const std::function<void(int, const RenderFrame &)> & done, KernelTiming * timing = nullptr);
} // namespace obscura::kernels
#endif
