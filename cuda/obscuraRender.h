#ifndef obscuraRender_h
#define obscuraRender_h
/** \file
 * \brief Plain-array entry point of the render kernel (kernels/obscuraRenderKernel.h). */
#include "obscuraKernelBackend.h"
#include "obscuraRenderKernel.h"

#include <functional>

namespace obscura::kernels
{
/** Renders `frames` images of `volume` (host memory, uploaded once for all of them): before frame k,
 * `prepare(k, frame)` sets its camera, its cut (or null) and the host buffers its outputs go to; after it,
 * `done(k, frame)` sees them filled. timing->kernelMs sums the frames' launches. */
void
RenderFrames(Backend backend, const RenderVolume & volume, const RenderParameters & parameters, int frames,
             const std::function<void(int, RenderFrame &)> &       prepare,
             const std::function<void(int, const RenderFrame &)> & done, KernelTiming * timing = nullptr);
} // namespace obscura::kernels
#endif
