// SPDX-License-Identifier: BSD-3-Clause
// Transfer functions: Slicer .vp.json round trips, VTK conversion, lookup tables against VTK's own evaluation,
// opacity correction against its closed form, presets against Slicer's schema, and bad input.
#include "obscuraError.h"
#include "obscuraFocusContextColors.h"
#include "obscuraTestData.h"
#include "obscuraTestErrors.h"
#include "obscuraTransferFunction.h"

#include <vtkColorTransferFunction.h>
#include <vtkNew.h>
#include <vtkPiecewiseFunction.h>
#include <vtkVolumeProperty.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <sys/stat.h>
#include <unistd.h>

namespace
{
using obscura::Classification;
using obscura::TransferFunction;
using Json = nlohmann::json;
namespace fs = std::filesystem;

const char * const kSchemaName = "volume-property-schema-v1.0.0.json";

/** A fresh scratch directory for one test. */
std::string
Scratch(const std::string & name)
{
  return obscura_test::ScratchDir("TransferFunction", name);
}

std::string
ReadText(const std::string & path)
{
  std::ifstream     in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void
WriteText(const std::string & path, const std::string & text)
{
  std::ofstream(path, std::ios::binary) << text;
}

std::set<std::string>
Listing(const std::string & dir)
{
  std::set<std::string> out;
  for (const auto & e : fs::directory_iterator(dir))
    out.insert(e.path().filename().string());
  return out;
}

/** Every field set away from its default, with midpoints, sharpnesses and doubles that text must carry exactly. */
TransferFunction
Elaborate()
{
  TransferFunction tf;
  tf.SetScalarOpacityPoints({ { -1024.0, 0.0, 0.5, 0.0 },
                              { 100.125, 0.1, 0.25, 0.3 },
                              { 400.0 / 3.0 + 200.0, 1.0 / 3.0, 0.7, 0.9 },
                              { 1500.0, 0.8, 0.5, 1.0 },
                              { 3071.0, 0.75, 0.5, 0.0 } });
  tf.SetColorPoints({ { -1024.0, 0.0, 0.0, 0.0, 0.5, 0.0 },
                      { 150.0, 0.6, 0.1, 1.0 / 7.0, 0.35, 0.5 },
                      { 700.0, 0.95, 0.9, 0.8, 0.6, 0.2 },
                      { 3071.0, 1.0, 1.0, 1.0, 0.5, 0.0 } });
  tf.SetGradientOpacityPoints({ { 0.0, 0.0, 0.5, 0.0 }, { 35.5, 0.2, 0.4, 0.6 }, { 900.0, 1.0, 0.5, 0.0 } });
  tf.SetDisableGradientOpacity(true);
  tf.SetScalarOpacityUnitDistance(0.7209135890007019);
  tf.SetShade(true);
  tf.SetLighting({ 0.15, 0.8, 0.35, 27.5 });
  tf.SetInterpolation(TransferFunction::Interpolation::Nearest);
  tf.SetEffectiveRange(-2048.5, 4000.0);
  return tf;
}

/** Runs jsonschema on files (one interpreter for all); empty when they all validate, else the first failure. */
std::string
SchemaProblem(const std::vector<std::string> & files, const std::string & schema)
{
  std::string cmd = "/usr/bin/python3 -c 'import json,jsonschema,sys; s = json.load(open(sys.argv[1])); "
                    "[jsonschema.validate(json.load(open(f)), s) for f in sys.argv[2:]]' '" +
                    schema + "'";
  for (const auto & f : files)
    cmd += " '" + f + "'";
  const std::string log = obscura_test::TempDir() + "/schema-problem.txt";
  cmd += " > /dev/null 2> '" + log + "'";
  if (std::system(cmd.c_str()) == 0)
    return "";
  // The last line of the traceback is jsonschema's one-line reason.
  std::string       text = ReadText(log), last;
  std::stringstream lines(text);
  for (std::string line; std::getline(lines, line);)
    if (!line.empty())
      last = line;
  return last.empty() ? "validation failed" : last;
}

bool
HaveJsonSchema()
{
  return std::system("/usr/bin/python3 -c 'import jsonschema' > /dev/null 2>&1") == 0;
}

/** The schemas to validate against: the copy in Testing/Data always, Slicer's original in ../shared when present. */
std::vector<std::string>
Schemas()
{
  std::vector<std::string> out{ obscura_test::kSourceDir + "/Testing/Data/" + kSchemaName };
  const std::string        shared = obscura_test::kSourceDir + "/../shared/schemas/" + kSchemaName;
  if (obscura_test::FileExists(shared))
    out.push_back(shared);
  return out;
}

/** x of table entry i, as the table is documented. */
double
Node(const Classification & c, std::size_t i)
{
  return c.scalarMin + static_cast<double>(i) * (c.scalarMax - c.scalarMin) / static_cast<double>(c.Size() - 1);
}

// ---------------------------------------------------------------------------------------------------------------
TEST(TransferFunction, JsonRoundTripIsExact)
{
  const std::string      dir = Scratch("roundtrip");
  const TransferFunction tf = Elaborate();
  const std::string      a = dir + "/a.vp.json";
  tf.WriteVolumePropertyJson(a);
  const TransferFunction back = TransferFunction::ReadVolumePropertyJson(a);

  ASSERT_EQ(back.GetScalarOpacityPoints().size(), tf.GetScalarOpacityPoints().size());
  for (std::size_t i = 0; i < tf.GetScalarOpacityPoints().size(); ++i)
  {
    const auto & p = tf.GetScalarOpacityPoints()[i];
    const auto & q = back.GetScalarOpacityPoints()[i];
    EXPECT_EQ(q.x, p.x);
    EXPECT_EQ(q.y, p.y);
    EXPECT_EQ(q.midpoint, p.midpoint);
    EXPECT_EQ(q.sharpness, p.sharpness);
  }
  ASSERT_EQ(back.GetColorPoints().size(), tf.GetColorPoints().size());
  for (std::size_t i = 0; i < tf.GetColorPoints().size(); ++i)
  {
    const auto & p = tf.GetColorPoints()[i];
    const auto & q = back.GetColorPoints()[i];
    EXPECT_EQ(q.x, p.x);
    EXPECT_EQ(q.r, p.r);
    EXPECT_EQ(q.g, p.g);
    EXPECT_EQ(q.b, p.b);
    EXPECT_EQ(q.midpoint, p.midpoint);
    EXPECT_EQ(q.sharpness, p.sharpness);
  }
  EXPECT_EQ(back.GetGradientOpacityPoints(), tf.GetGradientOpacityPoints());
  EXPECT_TRUE(back.GetDisableGradientOpacity());
  EXPECT_EQ(back.GetScalarOpacityUnitDistance(), 0.7209135890007019);
  EXPECT_TRUE(back.GetShade());
  EXPECT_EQ(back.GetLighting().ambient, 0.15);
  EXPECT_EQ(back.GetLighting().diffuse, 0.8);
  EXPECT_EQ(back.GetLighting().specular, 0.35);
  EXPECT_EQ(back.GetLighting().specularPower, 27.5);
  EXPECT_EQ(back.GetInterpolation(), TransferFunction::Interpolation::Nearest);
  EXPECT_EQ(back.GetEffectiveRange()[0], -2048.5);
  EXPECT_EQ(back.GetEffectiveRange()[1], 4000.0);
  EXPECT_TRUE(back == tf);

  // Writing what was read gives the same bytes: nothing drifts over repeated saves.
  const std::string b = dir + "/b.vp.json";
  back.WriteVolumePropertyJson(b);
  EXPECT_EQ(ReadText(b), ReadText(a));
  // Only the two files: no temporaries left.
  EXPECT_EQ(Listing(dir), (std::set<std::string>{ "a.vp.json", "b.vp.json" }));

  // Cubic exists in the schema (not in VTK 9.1): the file keeps it.
  TransferFunction cubic = tf;
  cubic.SetInterpolation(TransferFunction::Interpolation::Cubic);
  cubic.WriteVolumePropertyJson(b);
  EXPECT_EQ(TransferFunction::ReadVolumePropertyJson(b).GetInterpolation(), TransferFunction::Interpolation::Cubic);
}

TEST(TransferFunction, WrittenFileHasSlicerLayout)
{
  const std::string dir = Scratch("layout");
  const std::string file = dir + "/x.vp.json";
  Elaborate().WriteVolumePropertyJson(file);
  const Json j = Json::parse(ReadText(file));
  EXPECT_NE(j.at("@schema").get<std::string>().find(kSchemaName), std::string::npos);
  const Json & vp = j.at("volumeProperties").at(0);
  EXPECT_EQ(vp.at("effectiveRange"), Json::array({ -2048.5, 4000.0 }));
  EXPECT_EQ(vp.at("interpolationType"), "nearest");
  const Json & c = vp.at("components").at(0);
  EXPECT_EQ(c.at("scalarOpacity").at("points").size(), 5u);
  EXPECT_EQ(c.at("scalarOpacity").at("points").at(1).at("x"), 100.125);
  EXPECT_EQ(c.at("scalarOpacity").at("points").at(1).at("sharpness"), 0.3);
  EXPECT_EQ(c.at("rgbTransferFunction").at("points").at(1).at("color"), Json::array({ 0.6, 0.1, 1.0 / 7.0 }));
  EXPECT_EQ(c.at("gradientOpacity").at("points").size(), 3u);
  EXPECT_EQ(c.at("disableGradientOpacity"), true);
  EXPECT_EQ(c.at("lighting").at("specularPower"), 27.5);

  // No gradient opacity: no gradientOpacity key (Slicer then uses none).
  TransferFunction::Ramp(0.0, 1.0).WriteVolumePropertyJson(file);
  EXPECT_FALSE(
    Json::parse(ReadText(file)).at("volumeProperties").at(0).at("components").at(0).contains("gradientOpacity"));
}

// ---------------------------------------------------------------------------------------------------------------
TEST(TransferFunction, VtkRoundTripIsIdentity)
{
  TransferFunction tf = Elaborate();
  // vtkVolumeProperty carries no effective range: the identity holds for the default one (the nodes' span).
  TransferFunction spanRange = tf;
  spanRange.SetEffectiveRange(-1024.0, 3071.0);
  vtkSmartPointer<vtkVolumeProperty> p = spanRange.ToVolumeProperty();
  EXPECT_TRUE(TransferFunction::FromVolumeProperty(p) == spanRange);

  // What VTK holds, number by number.
  EXPECT_EQ(p->GetScalarOpacity()->GetSize(), 5);
  double node[6];
  p->GetScalarOpacity()->GetNodeValue(2, node);
  EXPECT_EQ(node[0], 400.0 / 3.0 + 200.0);
  EXPECT_EQ(node[1], 1.0 / 3.0);
  EXPECT_EQ(node[2], 0.7);
  EXPECT_EQ(node[3], 0.9);
  p->GetRGBTransferFunction()->GetNodeValue(1, node);
  EXPECT_EQ(node[0], 150.0);
  EXPECT_EQ(node[3], 1.0 / 7.0);
  EXPECT_EQ(node[4], 0.35);
  EXPECT_EQ(node[5], 0.5);
  EXPECT_TRUE(p->HasGradientOpacity());
  EXPECT_EQ(p->GetStoredGradientOpacity()->GetSize(), 3);
  EXPECT_EQ(p->GetDisableGradientOpacity(), 1);
  EXPECT_EQ(p->GetScalarOpacityUnitDistance(), 0.7209135890007019);
  EXPECT_EQ(p->GetShade(), 1);
  EXPECT_EQ(p->GetAmbient(), 0.15);
  EXPECT_EQ(p->GetDiffuse(), 0.8);
  EXPECT_EQ(p->GetSpecular(), 0.35);
  EXPECT_EQ(p->GetSpecularPower(), 27.5);
  EXPECT_EQ(p->GetInterpolationType(), VTK_NEAREST_INTERPOLATION);

  // Without a gradient function, linear interpolation, shading off.
  const TransferFunction             ramp = TransferFunction::Ramp(10.0, 20.0, 0.5, 0.2, 0.4, 0.6);
  vtkSmartPointer<vtkVolumeProperty> rp = ramp.ToVolumeProperty();
  EXPECT_FALSE(rp->HasGradientOpacity());
  EXPECT_EQ(rp->GetInterpolationType(), VTK_LINEAR_INTERPOLATION);
  EXPECT_TRUE(TransferFunction::FromVolumeProperty(rp) == ramp);

  // VTK 9.1 has no cubic sampling: it becomes linear there (the one documented loss).
  tf.SetInterpolation(TransferFunction::Interpolation::Cubic);
  EXPECT_EQ(tf.ToVolumeProperty()->GetInterpolationType(), VTK_LINEAR_INTERPOLATION);
}

TEST(TransferFunction, FromVolumePropertyReadsGreyAndRejectsInvalid)
{
  vtkNew<vtkVolumeProperty>    p;
  vtkNew<vtkPiecewiseFunction> opacity;
  opacity->AddPoint(0.0, 0.0);
  opacity->AddPoint(100.0, 0.5, 0.3, 0.2);
  vtkNew<vtkPiecewiseFunction> grey;
  grey->AddPoint(0.0, 0.25);
  grey->AddPoint(100.0, 0.75);
  p->SetScalarOpacity(opacity);
  p->SetColor(grey);
  const TransferFunction tf = TransferFunction::FromVolumeProperty(p);
  ASSERT_EQ(tf.GetColorPoints().size(), 2u);
  EXPECT_EQ(tf.GetColorPoints()[1].r, 0.75);
  EXPECT_EQ(tf.GetColorPoints()[1].g, 0.75);
  EXPECT_EQ(tf.GetColorPoints()[1].b, 0.75);
  EXPECT_EQ(tf.GetScalarOpacityPoints()[1].midpoint, 0.3);
  EXPECT_EQ(tf.GetScalarOpacityPoints()[1].sharpness, 0.2);
  EXPECT_TRUE(tf.GetGradientOpacityPoints().empty());

  opacity->AddPoint(50.0, 2.0); // VTK accepts it; a transfer function does not
  try
  {
    TransferFunction::FromVolumeProperty(p);
    FAIL() << "an opacity of 2 was accepted";
  }
  catch (const obscura::Error & e)
  {
    EXPECT_STREQ(e.what(), "vtkVolumeProperty: scalarOpacity.points[1].y is 2.0, outside [0,1]");
  }
  EXPECT_ONE_LINE_ERROR(TransferFunction::FromVolumeProperty(nullptr));
}

// ---------------------------------------------------------------------------------------------------------------
TEST(TransferFunction, ClassificationEqualsVtkEvaluation)
{
  TransferFunction tf = Elaborate();
  tf.SetDisableGradientOpacity(false);
  vtkSmartPointer<vtkVolumeProperty> p = tf.ToVolumeProperty();
  vtkPiecewiseFunction *             opacity = p->GetScalarOpacity();
  vtkColorTransferFunction *         color = p->GetRGBTransferFunction();
  vtkPiecewiseFunction *             gradient = p->GetStoredGradientOpacity();

  // Over [-1024, 3071] with 4096 entries the nodes are the integers: the integer control points are table nodes,
  // and the table is VTK's value there bit for bit.
  const Classification c = tf.BuildClassification(-1024.0, 3071.0, 4096);
  ASSERT_EQ(c.Size(), 4096u);
  ASSERT_EQ(c.rgb.size(), 3u * 4096u);
  EXPECT_EQ(c.unitDistance, tf.GetScalarOpacityUnitDistance());
  for (std::size_t i = 0; i < c.Size(); ++i)
  {
    const double x = Node(c, i);
    ASSERT_EQ(x, -1024.0 + static_cast<double>(i));
    ASSERT_EQ(c.opacity[i], static_cast<float>(opacity->GetValue(x))) << "x = " << x;
    double rgb[3];
    color->GetColor(x, rgb);
    for (int k = 0; k < 3; ++k)
      ASSERT_EQ(c.rgb[3 * i + k], static_cast<float>(rgb[k])) << "x = " << x << " channel " << k;
  }
  // At the control points the table holds the node values themselves.
  EXPECT_EQ(c.opacity[c.ScalarIndex(-1024.0)], 0.0f);
  EXPECT_EQ(c.opacity[c.ScalarIndex(1500.0)], 0.8f);
  EXPECT_EQ(c.opacity[c.ScalarIndex(3071.0)], 0.75f);
  EXPECT_EQ(c.rgb[3 * c.ScalarIndex(700.0) + 0], 0.95f);
  EXPECT_EQ(c.rgb[3 * c.ScalarIndex(700.0) + 1], 0.9f);
  EXPECT_EQ(c.rgb[3 * c.ScalarIndex(700.0) + 2], 0.8f);
  EXPECT_EQ(c.rgb[3 * c.ScalarIndex(150.0) + 2], static_cast<float>(1.0 / 7.0));

  // Arbitrary sample points: the lookup lands on the nearest node, whose value is VTK's value there (to float
  // rounding: VTK may round a non-integer node position differently).
  const Classification d = tf.BuildClassification(-1000.5, 2999.25, 1000);
  const double         step = (d.scalarMax - d.scalarMin) / 999.0;
  for (double s = -1200.0; s < 3200.0; s += 7.31)
  {
    const std::size_t i = d.ScalarIndex(s);
    const double      x = Node(d, i);
    const double      clamped = std::min(std::max(s, d.scalarMin), d.scalarMax);
    ASSERT_LE(std::abs(clamped - x), 0.5 * step + 1e-9) << "s = " << s;
    ASSERT_FLOAT_EQ(d.opacity[i], static_cast<float>(opacity->GetValue(x))) << "s = " << s;
    ASSERT_FLOAT_EQ(d.rgb[3 * i + 1], static_cast<float>(color->GetGreenValue(x))) << "s = " << s;
  }
  // Outside the nodes VTK clamps to the end values, and so does the table.
  const Classification wide = tf.BuildClassification(-5000.0, 5000.0, 101);
  EXPECT_EQ(wide.opacity.front(), 0.0f);
  EXPECT_EQ(wide.opacity.back(), 0.75f);

  // The gradient table spans [0, last gradient node] and equals VTK's gradient function there.
  ASSERT_TRUE(c.UsesGradient());
  EXPECT_EQ(c.gradientMax, 900.0);
  ASSERT_EQ(c.gradientOpacity.size(), 4096u);
  for (std::size_t i = 0; i < c.gradientOpacity.size(); ++i)
  {
    const double g = static_cast<double>(i) * 900.0 / 4095.0;
    ASSERT_FLOAT_EQ(c.gradientOpacity[i], static_cast<float>(gradient->GetValue(g))) << "g = " << g;
  }
  EXPECT_EQ(c.gradientOpacity.front(), 0.0f);
  EXPECT_EQ(c.gradientOpacity.back(), 1.0f);
  EXPECT_EQ(c.GradientIndex(1e6), 4095u);

  EXPECT_ONE_LINE_ERROR(tf.BuildClassification(5.0, 5.0));
  EXPECT_ONE_LINE_ERROR(tf.BuildClassification(0.0, 1.0, 1));
  EXPECT_ONE_LINE_ERROR(tf.BuildClassification(0.0, std::nan("")));
}

TEST(TransferFunction, UsesGradientOnlyWhenItChangesSomething)
{
  TransferFunction tf = TransferFunction::Ramp(0.0, 100.0);
  EXPECT_FALSE(tf.UsesGradient());
  EXPECT_FALSE(tf.BuildClassification(0.0, 100.0).UsesGradient());
  tf.SetGradientOpacityPoints({ { 0.0, 1.0 }, { 255.0, 1.0 } }); // VTK's default: constant 1
  EXPECT_FALSE(tf.UsesGradient());
  EXPECT_FALSE(tf.BuildClassification(0.0, 100.0).UsesGradient());
  tf.SetGradientOpacityPoints({ { 0.0, 0.0 }, { 50.0, 1.0 } });
  EXPECT_TRUE(tf.UsesGradient());
  EXPECT_TRUE(tf.BuildClassification(0.0, 100.0).UsesGradient());
  tf.SetDisableGradientOpacity(true);
  EXPECT_FALSE(tf.UsesGradient());
  EXPECT_FALSE(tf.BuildClassification(0.0, 100.0).UsesGradient());
}

TEST(TransferFunction, FullyTransparentIsDetected)
{
  const TransferFunction ramp = TransferFunction::Ramp(1000.0, 2000.0, 0.9);
  EXPECT_TRUE(ramp.BuildClassification(0.0, 500.0).FullyTransparent()); // data entirely below the ramp
  EXPECT_FALSE(ramp.BuildClassification(0.0, 1500.0).FullyTransparent());

  TransferFunction zero = TransferFunction::Ramp(0.0, 10.0);
  zero.SetScalarOpacityPoints({ { 0.0, 0.0 }, { 10.0, 0.0 } });
  EXPECT_TRUE(zero.BuildClassification(-100.0, 100.0).FullyTransparent());

  // A gradient opacity of 0 everywhere makes scalar * gradient 0 everywhere.
  TransferFunction noGradient = TransferFunction::Ramp(0.0, 10.0);
  noGradient.SetGradientOpacityPoints({ { 0.0, 0.0 }, { 100.0, 0.0 } });
  EXPECT_TRUE(noGradient.BuildClassification(0.0, 10.0).FullyTransparent());
}

TEST(TransferFunction, RampValues)
{
  const TransferFunction grey = TransferFunction::Ramp(100.0, 200.0, 0.8);
  const Classification   c = grey.BuildClassification(0.0, 300.0, 301); // nodes at the integers
  EXPECT_EQ(c.opacity[50], 0.0f);
  EXPECT_FLOAT_EQ(c.opacity[150], 0.4f);
  EXPECT_FLOAT_EQ(c.opacity[200], 0.8f);
  EXPECT_FLOAT_EQ(c.opacity[300], 0.8f);
  EXPECT_FLOAT_EQ(c.rgb[3 * 150], 0.5f);
  EXPECT_FLOAT_EQ(c.rgb[3 * 175 + 2], 0.75f);
  EXPECT_EQ(grey.GetEffectiveRange(), (std::array<double, 2>{ 100.0, 200.0 }));

  const TransferFunction red = TransferFunction::Ramp(100.0, 200.0, 1.0, 1.0, 0.0, 0.0);
  const Classification   r = red.BuildClassification(0.0, 300.0, 301);
  EXPECT_EQ(r.rgb[3 * 40], 1.0f);
  EXPECT_EQ(r.rgb[3 * 250 + 1], 0.0f);
  EXPECT_FLOAT_EQ(r.opacity[125], 0.25f);

  EXPECT_ONE_LINE_ERROR(TransferFunction::Ramp(5.0, 5.0));
  EXPECT_ONE_LINE_ERROR(TransferFunction::Ramp(0.0, 1.0, 1.5));
}

TEST(TransferFunction, SettersRejectAndKeepTheOldValue)
{
  TransferFunction       tf = TransferFunction::Ramp(0.0, 1.0);
  const TransferFunction before = tf;
  try
  {
    tf.SetScalarOpacityPoints({ { 0.0, 0.0 }, { 1.0, 0.5 }, { 1.0, 0.7 } });
    FAIL() << "equal x accepted";
  }
  catch (const obscura::Error & e)
  {
    EXPECT_STREQ(e.what(),
                 "TransferFunction: scalarOpacity.points[2].x is 1.0, not above points[1].x = 1.0 (x must increase)");
  }
  EXPECT_ONE_LINE_ERROR(tf.SetScalarOpacityPoints({}));
  EXPECT_ONE_LINE_ERROR(tf.SetColorPoints({ { 0.0, 0.5, -0.1, 0.5 } }));
  EXPECT_ONE_LINE_ERROR(tf.SetGradientOpacityPoints({ { 0.0, 0.5, 1.5, 0.0 } })); // midpoint
  EXPECT_ONE_LINE_ERROR(tf.SetScalarOpacityUnitDistance(0.0));
  EXPECT_ONE_LINE_ERROR(tf.SetScalarOpacityUnitDistance(-1.0));
  EXPECT_ONE_LINE_ERROR(tf.SetLighting({ 0.1, 1.2, 0.2, 10.0 }));
  EXPECT_ONE_LINE_ERROR(tf.SetEffectiveRange(2.0, 1.0));
  EXPECT_TRUE(tf == before);
}

// ---------------------------------------------------------------------------------------------------------------
TEST(TransferFunction, OpacityCorrectionClosedFormAndLimits)
{
  // 1 - (1 - a)^(d/u) for ordinary values.
  for (double a : { 0.01, 0.1, 0.5, 0.9, 0.999 })
    for (double ratio : { 0.125, 0.5, 1.0, 2.0, 3.7 })
    {
      const double unit = 0.72;
      EXPECT_NEAR(Classification::OpacityForStep(a, ratio * unit, unit), 1.0 - std::pow(1.0 - a, ratio), 1e-15)
        << "a = " << a << " d/u = " << ratio;
    }
  // Limits.
  EXPECT_EQ(Classification::OpacityForStep(0.0, 2.0, 1.0), 0.0);
  EXPECT_EQ(Classification::OpacityForStep(1.0, 0.01, 1.0), 1.0);
  EXPECT_EQ(Classification::OpacityForStep(0.4, 0.0, 1.0), 0.0);
  for (double a : { 1e-9, 0.3, 0.77, 0.999999 })
    EXPECT_DOUBLE_EQ(Classification::OpacityForStep(a, 1.5, 1.5), a) << "d = unit must give a back";
  // Two half steps compose to one full step: (1 - a_half)^2 = 1 - a.
  const double half = Classification::OpacityForStep(0.6, 0.5, 1.0);
  EXPECT_NEAR(1.0 - (1.0 - half) * (1.0 - half), 0.6, 1e-15);

  // Tiny opacity: 1 - (1 - a)^2 = 2a - a^2 exactly; log1p/expm1 keep full relative precision where the naive
  // formula loses about 4 of its 16 digits to the cancellation in 1 - (1 - a).
  const double a = 1e-12;
  const double exact = 2.0 * a - a * a;
  const double corrected = Classification::OpacityForStep(a, 2.0, 1.0);
  EXPECT_LE(std::abs(corrected - exact), 1e-15 * exact);
  const double naive = 1.0 - std::pow(1.0 - a, 2.0);
  EXPECT_GT(std::abs(naive - exact), 1e-6 * exact) << "naive formula unexpectedly exact: the test lost its point";

  // The table version applies the same correction per entry.
  const TransferFunction ramp = TransferFunction::Ramp(0.0, 1.0, 0.5);
  Classification         c = ramp.BuildClassification(0.0, 1.0, 11);
  c.unitDistance = 2.0;
  const std::vector<double> t = c.OpacityTableForStep(0.5);
  ASSERT_EQ(t.size(), c.Size());
  for (std::size_t i = 0; i < t.size(); ++i)
    EXPECT_NEAR(t[i], 1.0 - std::pow(1.0 - static_cast<double>(c.opacity[i]), 0.25), 1e-15);
}

// ---------------------------------------------------------------------------------------------------------------
TEST(TransferFunction, PresetsLoadAndValidateAgainstSlicerSchema)
{
  const std::vector<std::string> names = TransferFunction::PresetNames();
  for (const char * expected : { "CT-Angio", "CT-Bone", "CT-Bone-Gradient", "MR-Brain", "MRA-Vessels" })
    EXPECT_NE(std::find(names.begin(), names.end(), expected), names.end()) << expected << " missing";
  EXPECT_TRUE(std::is_sorted(names.begin(), names.end()));

  const bool               validate = HaveJsonSchema();
  const std::string        dir = Scratch("presets");
  std::vector<std::string> files;
  for (const std::string & name : names)
  {
    SCOPED_TRACE(name);
    const TransferFunction tf = TransferFunction::Preset(name);
    EXPECT_TRUE(TransferFunction::FromVolumeProperty(tf.ToVolumeProperty()) == tf);
    const std::string file = dir + "/" + name + ".vp.json";
    tf.WriteVolumePropertyJson(file);
    EXPECT_TRUE(TransferFunction::ReadVolumePropertyJson(file) == tf);
    // The shipped presets are in the writer's canonical form, so a preset saved again does not change.
    EXPECT_EQ(ReadText(file), ReadText(TransferFunction::PresetDirectory() + "/" + name + ".vp.json"));
    files.push_back(file);                                                          // what Obscura writes
    files.push_back(TransferFunction::PresetDirectory() + "/" + name + ".vp.json"); // what it ships
  }
  // Elaborate() exercises every key the writer can produce, gradient opacity included.
  files.push_back(dir + "/elaborate.vp.json");
  Elaborate().WriteVolumePropertyJson(files.back());
  // The copy in Testing/Data is Slicer's schema unchanged.
  const std::vector<std::string> schemas = Schemas();
  if (schemas.size() > 1)
  {
    EXPECT_EQ(ReadText(schemas[0]), ReadText(schemas[1]));
  }
  if (!validate)
    GTEST_SKIP() << "python3 jsonschema not installed: presets loaded, schema validation skipped";
  for (const std::string & schema : schemas)
  {
    EXPECT_EQ(SchemaProblem(files, schema), "") << schema;
    // The validator does run: a colour of 1.5 is refused.
    Json bad = Json::parse(ReadText(files.back()));
    bad["volumeProperties"][0]["components"][0]["rgbTransferFunction"]["points"][0]["color"][0] = 1.5;
    WriteText(dir + "/invalid.json", bad.dump());
    EXPECT_NE(SchemaProblem({ dir + "/invalid.json" }, schema), "") << schema;
  }
}

TEST(TransferFunction, PresetsShowWhatTheyAreFor)
{
  // Opacity at a value, from a table whose nodes are the integers.
  auto opacityAt = [](const std::string & preset, double lo, double hi, double s) {
    const Classification c =
      TransferFunction::Preset(preset).BuildClassification(lo, hi, static_cast<std::size_t>(hi - lo) + 1);
    return c.opacity[c.ScalarIndex(s)];
  };
  // CT in HU: air, fat, water and soft tissue transparent; cortical bone dense.
  EXPECT_EQ(opacityAt("CT-Bone", -1024.0, 3071.0, -1000.0), 0.0f);
  EXPECT_EQ(opacityAt("CT-Bone", -1024.0, 3071.0, 40.0), 0.0f);
  EXPECT_GT(opacityAt("CT-Bone", -1024.0, 3071.0, 1000.0), 0.75f);
  // CT angiography: soft tissue transparent, contrast vessels (300 HU) opaque; CT_AVM.nii.gz spans 0..563 HU.
  EXPECT_EQ(opacityAt("CT-Angio", -1024.0, 3071.0, 40.0), 0.0f);
  EXPECT_GT(opacityAt("CT-Angio", -1024.0, 3071.0, 300.0), 0.7f);
  EXPECT_FALSE(
    TransferFunction::Preset("CT-Angio").BuildClassification(0.0, 255 * 2.208627462387085).FullyTransparent());
  // T1 templates (0..255): background and CSF transparent, grey and white matter visible, scalp fat transparent.
  EXPECT_EQ(opacityAt("MR-Brain", 0.0, 255.0, 0.0), 0.0f);
  EXPECT_EQ(opacityAt("MR-Brain", 0.0, 255.0, 30.0), 0.0f);
  EXPECT_GT(opacityAt("MR-Brain", 0.0, 255.0, 80.0), 0.3f);
  EXPECT_GT(opacityAt("MR-Brain", 0.0, 255.0, 110.0), 0.6f);
  EXPECT_EQ(opacityAt("MR-Brain", 0.0, 255.0, 200.0), 0.0f);
  // MRA: only the highest intensities matter.
  EXPECT_EQ(opacityAt("MRA-Vessels", 0.0, 255.0, 6.0), 0.0f);
  EXPECT_EQ(opacityAt("MRA-Vessels", 0.0, 255.0, 60.0), 0.0f);
  EXPECT_GT(opacityAt("MRA-Vessels", 0.0, 255.0, 220.0), 0.7f);
  // The 2D preset: same scalar opacity as CT-Bone, suppressed where the gradient is small.
  const TransferFunction g = TransferFunction::Preset("CT-Bone-Gradient");
  EXPECT_TRUE(g.UsesGradient());
  EXPECT_FALSE(TransferFunction::Preset("CT-Bone").UsesGradient());
  EXPECT_EQ(g.GetScalarOpacityPoints(), TransferFunction::Preset("CT-Bone").GetScalarOpacityPoints());
  const Classification c = g.BuildClassification(-1024.0, 3071.0);
  EXPECT_EQ(c.gradientOpacity[c.GradientIndex(10.0)], 0.0f);
  EXPECT_EQ(c.gradientOpacity[c.GradientIndex(1000.0)], 1.0f);

  try
  {
    TransferFunction::Preset("No-Such-Preset");
    FAIL() << "unknown preset accepted";
  }
  catch (const obscura::Error & e)
  {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("Preset: no preset \"No-Such-Preset\"", 0), 0u) << what;
    EXPECT_NE(what.find("CT-Bone"), std::string::npos) << what;
  }
  EXPECT_ONE_LINE_ERROR(TransferFunction::Preset("../Presets/CT-Bone"));
}

TEST(TransferFunction, ColorMapsAreWellFormed)
{
  for (const char * name : { "viridis", "cool-warm" })
  {
    SCOPED_TRACE(name);
    std::ifstream in(obscura_test::kResourcesDir + "/ColorMaps/" + name + ".csv");
    ASSERT_TRUE(in.good());
    std::string line;
    std::getline(in, line);
    EXPECT_EQ(line, "value,r,g,b");
    std::vector<double> values;
    while (std::getline(in, line))
    {
      std::stringstream s(line);
      double            v[4];
      char              comma;
      s >> v[0] >> comma >> v[1] >> comma >> v[2] >> comma >> v[3];
      ASSERT_FALSE(s.fail()) << line;
      for (int k = 1; k < 4; ++k)
        EXPECT_TRUE(v[k] >= 0.0 && v[k] <= 1.0) << line;
      values.push_back(v[0]);
    }
    ASSERT_GE(values.size(), 2u);
    EXPECT_EQ(values.front(), 0.0);
    EXPECT_EQ(values.back(), 1.0);
    EXPECT_TRUE(std::is_sorted(values.begin(), values.end()));
    EXPECT_EQ(std::adjacent_find(values.begin(), values.end()), values.end());
  }
}

// ---------------------------------------------------------------------------------------------------------------
/** Writes a valid file, lets `mutate` break it, reads it and returns the error message ("" when none). */
std::string
ReadError(const std::string & file, const std::function<void(Json &)> & mutate)
{
  TransferFunction::Ramp(0.0, 100.0, 0.5).WriteVolumePropertyJson(file);
  Json j = Json::parse(ReadText(file));
  mutate(j);
  WriteText(file, j.dump(1));
  try
  {
    TransferFunction::ReadVolumePropertyJson(file);
  }
  catch (const obscura::Error & e)
  {
    return e.what();
  }
  return "";
}

TEST(TransferFunction, BadFilesThrowNamingFileAndProblem)
{
  const std::string file = Scratch("bad") + "/bad.vp.json";
  const std::string c = "volumeProperties[0].components[0].";
  auto              component = [](Json & j) -> Json & { return j["volumeProperties"][0]["components"][0]; };
  const std::vector<std::pair<std::function<void(Json &)>, std::string>> cases = {
    { [](Json & j) { j.erase("volumeProperties"); }, "volumeProperties is missing" },
    { [](Json & j) { j["volumeProperties"] = Json::object(); }, "volumeProperties is {}, expected an array" },
    { [](Json & j) { j["volumeProperties"] = Json::array(); }, "volumeProperties is empty" },
    { [](Json & j) { j["@schema"] = "https://example.org/other-schema.json"; }, "@schema is" },
    { [](Json & j) { j["volumeProperties"][0]["components"] = Json::array(); },
      "volumeProperties[0].components is empty" },
    { [&](Json & j) { component(j)["scalarOpacity"]["points"][1]["y"] = 1.7; },
      c + "scalarOpacity.points[1].y is 1.7, outside [0,1]" },
    { [&](Json & j) { component(j)["scalarOpacity"]["points"][1]["x"] = -5.0; },
      c + "scalarOpacity.points[1].x is -5.0, not above points[0].x = 0.0 (x must increase)" },
    { [&](Json & j) { component(j)["scalarOpacity"]["points"] = Json::array(); }, c + "scalarOpacity.points is empty" },
    { [&](Json & j) { component(j).erase("scalarOpacity"); }, c + "scalarOpacity is missing" },
    { [&](Json & j) { component(j)["scalarOpacity"]["points"][0]["x"] = "abc"; },
      c + "scalarOpacity.points[0].x is \"abc\", expected a number" },
    { [&](Json & j) { component(j)["scalarOpacity"]["points"][0].erase("midpoint"); },
      c + "scalarOpacity.points[0].midpoint is missing" },
    { [&](Json & j) { component(j)["scalarOpacity"]["points"] = 3; },
      c + "scalarOpacity.points is 3, expected an array" },
    { [&](Json & j) { component(j)["shade"] = "yes"; }, c + "shade is \"yes\", expected true or false" },
    { [&](Json & j) { component(j)["rgbTransferFunction"]["points"][0]["color"][1] = 1.2; },
      c + "rgbTransferFunction.points[0].color[1] is 1.2, outside [0,1]" },
    { [&](Json & j) {
       component(j)["rgbTransferFunction"]["points"][0]["color"] = Json::array({ 0.5, 0.5 });
     },
      c + "rgbTransferFunction.points[0].color has 2 entries, expected 3 (r, g, b)" },
    { [&](Json & j) { component(j)["scalarOpacityUnitDistance"] = -1.0; },
      c + "scalarOpacityUnitDistance is -1.0, expected a positive number of mm" },
    { [&](Json & j) {
       component(j)["gradientOpacity"] = { { "points", Json::array({ Json{ { "x", 0.0 } } }) } };
     },
      c + "gradientOpacity.points[0].y is missing" },
    { [&](Json & j) { component(j)["lighting"].erase("ambient"); }, c + "lighting.ambient is missing" },
    { [](Json & j) { j["volumeProperties"][0]["interpolationType"] = "bicubic"; },
      "volumeProperties[0].interpolationType is \"bicubic\", expected \"nearest\", \"linear\" or \"cubic\"" },
    { [](Json & j) { j["volumeProperties"][0]["effectiveRange"] = Json::array({ 1.0 }); },
      "volumeProperties[0].effectiveRange has 1 entries, expected 2" },
  };
  for (const auto & [mutate, problem] : cases)
  {
    const std::string what = ReadError(file, mutate);
    SCOPED_TRACE(what);
    EXPECT_EQ(what.rfind(file + ": " + problem, 0), 0u) << "expected: " << file << ": " << problem;
    EXPECT_EQ(what.find('\n'), std::string::npos) << "not one line";
  }

  // Not JSON at all, and not there at all.
  WriteText(file, "{ \"@schema\": nope");
  try
  {
    TransferFunction::ReadVolumePropertyJson(file);
    FAIL() << "garbage accepted";
  }
  catch (const obscura::Error & e)
  {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(file + ": is not valid JSON: parse error at line 1", 0), 0u) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
  const std::string missing = file + ".absent";
  try
  {
    TransferFunction::ReadVolumePropertyJson(missing);
    FAIL() << "absent file accepted";
  }
  catch (const obscura::Error & e)
  {
    EXPECT_STREQ(e.what(), (missing + ": cannot be opened: No such file or directory").c_str());
  }
  const std::string directory = fs::path(file).parent_path().string();
  try
  {
    TransferFunction::ReadVolumePropertyJson(directory);
    FAIL() << "directory accepted";
  }
  catch (const obscura::Error & e)
  {
    EXPECT_STREQ(e.what(), (directory + ": is a directory, expected a .vp.json file").c_str());
  }
}

TEST(TransferFunction, FailedWriteLeavesNothingBehind)
{
  const std::string      dir = Scratch("unwritable");
  const TransferFunction tf = TransferFunction::Ramp(0.0, 1.0);

  // A directory that does not exist.
  const std::string nowhere = dir + "/no/such/dir/x.vp.json";
  try
  {
    tf.WriteVolumePropertyJson(nowhere);
    FAIL() << "wrote into a missing directory";
  }
  catch (const obscura::Error & e)
  {
    EXPECT_STREQ(e.what(), (nowhere + ": cannot be written: No such file or directory").c_str());
  }

  // The target is a directory: the temporary is written, the rename fails, and the temporary must go.
  const std::string target = dir + "/occupied.vp.json";
  fs::create_directories(target + "/inside");
  const std::set<std::string> before = Listing(dir);
  try
  {
    tf.WriteVolumePropertyJson(target);
    FAIL() << "replaced a directory";
  }
  catch (const obscura::Error & e)
  {
    EXPECT_EQ(std::string(e.what()).rfind(target + ": cannot be renamed into place: ", 0), 0u) << e.what();
  }
  EXPECT_EQ(Listing(dir), before);

  // A read-only directory (root ignores permissions, so only checked for other users).
  const std::string ro = dir + "/readonly";
  fs::create_directories(ro);
  ::chmod(ro.c_str(), 0555);
  if (::geteuid() != 0)
  {
    EXPECT_ONE_LINE_ERROR(tf.WriteVolumePropertyJson(ro + "/x.vp.json"));
    EXPECT_TRUE(Listing(ro).empty());
  }
  ::chmod(ro.c_str(), 0755);
}
} // namespace

// ---------------------------------------------------------------------------------------------------------------
// Focus+context colours (thesis sec. 8.5, fig. 8.7): a grey context and coloured focus segments.
namespace
{
using obscura::FocusContextColors;
using obscura::GreyRamp;
using obscura::IntensityAxis;
using Rgb = std::array<double, 3>;
using obscura_test::ErrorOf;
using obscura_test::ExpectMessage;

/** The colour function of \a tf as VTK evaluates it (what Slicer and the ray engines' tables see). */
Rgb
ColourAt(const TransferFunction & tf, double x)
{
  Rgb c;
  tf.ToVolumeProperty()->GetRGBTransferFunction(0)->GetColor(x, c.data());
  return c;
}

/** VTK's interpolation between two equal nodes, (1 - t) c + t c, is c to within rounding. */
void
ExpectColour(const Rgb & c, const Rgb & expected)
{
  for (int ch = 0; ch < 3; ++ch)
    EXPECT_NEAR(c[ch], expected[ch], 1e-12) << "channel " << ch;
}

/** \a tf with the colour points of \a coloured: what FocusContextColors() must give. */
TransferFunction
WithColoursOf(TransferFunction tf, const TransferFunction & coloured)
{
  tf.SetColorPoints(coloured.GetColorPoints());
  return tf;
}

/** CT-like: 256 bins of 16 from -1024 (span 4096), two focus slots. */
IntensityAxis
CtAxis()
{
  IntensityAxis axis;
  axis.intensityLow = -1024.0;
  axis.intensityWidth = 16.0;
  axis.intensityBins = 256;
  return axis;
}
} // namespace

TEST(FocusContextColors, ValuesAtBinCentresOfEverySlot)
{
  const IntensityAxis                axis = CtAxis();
  const GreyRamp                     ramp;
  const std::vector<Rgb>             focus{ { 0.9, 0.6, 0.0 }, { 0.0, 0.45, 0.7 } };
  const TransferFunction             out = FocusContextColors(Elaborate(), axis, focus);
  vtkSmartPointer<vtkVolumeProperty> property = out.ToVolumeProperty();
  vtkColorTransferFunction *         colour = property->GetRGBTransferFunction(0);
  for (int slot = 0; slot < 3; ++slot)
    for (int bin = 0; bin < axis.intensityBins; ++bin)
    {
      SCOPED_TRACE("slot " + std::to_string(slot) + " bin " + std::to_string(bin));
      Rgb c;
      colour->GetColor(axis.BinCentre(slot, bin), c.data());
      if (slot == 0)
      {
        // The ramp: 0.2 at the lowest bin's centre, 0.9 at the highest's, linear in between; grey.
        const double t = bin / 255.0, grey = (1.0 - t) * 0.2 + t * 0.9;
        EXPECT_NEAR(c[0], grey, 1e-12);
        EXPECT_EQ(c[0], c[1]);
        EXPECT_EQ(c[1], c[2]);
        EXPECT_EQ(ramp.AtBin(bin, axis.intensityBins), grey);
      }
      else
        ExpectColour(c, focus[slot - 1]); // the segment's colour, whatever the intensity
    }
  // The ends of the ramp are exact; slots do not bleed: just below a slot's start the previous slot's colour holds.
  ExpectColour(ColourAt(out, axis.BinCentre(0, 0)), (Rgb{ 0.2, 0.2, 0.2 }));
  ExpectColour(ColourAt(out, axis.BinCentre(0, 255)), (Rgb{ 0.9, 0.9, 0.9 }));
  ExpectColour(ColourAt(out, axis.intensityLow), (Rgb{ 0.2, 0.2, 0.2 }));
  const double span = axis.Span();
  ExpectColour(ColourAt(out, axis.intensityLow + span - 1e-6 * span), (Rgb{ 0.9, 0.9, 0.9 }));
  ExpectColour(ColourAt(out, axis.intensityLow + span), focus[0]);
  ExpectColour(ColourAt(out, axis.intensityLow + 2 * span - 1e-6 * span), focus[0]);
  ExpectColour(ColourAt(out, axis.intensityLow + 2 * span), focus[1]);
  ExpectColour(ColourAt(out, axis.intensityLow + 3 * span + 100.0), focus[1]); // clamped beyond the last slot
  // Between bin centres the context is GreyRamp::At, the grey FocusColorModulation() gives a plain volume.
  for (double v : { -1020.0, -500.3, 0.0, 1234.5, 3067.0, 3070.0 })
    EXPECT_NEAR(ColourAt(out, v)[0], ramp.At(v, axis), 1e-12) << v;
  // The nodes hold the definition exactly: four for the ramp (start, first and last bin centre, end), two per
  // focus slot (start, end).
  const auto & nodes = out.GetColorPoints();
  ASSERT_EQ(nodes.size(), 4u + 2u * focus.size());
  const double ramp0[4][2] = { { axis.intensityLow, 0.2 },
                               { axis.BinCentre(0, 0), 0.2 },
                               { axis.BinCentre(0, 255), 0.9 },
                               { axis.intensityLow + span - 1e-9 * span, 0.9 } };
  for (int i = 0; i < 4; ++i)
  {
    EXPECT_EQ(nodes[i].x, ramp0[i][0]) << i;
    EXPECT_EQ((Rgb{ nodes[i].r, nodes[i].g, nodes[i].b }), (Rgb{ ramp0[i][1], ramp0[i][1], ramp0[i][1] })) << i;
  }
  for (std::size_t s = 1; s <= focus.size(); ++s)
    for (std::size_t k = 0; k < 2; ++k)
    {
      const auto & p = nodes[4 + 2 * (s - 1) + k];
      EXPECT_EQ(p.x, axis.intensityLow + s * span + (k ? span - 1e-9 * span : 0.0));
      EXPECT_EQ((Rgb{ p.r, p.g, p.b }), focus[s - 1]);
    }
}

TEST(FocusContextColors, OnlyTheColourIsReplaced)
{
  const IntensityAxis    axis = CtAxis();
  const std::vector<Rgb> focus{ { 0.9, 0.6, 0.0 } };
  // Elaborate(): gradient opacity (disabled), shading, lighting, nearest interpolation, an explicit range.
  const TransferFunction tf = Elaborate();
  const TransferFunction out = FocusContextColors(tf, axis, focus);
  EXPECT_TRUE(out == WithColoursOf(tf, out));
  EXPECT_EQ(out.GetScalarOpacityPoints(), tf.GetScalarOpacityPoints());
  EXPECT_EQ(out.GetGradientOpacityPoints(), tf.GetGradientOpacityPoints());
  EXPECT_EQ(out.GetDisableGradientOpacity(), tf.GetDisableGradientOpacity());
  EXPECT_EQ(out.GetShade(), tf.GetShade());
  EXPECT_TRUE(out.GetLighting() == tf.GetLighting());
  EXPECT_EQ(out.GetScalarOpacityUnitDistance(), tf.GetScalarOpacityUnitDistance());
  EXPECT_EQ(out.GetInterpolation(), tf.GetInterpolation());
  EXPECT_EQ(out.GetEffectiveRange(), tf.GetEffectiveRange());
  // The sampled opacity the engines use is the same over the whole augmented axis.
  const Classification a = tf.BuildClassification(axis.intensityLow, axis.intensityLow + 2 * axis.Span(), 1024);
  const Classification b = out.BuildClassification(axis.intensityLow, axis.intensityLow + 2 * axis.Span(), 1024);
  EXPECT_EQ(a.opacity, b.opacity);
  EXPECT_EQ(a.unitDistance, b.unitDistance);
  EXPECT_EQ(a.gradientOpacity, b.gradientOpacity);

  // A preset without an explicit range keeps its range, not the span of the new colour nodes; with a gradient
  // opacity that is applied (CT-Bone-Gradient) it stays applied.
  for (const char * name : { "CT-Bone", "CT-Bone-Gradient", "MR-Brain" })
  {
    SCOPED_TRACE(name);
    const TransferFunction preset = TransferFunction::Preset(name);
    const TransferFunction wrapped = FocusContextColors(preset, axis, focus);
    EXPECT_TRUE(wrapped == WithColoursOf(preset, wrapped));
    EXPECT_EQ(wrapped.GetEffectiveRange(), preset.GetEffectiveRange());
    EXPECT_EQ(wrapped.UsesGradient(), preset.UsesGradient());
  }
  // A plain volume (no focus colours): the ramp alone.
  const TransferFunction plain = FocusContextColors(tf, IntensityAxis::Uniform(0.0, 255.0, 255), {});
  EXPECT_EQ(plain.GetColorPoints().size(), 4u);
  ExpectColour(ColourAt(plain, 1000.0), (Rgb{ 0.9, 0.9, 0.9 }));
}

TEST(FocusContextColors, WrittenPropertyValidatesAndReadsBack)
{
  const std::string      dir = Scratch("focuscontext");
  const IntensityAxis    axis = CtAxis();
  const TransferFunction out =
    FocusContextColors(TransferFunction::Preset("CT-Bone"), axis, { { 0.9, 0.6, 0.0 }, { 0.0, 0.45, 0.7 } });
  const std::string file = dir + "/focus.vp.json";
  out.WriteVolumePropertyJson(file);
  EXPECT_TRUE(TransferFunction::ReadVolumePropertyJson(file) == out);
  if (!HaveJsonSchema())
    GTEST_SKIP() << "python3 jsonschema not installed: written and read back, schema validation skipped";
  for (const std::string & schema : Schemas())
    EXPECT_EQ(SchemaProblem({ file }, schema), "") << schema;
}

TEST(FocusContextColors, BadArgumentsAreErrors)
{
  const TransferFunction tf;
  IntensityAxis          none = CtAxis();
  none.intensityBins = 0;
  ExpectMessage(ErrorOf([&] { FocusContextColors(tf, none, {}); }),
                { "FocusContextColors: the intensity axis needs at least one bin of positive, finite width" });
  IntensityAxis flat = CtAxis();
  flat.intensityWidth = 0.0;
  EXPECT_NE(ErrorOf([&] { FocusContextColors(tf, flat, {}); }), "");
  ExpectMessage(ErrorOf([&] {
                  FocusContextColors(tf, CtAxis(), { { 0.1, 0.2, 0.3 }, { 0.1, 1.5, 0.3 } });
                }),
                { "FocusContextColors: the colour of focus slot 2 has a component 1.5" });
  GreyRamp bright;
  bright.light = 2.0;
  ExpectMessage(ErrorOf([&] { FocusContextColors(tf, CtAxis(), {}, bright); }),
                { "FocusContextColors: the grey ramp's light end" });
  // One bin: a constant grey context, still a valid function.
  IntensityAxis one = CtAxis();
  one.intensityBins = 1;
  const TransferFunction single = FocusContextColors(tf, one, { { 1.0, 0.0, 0.0 } });
  ExpectColour(ColourAt(single, one.BinCentre(0, 0)), (Rgb{ 0.2, 0.2, 0.2 }));
  ExpectColour(ColourAt(single, one.BinCentre(1, 0)), (Rgb{ 1.0, 0.0, 0.0 }));
}

TEST(FocusContextColors, FocusSegmentColoursStayColoured)
{
  using obscura::Segment;
  using obscura::SegmentColorSource;
  const auto &        palette = obscura::CategoricalPalette();
  obscura::LabelTable table;
  table.source = "table.txt";
  table.segments = { { "Grey", 1, Rgb{ 0.8, 0.8, 0.8 }, SegmentColorSource::LookupTable },
                     { "Black", 2, Rgb{ 0.0, 0.0, 0.0 }, SegmentColorSource::LookupTable },
                     { "Yellow", 3, Rgb{ 0.8, 0.8, 0.0 }, SegmentColorSource::LookupTable },
                     { "AlsoYellow", 4, Rgb{ 0.8, 0.8, 0.0 }, SegmentColorSource::LookupTable },
                     { "None", 5, std::nullopt, SegmentColorSource::None },
                     { "Orange", 6, palette[0], SegmentColorSource::Segmentation } };
  // Coloured ones keep their colour (shared colours too); grey, black and missing ones get the first palette
  // colour the focus does not use yet.
  std::vector<Segment> focus = obscura::FocusSegmentColors(table, { 3, 4, 1, 6, 2, 5 });
  ASSERT_EQ(focus.size(), 6u);
  EXPECT_EQ(focus[0].name, "Yellow");
  EXPECT_EQ(*focus[0].color, (Rgb{ 0.8, 0.8, 0.0 }));
  EXPECT_EQ(focus[0].colorSource, SegmentColorSource::LookupTable);
  EXPECT_EQ(*focus[1].color, (Rgb{ 0.8, 0.8, 0.0 }));
  EXPECT_EQ(*focus[2].color, palette[0]);
  EXPECT_EQ(focus[2].colorSource, SegmentColorSource::Palette);
  EXPECT_EQ(*focus[3].color, palette[0]); // its own colour, even if the palette gave it to another already
  EXPECT_EQ(*focus[4].color, palette[1]);
  EXPECT_EQ(*focus[5].color, palette[2]);
  // distinct: a colour an earlier focus segment has is replaced too.
  focus = obscura::FocusSegmentColors(table, { 3, 4, 6 }, true);
  EXPECT_EQ(*focus[0].color, (Rgb{ 0.8, 0.8, 0.0 }));
  EXPECT_EQ(*focus[1].color, palette[0]);
  EXPECT_EQ(*focus[2].color, palette[1]);
  ExpectMessage(ErrorOf([&] {
                  obscura::FocusSegmentColors(table, { 3, 9 });
                }),
                { "table.txt: no segment with label value 9 to colour" });

  // The demo's focus: AAL's hippocampi are yellow in aal.nii.lut, and stay so.
  const std::string aal = obscura_test::kMricronData + "/aal.nii.gz";
  if (obscura_test::FileExists(obscura_test::kMricronData + "/aal.nii.lut"))
  {
    const obscura::Segmentation seg = obscura::ReadSegmentation(aal);
    focus = obscura::FocusSegmentColors(seg.table, obscura::SelectSegments(seg.table, "Hippocampus_L,Hippocampus_R"));
    EXPECT_EQ(*focus[0].color, (Rgb{ 203 / 255.0, 203 / 255.0, 0.0 }));
    EXPECT_EQ(*focus[1].color, *focus[0].color);
    // Precentral_L is grey (204, 204, 204) there: it gets a palette colour.
    focus = obscura::FocusSegmentColors(seg.table, obscura::SelectSegments(seg.table, "Precentral_L"));
    EXPECT_EQ(*focus[0].color, palette[0]);
  }
}

TEST(FocusContextColors, ColourModulationVolumeOfAPlainVolume)
{
  using obscura::LabelMapType;
  using obscura::Segment;
  using obscura::SegmentColorSource;
  using obscura::VolumeType;
  // 5x4x3 voxels, values 0..59 (x + 5y + 20z); labels: x == 1 is segment 7, x == 3 segment 9, y == 3 label 2.
  auto volume = VolumeType::New();
  volume->SetRegions(VolumeType::SizeType{ { 5, 4, 3 } });
  volume->SetSpacing(0.5);
  volume->Allocate();
  auto labels = obscura::AllocateLike<LabelMapType>(volume.GetPointer());
  for (unsigned z = 0; z < 3; ++z)
    for (unsigned y = 0; y < 4; ++y)
      for (unsigned x = 0; x < 5; ++x)
      {
        const VolumeType::IndexType index{ { x, y, z } };
        volume->SetPixel(index, static_cast<float>(x + 5 * y + 20 * z));
        labels->SetPixel(index, static_cast<unsigned short>(x == 1 ? 7 : x == 3 ? 9 : y == 3 ? 2 : 0));
      }
  const std::vector<Segment> focus{ { "seven", 7, Rgb{ 1.0, 0.5, 0.0 }, SegmentColorSource::LookupTable },
                                    { "nine", 9, Rgb{ 0.0, 0.25, 0.75 }, SegmentColorSource::Palette } };
  const IntensityAxis        axis = IntensityAxis::Uniform(0.0, 59.0, 10);
  GreyRamp                   ramp;
  ramp.dark = 0.1;
  ramp.light = 0.7;
  const obscura::RGBVolumeType::Pointer m = obscura::FocusColorModulation(volume, labels, focus, axis, ramp);
  EXPECT_EQ(m->GetLargestPossibleRegion(), volume->GetLargestPossibleRegion());
  EXPECT_EQ(m->GetSpacing(), volume->GetSpacing());
  // Bin centres 2.95 .. 56.05: the grey of value v is 0.1 + 0.6 (v - 2.95) / 53.1, clamped.
  for (unsigned z = 0; z < 3; ++z)
    for (unsigned y = 0; y < 4; ++y)
      for (unsigned x = 0; x < 5; ++x)
      {
        const VolumeType::IndexType index{ { x, y, z } };
        const double                v = x + 5 * y + 20 * z;
        const auto                  c = m->GetPixel(index);
        Rgb                         expected;
        if (x == 1)
          expected = *focus[0].color;
        else if (x == 3)
          expected = *focus[1].color;
        else
          expected.fill(0.1 + 0.6 * std::clamp((v - 2.95) / 53.1, 0.0, 1.0)); // up to rounding
        for (int ch = 0; ch < 3; ++ch)
          EXPECT_NEAR(c[ch], expected[ch], 1e-6) << x << " " << y << " " << z;
        if (x == 1 || x == 3)
        {
          EXPECT_EQ(c[0], static_cast<float>(expected[0])); // exact: the colour, cast to float
          EXPECT_EQ(c[2], static_cast<float>(expected[2]));
        }
        else
          EXPECT_EQ(c[0], static_cast<float>(ramp.At(v, axis))); // label 2 is context too
      }

  // WhiteColors: the colour function is white everywhere, the rest untouched.
  const TransferFunction tf = Elaborate();
  const TransferFunction white = obscura::WhiteColors(tf);
  EXPECT_TRUE(white == WithColoursOf(tf, white));
  for (double x : { -5000.0, -1024.0, 0.0, 700.0, 9000.0 })
    ExpectColour(ColourAt(white, x), (Rgb{ 1.0, 1.0, 1.0 }));

  // Refusals.
  auto small = obscura::AllocateLike<LabelMapType>(obscura::AllocateLike<VolumeType>(volume.GetPointer()).GetPointer());
  small->SetRegions(LabelMapType::SizeType{ { 2, 2, 2 } });
  small->Allocate();
  ExpectMessage(ErrorOf([&] { obscura::FocusColorModulation(volume, small, focus, axis); }),
                { "FocusColorModulation: the label map is not on the volume's grid" });
  std::vector<Segment> uncoloured = focus;
  uncoloured[1].color.reset();
  ExpectMessage(ErrorOf([&] { obscura::FocusColorModulation(volume, labels, uncoloured, axis); }),
                { "FocusColorModulation: focus segment 'nine' has no colour" });
  std::vector<Segment> twice{ focus[0], focus[0] };
  ExpectMessage(ErrorOf([&] { obscura::FocusColorModulation(volume, labels, twice, axis); }),
                { "FocusColorModulation: label value 7 is listed twice" });
}
