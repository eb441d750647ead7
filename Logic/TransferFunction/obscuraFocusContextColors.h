// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraFocusContextColors_h
#define obscuraFocusContextColors_h
#include "obscuraImageTypes.h"
#include "obscuraSegmentation.h"
#include "obscuraTransferFunction.h"

#include <array>
#include <vector>

namespace obscura
{
/** \brief The intensity axis a designed transfer function maps, as the design lays out its bins (BinLayout without
 * the gradient, which is a layer above): intensityBins bins of intensityWidth from intensityLow. With a mask the
 * axis is augmented (thesis sec. 8.4.1.2): a voxel of slot s maps to value + s * Span(), so slot s owns
 * [intensityLow + s * Span(), intensityLow + (s + 1) * Span()); slot 0 is the context, slot s > 0 the s-th focus
 * segment. */
struct IntensityAxis
{
  double intensityLow = 0.0;
  double intensityWidth = 1.0 / 256.0;
  int    intensityBins = 256;

  /** `bins` equal bins over [minimum, maximum], as BinLayout::Uniform. */
  static IntensityAxis
  Uniform(double minimum, double maximum, int bins);
  /** One slot's length on the augmented axis: intensityBins * intensityWidth. */
  double
  Span() const
  {
    return this->intensityBins * this->intensityWidth;
  }
  /** Centre of intensity bin `bin` on slot `slot`'s copy of the axis. */
  double
  BinCentre(int slot, int bin) const
  {
    return this->intensityLow + slot * this->Span() + (bin + 0.5) * this->intensityWidth;
  }
};

/** \brief The context's grey ramp: grey level `dark` at the centre of the lowest intensity bin rising linearly to
 * `light` at the centre of the highest, flat over the half bins beyond.
 *
 * Not black to white: a dark end above 0 keeps faint low-intensity context (skin, CSF) readable against a black
 * background, and a light end below 1 keeps the brightest context from outshining the focus colours and leaves
 * specular highlights room to show. Linear in intensity, so the grey orders the tissues as the data does. */
struct GreyRamp
{
  double dark = 0.2;
  double light = 0.9;

  /** Grey level of intensity bin `bin` of `bins` (the dark end for a single bin). */
  double
  AtBin(int bin, int bins) const
  {
    const double t = bins > 1 ? bin / (bins - 1.0) : 0.0;
    return (1.0 - t) * this->dark + t * this->light; // exactly dark and light at the ends
  }
  /** Grey level of intensity `value` on `axis` (slot 0): the ramp between bin centres, clamped at the ends. */
  double
  At(double value, const IntensityAxis & axis) const;
};

/** \brief Focus+context colours over the augmented axis (thesis sec. 8.5, fig. 8.7: "rendered in greyscale and
 * using colour in the important area"): \a tf with its colour function replaced, slot 0 (the context) by \a ramp
 * and slot s > 0 by the constant colour focusColors[s - 1].
 *
 * Constant, not shaded by intensity: the hue is what tells a focus segment from the grey context and from the other
 * segments, and it must match the legend (the atlas' colour table); the intensity structure inside a segment still
 * shows through the designed opacity and the shading, while darkening its low intensities would pull them towards
 * the grey of the context. Each slot's colours hold over its whole interval and change within 1e-9 of a span at its
 * upper end, so no slot's colour bleeds into its neighbour's bins (nodes: the slot's start, the centres of its first
 * and last bins for the ramp, and just below the slot's end). Everything else of \a tf (scalar and gradient
 * opacity, unit distance, shading, lighting, interpolation, effective range) is kept as it is, so this wraps a
 * designed transfer function or a preset alike. Without focus colours only the context ramp is set (a plain
 * volume). Throws obscura::Error("FocusContextColors", ...) for an axis without bins or of zero width, or a
 * colour outside [0, 1].
 *
 * The function is right on the axis; a renderer that interpolates the augmented volume trilinearly is not: a
 * sample between a context voxel (slot 0) and one of slot 3 reads a value in slot 1 or 2, so segment borders show
 * other slots' colours and opacities. Render masks with the plain volume, WhiteColors() and FocusColorModulation(),
 * or look up the slot of the nearest voxel as the bin casters do.
 * \sa SlotClassifications, FocusSegmentColors */
TransferFunction
FocusContextColors(const TransferFunction & tf, const IntensityAxis & axis,
                   const std::vector<std::array<double, 3>> & focusColors, const GreyRamp & ramp = GreyRamp());

/** \brief The colours of the focus segments \a selection of \a table, in selection order (slot s is entry s - 1):
 * each segment's own colour (ReadSegmentation() gives every segment one), except that an achromatic one (max - min
 * of r, g, b below 0.1: an atlas' grey or black table entries) or a missing one would be lost in the grey context and
 * is replaced by the first palette colour (CategoricalPalette()) not yet used by the focus. With \a distinct, a
 * colour an earlier focus segment already has is replaced the same way (an atlas may give left and right of a
 * structure one colour). Returns the selected segments, colorSource set to Palette where a colour was replaced. A label
 * not in the table is an obscura::Error naming the table. */
std::vector<Segment>
FocusSegmentColors(const LabelTable & table, const std::vector<unsigned short> & selection, bool distinct = false);

/** \brief The colour function for the mask focus+context render of a plain (not augmented) volume: \a tf with a
 * constant white colour function, so that the colour modulation volume (FocusColorModulation(), the renderer's
 * SetColorModulation multiplier) is the sample colour. Everything else of \a tf is kept. */
TransferFunction
WhiteColors(const TransferFunction & tf);

/** \brief The RGB colour modulation volume of the mask focus+context render of \a volume: a voxel whose label in
 * \a labels (on the volume's grid, see ResampleLabelMapToVolume()) is a focus segment's carries that segment's
 * colour, every other voxel the grey \a ramp.At(value, axis) of its intensity. With WhiteColors() this renders a
 * plain volume as FocusContextColors() renders the augmented one (the renderer interpolates the modulation, so
 * segment borders blend over one voxel). Throws obscura::Error("FocusColorModulation", ...) when the grids'
 * sizes differ, a focus segment has no colour or a label is listed twice. */
RGBVolumeType::Pointer
FocusColorModulation(const VolumeType * volume, const LabelMapType * labels, const std::vector<Segment> & focus,
                     const IntensityAxis & axis, const GreyRamp & ramp = GreyRamp());
} // namespace obscura
#endif
