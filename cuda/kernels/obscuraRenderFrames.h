// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraRenderFrames_h
#define obscuraRenderFrames_h
/** \file
 * \brief A render's launches on one executor (RunRenderFrames): per frame the cutaway's focus entry depths
 * (FocusEntryKernel) when it has one, then the render kernel over the image. */
#include "obscuraRenderKernel.h"

namespace obscura::kernels
{
/** The cutaway's first step, one thread per pixel: the depth t = k step at which the pixel's ray first samples the
 * focus map (nearest-voxel rule) inside the focus' voxel box, through each displaced slab's piece in turn, +infinity
 * where it does not. The cut itself (FocusCutaway::Build, a sequential distance transform) is made from these on
 * the host. */
struct FocusEntryKernel
{
  using K = RenderKernel;
  RenderGrid           grid;
  RenderExplosion      explosion;
  RenderCamera         camera;
  int                  width = 1, height = 1;
  double               step = 1.0;
  double               box[6] = {}; ///< the focus' voxel box, a hair wider (lower corner, upper corner)
  const std::uint8_t * focus = nullptr;
  double *             entry = nullptr;

  /** The first focus sample's depth on o + t d, t in [tA, tB] clipped to the box; +infinity if none. */
  OBSCURA_HD double
  EntryOf(const K::V3 & o, const K::V3 & d, double tA, double tB) const
  {
    const double oo[3] = { o.x, o.y, o.z }, dd[3] = { d.x, d.y, d.z };
    for (int a = 0; a < 3; ++a)
    {
      if (dd[a] == 0.0)
      {
        if (oo[a] < box[a] || oo[a] > box[3 + a])
          return INFINITY;
        continue;
      }
      double t0 = (box[a] - oo[a]) / dd[a], t1 = (box[3 + a] - oo[a]) / dd[a];
      if (t0 > t1)
      {
        const double swap = t0;
        t0 = t1;
        t1 = swap;
      }
      tA = K::Max(tA, t0);
      tB = K::Min(tB, t1);
    }
    TrilinearStencil st;
    for (long long k = static_cast<long long>(ceil(K::Max(tA, 0.0) / step)); k * step <= tB; ++k)
    {
      const K::V3 ci = K::Add(o, K::Scale(k * step, d));
      st.Set(ci.x, ci.y, ci.z, grid.size);
      if (focus[st.NearestOffset()])
        return k * step;
    }
    return INFINITY;
  }

  OBSCURA_HD void
  operator()(const Index3 & i) const
  {
    if (i.x >= width || i.y >= height)
      return;
    double & e = entry[std::size_t(i.y) * width + i.x];
    e = INFINITY;
    if (!(box[3] >= box[0])) // no focus voxel
      return;
    K::V3 origin, dir, o, d;
    K::PixelRay(camera, grid, width, height, i.y, i.x, origin, dir, o, d);
    double tA, tB;
    if (explosion.slabs == 0)
    {
      if (K::ClipRay(grid, o, d, tA, tB))
        e = EntryOf(o, d, tA, tB);
      return;
    }
    // The first slab whose piece reaches the focus.
    K::ForEachSlabSegment(explosion, grid, origin, dir, o, d, step, [&](const K::V3 & shifted, double t0, double t1) {
      e = EntryOf(shifted, d, t0, t1);
      return !(e < INFINITY);
    });
  }
};

/** The entry kernel of a render's inputs: their grid, explosion, step, focus map and box (the camera and the output
 * are the caller's). */
inline FocusEntryKernel
FocusEntryKernelOf(const RenderVolume & v, const RenderParameters & p)
{
  FocusEntryKernel k;
  k.grid = v.grid;
  k.explosion = v.explosion;
  k.width = p.width;
  k.height = p.height;
  k.step = p.step;
  for (int a = 0; a < 6; ++a)
    k.box[a] = v.focusBox[a];
  k.focus = v.focus;
  return k;
}

/** One frame of a sequence: its camera and cut (host memory; the cut set by RunRenderFrames' `cut`), and where its
 * outputs go (host memory). */
struct RenderFrame
{
  RenderCamera       camera;
  const double *     cutLimit = nullptr; ///< width * height, or null without the cutaway
  const double *     cutDepth = nullptr;
  float *            rgba = nullptr;         ///< width * height * 4
  double *           focusSum = nullptr;     ///< with measures
  double *           transparency = nullptr; ///< with measures
  unsigned long long samples = 0;            ///< filled: the samples the frame took
};

/** The job on one executor: the volume, hooks and tables uploaded once, then per frame `prepare(k, frame)` (the
 * camera and the output pointers); with the cutaway (RenderParameters::cutaway) a launch for the focus entry depths,
 * downloaded for `cut(k, entryDepths, frame)` to set the frame's cut; one launch over the image, the downloads and
 * `done(k, frame)`. */
template <class Executor, class Prepare, class Cut, class Done>
void
RunRenderFrames(Executor & ex, const RenderVolume & host, const RenderParameters & p, int frames, Prepare && prepare,
                Cut && cut, Done && done)
{
  const std::size_t n = std::size_t(host.grid.size[0]) * host.grid.size[1] * host.grid.size[2];
  const std::size_t blocks = std::size_t(host.grid.blocks[0]) * host.grid.blocks[1] * host.grid.blocks[2];
  auto              in = [&](const auto * a, std::size_t count) { return a ? ex.Input(a, count) : nullptr; };
  RenderKernel      k;
  k.p = p;
  k.v = host;
  k.v.values = in(host.values, n);
  k.v.gradient = in(host.gradient, 3 * n);
  k.v.ambient = in(host.ambient, n);
  k.v.opacity = in(host.opacity, n);
  k.v.colour = in(host.colour, 3 * n);
  k.v.offset = in(host.offset, n);
  k.v.stipple = in(host.stipple, n);
  k.v.slots = in(host.slots, n);
  k.v.focus = in(host.focus, n);
  k.v.blockDistance = in(host.blockDistance, blocks);
  const std::size_t slabs = std::size_t(host.explosion.slabs);
  k.v.explosion.planes = in(host.explosion.planes, slabs ? slabs - 1 : 0);
  k.v.explosion.translations = in(host.explosion.translations, slabs);
  k.v.cells = in(host.cells, n);
  k.v.tables = in(host.tables, std::size_t(host.tableCount));
  k.v.alpha = in(host.alpha, std::size_t(host.entries));
  k.v.opacityTable = in(host.opacityTable, std::size_t(host.entries));
  k.v.rgb = in(host.rgb, 3 * std::size_t(host.entries));
  k.v.gradientOpacity = in(host.gradientOpacity, std::size_t(host.gradientEntries));
  k.v.specular = in(host.specular, std::size_t(kSpecularEntries + 2));
  const std::size_t pixels = std::size_t(p.width) * p.height;
  double *          cutLimit = nullptr, *cutDepth = nullptr;
  k.samples = ex.template Scratch<unsigned long long>(1);
  k.rgba = ex.template Scratch<float>(4 * pixels);
  if (p.measures)
  {
    k.focusSum = ex.template Scratch<double>(pixels);
    k.transparency = ex.template Scratch<double>(pixels);
  }
  FocusEntryKernel    entryKernel;
  std::vector<double> entries;
  if (p.cutaway)
  {
    entryKernel = FocusEntryKernelOf(k.v, p);
    entryKernel.entry = ex.template Scratch<double>(pixels);
    entries.resize(pixels);
  }
  for (int f = 0; f < frames; ++f)
  {
    RenderFrame frame;
    prepare(f, frame);
    k.camera = frame.camera;
    if (p.cutaway)
    {
      entryKernel.camera = frame.camera;
      ex.Launch(LaunchShape::Cover({ p.width, p.height, 1 }, { 16, 8, 1 }), entryKernel);
      ex.Download(entries.data(), entryKernel.entry, pixels);
      cut(f, entries.data(), frame);
    }
    k.cutLimit = k.cutDepth = nullptr;
    if (frame.cutLimit)
    {
      if (!cutLimit)
      {
        cutLimit = ex.template Scratch<double>(pixels);
        cutDepth = ex.template Scratch<double>(pixels);
      }
      ex.Upload(cutLimit, frame.cutLimit, pixels);
      ex.Upload(cutDepth, frame.cutDepth, pixels);
      k.cutLimit = cutLimit;
      k.cutDepth = cutDepth;
    }
    ex.Fill(k.samples, 0ull, 1);
    // 16 x 8 pixels per block: neighbouring rays march the same depth planes through nearby voxels.
    ex.Launch(LaunchShape::Cover({ p.width, p.height, 1 }, { 16, 8, 1 }), k);
    ex.Download(frame.rgba, k.rgba, 4 * pixels);
    if (p.measures)
    {
      ex.Download(frame.focusSum, k.focusSum, pixels);
      ex.Download(frame.transparency, k.transparency, pixels);
    }
    ex.Download(&frame.samples, k.samples, 1);
    done(f, frame);
  }
}
} // namespace obscura::kernels
#endif
