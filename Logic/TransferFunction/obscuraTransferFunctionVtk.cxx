// SPDX-License-Identifier: BSD-3-Clause
// TransferFunction through VTK: to and from a vtkVolumeProperty, and sampled into the ray engines' tables by VTK's
// own functions.
#include "obscuraTransferFunction.h"
#include "obscuraTransferFunctionText.h"

#include "obscuraError.h"

#include <vtkColorTransferFunction.h>
#include <vtkNew.h>
#include <vtkPiecewiseFunction.h>
#include <vtkVolumeProperty.h>

#include <algorithm>
#include <climits>
#include <cmath>

namespace obscura
{
namespace
{
using TransferFunctionText::Number;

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
} // namespace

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
                "scalar range [" + Number(scalarMin) + ", " + Number(scalarMax) +
                  "] is not a finite increasing interval");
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
} // namespace obscura
