// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraRenderEffects_h
#define obscuraRenderEffects_h
/** \file
 * \brief The render effects: how an effect plugs into the render kernel (EffectList), the effects and their
 * parameters. An effect is its struct and parameters here, its RenderSettings field and the line that copies it
 * (VolumeRenderer's kernel job). */
#include "obscuraRenderInputs.h"

namespace obscura::kernels
{
/** The render effects' parameters, as RenderSettings sets them. */
struct EffectParameters
{
  double depthCue = 0.0;                                  ///< DepthCue's strength in [0, 1]; 0: off
  double depthCentre[3] = { 0, 0, 0 }, depthRadius = 1.0; ///< DepthCue: the cued depths, centre ± radius (mm)
};

/** \brief How an effect plugs into the render kernel: an effect is one struct that the kernel calls at two points,
 * its parameters in EffectParameters (RenderParameters::effects, set by the renderer from RenderSettings).
 * - `E::State`, what it keeps per pixel, with a flag `on` (false: the effect leaves every sample alone), made once
 *   per pixel by `E::Begin(parameters, camera, dir)` (dir: the ray's physical direction);
 * - `E::Sample(parameters, state, t, alpha, colour)`, for every composited sample after its classification and
 *   shading and before it is composited (t: its distance along the ray in mm; alpha: its opacity for the step;
 *   colour: its colour, not premultiplied); it may change both.
 * RenderEffects lists the effects in the order they apply. Maximum-intensity projection composites no sample, so
 * no effect applies to it. */
template <class... Effects>
struct EffectList;
template <>
struct EffectList<>
{
  struct State
  {};
  OBSCURA_HD static State
  Begin(const EffectParameters &, const RenderCamera &, const RenderV3 &)
  {
    return {};
  }
  OBSCURA_HD static void
  Sample(const EffectParameters &, const State &, double, double &, RenderV3 &)
  {}
};
template <class Effect, class... Rest>
struct EffectList<Effect, Rest...>
{
  struct State
  {
    typename Effect::State              first;
    typename EffectList<Rest...>::State rest;
  };
  OBSCURA_HD static State
  Begin(const EffectParameters & p, const RenderCamera & camera, const RenderV3 & dir)
  {
    return { Effect::Begin(p, camera, dir), EffectList<Rest...>::Begin(p, camera, dir) };
  }
  OBSCURA_HD static void
  Sample(const EffectParameters & p, const State & s, double t, double & alpha, RenderV3 & colour)
  {
    if (s.first.on)
      Effect::Sample(p, s.first, t, alpha, colour);
    EffectList<Rest...>::Sample(p, s.rest, t, alpha, colour);
  }
};

/** \brief Depth cueing (the classic linear depth cue, as in OpenGL's linear fog towards black): a sample's colour
 * times 1 - depthCue z, where z in [0, 1] is its view depth (along the camera's forward axis) through the cued
 * sphere (the volume's bounding sphere unless the render gives one), 0 at its nearest point and 1 at its farthest: z =
 * (t dir.f - ((c - e).f - R)) / (2 R) (camera position e, forward f, sphere centre c and radius R). Near structures
 * keep their colour, far ones darken by up to depthCue; opacity is unchanged. */
struct DepthCue
{
  struct State
  {
    bool   on = false;
    double perMm = 0.0, atOrigin = 0.0; ///< z = t perMm - atOrigin
  };
  OBSCURA_HD static State
  Begin(const EffectParameters & p, const RenderCamera & camera, const RenderV3 & dir)
  {
    State s;
    s.on = p.depthCue > 0.0;
    const double * f = camera.forward;
    const double   nearest = (p.depthCentre[0] - camera.position[0]) * f[0] +
                           (p.depthCentre[1] - camera.position[1]) * f[1] +
                           (p.depthCentre[2] - camera.position[2]) * f[2] - p.depthRadius;
    s.perMm = (dir.x * f[0] + dir.y * f[1] + dir.z * f[2]) / (2.0 * p.depthRadius);
    s.atOrigin = nearest / (2.0 * p.depthRadius);
    return s;
  }
  OBSCURA_HD static void
  Sample(const EffectParameters & p, const State & s, double t, double &, RenderV3 & colour)
  {
    const double z = t * s.perMm - s.atOrigin;
    const double k = 1.0 - p.depthCue * (z < 0.0 ? 0.0 : z > 1.0 ? 1.0 : z);
    colour = RenderV3{ k * colour.x, k * colour.y, k * colour.z };
  }
};

/** The effects every render runs through, in order. */
using RenderEffects = EffectList<DepthCue>;
} // namespace obscura::kernels
#endif
