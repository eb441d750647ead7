// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraKernelDevice.cuh"
#include "obscuraRender.h"

namespace obscura::kernels
{
void
RenderFrames(Backend backend, const RenderVolume & volume, const RenderParameters & parameters, int frames,
             const std::function<void(int, RenderFrame &)> &                 prepare,
             const std::function<void(int, const double *, RenderFrame &)> & cut,
             const std::function<void(int, const RenderFrame &)> & done, KernelTiming * timing)
{
  RunOn(
    backend, "render", timing, [&](auto & ex) { RunRenderFrames(ex, volume, parameters, frames, prepare, cut, done); });
}
} // namespace obscura::kernels
