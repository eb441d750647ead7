// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraRenderKernel_h
#define obscuraRenderKernel_h
/** \file
 * \brief The shaded renderer (obscura::VolumeRenderer, Logic/RayCasting), one thread per pixel: the ray of the pixel
 * (PixelRays), its clip to the sampled box (VolumeGeometry::ClipRay), the march on the global depth grid with the
 * empty-space leaps and the per-cell transparency mask (EmptySpaceMap::MarchSamples), trilinear samples
 * (TrilinearStencil), post-classification with the per-step tables, gradient opacity, Blinn-Phong with the
 * specular table, the ambient modes and their remap, opacity and colour modulation, the colour offset, stippling,
 * the cutaway's per-pixel limit, front-to-back compositing with early termination, and maximum-intensity
 * projection. Every operation is the CPU renderer's, in its order (glm's dvec3 arithmetic written out
 * component-wise), so the emulated launch gives its bits; on the device so does everything but the opacity
 * modulation's expm1/log1p (CUDA's, not glibc's). The tables (per-step opacities, specular, empty space) are
 * computed on the host by the renderer's own code and uploaded. */
#include "obscuraKernelLaunch.h"
#include "obscuraEmptySpaceMarch.h"
#include "obscuraRayPrimitives.h"
#include "obscuraTableIndex.h"
#include "obscuraTrilinearStencil.h"

#include <cmath>
#include <cstdint>
#include <vector>

namespace obscura::kernels
{
/** The cutaway's focus share of a sample from the focus map interpolated trilinearly (w in [0, 1]): 0 up to the
 * map's half-way surface, rising linearly to 1 inside; the sample's context share 1 - FocusShare is what the cut
 * thins. So the cut's border is that smooth surface, and the context the nearest-voxel rule called context is
 * thinned as before. The renderer's and the kernel's one rule. */
OBSCURA_HD inline double
FocusShare(double w)
{
  const double share = 2.0 * w - 1.0;
  return share < 0.0 ? 0.0 : share > 1.0 ? 1.0 : share;
}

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

/** A camera's frame as PixelRays computes it on the host (normalised forward, right, up; half extents). */
struct RenderCamera
{
  double position[3] = { 0, 0, 1 }, forward[3] = { 0, 0, -1 }, right[3] = { 1, 0, 0 }, up[3] = { 0, 1, 0 };
  double halfW = 1.0, halfH = 1.0;
  bool   parallel = true;
};

/** RenderSettings as the sample loop uses them. */
struct RenderParameters
{
  int           width = 1, height = 1;
  double        step = 1.0;
  bool          composite = true, shade = false, gradientOpacity = false;
  int           ambientMode = 0; ///< with an ambient volume: 0 scale, 1 additive (eq. 3.7), 2 multiply (eq. 5.5)
  bool          remapAmbient = false;
  double        ambientLow = 0.0, ambientHigh = 1.0;
  double        ambient = 0.1, diffuse = 0.7, ambientWeight = 0.5, ambientIntensity = 1.0;
  double        background[3] = { 0, 0, 0 };
  double        earlyTermination = 0.01;
  double        colorOffsetScale = 0.0;
  double        stippleThreshold = 1.0, stippleDensity = 1.0;
  std::uint64_t stippleSeed = 1;
  bool          measures = false; ///< write each pixel's focus sum and transparency
  bool          cutaway = false;  ///< the focus entry depths, then the cut (RenderFrame::cutLimit, cutDepth)
};

/** The volume, its hooks and the tables (one pointer per array; null where a hook is not set). */
struct RenderVolume
{
  RenderGrid           grid;
  const float *        values = nullptr;
  const float *        gradient = nullptr; ///< 3 per voxel
  const float *        ambient = nullptr;
  const float *        opacity = nullptr;
  const float *        colour = nullptr; ///< 3 per voxel
  const float *        offset = nullptr;
  const float *        stipple = nullptr;
  const std::uint8_t * slots = nullptr;
  const std::uint8_t * focus = nullptr;
  double               focusBox[6] = { INFINITY, INFINITY, INFINITY, -INFINITY, -INFINITY, -INFINITY }; ///< cutaway
  const std::uint8_t * blockDistance = nullptr; ///< composite only: EmptySpaceMap::BlockDistances
  const std::uint8_t * cells = nullptr;         ///< composite only: EmptySpaceMap::CellMask
  const RenderTable *  tables = nullptr;
  int                  tableCount = 0;
  const double *       alpha = nullptr; ///< per-step opacities of every table, flattened
  const float *        opacityTable = nullptr;
  const float *        rgb = nullptr;
  const float *        gradientOpacity = nullptr;
  int                  entries = 0, gradientEntries = 0; ///< lengths of the flattened tables
  const double *       specular = nullptr;               ///< kSpecularEntries + 2 values
};

constexpr int kSpecularEntries = 1024;

/** The per-pixel work. Pointers are the executor's (device memory on the GPU). */
struct RenderKernel
{
  RenderVolume         v;
  RenderParameters     p;
  RenderCamera         camera;
  const double *       cutLimit = nullptr; ///< per pixel, with the cutaway
  const double *       cutDepth = nullptr;
  float *              rgba = nullptr;
  double *             focusSum = nullptr;     ///< with measures: the sum of T alpha over focus samples
  double *             transparency = nullptr; ///< with measures: T
  unsigned long long * samples = nullptr;

  struct V3
  {
    double x, y, z;
  };
  OBSCURA_HD static V3
  Add(const V3 & a, const V3 & b)
  {
    return { a.x + b.x, a.y + b.y, a.z + b.z };
  }
  OBSCURA_HD static V3
  Scale(double s, const V3 & a)
  {
    return { s * a.x, s * a.y, s * a.z };
  }
  OBSCURA_HD static double
  Dot(const V3 & a, const V3 & b)
  {
    return a.x * b.x + a.y * b.y + a.z * b.z; // glm: (a * b).x + .y + .z
  }
  OBSCURA_HD static V3
  Mul(const double * m, const V3 & v) // glm's mat3 * vec3
  {
    return { m[0] * v.x + m[3] * v.y + m[6] * v.z,
             m[1] * v.x + m[4] * v.y + m[7] * v.z,
             m[2] * v.x + m[5] * v.y + m[8] * v.z };
  }
  OBSCURA_HD static V3
  Load(const double * a)
  {
    return { a[0], a[1], a[2] };
  }
  OBSCURA_HD static double
  Min(double a, double b) // std::min(a, b)
  {
    return b < a ? b : a;
  }
  OBSCURA_HD static double
  Max(double a, double b) // std::max(a, b)
  {
    return a < b ? b : a;
  }

  /** The renderer's UniformFromKey (SplitMix64's finaliser). */
  OBSCURA_HD static double
  UniformFromKey(std::uint64_t key, std::uint64_t seed)
  {
    std::uint64_t z = key + seed * 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return static_cast<double>(z >> 11) * 0x1.0p-53;
  }

  OBSCURA_HD std::size_t
             ScalarIndexer(const RenderTable & t, double s) const
  {
    return TableIndex((s - t.minimum) * t.scale, std::size_t(t.last));
  }
  OBSCURA_HD double
  AmbientAt(const TrilinearStencil & st) const
  {
    const double a = st.Interpolate(v.ambient);
    if (!p.remapAmbient)
      return a;
    return a < p.ambientLow ? 0.0 : a > p.ambientHigh ? 1.0 : a;
  }

  /** The renderer's classifySample: false for a sample that contributes nothing. */
  OBSCURA_HD bool
  Classify(const RenderTable & t, const TrilinearStencil & st, double value, const V3 & dir, std::uint64_t key,
           double & alpha, V3 & c) const
  {
    const std::size_t e = ScalarIndexer(t, value);
    alpha = v.alpha[t.first + e];
    if (alpha <= 0.0)
      return false;
    V3     n{ 0.0, 0.0, 0.0 };
    double gradientFactor = 1.0;
    if (p.shade || p.gradientOpacity)
    {
      for (int q = 0; q < 8; ++q)
      {
        const float * g = v.gradient + 3 * st.offset[q];
        n = Add(n, Scale(st.weight[q], V3{ g[0], g[1], g[2] }));
      }
      if (p.gradientOpacity && t.gradientCount > 0)
      {
        // Classification::GradientIndex of |n|.
        const double n1 = static_cast<double>(t.gradientCount - 1);
        const double x = sqrt(Dot(n, n)) / t.gradientMax * n1;
        const int    gi = !(x > 0.0) ? 0 : x >= n1 ? t.gradientCount - 1 : static_cast<int>(x + 0.5);
        gradientFactor = v.gradientOpacity[t.gradientFirst + gi];
      }
    }
    if (v.opacity)
    {
      // Classification::OpacityForStep of the modulated opacity: the one transcendental step (expm1, log1p).
      const double a = Min(1.0, double(v.opacityTable[t.first + e]) * st.Interpolate(v.opacity));
      alpha = a >= 1.0 ? 1.0 : a <= 0.0 ? 0.0 : -expm1(p.step / t.unitDistance * log1p(-a));
    }
    alpha *= gradientFactor;
    if (alpha <= 0.0)
      return false;
    const float * rgb = v.rgb + 3 * (t.first + e);
    c = V3{ rgb[0], rgb[1], rgb[2] };
    if (v.colour)
    {
      double m[3];
      for (int ch = 0; ch < 3; ++ch)
      {
        m[ch] = 0.0;
        for (int q = 0; q < 8; ++q)
          m[ch] += st.weight[q] * v.colour[3 * st.offset[q] + ch];
      }
      c = V3{ c.x * m[0], c.y * m[1], c.z * m[2] };
    }
    if (v.stipple)
    {
      const double s = st.Interpolate(v.stipple);
      const bool   white = s >= p.stippleThreshold || p.stippleDensity * s >= UniformFromKey(key, p.stippleSeed);
      c = white ? V3{ 1.0, 1.0, 1.0 } : V3{ 0.0, 0.0, 0.0 };
      return true;
    }
    if (p.shade)
    {
      const double ambientTerm = v.ambient ? AmbientAt(st) : 1.0;
      const double len = sqrt(Dot(n, n));
      const double nl = len > 1e-12 ? fabs(Dot(n, dir)) / len : 0.0;
      const double x = nl * kSpecularEntries;
      const int    xi = static_cast<int>(x);
      const double spec = v.specular[xi] + (x - xi) * (v.specular[xi + 1] - v.specular[xi]);
      const V3     sp{ spec, spec, spec };
      if (v.ambient && p.ambientMode == 1)
        c = Add(Scale(1.0 - p.ambientWeight, Add(Scale(p.diffuse * nl, c), sp)),
                Scale(p.ambientWeight * p.ambientIntensity * ambientTerm, c));
      else if (v.ambient && p.ambientMode == 2)
      {
        const V3 lit = Add(Scale(p.diffuse * nl, c), sp);
        c = V3{ lit.x * ambientTerm, lit.y * ambientTerm, lit.z * ambientTerm };
      }
      else
        c = Add(Scale(p.ambient * ambientTerm + p.diffuse * nl, c), sp);
    }
    else if (v.ambient)
    {
      const double k = p.ambientIntensity * AmbientAt(st);
      c = V3{ c.x * k, c.y * k, c.z * k };
    }
    if (v.offset)
    {
      const double o = p.colorOffsetScale * st.Interpolate(v.offset);
      c = V3{ Max(c.x + o, 0.0), Max(c.y + o, 0.0), Max(c.z + o, 0.0) };
    }
    return true;
  }

  /** PixelRays::Get: pixel (row, col)'s ray, its physical direction `dir`, and the ray in index space (o, d). */
  OBSCURA_HD static void
  PixelRay(const RenderCamera & camera, const RenderGrid & grid, int width, int height, int row, int col, V3 & dir,
           V3 & o, V3 & d)
  {
    const double py = camera.halfH * (1.0 - 2.0 * (row + 0.5) / height);
    const double px = camera.halfW * (2.0 * (col + 0.5) / width - 1.0);
    const V3     right = Load(camera.right), up = Load(camera.up), forward = Load(camera.forward);
    V3           origin;
    if (camera.parallel)
    {
      origin = Add(Add(Load(camera.position), Scale(px, right)), Scale(py, up));
      dir = forward;
    }
    else
    {
      origin = Load(camera.position);
      const V3 w = Add(Add(forward, Scale(px, right)), Scale(py, up));
      dir = Scale(1.0 / sqrt(Dot(w, w)), w); // glm::normalize: v * inversesqrt(dot(v, v))
    }
    o =
      Mul(grid.physicalToIndex, V3{ origin.x - grid.origin[0], origin.y - grid.origin[1], origin.z - grid.origin[2] });
    d = Mul(grid.physicalToIndex, dir);
  }
  /** VolumeGeometry::ClipRay: the index-space ray clipped to the sampled box; false when it misses. */
  OBSCURA_HD static bool
  ClipRay(const RenderGrid & grid, const V3 & o, const V3 & d, double & tEnter, double & tExit)
  {
    const double oo[3] = { o.x, o.y, o.z }, dd[3] = { d.x, d.y, d.z };
    return ClipRayToSampledBox(grid.size, oo, dd, tEnter, tExit);
  }

  OBSCURA_HD void
  operator()(const Index3 & i) const
  {
    if (i.x >= p.width || i.y >= p.height)
      return;
    const int         row = i.y, col = i.x;
    const std::size_t pixel = std::size_t(row) * p.width + col;
    V3                dir, o, d;
    PixelRay(camera, v.grid, p.width, p.height, row, col, dir, o, d);
    V3                 colour{ 0.0, 0.0, 0.0 };
    double             T = 1.0, maxValue = -INFINITY, focus = 0.0;
    int                maxSlot = 0;
    unsigned long long count = 0;
    const double       cutFloor = cutLimit ? 1.0 - cutLimit[pixel] : 0.0;
    const double       cutDepthHere = cutDepth ? cutDepth[pixel] : 0.0;
    const bool         cutting = cutFloor > 0.0;
    double             tEnter, tExit;
    const bool         hit = ClipRay(v.grid, o, d, tEnter, tExit);
    if (hit)
    {
      // EmptySpaceMap::MarchSamples over [max(tEnter, 0), tExit]; maximum-intensity projection sees every sample.
      EmptySpaceMarch march;
      march.distances = p.composite ? v.blockDistance : nullptr;
      for (int a = 0; a < 3; ++a)
      {
        march.size[a] = v.grid.size[a];
        march.blocks[a] = v.grid.blocks[a];
      }
      const double     oo[3] = { o.x, o.y, o.z }, dd[3] = { d.x, d.y, d.z };
      TrilinearStencil st;
      march.March(oo, dd, Max(tEnter, 0.0), tExit, p.step, [&](const double c[3], long long k) {
        const V3 ci{ c[0], c[1], c[2] };
        ++count;
        if (v.cells && !v.cells[TrilinearStencil::LowerCorner(ci.x, ci.y, ci.z, v.grid.size)])
          return true;
        st.Set(ci.x, ci.y, ci.z, v.grid.size);
        const double value = st.Interpolate(v.values);
        int          slot = 0;
        bool         inFocus = false;
        if (v.slots || v.focus)
        {
          const std::size_t nearest = st.NearestOffset();
          slot = v.slots ? v.slots[nearest] : 0;
          inFocus = v.focus && v.focus[nearest];
        }
        if (!p.composite)
        {
          if (value > maxValue)
          {
            maxValue = value;
            maxSlot = slot;
          }
          return true;
        }
        double alpha;
        V3     sampleColour;
        if (!Classify(v.tables[slot],
                      st,
                      value,
                      dir,
                      (std::uint64_t(pixel) << 24) ^ static_cast<std::uint64_t>(k),
                      alpha,
                      sampleColour))
          return true;
        if (cutting && k * p.step < cutDepthHere && T * (1.0 - alpha) < cutFloor)
        {
          const double w = v.focus ? FocusShare(st.Interpolate(v.focus)) : 0.0;
          if (w < 1.0)
          {
            const double thinned = T > cutFloor ? 1.0 - cutFloor / T : 0.0;
            alpha = w * alpha + (1.0 - w) * thinned;
            if (!(alpha > 0.0))
              return true;
          }
        }
        if (inFocus)
          focus += T * alpha;
        colour = Add(colour, Scale(T * alpha, sampleColour));
        T *= 1.0 - alpha;
        return !(T < p.earlyTermination);
      });
    }
    if (!p.composite && maxValue > -INFINITY)
    {
      // Classification::ScalarIndex (with its division), then the table's own opacity and colour.
      const RenderTable & t = v.tables[maxSlot];
      const double        n1 = static_cast<double>(t.last);
      const double        x = (maxValue - t.scalarMin) / (t.scalarMax - t.scalarMin) * n1;
      const int           e = !(x > 0.0) ? 0 : x >= n1 ? t.last : static_cast<int>(x + 0.5);
      const double        alpha = v.opacityTable[t.first + e];
      const float *       rgb = v.rgb + 3 * (t.first + e);
      colour = Scale(alpha, V3{ rgb[0], rgb[1], rgb[2] });
      T = 1.0 - alpha;
    }
    colour = Add(colour, Scale(T, V3{ p.background[0], p.background[1], p.background[2] }));
    float * out = rgba + 4 * pixel;
    out[0] = static_cast<float>(Min(1.0, colour.x));
    out[1] = static_cast<float>(Min(1.0, colour.y));
    out[2] = static_cast<float>(Min(1.0, colour.z));
    out[3] = static_cast<float>(1.0 - T);
    if (p.measures)
    {
      focusSum[pixel] = focus;
      transparency[pixel] = T;
    }
    if (count)
      AtomicAdd(samples, count);
  }
};

/** The cutaway's first step (VolumeRenderer::FocusEntryDepths), one thread per pixel: the depth t = k step at which
 * the pixel's ray first samples the focus map (nearest-voxel rule) inside the focus' voxel box, +infinity where it
 * does not. The cut itself (FocusCutaway::Build, a sequential distance transform) is made from these on the host. */
struct FocusEntryKernel
{
  RenderGrid           grid;
  RenderCamera         camera;
  int                  width = 1, height = 1;
  double               step = 1.0;
  double               box[6] = {}; ///< the focus' voxel box, a hair wider (lower corner, upper corner)
  const std::uint8_t * focus = nullptr;
  double *             entry = nullptr;

  OBSCURA_HD void
  operator()(const Index3 & i) const
  {
    if (i.x >= width || i.y >= height)
      return;
    using K = RenderKernel;
    double & e = entry[std::size_t(i.y) * width + i.x];
    e = INFINITY;
    if (!(box[3] >= box[0])) // no focus voxel
      return;
    K::V3 dir, o, d;
    K::PixelRay(camera, grid, width, height, i.y, i.x, dir, o, d);
    double tA, tB;
    if (!K::ClipRay(grid, o, d, tA, tB))
      return;
    const double oo[3] = { o.x, o.y, o.z }, dd[3] = { d.x, d.y, d.z };
    for (int a = 0; a < 3; ++a)
    {
      if (dd[a] == 0.0)
      {
        if (oo[a] < box[a] || oo[a] > box[3 + a])
          return;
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
      {
        e = k * step;
        return;
      }
    }
  }
};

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
    entryKernel.grid = host.grid;
    entryKernel.width = p.width;
    entryKernel.height = p.height;
    entryKernel.step = p.step;
    for (int a = 0; a < 6; ++a)
      entryKernel.box[a] = host.focusBox[a];
    entryKernel.focus = k.v.focus;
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
