// SPDX-License-Identifier: BSD-3-Clause
// TransferFunction's Slicer `.vp.json` files: the reader (every failure names the file and the JSON location) and
// the writer.
#include "obscuraTransferFunction.h"
#include "obscuraTransferFunctionText.h"

#include "obscuraAtomicFile.h"
#include "obscuraError.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>

namespace obscura
{
namespace
{
// Ordered, so that written files list their keys in Slicer's order.
using Json = nlohmann::ordered_json;
namespace fs = std::filesystem;
using TransferFunctionText::Child;
using TransferFunctionText::Item;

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

/** A JSON value for a message: one line, cut short when long. */
std::string
Show(const Json & v)
{
  std::string s = v.dump();
  return s.size() > 40 ? s.substr(0, 37) + "..." : s;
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

Json
PiecewiseJson(const std::vector<TransferFunction::OpacityPoint> & points)
{
  Json a = Json::array();
  for (const auto & p : points)
    a.push_back({ { "x", p.x }, { "y", p.y }, { "midpoint", p.midpoint }, { "sharpness", p.sharpness } });
  return { { "type", "piecewiseLinearFunction" }, { "points", a } };
}
} // namespace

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
  catch (const Json::exception & e)
  {
    // what() is "[json.exception.parse_error.101] parse error at line L, column C: ..." (or out_of_range.406,
    // "number overflow parsing '1e400'"); keep from "parse error", or what follows the bracket.
    const std::string what = e.what();
    const auto        at = what.find("parse error");
    const auto        bracket = what.find("] ");
    throw Error(path,
                "is not valid JSON: " + (at != std::string::npos        ? what.substr(at)
                                         : bracket != std::string::npos ? what.substr(bracket + 2)
                                                                        : what));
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
} // namespace obscura
