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
  // The plan renders one frame with no hooks, its cut (with the cutaway) a placeholder: the same buffers.
  static const double placeholder = 0.0;
  auto                plan = [&](auto & ex) {
    RunRenderFrames(
      ex,
      volume,
      parameters,
      frames > 0 ? 1 : 0,
      [](int, RenderFrame &) {},
      [](int, const double *, RenderFrame & f) { f.cutLimit = f.cutDepth = &placeholder; },
      [](int, const RenderFrame &) {});
  };
  RunOn(backend, "render", timing, plan, [&](auto & ex) {
    RunRenderFrames(ex, volume, parameters, frames, prepare, cut, done);
  });
}
} // namespace obscura::kernels
