// SPDX-License-Identifier: BSD-3-Clause
// TransferFunction as a value: its invariants, setters, comparison, ramps and presets.
#include "obscuraTransferFunction.h"
#include "obscuraResources.h"
#include "obscuraTransferFunctionText.h"

#include "obscuraError.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

namespace obscura
{
namespace TransferFunctionText
{
std::string
Number(double v)
{
  if (!std::isfinite(v))
  {
    std::ostringstream s;
    s << v;
    return s.str();
  }
  return nlohmann::ordered_json(v).dump();
}

std::string
Child(const std::string & where, const std::string & key)
{
  return where.empty() ? key : where + "." + key;
}
std::string
Item(const std::string & where, std::size_t i)
{
  return where + "[" + std::to_string(i) + "]";
}
} // namespace TransferFunctionText

namespace
{
namespace fs = std::filesystem;
using TransferFunctionText::Item;
using TransferFunctionText::Number;
} // namespace

bool
TransferFunction::OpacityPoint::operator==(const OpacityPoint & o) const
{
  return x == o.x && y == o.y && midpoint == o.midpoint && sharpness == o.sharpness;
}
bool
TransferFunction::ColorPoint::operator==(const ColorPoint & o) const
{
  return x == o.x && r == o.r && g == o.g && b == o.b && midpoint == o.midpoint && sharpness == o.sharpness;
}
bool
TransferFunction::Lighting::operator==(const Lighting & o) const
{
  return ambient == o.ambient && diffuse == o.diffuse && specular == o.specular && specularPower == o.specularPower;
}

TransferFunction::TransferFunction()
  : ScalarOpacity{ { 0.0, 0.0 }, { 1.0, 1.0 } }
  , Color{ { 0.0, 0.0, 0.0, 0.0 }, { 1.0, 1.0, 1.0, 1.0 } }
{}

template <class Change>
void
TransferFunction::Modify(Change change)
{
  TransferFunction changed(*this);
  change(changed);
  changed.Check("TransferFunction", "", "");
  *this = std::move(changed);
}

void
TransferFunction::SetScalarOpacityPoints(const std::vector<OpacityPoint> & points)
{
  this->Modify([&](TransferFunction & t) { t.ScalarOpacity = points; });
}
void
TransferFunction::SetColorPoints(const std::vector<ColorPoint> & points)
{
  this->Modify([&](TransferFunction & t) { t.Color = points; });
}
void
TransferFunction::SetGradientOpacityPoints(const std::vector<OpacityPoint> & points)
{
  this->Modify([&](TransferFunction & t) { t.GradientOpacity = points; });
}
void
TransferFunction::SetScalarOpacityUnitDistance(double mm)
{
  this->Modify([&](TransferFunction & t) { t.ScalarOpacityUnitDistance = mm; });
}
void
TransferFunction::SetLighting(const Lighting & lighting)
{
  this->Modify([&](TransferFunction & t) { t.Light = lighting; });
}
void
TransferFunction::SetEffectiveRange(double lo, double hi)
{
  this->Modify([&](TransferFunction & t) { t.EffectiveRange = std::array<double, 2>{ lo, hi }; });
}

std::array<double, 2>
TransferFunction::GetEffectiveRange() const
{
  if (this->EffectiveRange)
    return *this->EffectiveRange;
  // Slicer's vtkMRMLVolumePropertyNode::CalculateEffectiveRange: the union of the opacity and colour node spans.
  return { std::min(this->ScalarOpacity.front().x, this->Color.front().x),
           std::max(this->ScalarOpacity.back().x, this->Color.back().x) };
}

bool
TransferFunction::UsesGradient() const
{
  // A gradient function that is 1 at every node is 1 everywhere (VTK interpolates between node values).
  return !this->DisableGradientOpacity && std::any_of(this->GradientOpacity.begin(),
                                                      this->GradientOpacity.end(),
                                                      [](const OpacityPoint & p) { return p.y != 1.0; });
}

bool
TransferFunction::operator==(const TransferFunction & o) const
{
  return this->ScalarOpacity == o.ScalarOpacity && this->Color == o.Color &&
         this->GradientOpacity == o.GradientOpacity && this->DisableGradientOpacity == o.DisableGradientOpacity &&
         this->ScalarOpacityUnitDistance == o.ScalarOpacityUnitDistance && this->Shade == o.Shade &&
         this->Light == o.Light && this->InterpolationType == o.InterpolationType &&
         this->GetEffectiveRange() == o.GetEffectiveRange();
}

void
TransferFunction::Check(const std::string & subject, const std::string & volumeWhere,
                        const std::string & componentWhere) const
{
  auto fail = [&](const std::string & where, const std::string & problem) {
    throw Error(subject, where + " " + problem);
  };
  auto finite = [&](const std::string & where, double v) {
    if (!std::isfinite(v))
      fail(where, "is " + Number(v) + ", not a finite number");
  };
  // Written so that NaN fails as well.
  auto unit = [&](const std::string & where, double v) {
    if (!(v >= 0.0 && v <= 1.0))
      fail(where, "is " + Number(v) + ", outside [0,1]");
  };
  // What every node of every function must satisfy; `values` checks the node's own values.
  auto nodes = [&](const char * name, const auto & points, bool required, auto values) {
    const std::string where = componentWhere + name + ".points";
    if (required && points.empty())
      fail(where, "is empty");
    for (std::size_t i = 0; i < points.size(); ++i)
    {
      const std::string at = Item(where, i);
      finite(at + ".x", points[i].x);
      // vtkPiecewiseFunction::AddPoint replaces a node at an equal x, so equal x would silently lose a node.
      if (i > 0 && !(points[i].x > points[i - 1].x))
        fail(at + ".x",
             "is " + Number(points[i].x) + ", not above points[" + std::to_string(i - 1) +
               "].x = " + Number(points[i - 1].x) + " (x must increase)");
      values(at, points[i]);
      unit(at + ".midpoint", points[i].midpoint);
      unit(at + ".sharpness", points[i].sharpness);
    }
  };
  auto opacityValue = [&](const std::string & at, const OpacityPoint & p) { unit(at + ".y", p.y); };
  nodes("scalarOpacity", this->ScalarOpacity, true, opacityValue);
  nodes("rgbTransferFunction", this->Color, true, [&](const std::string & at, const ColorPoint & p) {
    unit(Item(at + ".color", 0), p.r);
    unit(Item(at + ".color", 1), p.g);
    unit(Item(at + ".color", 2), p.b);
  });
  nodes("gradientOpacity", this->GradientOpacity, false, opacityValue);

  if (!(this->ScalarOpacityUnitDistance > 0.0 && std::isfinite(this->ScalarOpacityUnitDistance)))
    fail(componentWhere + "scalarOpacityUnitDistance",
         "is " + Number(this->ScalarOpacityUnitDistance) + ", expected a positive number of mm");
  unit(componentWhere + "lighting.ambient", this->Light.ambient);
  unit(componentWhere + "lighting.diffuse", this->Light.diffuse);
  unit(componentWhere + "lighting.specular", this->Light.specular);
  finite(componentWhere + "lighting.specularPower", this->Light.specularPower);
  if (this->Light.specularPower < 0.0)
    fail(componentWhere + "lighting.specularPower", "is " + Number(this->Light.specularPower) + ", below 0");

  if (this->EffectiveRange)
  {
    const auto & r = *this->EffectiveRange;
    finite(Item(volumeWhere + "effectiveRange", 0), r[0]);
    finite(Item(volumeWhere + "effectiveRange", 1), r[1]);
    if (r[0] > r[1])
      fail(volumeWhere + "effectiveRange",
           "is [" + Number(r[0]) + ", " + Number(r[1]) + "], lower end above upper end");
  }
}


TransferFunction
TransferFunction::Ramp(double lo, double hi, double maxOpacity, double r, double g, double b)
{
  if (!(lo < hi))
    throw Error("Ramp", "lo = " + Number(lo) + " is not below hi = " + Number(hi));
  TransferFunction tf;
  tf.SetScalarOpacityPoints({ { lo, 0.0 }, { hi, maxOpacity } });
  tf.SetColorPoints({ { lo, r, g, b } });
  return tf;
}

TransferFunction
TransferFunction::Ramp(double lo, double hi, double maxOpacity)
{
  TransferFunction tf = Ramp(lo, hi, maxOpacity, 0.0, 0.0, 0.0);
  tf.SetColorPoints({ { lo, 0.0, 0.0, 0.0 }, { hi, 1.0, 1.0, 1.0 } });
  return tf;
}

std::string
TransferFunction::PresetDirectory()
{
  return ResourceDirectory("Presets");
}

std::vector<std::string>
TransferFunction::PresetNames()
{
  static const std::string suffix = ".vp.json";
  std::vector<std::string> names;
  std::error_code          ec;
  for (const auto & entry : fs::directory_iterator(PresetDirectory(), ec))
  {
    const std::string file = entry.path().filename().string();
    if (file.size() > suffix.size() && file.compare(file.size() - suffix.size(), suffix.size(), suffix) == 0)
      names.push_back(file.substr(0, file.size() - suffix.size()));
  }
  std::sort(names.begin(), names.end());
  return names;
}

TransferFunction
TransferFunction::Preset(const std::string & name)
{
  const std::vector<std::string> names = PresetNames();
  if (std::find(names.begin(), names.end(), name) == names.end())
  {
    std::string available;
    for (const auto & n : names)
      available += (available.empty() ? "" : ", ") + n;
    throw Error("Preset",
                "no preset \"" + name + "\" in " + PresetDirectory() +
                  " (available: " + (available.empty() ? "none" : available) + ")");
  }
  return ReadVolumePropertyJson(PresetDirectory() + "/" + name + ".vp.json");
}
} // namespace obscura
