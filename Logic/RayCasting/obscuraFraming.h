// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraFraming_h
#define obscuraFraming_h
#include "obscuraRayGeometry.h"
#include "obscuraResults.h"
#include "obscuraVolumeRenderer.h"
#include <glm/vec3.hpp>
#include <cstdint>
#include <limits>
#include <vector>

namespace obscura
{
/** \brief An axis-aligned box in physical (LPS) space; empty (lo > hi) by default. */
struct PhysicalBox
{
  glm::dvec3 lo{ std::numeric_limits<double>::infinity() };
  glm::dvec3 hi{ -std::numeric_limits<double>::infinity() };
  bool
  Empty() const
  {
    return !(lo.x <= hi.x && lo.y <= hi.y && lo.z <= hi.z);
  }
  glm::dvec3
  Centre() const
  {
    return 0.5 * (lo + hi);
  }
  /** Corner i (bit 0: x, bit 1: y, bit 2: z; a set bit takes hi). */
  glm::dvec3
  Corner(int i) const
  {
    return { (i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z };
  }
  void
  Extend(const glm::dvec3 & p)
  {
    for (int a = 0; a < 3; ++a)
    {
      lo[a] = std::min(lo[a], p[a]);
      hi[a] = std::max(hi[a], p[a]);
    }
  }
};

/** The physical box bounding the cells of the voxels where `mask` (one byte per voxel, buffer order) is non-zero:
 * the box of the object map, or of the visible voxels; empty when no voxel is set. For an oblique volume it bounds
 * the transformed index box. Throws obscura::Error when the mask's size is not the voxel count. */
PhysicalBox
MaskBounds(const VolumeGeometry & geometry, const std::vector<std::uint8_t> & mask);

/** The voxels a transfer function shows: 1 where the opacity of the voxel's own value is above zero (the scalar
 * table's nearest entry; gradient opacity is not applied, so this is a superset of what a render shows). With
 * MaskBounds, the box of the visible voxels to frame. */
std::vector<std::uint8_t>
VisibleVoxels(const VolumeType * volume, const Classification & classification);

/** The physical box bounding the whole sampled volume. */
PhysicalBox
VolumeBounds(const VolumeGeometry & geometry);

/** \brief Where a box projects in a camera's image: normalised coordinates, -1 and 1 at the image's edges
 * (x to the right, y up; aspect = width / height). */
struct ImageExtent
{
  double xMin, xMax, yMin, yMax;
};
ImageExtent
ProjectedExtent(const Camera & camera, const PhysicalBox & box, double aspect);

/** Fraction of the half-image the farthest projected corner of a framed box reaches at zoom 1. */
constexpr double kFramingFill = 0.9;

/** \brief A camera that frames `box` from `direction` (a unit direction from the box towards the camera, as for
 * Camera::LookingAt, whose view-up it takes).
 *
 * The camera looks at the box's centre. Its scale is set so the box corner that projects farthest from the image
 * centre, horizontally (divided by `aspect`) or vertically, lands at kFramingFill * zoom of the half-image: at zoom 1
 * the whole box is in view with a margin, and its larger projected extent spans at least 0.9 of the image's
 * smaller side (parallel: exactly 0.9 of the limiting side, since a box projects symmetrically; perspective: the
 * near corners reach 0.9, the far ones a little less). zoom > 1 magnifies (the box may be cropped), < 1 shrinks.
 *  - parallel: parallelScale = max over corners of max(|y|, |x| / aspect) / (kFramingFill * zoom); the camera
 *    sits 2 radii of the volume's bounding sphere beyond the box centre, outside the whole volume.
 *  - perspective: the view angle stays 30 degrees and the camera moves to the distance D = max over corners of
 *    (b + max(|y|, |x| / aspect) / (kFramingFill * zoom * tan 15 deg)), b the corner's offset towards the camera,
 *    unless that would put the camera inside the volume's bounding sphere (a small box deep inside: the volume in
 *    front of it would be cut away); then it stays just outside the sphere and narrows the view angle instead.
 * Throws obscura::Error for an empty or flat-on-view box, a zero direction, or zoom or aspect not positive. */
Camera
FramingCamera(const VolumeGeometry & geometry, const PhysicalBox & box, const glm::dvec3 & direction, bool parallel,
              double aspect = 1.0, double zoom = 1.0);

/** \brief A camera that frames the voxels where `mask` is set as tightly as the view allows (e.g. the visible
 * object), each voxel taken as the box `reach` voxels around its centre along each index axis (trilinear samples
 * reach 1 voxel), projected with each axis' own spacing: an anisotropic volume is not padded by its coarsest axis.
 * The camera looks at the middle of the voxels' extent along its own axes (right, up, view). Parallel: the farthest
 * voxel lands at kFramingFill * zoom of the half-image on the limiting side, whatever the view (a box aligned with
 * the volume's axes, seen obliquely, projects up to sqrt 3 times wider than a round object inside it).
 * Perspective (view angle 30 degrees): the distance is the smallest at which every voxel is within kFramingFill *
 * zoom of the half-angle, D = max over voxels of (t + a / (kFramingFill * zoom * tan 15 deg)), with a its offset
 * across and t towards the camera; inside the volume's bounding sphere it stays outside and narrows the angle, as
 * FramingCamera. Throws obscura::Error when no voxel is set or the size is not the voxel count, and as
 * FramingCamera for the direction, aspect and zoom. */
Camera
FramingCameraOnVoxels(const VolumeGeometry & geometry, const std::vector<std::uint8_t> & mask,
                      const glm::dvec3 & direction, bool parallel, double aspect = 1.0, double zoom = 1.0,
                      double reach = 0.0);

/** \brief The camera that makes what `camera` drew in `extent` (normalised image coordinates, as ImageExtent, e.g.
 * the box of a preview render's opaque pixels) fill kFramingFill * zoom of the half-image on its limiting side,
 * centred. Framing on voxels bounds every sample a voxel can reach; a translucent object draws less than that
 * (near its silhouette the rays cross too little of it to show), and this tightens the frame to what is drawn.
 * Parallel: pans by the extent's centre and scales parallelScale by max(half-width, half-height) / fill, exact.
 * Perspective: turns to look at the extent's centre from the same position and narrows the view angle by the same
 * ratio of tangents, exact at the centre and to first order in the extent's angular offset.
 * Returns `camera` unchanged when the extent is empty, already touches an image edge (what lies beyond it is
 * unknown) or would have to grow. */
/** The extent (normalised image coordinates, pixel edges, row 0 at the top as the renderer writes it) of the
 * pixels of a width x height RGBA image whose alpha is at least `alpha`; empty (min > max) when none is. */
ImageExtent
OpaqueExtent(const std::vector<float> & rgba, int width, int height, float alpha);

Camera
ReframeOnImageExtent(const Camera & camera, const ImageExtent & extent, double aspect, double zoom = 1.0);

/// A pixel at least this opaque shows the object: what a render's span is measured on and framing tightens onto.
constexpr float kDrawnAlpha = 0.05f;

/** \brief `camera` tightened onto what `renderer` draws with `settings` from it: a preview at a quarter of the
 * size (at least 96 pixels across, at most the full size) finds the pixels at least kDrawnAlpha opaque, grown by
 * one preview pixel each way, and ReframeOnImageExtent() fills kFramingFill * zoom with them. */
Camera
TightenedOnDrawing(const VolumeRenderer & renderer, const Camera & camera, const RenderSettings & settings,
                   double zoom = 1.0);

/** objectSpan of PictureMeasures: the larger side of the box of the pixels at least kDrawnAlpha opaque over the
 * image's smaller side; 0 when no pixel is. */
double
ObjectSpan(const std::vector<float> & rgba, int width, int height);

/** \brief What a render's picture shows of its object, the figures the study corpus holds to its bars:
 * objectSpan, the larger side of the box of the pixels at least kDrawnAlpha opaque over the image's smaller side
 * (what the framing aims at); with the render's focus measures, objectLuminance (ShownLuminance) and objectOpacity
 * (MeanOpacity) over the object's silhouette. Each is left out where it has no pixels. */
NamedResults
PictureMeasures(const std::vector<float> & rgba, int width, int height, const FocusMeasures * measures,
                const glm::dvec3 & background);
} // namespace obscura
#endif
