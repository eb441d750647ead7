// SPDX-License-Identifier: BSD-3-Clause
/** \file
 * \brief Vectors of the render kernel: CT_AVM at half resolution (the shared "ct-half") classified by the CT-Angio
 * preset, and VolumeRenderer's production CPU images of it at 256 x 256 for seven cameras and effects. Each case
 * records the kernel's inputs as the renderer's device path builds them (VolumeRenderer::KernelInputs): the
 * flattened tables, the empty-space blocks and cells, the settings and the camera. The gradient is not stored: the
 * check computes it with the gradient kernel, bit-identical to the filter used here. The effects' volumes come from
 * one byte field (the CT smoothed by a 2 mm Gaussian, scaled to 0..255), decoded as f = byte / 255 by both sides:
 * ambient A = f, importance (opacity factor, colour offset, stippling) = f, colour (f, 1 - f, 1/2), focus f >= 2/3. */
#include "itkCentralDifferenceGradientImageFilter.h"
#include "itkSmoothingRecursiveGaussianImageFilter.h"
#include "obscuraDeviceVectors.h"
#include "obscuraInputs.h"
#include "obscuraRenderKernel.h"
#include "obscuraVolumeRenderer.h"

#include <algorithm>

namespace obscura::device
{
namespace
{
constexpr int     kSize = 256;
const std::string kPrefix = "render-";

/** The effects' byte field on the volume's grid. */
std::vector<std::uint8_t>
EffectField(const VolumeType * ct)
{
  auto smooth = itk::SmoothingRecursiveGaussianImageFilter<VolumeType, VolumeType>::New();
  smooth->SetInput(ct);
  smooth->SetSigma(2.0);
  smooth->Update();
  const float *     v = smooth->GetOutput()->GetBufferPointer();
  const std::size_t n = ct->GetLargestPossibleRegion().GetNumberOfPixels();
  const auto [lo, hi] = std::minmax_element(v, v + n);
  std::vector<std::uint8_t> field(n);
  for (std::size_t i = 0; i < n; ++i)
    field[i] = static_cast<std::uint8_t>(std::lround(255.0 * (v[i] - *lo) / (*hi - *lo)));
  return field;
}

VolumeType::Pointer
Decoded(const VolumeType * grid, const std::vector<std::uint8_t> & field)
{
  auto out = VolumeType::New();
  out->CopyInformation(grid);
  out->SetRegions(grid->GetLargestPossibleRegion());
  out->Allocate();
  for (std::size_t i = 0; i < field.size(); ++i)
    out->GetBufferPointer()[i] = field[i] / 255.0f;
  return out;
}

/** The cells as bits (8 per byte, lowest bit first): an eighth of the bytes, within the vector budget. */
std::vector<std::uint8_t>
PackedBits(const std::uint8_t * bytes, std::size_t count)
{
  std::vector<std::uint8_t> bits((count + 7) / 8, 0);
  for (std::size_t i = 0; i < count; ++i)
    if (bytes[i])
      bits[i / 8] |= std::uint8_t(1u << (i % 8));
  return bits;
}

std::string
Numbers(const double * x, int count)
{
  std::string s;
  for (int i = 0; i < count; ++i)
    s += (i ? "," : "") + Exact(x[i]);
  return s;
}

void
MakeRenderVectors(VectorSources & sources, VectorWriter & out)
{
  const VolumeType::Pointer ct = sources.CtHalf();
  const std::string         input = out.SharedVolume("ct-half", ct);
  const TransferFunction    tf = LoadTransferFunction("CT-Angio");
  const Classification      cls = ClassifyVolume(tf, ct, "CT-Angio", "ct-half");
  auto gradientFilter = itk::CentralDifferenceGradientImageFilter<VolumeType, GradientImageType>::New();
  gradientFilter->SetInput(ct);
  gradientFilter->Update();
  const GradientImageType::Pointer gradient = gradientFilter->GetOutput();
  const std::vector<std::uint8_t>  field = EffectField(ct);
  const VolumeType::Pointer        f = Decoded(ct, field);
  auto                             colour = RGBVolumeType::New();
  colour->CopyInformation(ct);
  colour->SetRegions(ct->GetLargestPossibleRegion());
  colour->Allocate();
  std::vector<std::uint8_t> focus(field.size());
  for (std::size_t i = 0; i < field.size(); ++i)
  {
    const float x = field[i] / 255.0f;
    colour->GetBufferPointer()[i] = itk::Vector<float, 3>();
    colour->GetBufferPointer()[i][0] = x;
    colour->GetBufferPointer()[i][1] = 1.0f - x;
    colour->GetBufferPointer()[i][2] = 0.5f;
    focus[i] = field[i] >= 170;
  }
  out.Bytes(kPrefix + "field", field.data(), field.size());
  const auto       light = tf.GetLighting();
  const auto       geometry = VolumeGeometry::FromImage(ct.GetPointer());
  bool             tablesWritten = false, emptySpaceWritten = false;
  const glm::dvec3 views[] = { { 0.3, -0.9, 0.3 }, { -0.7, -0.2, 0.68 }, { 0.1, 0.2, -0.97 }, { 0.9, 0.4, 0.17 } };

  struct Effects
  {
    std::string name;
    int         view;
    bool        parallel;
    std::string hooks; ///< comma-separated: ambient, opacity, colour, offset, stipple, focus
    void (*settings)(RenderSettings &);
  };
  const std::vector<Effects> cases = {
    { "shaded", 0, false, "", [](RenderSettings &) {} },
    { "mip", 1, true, "", [](RenderSettings & s) { s.blend = BlendMode::MaximumIntensity; } },
    { "ambient",
      2,
      true,
      "ambient,colour,offset",
      [](RenderSettings & s) {
        s.ambientMode = RenderSettings::AmbientMode::Additive;
        s.ambientLow = 0.2;
        s.ambientHigh = 0.8;
        s.colorOffsetScale = 0.4;
      } },
    { "obscurance",
      3,
      false,
      "ambient",
      [](RenderSettings & s) { s.ambientMode = RenderSettings::AmbientMode::Obscurance; } },
    { "stipple",
      0,
      true,
      "stipple",
      [](RenderSettings & s) {
        s.stippleThreshold = 0.7;
        s.stippleDensity = 0.8;
        s.stippleSeed = 7;
      } },
    { "cutaway",
      1,
      false,
      "focus",
      [](RenderSettings & s) {
        s.focusContext = RenderSettings::FocusContext::Cutaway;
        s.contextOpacity = 0.15;
      } },
    { "opacity", 2, false, "opacity", [](RenderSettings &) {} },
  };
  for (const Effects & e : cases)
  {
    VolumeRenderer renderer;
    renderer.SetVolume(ct);
    renderer.SetClassification(cls);
    renderer.SetGradient(gradient);
    auto has = [&](const char * hook) {
      return ("," + e.hooks + ",").find(std::string(",") + hook + ",") != std::string::npos;
    };
    if (has("ambient"))
      renderer.SetAmbientVolume(f);
    if (has("opacity"))
      renderer.SetOpacityModulation(f);
    if (has("colour"))
      renderer.SetColorModulation(colour);
    if (has("offset"))
      renderer.SetColorOffset(f);
    if (has("stipple"))
      renderer.SetStippleVolume(f);
    if (has("focus"))
      renderer.SetFocusMask(&focus);
    RenderSettings s;
    s.width = s.height = kSize;
    s.ambient = light.ambient;
    s.diffuse = light.diffuse;
    s.specular = light.specular;
    s.specularPower = light.specularPower;
    s.background = { 0.1, 0.1, 0.15 };
    e.settings(s);
    const Camera       camera = Camera::LookingAt(geometry, glm::normalize(views[e.view]), e.parallel);
    std::vector<float> image;
    const double       ms = MedianMilliseconds([&] { image = renderer.Render(camera, s); });
    const std::string  name = kPrefix + e.name;
    out.Floats(name + "-reference", image.data(), image.size());
    std::map<std::string, std::string> values{ { "input", input },
                                               { "hooks", e.hooks },
                                               { "cpu_ms", Exact(ms) },
                                               { "samples", std::to_string(renderer.LastSampleCount()) } };
    renderer.KernelInputs(
      camera,
      s,
      [&](const kernels::RenderVolume &     v,
          const kernels::RenderParameters & p,
          const kernels::RenderCamera &     c,
          const double *                    cutLimit,
          const double *                    cutDepth,
          const double *                    entryDepths) {
        // One classification and lighting for every case: its tables and empty space are written once.
        if (!tablesWritten)
        {
          std::vector<double> t;
          for (int k = 0; k < v.tableCount; ++k)
          {
            const kernels::RenderTable & r = v.tables[k];
            t.insert(t.end(),
                     { r.minimum,
                       r.scale,
                       double(r.last),
                       r.scalarMin,
                       r.scalarMax,
                       double(r.first),
                       r.unitDistance,
                       double(r.gradientFirst),
                       double(r.gradientCount),
                       r.gradientMax });
          }
          out.Doubles(kPrefix + "tables", t.data(), t.size());
          out.Doubles(kPrefix + "alpha", v.alpha, v.entries);
          out.Floats(kPrefix + "opacity-table", v.opacityTable, v.entries);
          out.Floats(kPrefix + "rgb", v.rgb, 3 * std::size_t(v.entries));
          out.Doubles(kPrefix + "specular", v.specular, kernels::kSpecularEntries + 2);
          tablesWritten = true;
        }
        if (v.cells && !emptySpaceWritten)
        {
          const std::size_t blocks = std::size_t(v.grid.blocks[0]) * v.grid.blocks[1] * v.grid.blocks[2];
          out.Bytes(kPrefix + "blocks", v.blockDistance, blocks);
          const std::vector<std::uint8_t> bits = PackedBits(v.cells, field.size());
          out.Bytes(kPrefix + "cells", bits.data(), bits.size());
          emptySpaceWritten = true;
        }
        values["tables"] = std::to_string(v.tableCount);
        values["entries"] = std::to_string(v.entries);
        values["gradient_entries"] = std::to_string(v.gradientEntries);
        values["blocks"] = Numbers(
          std::vector<double>{ double(v.grid.blocks[0]), double(v.grid.blocks[1]), double(v.grid.blocks[2]) }.data(),
          3);
        values["physical_to_index"] = Numbers(v.grid.physicalToIndex, 9);
        values["origin"] = Numbers(v.grid.origin, 3);
        values["step"] = Exact(p.step);
        values["composite"] = std::to_string(p.composite);
        values["shade"] = std::to_string(p.shade);
        values["gradient_opacity"] = std::to_string(p.gradientOpacity);
        values["ambient_mode"] = std::to_string(static_cast<int>(p.ambientMode));
        values["remap_ambient"] = std::to_string(p.remapAmbient);
        values["ambient_range"] = Exact(p.ambientLow) + "," + Exact(p.ambientHigh);
        values["lighting"] =
          Exact(p.ambient) + "," + Exact(p.diffuse) + "," + Exact(p.ambientWeight) + "," + Exact(p.ambientIntensity);
        values["background"] = Numbers(p.background, 3);
        values["early_termination"] = Exact(p.earlyTermination);
        values["color_offset_scale"] = Exact(p.colorOffsetScale);
        values["stipple"] = Exact(p.stippleThreshold) + "," + Exact(p.stippleDensity);
        values["stipple_seed"] = std::to_string(p.stippleSeed);
        values["size"] = std::to_string(p.width) + "," + std::to_string(p.height);
        values["camera_position"] = Numbers(c.position, 3);
        values["camera_forward"] = Numbers(c.forward, 3);
        values["camera_right"] = Numbers(c.right, 3);
        values["camera_up"] = Numbers(c.up, 3);
        values["camera_half"] = Exact(c.halfW) + "," + Exact(c.halfH);
        values["camera_parallel"] = std::to_string(c.parallel);
        if (cutLimit)
        {
          // The cutaway's cut is the kernel's input, computed on the CPU: each pixel's limit, then its depth.
          const std::size_t   pixels = std::size_t(p.width) * p.height;
          std::vector<double> cut(cutLimit, cutLimit + pixels);
          cut.insert(cut.end(), cutDepth, cutDepth + pixels);
          out.Doubles(name + "-cut", cut.data(), cut.size());
          values["cut"] = name + "-cut";
          // The depths the cut was made from: the focus entry kernel's reference.
          out.Doubles(name + "-entry", entryDepths, pixels);
          values["entry"] = name + "-entry";
          values["focus_box"] = Numbers(v.focusBox, 6);
        }
      });
    out.Case(name, values);
  }
}
} // namespace
OBSCURA_DEVICE_VECTORS("render", MakeRenderVectors);
} // namespace obscura::device
