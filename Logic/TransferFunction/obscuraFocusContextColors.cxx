// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraFocusContextColors.h"

#include "obscuraError.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace obscura
{
namespace
{
const char * const kSubject = "FocusContextColors";

bool
Achromatic(const std::array<double, 3> & c)
{
  return std::max({ c[0], c[1], c[2] }) - std::min({ c[0], c[1], c[2] }) < 0.1;
}

void
CheckColor(const std::array<double, 3> & c, const std::string & subject, const std::string & what)
{
  for (double v : c)
    if (!(v >= 0.0 && v <= 1.0))
      throw Error(subject, what + " has a component " + std::to_string(v) + " outside [0, 1]");
}
} // namespace

IntensityAxis
IntensityAxis::Uniform(double minimum, double maximum, int bins)
{
  IntensityAxis axis;
  axis.intensityLow = minimum;
  axis.intensityBins = bins;
  axis.intensityWidth = (maximum - minimum) / bins;
  return axis;
}

double
GreyRamp::At(double value, const IntensityAxis & axis) const
{
  if (axis.intensityBins < 2)
    return this->dark;
  const double first = axis.BinCentre(0, 0), last = axis.BinCentre(0, axis.intensityBins - 1);
  const double t = std::clamp((value - first) / (last - first), 0.0, 1.0);
  return (1.0 - t) * this->dark + t * this->light;
}

TransferFunction
FocusContextColors(const TransferFunction & tf, const IntensityAxis & axis,
                   const std::vector<std::array<double, 3>> & focusColors, const GreyRamp & ramp)
{
  if (axis.intensityBins < 1 || !(axis.intensityWidth > 0.0) || !std::isfinite(axis.Span()) ||
      !std::isfinite(axis.intensityLow))
    throw Error(kSubject, "the intensity axis needs at least one bin of positive, finite width");
  CheckColor({ ramp.dark, ramp.dark, ramp.dark }, kSubject, "the grey ramp's dark end");
  CheckColor({ ramp.light, ramp.light, ramp.light }, kSubject, "the grey ramp's light end");
  for (std::size_t i = 0; i < focusColors.size(); ++i)
    CheckColor(focusColors[i], kSubject, "the colour of focus slot " + std::to_string(i + 1));

  const double span = axis.Span();
  const double end = 1e-9 * span; // a slot's colour holds up to this close to the next slot's start
  std::vector<TransferFunction::ColorPoint> points;
  auto                                      add = [&points](double x, double grey, const std::array<double, 3> * c) {
    if (!points.empty() && !(x > points.back().x))
      return; // a single bin: its centre's node is already there
    TransferFunction::ColorPoint p;
    p.x = x;
    p.r = c ? (*c)[0] : grey;
    p.g = c ? (*c)[1] : grey;
    p.b = c ? (*c)[2] : grey;
    points.push_back(p);
  };
  const int last = axis.intensityBins - 1;
  add(axis.intensityLow, ramp.AtBin(0, axis.intensityBins), nullptr);
  add(axis.BinCentre(0, 0), ramp.AtBin(0, axis.intensityBins), nullptr);
  add(axis.BinCentre(0, last), ramp.AtBin(last, axis.intensityBins), nullptr);
  add(axis.intensityLow + span - end, ramp.AtBin(last, axis.intensityBins), nullptr);
  for (std::size_t s = 1; s <= focusColors.size(); ++s)
  {
    const double start = axis.intensityLow + static_cast<double>(s) * span;
    add(start, 0.0, &focusColors[s - 1]);
    add(start + span - end, 0.0, &focusColors[s - 1]);
  }

  TransferFunction            out = tf;
  const std::array<double, 2> range = tf.GetEffectiveRange();
  out.SetColorPoints(points);
  out.SetEffectiveRange(range[0], range[1]); // an implicit range would follow the new colour nodes
  return out;
}

std::vector<Segment>
FocusSegmentColors(const LabelTable & table, const std::vector<unsigned short> & selection, bool distinct)
{
  std::vector<Segment>               focus;
  std::vector<std::array<double, 3>> used;
  for (unsigned short label : selection)
  {
    const auto found = std::find_if(
      table.segments.begin(), table.segments.end(), [label](const Segment & s) { return s.label == label; });
    if (found == table.segments.end())
      throw Error(table.source, "no segment with label value " + std::to_string(label) + " to colour");
    Segment    segment = *found;
    const bool taken = segment.color && distinct && std::find(used.begin(), used.end(), *segment.color) != used.end();
    if (!segment.color || Achromatic(*segment.color) || taken)
    {
      const auto & palette = CategoricalPalette();
      auto         free = std::find_if(palette.begin(), palette.end(), [&used](const std::array<double, 3> & c) {
        return std::find(used.begin(), used.end(), c) == used.end();
      });
      // More focus segments than palette colours: reuse them in turn.
      segment.color = free != palette.end() ? *free : palette[focus.size() % palette.size()];
      segment.colorSource = SegmentColorSource::Palette;
    }
    used.push_back(*segment.color);
    focus.push_back(segment);
  }
  return focus;
}

TransferFunction
WhiteColors(const TransferFunction & tf)
{
  TransferFunction             out = tf;
  const std::array<double, 2>  range = tf.GetEffectiveRange();
  TransferFunction::ColorPoint white;
  white.x = tf.GetColorPoints().front().x;
  white.r = white.g = white.b = 1.0;
  out.SetColorPoints({ white }); // one node: constant everywhere (VTK clamps beyond the nodes)
  out.SetEffectiveRange(range[0], range[1]);
  return out;
}

RGBVolumeType::Pointer
FocusColorModulation(const VolumeType * volume, const LabelMapType * labels, const std::vector<Segment> & focus,
                     const IntensityAxis & axis, const GreyRamp & ramp)
{
  const char * const subject = "FocusColorModulation";
  if (!volume || !labels)
    throw Error(subject, "needs a volume and a label map");
  const auto size = volume->GetLargestPossibleRegion().GetSize();
  if (labels->GetLargestPossibleRegion().GetSize() != size)
    throw Error(subject, "the label map is not on the volume's grid (resample it with ResampleLabelMapToVolume)");
  // Per label: the index of its focus segment + 1, 0 for the context.
  std::vector<std::size_t> focusOf(65536, 0);
  for (std::size_t i = 0; i < focus.size(); ++i)
  {
    const Segment & s = focus[i];
    if (!s.color)
      throw Error(subject, "focus segment '" + s.name + "' has no colour (see FocusSegmentColors)");
    CheckColor(*s.color, subject, "the colour of focus segment '" + s.name + "'");
    if (focusOf[s.label])
      throw Error(subject, "label value " + std::to_string(s.label) + " is listed twice");
    focusOf[s.label] = i + 1;
  }
  auto                    out = AllocateLike<RGBVolumeType>(volume);
  const float *           v = volume->GetBufferPointer();
  const unsigned short *  l = labels->GetBufferPointer();
  itk::Vector<float, 3> * rgb = out->GetBufferPointer();
  const std::size_t       n = volume->GetLargestPossibleRegion().GetNumberOfPixels();
  for (std::size_t z = 0; z < n; ++z)
  {
    const std::size_t f = focusOf[l[z]];
    if (f)
      for (int c = 0; c < 3; ++c)
        rgb[z][c] = static_cast<float>((*focus[f - 1].color)[c]);
    else
      rgb[z].Fill(static_cast<float>(ramp.At(v[z], axis)));
  }
  return out;
}
} // namespace obscura
