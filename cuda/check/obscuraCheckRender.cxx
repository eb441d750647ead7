// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief Checks of the render kernel against VolumeRenderer's production CPU images (Testing/Device/
 * obscuraVectorsRender.cxx): CT_AVM at half resolution, CT-Angio, 256 x 256, seven cameras and effects.
 *
 * Bounds. The kernel does the CPU renderer's operations in its order and takes its tables (per-step opacities,
 * specular, empty space, the cutaway's cut) from the host, so the emulated launch must give the image bit for bit,
 * and so must the device (nvcc --fmad=false; IEEE division and sqrt) for every case but "opacity": the opacity
 * factor enters through 1 - (1 - m A)^(step / unit), evaluated per sample with CUDA's expm1 and log1p (at most 1-2
 * ulp from glibc's), which moves an opacity by ~1e-16 relative. Such a difference propagates linearly through the
 * compositing (|d colour| <= sum of |d alpha| < 1e-13 per pixel), far below the float output's 6e-8 resolution,
 * except where it flips a comparison (early termination at T < 0.01, a stipple or a cut threshold): one more or one
 * less sample of at most alpha * T <= 0.01 of the pixel. Hence the device bound for "opacity": |d| <= 0.01 on a
 * channel (2.6 8-bit levels), on at most 0.5% of the pixels. */
#include "obscuraCheckSupport.h"
#include "obscuraGradient.h"
#include "obscuraRender.h"

#include <algorithm>

namespace obscura::check
{
namespace
{
const std::string kPrefix = "render-";

/** The cells from their bits (8 per byte, lowest bit first). */
std::vector<std::uint8_t>
UnpackedBits(const std::vector<std::uint8_t> & bits, std::size_t count)
{
  std::vector<std::uint8_t> bytes(count);
  for (std::size_t i = 0; i < count; ++i)
    bytes[i] = (bits[i / 8] >> (i % 8)) & 1u;
  return bytes;
}

void
Copy(const std::vector<double> & from, double * to, std::size_t count, const std::string & what)
{
  if (from.size() != count)
    throw std::runtime_error(what + ": " + std::to_string(from.size()) + " numbers, not " + std::to_string(count));
  std::copy(from.begin(), from.end(), to);
}

/** A per-step table from its ten numbers in the vectors (the maker's order). */
kernels::RenderTable
TableAt(const double * r)
{
  kernels::RenderTable table;
  table.minimum = r[0];
  table.scale = r[1];
  table.last = int(r[2]);
  table.scalarMin = r[3];
  table.scalarMax = r[4];
  table.first = int(r[5]);
  table.unitDistance = r[6];
  table.gradientFirst = int(r[7]);
  table.gradientCount = int(r[8]);
  table.gradientMax = r[9];
  return table;
}

/** The case's kernel inputs, owning what the RenderVolume points to. */
struct RenderCase
{
  CaseFile                          cs;
  Grid                              g;
  std::vector<float>                values, gradient, field, colour;
  std::vector<std::uint8_t>         focus, blocks, cells;
  std::vector<kernels::RenderTable> tables;
  std::vector<double>               alpha, specular, cut, entry;
  std::vector<float>                opacityTable, rgb;
  kernels::RenderVolume             volume;
  kernels::RenderParameters         parameters;
  kernels::RenderCamera             camera;

  RenderCase(const CheckContext & c, const std::string & name)
    : cs(c.Case(name))
    , g(c.ReadGrid(cs.Get("input")))
  {
    const std::size_t n = g.extent.Count();
    values = c.Floats(cs.Get("input"), n);
    // The gradient by the gradient kernel: bit-identical to the filter the reference render used.
    gradient.resize(3 * n);
    kernels::GradientGrid gg;
    gg.extent = g.extent;
    std::copy(g.spacing, g.spacing + 3, gg.spacing);
    std::copy(g.direction, g.direction + 9, gg.direction);
    kernels::CentralDifferenceGradient(c.backend, gg, values.data(), gradient.data());
    const std::vector<std::uint8_t> bytes = c.Bytes(kPrefix + "field", n);
    field.resize(n);
    colour.resize(3 * n);
    focus.resize(n);
    for (std::size_t i = 0; i < n; ++i)
    {
      const float f = bytes[i] / 255.0f; // the vector maker's decoding
      field[i] = f;
      colour[3 * i] = f;
      colour[3 * i + 1] = 1.0f - f;
      colour[3 * i + 2] = 0.5f;
      focus[i] = bytes[i] >= 170;
    }
    const int                 tableCount = cs.Integer("tables");
    const std::vector<double> t = c.Doubles(kPrefix + "tables", 10 * std::size_t(tableCount));
    for (int k = 0; k < tableCount; ++k)
      tables.push_back(TableAt(&t[10 * std::size_t(k)]));
    const int entries = cs.Integer("entries");
    if (cs.Integer("gradient_entries") != 0)
      throw std::runtime_error(name + ".case: gradient opacity tables are not in the vectors");
    alpha = c.Doubles(kPrefix + "alpha", entries);
    opacityTable = c.Floats(kPrefix + "opacity-table", entries);
    rgb = c.Floats(kPrefix + "rgb", 3 * std::size_t(entries));
    specular = c.Doubles(kPrefix + "specular", kernels::kSpecularEntries + 2);

    kernels::RenderVolume &   v = volume;
    const std::vector<double> b = cs.Numbers("blocks");
    for (int a = 0; a < 3; ++a)
      v.grid.blocks[a] = int(b.at(a));
    v.grid.size[0] = g.extent.x;
    v.grid.size[1] = g.extent.y;
    v.grid.size[2] = g.extent.z;
    Copy(cs.Numbers("physical_to_index"), v.grid.physicalToIndex, 9, name + ".case: physical_to_index");
    Copy(cs.Numbers("origin"), v.grid.origin, 3, name + ".case: origin");
    ReadParameters(name);
    kernels::RenderParameters & p = parameters;

    v.values = values.data();
    v.gradient = p.shade || p.gradientOpacity ? gradient.data() : nullptr;
    const std::string hooks = "," + cs.Get("hooks") + ",";
    auto              has = [&](const char * h) { return hooks.find(std::string(",") + h + ",") != std::string::npos; };
    v.ambient = has("ambient") ? field.data() : nullptr;
    v.opacity = has("opacity") ? field.data() : nullptr;
    v.colour = has("colour") ? colour.data() : nullptr;
    v.offset = has("offset") && p.colorOffsetScale != 0.0 ? field.data() : nullptr;
    v.stipple = has("stipple") ? field.data() : nullptr;
    v.focus = has("focus") ? focus.data() : nullptr;
    if (p.composite)
    {
      blocks = c.Bytes(kPrefix + "blocks", std::size_t(v.grid.blocks[0]) * v.grid.blocks[1] * v.grid.blocks[2]);
      cells = UnpackedBits(c.Bytes(kPrefix + "cells", (n + 7) / 8), n);
      v.blockDistance = blocks.data();
      v.cells = cells.data();
    }
    v.tables = tables.data();
    v.tableCount = tableCount;
    v.alpha = alpha.data();
    v.opacityTable = opacityTable.data();
    v.rgb = rgb.data();
    v.entries = entries;
    v.specular = specular.data();
    if (cs.values.count("cut"))
    {
      cut = c.Doubles(cs.Get("cut"), 2 * std::size_t(p.width) * p.height);
      entry = c.Doubles(cs.Get("entry"), std::size_t(p.width) * p.height);
      Copy(cs.Numbers("focus_box"), v.focusBox, 6, name + ".case: focus_box");
      p.cutaway = true;
    }
  }

  /** The sample loop's parameters and the camera, from the case file. */
  void
  ReadParameters(const std::string & name)
  {
    kernels::RenderParameters & p = parameters;
    const std::vector<double>   size = cs.Numbers("size");
    p.width = int(size.at(0));
    p.height = int(size.at(1));
    p.step = cs.Number("step");
    p.composite = cs.Integer("composite") != 0;
    p.shade = cs.Integer("shade") != 0;
    p.gradientOpacity = cs.Integer("gradient_opacity") != 0;
    p.ambientMode = static_cast<kernels::AmbientMode>(cs.Integer("ambient_mode"));
    p.remapAmbient = cs.Integer("remap_ambient") != 0;
    const std::vector<double> range = cs.Numbers("ambient_range"), light = cs.Numbers("lighting");
    p.ambientLow = range.at(0);
    p.ambientHigh = range.at(1);
    p.ambient = light.at(0);
    p.diffuse = light.at(1);
    p.ambientWeight = light.at(2);
    p.ambientIntensity = light.at(3);
    Copy(cs.Numbers("background"), p.background, 3, name + ".case: background");
    p.earlyTermination = cs.Number("early_termination");
    p.colorOffsetScale = cs.Number("color_offset_scale");
    const std::vector<double> stipple = cs.Numbers("stipple");
    p.stippleThreshold = stipple.at(0);
    p.stippleDensity = stipple.at(1);
    p.stippleSeed = std::stoull(cs.Get("stipple_seed"));
    Copy(cs.Numbers("camera_position"), camera.position, 3, name + ".case: camera_position");
    Copy(cs.Numbers("camera_forward"), camera.forward, 3, name + ".case: camera_forward");
    Copy(cs.Numbers("camera_right"), camera.right, 3, name + ".case: camera_right");
    Copy(cs.Numbers("camera_up"), camera.up, 3, name + ".case: camera_up");
    const std::vector<double> half = cs.Numbers("camera_half");
    camera.halfW = half.at(0);
    camera.halfH = half.at(1);
    camera.parallel = cs.Integer("camera_parallel") != 0;
  }

  /** One frame: the image, the samples taken and, with the cutaway, the kernel's focus entry depths (the cut then
   * from the vectors, since FocusCutaway::Build is CPU code outside cuda/). */
  std::vector<float>
  Render(Backend backend, kernels::KernelTiming * timing, unsigned long long & samples,
         std::vector<double> & entries) const
  {
    const std::size_t  pixels = std::size_t(parameters.width) * parameters.height;
    std::vector<float> image(4 * pixels);
    kernels::RenderFrames(
      backend,
      volume,
      parameters,
      1,
      [&](int, kernels::RenderFrame & f) {
        f.camera = camera;
        f.rgba = image.data();
      },
      [&](int, const double * depths, kernels::RenderFrame & f) {
        entries.assign(depths, depths + pixels);
        f.cutLimit = cut.data();
        f.cutDepth = cut.data() + pixels;
      },
      [&](int, const kernels::RenderFrame & f) { samples = f.samples; },
      timing);
    return image;
  }
};

/** The share of pixels with any channel off by more than 0 (what the bound on "how many" counts). */
double
DifferingPixelShare(const std::vector<float> & a, const std::vector<float> & b)
{
  std::size_t differing = 0;
  for (std::size_t i = 0; i < a.size(); i += 4)
    differing += !std::equal(a.begin() + i, a.begin() + i + 4, b.begin() + i);
  return double(differing) / double(a.size() / 4);
}

CaseResult
CheckRenderCase(const CheckContext & c, const std::string & effects, bool transcendental)
{
  const RenderCase         rc(c, kPrefix + effects);
  const std::size_t        pixels = std::size_t(rc.parameters.width) * rc.parameters.height;
  const std::vector<float> reference = c.Floats(kPrefix + effects + "-reference", 4 * pixels);
  std::vector<float>       image;
  unsigned long long       samples = 0;
  CaseResult               r;
  std::vector<double>      entries;
  r.kernelMs = c.Time([&](kernels::KernelTiming & t) { image = rc.Render(c.backend, &t, samples, entries); });
  r.cpuMs = rc.cs.Number("cpu_ms");
  r.extra["pixels"] = std::to_string(pixels);
  r.extra["samples"] = std::to_string(samples);
  const bool   exact = c.backend == Backend::Emulated || !transcendental;
  const double share = DifferingPixelShare(image, reference);
  Judge(r, "rgba", MaxAbsDifference(image.data(), reference.data(), image.size()), exact ? 0.0 : 0.01);
  Judge(r, "share of pixels that differ", share, exact ? 0.0 : 0.005);
  // The kernel marched the CPU path's samples (the empty-space leaps included) where it is bit-identical.
  if (exact)
    Judge(r, "samples", std::abs(double(samples) - rc.cs.Number("samples")), 0.0);
  // The focus entry depths: the march's depths t = k step, exact everywhere (no transcendental).
  if (!rc.entry.empty())
    Judge(r, "focus entry depths", MaxAbsDifference(entries.data(), rc.entry.data(), entries.size()), 0.0);
  return r;
}

CaseResult
CheckShaded(const CheckContext & c)
{
  CaseResult r = CheckRenderCase(c, "shaded", false);
  if (c.backend == Backend::Device)
  {
    // Size-scaled: a 512 x 512 frame of a ch2better-sized volume (301 x 370 x 316, 35 M voxels: ct-half repeated
    // along every axis), without empty-space leaps (the blocks and cells of the tiling are not in the vectors).
    const RenderCase   rc(c, kPrefix + "shaded");
    const int          size[3] = { 301, 370, 316 };
    const std::size_t  n = std::size_t(size[0]) * size[1] * size[2];
    std::vector<float> values(n), gradient(3 * n);
    const Extent3 &    e = rc.g.extent;
    std::size_t        i = 0;
    for (int z = 0; z < size[2]; ++z)
      for (int y = 0; y < size[1]; ++y)
        for (int x = 0; x < size[0]; ++x, ++i)
          values[i] = rc.values[e.Offset(x % e.x, y % e.y, z % e.z)];
    kernels::GradientGrid gg;
    gg.extent = { size[0], size[1], size[2] };
    std::copy(rc.g.spacing, rc.g.spacing + 3, gg.spacing);
    kernels::CentralDifferenceGradient(c.backend, gg, values.data(), gradient.data());
    kernels::RenderVolume v = rc.volume;
    std::copy(size, size + 3, v.grid.size);
    for (int a = 0; a < 3; ++a)
      v.grid.blocks[a] = (size[a] + 3) / 4;
    std::vector<std::uint8_t> noBlocks(std::size_t(v.grid.blocks[0]) * v.grid.blocks[1] * v.grid.blocks[2], 0);
    v.values = values.data();
    v.gradient = gradient.data();
    v.blockDistance = noBlocks.data();
    v.cells = nullptr;
    kernels::RenderParameters p = rc.parameters;
    p.width = p.height = 512;
    // A parallel camera along the case's view, at twice the bounding radius, the view spanning the sphere.
    kernels::RenderCamera cam = rc.camera;
    double                centre[3], radius2 = 0.0;
    for (int r = 0; r < 3; ++r)
    {
      centre[r] = v.grid.origin[r];
      for (int a = 0; a < 3; ++a)
        centre[r] += rc.g.direction[3 * r + a] * rc.g.spacing[a] * 0.5 * (size[a] - 1);
      radius2 += 0.25 * (size[r] * rc.g.spacing[r]) * (size[r] * rc.g.spacing[r]);
    }
    const double radius = std::sqrt(radius2);
    for (int a = 0; a < 3; ++a)
      cam.position[a] = centre[a] - 2.0 * radius * cam.forward[a];
    cam.parallel = true;
    cam.halfW = cam.halfH = radius;
    std::vector<float>        image(4 * std::size_t(p.width) * p.height);
    const std::vector<double> ms = c.Time([&](kernels::KernelTiming & t) {
      kernels::RenderFrames(
        c.backend,
        v,
        p,
        1,
        [&](int, kernels::RenderFrame & f) {
          f.camera = cam;
          f.rgba = image.data();
        },
        [](int, const double *, kernels::RenderFrame &) {},
        [](int, const kernels::RenderFrame &) {},
        &t);
    });
    std::vector<double>       sorted = ms;
    std::sort(sorted.begin(), sorted.end());
    r.extra["kernel_ms_ch2better"] = std::to_string(sorted[sorted.size() / 2]);
  }
  return r;
}
// The other cases, bit-identical on both backends but "opacity" (see the file comment).
const CheckFunction CheckMip = [](const CheckContext & c) { return CheckRenderCase(c, "mip", false); };
const CheckFunction CheckAmbient = [](const CheckContext & c) { return CheckRenderCase(c, "ambient", false); };
const CheckFunction CheckObscurance = [](const CheckContext & c) { return CheckRenderCase(c, "obscurance", false); };
const CheckFunction CheckStipple = [](const CheckContext & c) { return CheckRenderCase(c, "stipple", false); };
const CheckFunction CheckCutaway = [](const CheckContext & c) { return CheckRenderCase(c, "cutaway", false); };
const CheckFunction CheckOpacity = [](const CheckContext & c) { return CheckRenderCase(c, "opacity", true); };
} // namespace
OBSCURA_KERNEL_CHECK("render-shaded", CheckShaded);
OBSCURA_KERNEL_CHECK("render-mip", CheckMip);
OBSCURA_KERNEL_CHECK("render-ambient", CheckAmbient);
OBSCURA_KERNEL_CHECK("render-obscurance", CheckObscurance);
OBSCURA_KERNEL_CHECK("render-stipple", CheckStipple);
OBSCURA_KERNEL_CHECK("render-cutaway", CheckCutaway);
OBSCURA_KERNEL_CHECK("render-opacity", CheckOpacity);
} // namespace obscura::check
