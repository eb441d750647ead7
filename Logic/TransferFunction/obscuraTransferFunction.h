// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraTransferFunction_h
#define obscuraTransferFunction_h
#include "obscuraClassification.h"

#include <vtkSmartPointer.h>

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

class vtkVolumeProperty;

namespace obscura
{
/** \class TransferFunction
 * \brief What a 3D Slicer volume property holds for one component: scalar opacity, colour, optional gradient
 * opacity, opacity unit distance, shading and lighting, interpolation and effective range.
 *
 * A plain value type (copyable, comparable) so that modules can pass transfer functions around without a VTK
 * pipeline; VTK is used only where it defines the meaning: the functions are evaluated by vtkPiecewiseFunction and
 * vtkColorTransferFunction (midpoint and sharpness included), so a `.vp.json` file means here exactly what it means
 * in Slicer. The ray engines consume the sampled form, Classification (BuildClassification()).
 *
 * Invariants, checked by every setter and by the reader (an obscura::Error names the offending entry): the scalar
 * opacity and colour functions have at least one point, every function has strictly increasing x, opacities,
 * colours, midpoints and sharpnesses lie in [0,1], the unit distance is positive, lighting follows the schema
 * (ambient, diffuse, specular in [0,1], specular power >= 0) and all numbers are finite.
 *
 * Opacity is Slicer's 2D convention: opacity(s, |grad s|) = scalarOpacity(s) * gradientOpacity(|grad s|), per
 * scalarOpacityUnitDistance millimetres (the classification step of thesis sec. 2.3.1.2, transfer functions as in
 * sec. 2.4). \sa Classification, FocusContextColors, SlotClassifications */
class TransferFunction
{
public:
  /** \brief One node of a piecewise function (vtkPiecewiseFunction::AddPoint's arguments). */
  struct OpacityPoint
  {
    double x = 0.0;
    double y = 0.0;
    double midpoint = 0.5;
    double sharpness = 0.0;
    bool
    operator==(const OpacityPoint & o) const;
  };
  /** \brief One node of a colour function (vtkColorTransferFunction::AddRGBPoint's arguments). */
  struct ColorPoint
  {
    double x = 0.0;
    double r = 0.0;
    double g = 0.0;
    double b = 0.0;
    double midpoint = 0.5;
    double sharpness = 0.0;
    bool
    operator==(const ColorPoint & o) const;
  };
  /** \brief Phong coefficients of the volume property (Slicer's defaults). */
  struct Lighting
  {
    double ambient = 0.1;
    double diffuse = 0.7;
    double specular = 0.2;
    double specularPower = 10.0;
    bool
    operator==(const Lighting & o) const;
  };
  /** \brief Sample interpolation, the schema's "nearest", "linear", "cubic". */
  enum class Interpolation
  {
    Nearest,
    Linear,
    Cubic
  };

  /** \brief The grey identity ramp on [0,1] (opacity and grey level equal the scalar): a valid, visible default. */
  TransferFunction();

  /** \brief Reads the first volume property (its first component) of a Slicer `.vp.json` file.
   * Throws obscura::Error("<path>", "<JSON location> <problem>") for a file that does not parse, misses a required
   * key, holds a value of the wrong type or breaks an invariant. Keys the schema allows but this class does not
   * model (iso-surfaces, clipping, scattering, component weight, further components) are ignored. */
  static TransferFunction
  ReadVolumePropertyJson(const std::string & path);
  /** \brief Writes a Slicer `.vp.json` file that validates against volume-property-schema-v1.0.0.json.
   * Atomic: the text goes to a temporary name in the same directory that is then renamed over `path`, so a failure
   * (obscura::Error naming the path) leaves neither a partial file nor the temporary behind. */
  void
  WriteVolumePropertyJson(const std::string & path) const;

  /** \brief A vtkVolumeProperty holding this transfer function as component 0, for VTK mappers.
   * VTK 9.1 volume properties know nearest and linear interpolation only: Cubic becomes linear there. */
  vtkSmartPointer<vtkVolumeProperty>
  ToVolumeProperty() const;
  /** \brief Reads component 0 of a VTK volume property (its stored gradient opacity, even when disabled).
   * vtkVolumeProperty has no effective range, so the result's is the span of its functions.
   * FromVolumeProperty(ToVolumeProperty()) gives back the same transfer function whenever the effective range is
   * that span and the interpolation is not cubic. Throws obscura::Error("vtkVolumeProperty", ...) when the property
   * breaks an invariant (e.g. an empty opacity function). */
  static TransferFunction
  FromVolumeProperty(vtkVolumeProperty * property);

  /** \brief Samples the functions into the ray engines' lookup tables over [scalarMin, scalarMax] (n entries,
   * entry i at scalarMin + i (scalarMax - scalarMin) / (n - 1)) with VTK's own GetTable, so midpoint and sharpness
   * mean what they mean in Slicer and values outside the nodes are clamped to the end nodes as VTK does.
   * When UsesGradient(), the gradient table has n entries over [0, gradientMax], gradientMax being the gradient
   * function's last x. Opacities are per unit distance (copied); the engines correct them with OpacityForStep().
   * Throws obscura::Error("BuildClassification", ...) unless scalarMin < scalarMax (finite) and n >= 2. */
  Classification
  BuildClassification(double scalarMin, double scalarMax, std::size_t n = 4096) const;

  /** \brief A linear opacity ramp from 0 at `lo` to `maxOpacity` at `hi` with a grey ramp from black to white over
   * the same interval (the usual first look at unknown data). Throws obscura::Error("Ramp", ...) unless lo < hi. */
  static TransferFunction
  Ramp(double lo, double hi, double maxOpacity = 1.0);
  /** \brief The same opacity ramp in one constant colour (r, g, b in [0,1]). */
  static TransferFunction
  Ramp(double lo, double hi, double maxOpacity, double r, double g, double b);

  /** \brief Loads the preset `<name>.vp.json` from PresetDirectory().
   * Throws obscura::Error("Preset", ...) listing the available names when there is no such preset. */
  static TransferFunction
  Preset(const std::string & name);
  /** \brief Names (without `.vp.json`) of the presets in PresetDirectory(), sorted. */
  static std::vector<std::string>
  PresetNames();
  /** \brief Where presets are read from: `<prefix>/share/obscura/Presets` when the running program lies in an
   * install prefix, as a module (`<prefix>/lib/Obscura/cli-modules`) or another program (`<prefix>/bin`), so an
   * install or a package stays relocatable; otherwise (the build tree) the source tree's Resources/Presets. */
  static std::string
  PresetDirectory();

  const std::vector<OpacityPoint> &
  GetScalarOpacityPoints() const
  {
    return this->ScalarOpacity;
  }
  void
  SetScalarOpacityPoints(const std::vector<OpacityPoint> & points);
  const std::vector<ColorPoint> &
  GetColorPoints() const
  {
    return this->Color;
  }
  void
  SetColorPoints(const std::vector<ColorPoint> & points);
  /** \brief Gradient-magnitude opacity nodes (x in intensity per mm); empty means no gradient opacity. */
  const std::vector<OpacityPoint> &
  GetGradientOpacityPoints() const
  {
    return this->GradientOpacity;
  }
  void
  SetGradientOpacityPoints(const std::vector<OpacityPoint> & points);
  /** \brief Slicer's disableGradientOpacity: the gradient function is kept but not applied. */
  bool
  GetDisableGradientOpacity() const
  {
    return this->DisableGradientOpacity;
  }
  void
  SetDisableGradientOpacity(bool disable)
  {
    this->DisableGradientOpacity = disable;
  }
  /** \brief True when the gradient opacity changes anything: present, not disabled, and not constant 1.
   * Only then does BuildClassification() produce a gradient table (and the engines need gradients). */
  bool
  UsesGradient() const;
  /** \brief Millimetres over which the opacities apply (Slicer's scalarOpacityUnitDistance), > 0. */
  double
  GetScalarOpacityUnitDistance() const
  {
    return this->ScalarOpacityUnitDistance;
  }
  void
  SetScalarOpacityUnitDistance(double mm);
  bool
  GetShade() const
  {
    return this->Shade;
  }
  void
  SetShade(bool shade)
  {
    this->Shade = shade;
  }
  const Lighting &
  GetLighting() const
  {
    return this->Light;
  }
  void
  SetLighting(const Lighting & lighting);
  Interpolation
  GetInterpolation() const
  {
    return this->InterpolationType;
  }
  void
  SetInterpolation(Interpolation interpolation)
  {
    this->InterpolationType = interpolation;
  }
  /** \brief Slicer's effective range: the one set (or read), otherwise the span of the opacity and colour nodes. */
  std::array<double, 2>
  GetEffectiveRange() const;
  /** \brief Sets an explicit effective range (lo <= hi, finite). */
  void
  SetEffectiveRange(double lo, double hi);

  /** \brief Exact equality of every point and property (effective ranges compared by value). */
  bool
  operator==(const TransferFunction & o) const;
  bool
  operator!=(const TransferFunction & o) const
  {
    return !(*this == o);
  }

private:
  /** Applies `change` to a copy, checks it and only then takes it over, so a rejected setter changes nothing. */
  template <class Change>
  void
  Modify(Change change);
  /** Throws obscura::Error(subject, ...) when an invariant does not hold; `volumeWhere` and `componentWhere` prefix
   * the names of the volume-level and component-level entries (JSON locations when reading a file). */
  void
  Check(const std::string & subject, const std::string & volumeWhere, const std::string & componentWhere) const;

  std::vector<OpacityPoint>            ScalarOpacity;
  std::vector<ColorPoint>              Color;
  std::vector<OpacityPoint>            GradientOpacity;
  bool                                 DisableGradientOpacity = false;
  double                               ScalarOpacityUnitDistance = 1.0;
  bool                                 Shade = false;
  Lighting                             Light;
  Interpolation                        InterpolationType = Interpolation::Linear;
  std::optional<std::array<double, 2>> EffectiveRange; ///< unset: the span of the nodes
};
} // namespace obscura
#endif
