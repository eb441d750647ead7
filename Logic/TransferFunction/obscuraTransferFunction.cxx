// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraTransferFunction.h"
#include "obscuraResources.h"

#include "obscuraAtomicFile.h"
#include "obscuraError.h"

#include <vtkColorTransferFunction.h>
#include <vtkNew.h>
#include <vtkPiecewiseFunction.h>
#include <vtkVolumeProperty.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <unistd.h>

namespace obscura
{
namespace
{
// Ordered, so that written files list their keys in Slicer's order.
using Json = nlohmann::ordered_json;
namespace fs = std::filesystem;

/** The schema URL Slicer itself writes. */
const char * const kSchemaUrl = "https://raw.githubusercontent.com/slicer/slicer/main/Modules/Loadable/VolumeRendering/"
                                "Resources/Schema/volume-property-schema-v1.0.0.json#";

struct InterpolationName
{
  TransferFunction::Interpolation type;
  const char *                    name;
};
const InterpolationName kInterpolationNames[] = { { TransferFunction::Interpolation::Nearest, "nearest" },
                                                  { TransferFunction::Interpolation::Linear, "linear" },
                                                  { TransferFunction::Interpolation::Cubic, "cubic" } };

/** A number as JSON writes it (shortest text that reads back to the same double), for messages. */
std::string
Show(double v)
{
  if (!std::isfinite(v))
  {
    std::ostringstream s;
    s << v;
    return s.str();
  }
  return Json(v).dump();
}

/** A JSON value for a message: one line, cut short when long. */
std::string
Show(const Json & v)
{
  std::string s = v.dump();
  return s.size() > 40 ? s.substr(0, 37) + "..." : s;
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

/** Typed access to a parsed `.vp.json` document; every failure names the file and the JSON location. */
class JsonReader
{
public:
  explicit JsonReader(const std::string & path)
    : Path(path)
  {}

  [[noreturn]] void
  Fail(const std::string & where, const std::string & problem) const
  {
    throw Error(this->Path, (where.empty() ? std::string("the top level") : where) + " " + problem);
  }
  const Json &
  Object(const Json & v, const std::string & where) const
  {
    if (!v.is_object())
      this->Fail(where, "is " + Show(v) + ", expected an object");
    return v;
  }
  const Json &
  Array(const Json & v, const std::string & where) const
  {
    if (!v.is_array())
      this->Fail(where, "is " + Show(v) + ", expected an array");
    return v;
  }
  double
  Number(const Json & v, const std::string & where) const
  {
    if (!v.is_number())
      this->Fail(where, "is " + Show(v) + ", expected a number");
    return v.get<double>();
  }
  bool
  Boolean(const Json & v, const std::string & where) const
  {
    if (!v.is_boolean())
      this->Fail(where, "is " + Show(v) + ", expected true or false");
    return v.get<bool>();
  }
  std::string
  String(const Json & v, const std::string & where) const
  {
    if (!v.is_string())
      this->Fail(where, "is " + Show(v) + ", expected a string");
    return v.get<std::string>();
  }
  /** The member `key` of an object already checked with Object(), or nullptr. */
  static const Json *
  Find(const Json & object, const char * key)
  {
    const auto it = object.find(key);
    return it == object.end() ? nullptr : &*it;
  }
  const Json &
  Require(const Json & object, const std::string & where, const char * key) const
  {
    const Json * v = Find(object, key);
    if (!v)
      this->Fail(Child(where, key), "is missing");
    return *v;
  }
  /** A non-empty array member, e.g. volumeProperties (only its first item is read). */
  const Json &
  FirstItem(const Json & object, const std::string & where, const char * key) const
  {
    const std::string at = Child(where, key);
    const Json &      a = this->Array(this->Require(object, where, key), at);
    if (a.empty())
      this->Fail(at, "is empty");
    return this->Object(a.front(), Item(at, 0));
  }
  /** The points of a piecewise function object (schema: x, y, midpoint, sharpness all required). */
  std::vector<TransferFunction::OpacityPoint>
  Piecewise(const Json & function, const std::string & where) const
  {
    std::vector<TransferFunction::OpacityPoint> out;
    for (const auto & [p, at] : this->Points(function, where))
      out.push_back({ this->Number(this->Require(p, at, "x"), at + ".x"),
                      this->Number(this->Require(p, at, "y"), at + ".y"),
                      this->Number(this->Require(p, at, "midpoint"), at + ".midpoint"),
                      this->Number(this->Require(p, at, "sharpness"), at + ".sharpness") });
    return out;
  }
  /** The points of a colour function object (schema: x, color[3], midpoint, sharpness all required). */
  std::vector<TransferFunction::ColorPoint>
  Colors(const Json & function, const std::string & where) const
  {
    std::vector<TransferFunction::ColorPoint> out;
    for (const auto & [p, at] : this->Points(function, where))
    {
      const std::string colorAt = at + ".color";
      const Json &      color = this->Array(this->Require(p, at, "color"), colorAt);
      if (color.size() != 3)
        this->Fail(colorAt, "has " + std::to_string(color.size()) + " entries, expected 3 (r, g, b)");
      out.push_back({ this->Number(this->Require(p, at, "x"), at + ".x"),
                      this->Number(color[0], Item(colorAt, 0)),
                      this->Number(color[1], Item(colorAt, 1)),
                      this->Number(color[2], Item(colorAt, 2)),
                      this->Number(this->Require(p, at, "midpoint"), at + ".midpoint"),
                      this->Number(this->Require(p, at, "sharpness"), at + ".sharpness") });
    }
    return out;
  }

private:
  /** Each point object of `function.points` with its location. */
  std::vector<std::pair<const Json &, std::string>>
  Points(const Json & function, const std::string & where) const
  {
    this->Object(function, where);
    const std::string at = Child(where, "points");
    const Json &      points = this->Array(this->Require(function, where, "points"), at);
    std::vector<std::pair<const Json &, std::string>> out;
    for (std::size_t i = 0; i < points.size(); ++i)
      out.emplace_back(this->Object(points[i], Item(at, i)), Item(at, i));
    return out;
  }

  std::string Path;
};

void
AddNodes(vtkPiecewiseFunction * f, const std::vector<TransferFunction::OpacityPoint> & points)
{
  for (const auto & p : points)
    f->AddPoint(p.x, p.y, p.midpoint, p.sharpness);
}

std::vector<TransferFunction::OpacityPoint>
Nodes(vtkPiecewiseFunction * f)
{
  std::vector<TransferFunction::OpacityPoint> out(static_cast<std::size_t>(f->GetSize()));
  for (std::size_t i = 0; i < out.size(); ++i)
  {
    double v[4];
    f->GetNodeValue(static_cast<int>(i), v);
    out[i] = { v[0], v[1], v[2], v[3] };
  }
  return out;
}

Json
PiecewiseJson(const std::vector<TransferFunction::OpacityPoint> & points)
{
  Json a = Json::array();
  for (const auto & p : points)
    a.push_back({ { "x", p.x }, { "y", p.y }, { "midpoint", p.midpoint }, { "sharpness", p.sharpness } });
  return { { "type", "piecewiseLinearFunction" }, { "points", a } };
}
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
      fail(where, "is " + Show(v) + ", not a finite number");
  };
  // Written so that NaN fails as well.
  auto unit = [&](const std::string & where, double v) {
    if (!(v >= 0.0 && v <= 1.0))
      fail(where, "is " + Show(v) + ", outside [0,1]");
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
             "is " + Show(points[i].x) + ", not above points[" + std::to_string(i - 1) +
               "].x = " + Show(points[i - 1].x) + " (x must increase)");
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
         "is " + Show(this->ScalarOpacityUnitDistance) + ", expected a positive number of mm");
  unit(componentWhere + "lighting.ambient", this->Light.ambient);
  unit(componentWhere + "lighting.diffuse", this->Light.diffuse);
  unit(componentWhere + "lighting.specular", this->Light.specular);
  finite(componentWhere + "lighting.specularPower", this->Light.specularPower);
  if (this->Light.specularPower < 0.0)
    fail(componentWhere + "lighting.specularPower", "is " + Show(this->Light.specularPower) + ", below 0");

  if (this->EffectiveRange)
  {
    const auto & r = *this->EffectiveRange;
    finite(Item(volumeWhere + "effectiveRange", 0), r[0]);
    finite(Item(volumeWhere + "effectiveRange", 1), r[1]);
    if (r[0] > r[1])
      fail(volumeWhere + "effectiveRange", "is [" + Show(r[0]) + ", " + Show(r[1]) + "], lower end above upper end");
  }
}

TransferFunction
TransferFunction::ReadVolumePropertyJson(const std::string & path)
{
  std::error_code ec;
  if (fs::is_directory(path, ec))
    throw Error(path, "is a directory, expected a .vp.json file");
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw Error(path, std::string("cannot be opened: ") + std::strerror(errno));
  Json root;
  try
  {
    root = Json::parse(in);
  }
  catch (const Json::parse_error & e)
  {
    // what() is "[json.exception.parse_error.101] parse error at line L, column C: ..."; keep from "parse error".
    const std::string what = e.what();
    const auto        at = what.find("parse error");
    throw Error(path, "is not valid JSON: " + (at == std::string::npos ? what : what.substr(at)));
  }

  const JsonReader r(path);
  r.Object(root, "");
  const std::string schema = r.String(r.Require(root, "", "@schema"), "@schema");
  // Slicer accepts any volume-property-schema-vX.Y.Z; this reader knows major version 1.
  static const std::regex schemaPattern("volume-property-schema-v1\\.[0-9]+\\.[0-9]+\\.json#?$", std::regex::icase);
  if (!std::regex_search(schema, schemaPattern))
    r.Fail("@schema", "is " + Show(Json(schema)) + ", expected Slicer's volume-property-schema-v1.x.y.json");

  const std::string vpAt = "volumeProperties[0]";
  const Json &      vp = r.FirstItem(root, "", "volumeProperties");
  const std::string cAt = vpAt + ".components[0]";
  const Json &      c = r.FirstItem(vp, vpAt, "components");

  TransferFunction tf;
  if (const Json * v = JsonReader::Find(vp, "effectiveRange"))
  {
    const std::string at = vpAt + ".effectiveRange";
    r.Array(*v, at);
    if (v->size() != 2)
      r.Fail(at, "has " + std::to_string(v->size()) + " entries, expected 2");
    tf.EffectiveRange = std::array<double, 2>{ r.Number((*v)[0], Item(at, 0)), r.Number((*v)[1], Item(at, 1)) };
  }
  if (const Json * v = JsonReader::Find(vp, "interpolationType"))
  {
    const std::string at = vpAt + ".interpolationType";
    const std::string name = r.String(*v, at);
    const auto        it = std::find_if(std::begin(kInterpolationNames),
                                 std::end(kInterpolationNames),
                                 [&](const InterpolationName & n) { return name == n.name; });
    if (it == std::end(kInterpolationNames))
      r.Fail(at, "is " + Show(*v) + ", expected \"nearest\", \"linear\" or \"cubic\"");
    tf.InterpolationType = it->type;
  }
  if (const Json * v = JsonReader::Find(c, "shade"))
    tf.Shade = r.Boolean(*v, cAt + ".shade");
  if (const Json * v = JsonReader::Find(c, "lighting"))
  {
    const std::string at = cAt + ".lighting";
    r.Object(*v, at);
    tf.Light.ambient = r.Number(r.Require(*v, at, "ambient"), at + ".ambient");
    tf.Light.diffuse = r.Number(r.Require(*v, at, "diffuse"), at + ".diffuse");
    tf.Light.specular = r.Number(r.Require(*v, at, "specular"), at + ".specular");
    tf.Light.specularPower = r.Number(r.Require(*v, at, "specularPower"), at + ".specularPower");
  }
  if (const Json * v = JsonReader::Find(c, "disableGradientOpacity"))
    tf.DisableGradientOpacity = r.Boolean(*v, cAt + ".disableGradientOpacity");
  if (const Json * v = JsonReader::Find(c, "scalarOpacityUnitDistance"))
    tf.ScalarOpacityUnitDistance = r.Number(*v, cAt + ".scalarOpacityUnitDistance");
  tf.ScalarOpacity = r.Piecewise(r.Require(c, cAt, "scalarOpacity"), cAt + ".scalarOpacity");
  tf.Color = r.Colors(r.Require(c, cAt, "rgbTransferFunction"), cAt + ".rgbTransferFunction");
  if (const Json * v = JsonReader::Find(c, "gradientOpacity"))
    tf.GradientOpacity = r.Piecewise(*v, cAt + ".gradientOpacity");

  tf.Check(path, vpAt + ".", cAt + ".");
  return tf;
}

void
TransferFunction::WriteVolumePropertyJson(const std::string & path) const
{
  Json colors = Json::array();
  for (const auto & p : this->Color)
    colors.push_back({ { "x", p.x },
                       { "color", Json::array({ p.r, p.g, p.b }) },
                       { "midpoint", p.midpoint },
                       { "sharpness", p.sharpness } });
  Json component = { { "componentWeight", 1.0 },
                     { "shade", this->Shade },
                     { "lighting",
                       { { "diffuse", this->Light.diffuse },
                         { "ambient", this->Light.ambient },
                         { "specular", this->Light.specular },
                         { "specularPower", this->Light.specularPower } } },
                     { "disableGradientOpacity", this->DisableGradientOpacity },
                     { "scalarOpacityUnitDistance", this->ScalarOpacityUnitDistance },
                     { "rgbTransferFunction", { { "type", "colorTransferFunction" }, { "points", colors } } },
                     { "scalarOpacity", PiecewiseJson(this->ScalarOpacity) } };
  if (!this->GradientOpacity.empty())
    component["gradientOpacity"] = PiecewiseJson(this->GradientOpacity);

  const auto range = this->GetEffectiveRange();
  const auto interpolation =
    std::find_if(std::begin(kInterpolationNames), std::end(kInterpolationNames), [&](const InterpolationName & n) {
      return n.type == this->InterpolationType;
    });
  // The keys this class does not model get Slicer's defaults for one independent component.
  Json       volumeProperty = { { "effectiveRange", Json::array({ range[0], range[1] }) },
                                { "isoSurfaceValues", Json::array() },
                                { "independentComponents", true },
                                { "interpolationType", interpolation->name },
                                { "useClippedVoxelIntensity", false },
                                { "clippedVoxelIntensity", 0.0 },
                                { "scatteringAnisotropy", 0.0 },
                                { "components", Json::array({ component }) } };
  const Json root = { { "@schema", kSchemaUrl }, { "volumeProperties", Json::array({ volumeProperty }) } };
  WriteTextFileAtomically(path, root.dump(2) + "\n");
}

vtkSmartPointer<vtkVolumeProperty>
TransferFunction::ToVolumeProperty() const
{
  vtkNew<vtkPiecewiseFunction> opacity;
  AddNodes(opacity, this->ScalarOpacity);
  vtkNew<vtkColorTransferFunction> color;
  for (const auto & p : this->Color)
    color->AddRGBPoint(p.x, p.r, p.g, p.b, p.midpoint, p.sharpness);

  auto property = vtkSmartPointer<vtkVolumeProperty>::New();
  property->SetScalarOpacity(opacity);
  property->SetColor(color);
  if (!this->GradientOpacity.empty())
  {
    vtkNew<vtkPiecewiseFunction> gradient;
    AddNodes(gradient, this->GradientOpacity);
    property->SetGradientOpacity(gradient);
  }
  property->SetDisableGradientOpacity(this->DisableGradientOpacity);
  property->SetScalarOpacityUnitDistance(this->ScalarOpacityUnitDistance);
  property->SetShade(this->Shade);
  property->SetAmbient(this->Light.ambient);
  property->SetDiffuse(this->Light.diffuse);
  property->SetSpecular(this->Light.specular);
  property->SetSpecularPower(this->Light.specularPower);
  // VTK 9.1 clamps the interpolation type to nearest..linear: cubic renders as linear there.
  property->SetInterpolationType(this->InterpolationType == Interpolation::Nearest ? VTK_NEAREST_INTERPOLATION
                                                                                   : VTK_LINEAR_INTERPOLATION);
  return property;
}

TransferFunction
TransferFunction::FromVolumeProperty(vtkVolumeProperty * property)
{
  if (!property)
    throw Error("vtkVolumeProperty", "is null");
  TransferFunction tf;
  tf.ScalarOpacity = Nodes(property->GetScalarOpacity(0));
  if (property->GetColorChannels(0) == 1)
  {
    // A grey transfer function: the colour is the grey level on every channel.
    tf.Color.clear();
    for (const auto & p : Nodes(property->GetGrayTransferFunction(0)))
      tf.Color.push_back({ p.x, p.y, p.y, p.y, p.midpoint, p.sharpness });
  }
  else
  {
    vtkColorTransferFunction * color = property->GetRGBTransferFunction(0);
    tf.Color.resize(static_cast<std::size_t>(color->GetSize()));
    for (std::size_t i = 0; i < tf.Color.size(); ++i)
    {
      double v[6];
      color->GetNodeValue(static_cast<int>(i), v);
      tf.Color[i] = { v[0], v[1], v[2], v[3], v[4], v[5] };
    }
  }
  if (property->HasGradientOpacity(0))
    tf.GradientOpacity = Nodes(property->GetStoredGradientOpacity(0));
  tf.DisableGradientOpacity = property->GetDisableGradientOpacity(0) != 0;
  tf.ScalarOpacityUnitDistance = property->GetScalarOpacityUnitDistance(0);
  tf.Shade = property->GetShade(0) != 0;
  tf.Light = {
    property->GetAmbient(0), property->GetDiffuse(0), property->GetSpecular(0), property->GetSpecularPower(0)
  };
  tf.InterpolationType =
    property->GetInterpolationType() == VTK_NEAREST_INTERPOLATION ? Interpolation::Nearest : Interpolation::Linear;
  tf.Check("vtkVolumeProperty", "", "");
  return tf;
}

Classification
TransferFunction::BuildClassification(double scalarMin, double scalarMax, std::size_t n) const
{
  if (!(std::isfinite(scalarMin) && std::isfinite(scalarMax) && scalarMin < scalarMax))
    throw Error("BuildClassification",
                "scalar range [" + Show(scalarMin) + ", " + Show(scalarMax) + "] is not a finite increasing interval");
  if (n < 2 || n > static_cast<std::size_t>(INT_MAX / 3))
    throw Error("BuildClassification",
                "table size " + std::to_string(n) + " is outside [2, " + std::to_string(INT_MAX / 3) + "]");
  // Sample the very VTK functions a VTK mapper would use, so the tables mean what the volume property means.
  const vtkSmartPointer<vtkVolumeProperty> property = this->ToVolumeProperty();
  const int                                size = static_cast<int>(n);
  Classification                           c;
  c.scalarMin = scalarMin;
  c.scalarMax = scalarMax;
  c.unitDistance = this->ScalarOpacityUnitDistance;
  c.opacity.resize(n);
  property->GetScalarOpacity(0)->GetTable(scalarMin, scalarMax, size, c.opacity.data());
  c.rgb.resize(3 * n);
  property->GetRGBTransferFunction(0)->GetTable(scalarMin, scalarMax, size, c.rgb.data());
  if (this->UsesGradient())
  {
    // Gradient magnitudes are >= 0; with every node at x <= 0 the clamped function is constant on [0, inf) and
    // any positive span samples it.
    const double last = this->GradientOpacity.back().x;
    c.gradientMax = last > 0.0 ? last : 1.0;
    c.gradientOpacity.resize(n);
    property->GetStoredGradientOpacity(0)->GetTable(0.0, c.gradientMax, size, c.gradientOpacity.data());
    // A gradient opacity of 0 everywhere makes the product 0 everywhere; zeroing the scalar table says so to
    // Classification::FullyTransparent(), which looks at the scalar table only, without changing any product.
    if (std::all_of(c.gradientOpacity.begin(), c.gradientOpacity.end(), [](float a) { return a == 0.0f; }))
      std::fill(c.opacity.begin(), c.opacity.end(), 0.0f);
  }
  return c;
}

TransferFunction
TransferFunction::Ramp(double lo, double hi, double maxOpacity, double r, double g, double b)
{
  if (!(lo < hi))
    throw Error("Ramp", "lo = " + Show(lo) + " is not below hi = " + Show(hi));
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
