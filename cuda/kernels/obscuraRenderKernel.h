// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraRenderKernel_h
#define obscuraRenderKernel_h
/** \file
 * \brief The shaded renderer (obscura::VolumeRenderer, Logic/RayCasting), one thread per pixel, on every path: the
 * CPU threads (obscura::ThreaderExecutor), the emulated launch and the GPU. The pixel's ray (PixelRay), its clip to
 * the sampled box, an exploded view's displaced slabs (ForEachSlabSegment), the march on the global depth grid with
 * the empty-space leaps and the per-cell transparency mask (EmptySpaceMarch), trilinear samples
 * (TrilinearStencil), post-classification with the per-step tables, gradient opacity, Blinn-Phong with the
 * specular table, the ambient modes and their remap, opacity and colour modulation, the colour offset, stippling,
 * the cutaway's per-pixel limit, front-to-back compositing with early
 * termination, and maximum-intensity projection. On the device every result is the CPU's bit for bit but the
 * opacity modulation's expm1/log1p (CUDA's, not glibc's). The tables (per-step opacities, specular, empty space)
 * are computed on the host by the renderer and uploaded. */
#include "obscuraKernelLaunch.h"
#include "obscuraAmbientMode.h"
#include "obscuraEmptySpaceMarch.h"
#include "obscuraRayPrimitives.h"
#include "obscuraTableIndex.h"
#include "obscuraTrilinearStencil.h"
#include "obscuraRenderEffects.h"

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

/** RenderSettings as the sample loop uses them. */
struct RenderParameters
{
  int              width = 1, height = 1;
  double           step = 1.0;
  bool             composite = true, shade = false, gradientOpacity = false;
  AmbientMode      ambientMode = AmbientMode::Scale; ///< Scale without an ambient volume; Only comes unshaded
  bool             remapAmbient = false;
  double           ambientLow = 0.0, ambientHigh = 1.0;
  double           ambient = 0.1, diffuse = 0.7, ambientWeight = 0.5, ambientIntensity = 1.0;
  double           background[3] = { 0, 0, 0 };
  double           earlyTermination = 0.01;
  double           colorOffsetScale = 0.0;
  double           stippleThreshold = 1.0, stippleDensity = 1.0;
  std::uint64_t    stippleSeed = 1;
  bool             measures = false; ///< write each pixel's focus sum and transparency
  bool             cutaway = false;  ///< the focus entry depths, then the cut (RenderFrame::cutLimit, cutDepth)
  EffectParameters effects;          ///< the render effects' (RenderEffects)
};

/** The volume, its hooks and the tables (one pointer per array; null where a hook is not set). */
struct RenderVolume
{
  RenderGrid           grid;
  RenderExplosion      explosion;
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

  using V3 = RenderV3;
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
  OBSCURA_RENDER_INLINE OBSCURA_HD bool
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
      // Only an exactly zero gradient has no normal: a threshold in intensity per mm would call a volume of small
      // values (denormals, or a fine unit) flat and light it by its ambient term alone.
      const double nl = len > 0.0 ? fabs(Dot(n, dir)) / len : 0.0;
      const double x = nl * kSpecularEntries;
      const int    xi = static_cast<int>(x);
      const double spec = v.specular[xi] + (x - xi) * (v.specular[xi + 1] - v.specular[xi]);
      const V3     sp{ spec, spec, spec };
      if (v.ambient && p.ambientMode == AmbientMode::Additive)
        c = Add(Scale(1.0 - p.ambientWeight, Add(Scale(p.diffuse * nl, c), sp)),
                Scale(p.ambientWeight * p.ambientIntensity * ambientTerm, c));
      else if (v.ambient && p.ambientMode == AmbientMode::Obscurance)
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

  /** Pixel (row, col)'s ray: its physical origin and direction `dir` (the renderer's camera frame), and the ray in
   * index space (o, d). */
  OBSCURA_HD static void
  PixelRay(const RenderCamera & camera, const RenderGrid & grid, int width, int height, int row, int col, V3 & origin,
           V3 & dir, V3 & o, V3 & d)
  {
    const double py = camera.halfH * (1.0 - 2.0 * (row + 0.5) / height);
    const double px = camera.halfW * (2.0 * (col + 0.5) / width - 1.0);
    const V3     right = Load(camera.right), up = Load(camera.up), forward = Load(camera.forward);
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

  /** The pieces of a ray (physical origin and direction; index-space o, d) inside the displaced slabs of an exploded
   * view, front first: `segment(origin, t0, t1)` for each, the index-space origin shifted by the slab's translation,
   * until it returns false. Slab k shows the volume point q = x - t_k a of the displaced point x = origin + t dir,
   * where q's offset (origin - c).a - t_k + t (dir.a) lies in [plane_{k-1}, plane_k). The slabs' pieces are disjoint
   * and ordered along the axis, so a ray meets them in ascending slab order when it moves up the axis, descending
   * when down, and in at most one when it moves across it. */
  template <class Segment>
  OBSCURA_HD static void
  ForEachSlabSegment(const RenderExplosion & x, const RenderGrid & grid, const V3 & origin, const V3 & dir,
                     const V3 & o, const V3 & d, double step, Segment && segment)
  {
    const V3     a = Load(x.axis);
    const double base = Dot(V3{ origin.x - x.centre[0], origin.y - x.centre[1], origin.z - x.centre[2] }, a);
    const double slope = Dot(dir, a);
    for (int i = 0; i < x.slabs; ++i)
    {
      const int    k = slope < 0.0 ? x.slabs - 1 - i : i;
      const double tk = x.translations[k];
      const double lo = k == 0 ? -INFINITY : x.planes[k - 1];
      const double hi = k == x.slabs - 1 ? INFINITY : x.planes[k];
      double       ta = -INFINITY, tb = INFINITY;
      if (fabs(slope) < 1e-12)
      {
        const double offset = base - tk;
        if (!(offset >= lo && offset < hi))
          continue;
      }
      else
      {
        // Half-open slabs: a sample exactly on a plane belongs to the slab above it only.
        ta = (lo - base + tk) / slope;
        tb = (hi - base + tk) / slope;
        if (ta > tb)
        {
          const double swap = ta;
          ta = tb;
          tb = swap;
        }
        tb -= 1e-9 * step;
      }
      const V3 shift = Mul(grid.physicalToIndex, Scale(tk, a));
      const V3 shifted{ o.x - shift.x, o.y - shift.y, o.z - shift.z };
      double   t0, t1;
      if (!ClipRay(grid, shifted, d, t0, t1))
        continue;
      t0 = Max(t0, ta);
      t1 = Min(t1, tb);
      if (t0 <= t1 && !segment(shifted, t0, t1))
        return;
    }
  }

  /** A ray's running state, carried from one slab's piece to the next. */
  struct RayState
  {
    V3                 colour{ 0.0, 0.0, 0.0 };
    double             T = 1.0, maxValue = -INFINITY;
    int                maxSlot = 0;    ///< the slot of the maximum's sample (MIP with slots)
    double             focus = 0.0;    ///< the focus measures' F: the sum of T alpha over focus samples
    double             cutFloor = 0.0; ///< the cutaway: the least T context samples in front of cutDepth may leave
    double             cutDepth = 0.0;
    unsigned long long count = 0; ///< samples taken
  };

  /** The march of the index-space ray o + t d over [max(tEnter, 0), tExit] (EmptySpaceMap::MarchSamples; maximum-
   * intensity projection sees every sample), compositing front to back into `ray` (or tracking the maximum).
   * Returns false once the ray is opaque enough to stop. */
  OBSCURA_RENDER_FLATTEN OBSCURA_HD bool
  MarchSegment(const V3 & o, const V3 & d, const V3 & dir, double tEnter, double tExit, std::size_t pixel,
               const RenderEffects::State & effects, RayState & ray) const
  {
    EmptySpaceMarch march;
    march.distances = p.composite ? v.blockDistance : nullptr;
    for (int a = 0; a < 3; ++a)
    {
      march.size[a] = v.grid.size[a];
      march.blocks[a] = v.grid.blocks[a];
    }
    // The running state in locals (registers) for the sample loop, written back once.
    V3                 colour = ray.colour;
    double             T = ray.T, maxValue = ray.maxValue, focus = ray.focus;
    int                maxSlot = ray.maxSlot;
    unsigned long long count = 0;
    const double       cutFloor = ray.cutFloor, cutDepthHere = ray.cutDepth;
    const bool         cutting = cutFloor > 0.0;
    bool               open = true;
    const double       oo[3] = { o.x, o.y, o.z }, dd[3] = { d.x, d.y, d.z };
    TrilinearStencil   st;
    march.March(oo, dd, Max(tEnter, 0.0), tExit, p.step, [&](const double c[3], long long k) OBSCURA_RENDER_INLINE {
      const V3 ci{ c[0], c[1], c[2] };
      ++count;
      if (v.cells && !v.cells[TrilinearStencil::LowerCorner(ci.x, ci.y, ci.z, v.grid.size)])
        return true; // transparent whatever the weights
      st.Set(ci.x, ci.y, ci.z, v.grid.size);
      const double value = st.Interpolate(v.values);
      int          slot = 0;
      bool         inFocus = false;
      // The nearest voxel only when something needs it (a slot, the focus map).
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
      RenderEffects::Sample(p.effects, effects, k * p.step, alpha, sampleColour);
      // The cut: context in front of the focus accumulates at most the pixel's limit (1 - cutFloor); the sample
      // that crosses it is thinned to reach it exactly, the ones after it vanish. A sample on the focus' border is
      // thinned by its context share 1 - w, so the cut's border is the map's smooth half-way surface.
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
      if (T < p.earlyTermination)
      {
        open = false;
        return false;
      }
      return true;
    });
    ray.colour = colour;
    ray.T = T;
    ray.maxValue = maxValue;
    ray.maxSlot = maxSlot;
    ray.focus = focus;
    ray.count += count;
    return open;
  }

  OBSCURA_HD void
  operator()(const Index3 & i) const
  {
    if (i.x >= p.width || i.y >= p.height)
      return;
    const int         row = i.y, col = i.x;
    const std::size_t pixel = std::size_t(row) * p.width + col;
    V3                origin, dir, o, d;
    PixelRay(camera, v.grid, p.width, p.height, row, col, origin, dir, o, d);
    const RenderEffects::State effects = RenderEffects::Begin(p.effects, camera, dir);
    RayState                   ray;
    ray.cutFloor = cutLimit ? 1.0 - cutLimit[pixel] : 0.0;
    ray.cutDepth = cutDepth ? cutDepth[pixel] : 0.0;
    double tEnter, tExit;
    if (v.explosion.slabs == 0)
    {
      if (ClipRay(v.grid, o, d, tEnter, tExit))
        MarchSegment(o, d, dir, tEnter, tExit, pixel, effects, ray);
    }
    else
      ForEachSlabSegment(v.explosion, v.grid, origin, dir, o, d, p.step, [&](const V3 & shifted, double t0, double t1) {
        return MarchSegment(shifted, d, dir, t0, t1, pixel, effects, ray);
      });
    V3     colour = ray.colour;
    double T = ray.T;
    if (!p.composite && ray.maxValue > -INFINITY)
    {
      // Classification::ScalarIndex (with its division), then the table's own opacity and colour.
      const RenderTable & t = v.tables[ray.maxSlot];
      const double        n1 = static_cast<double>(t.last);
      const double        x = (ray.maxValue - t.scalarMin) / (t.scalarMax - t.scalarMin) * n1;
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
      focusSum[pixel] = ray.focus;
      transparency[pixel] = T;
    }
    if (ray.count)
      AtomicAdd(samples, ray.count);
  }
};

} // namespace obscura::kernels
#endif
