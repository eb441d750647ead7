// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraTurntable_h
#define obscuraTurntable_h
#include "obscuraVolumeRenderer.h"
#include <cstdint>
#include <functional>
#include <vector>

namespace obscura
{
/** \brief The upright cylinder that holds an object at every angle of a turntable: its axis (through `centre`,
 * along the unit `axis`), its radius and its extent along the axis from `centre`, all in mm. */
struct TurntableCylinder
{
  glm::dvec3 centre{ 0.0 }, axis{ 0.0, 0.0, 1.0 };
  double     radius = 0.0, below = 0.0, above = 0.0;
};

/** The cylinder about the line along `axis` through the middle of the voxels where `mask` is set (one byte per
 * voxel, buffer order), holding each such voxel grown by `padding` mm. Throws obscura::Error when no voxel is set,
 * the mask's size is not the voxel count or the axis is not a unit vector. */
TurntableCylinder
ObjectCylinder(const VolumeGeometry & geometry, const std::vector<std::uint8_t> & mask, const glm::dvec3 & axis,
               double padding);

/** \brief The first frame's camera: looking from `direction` at the cylinder's middle, as tight as the view allows
 * with the whole cylinder in view, which holds the object at every turn, so one scale serves every frame (the
 * object turns without the zoom pumping). The rules are FramingCameraOnVoxels' applied to the cylinder's rims
 * (sampled every 5 degrees): parallel, the farthest rim point lands at kFramingFill * zoom of the half-image;
 * perspective, 30 degrees and the nearest distance that holds the rims, kept outside the volume's bounding sphere
 * (the view angle narrows instead). View-up as Camera::LookingAt. */
Camera
TurntableCamera(const VolumeGeometry & geometry, const TurntableCylinder & cylinder, const glm::dvec3 & direction,
                bool parallel, double aspect = 1.0, double zoom = 1.0);

/** \brief `camera` turned by `radians` about the line through `centre` along the unit `axis` (right-handed: counter-
 * clockwise seen from the axis' tip): its position, focal point and view-up, with its projection unchanged. */
Camera
TurnedCamera(const Camera & camera, const glm::dvec3 & centre, const glm::dvec3 & axis, double radians);

/** \brief `start` tightened onto what the turntable draws: `previews` renders at a quarter of the size (as
 * TightenedOnDrawing's) at angles evenly around the turn, the union of the pixels they draw at least kDrawnAlpha
 * opaque, made symmetric about the image's middle column (where the turning axis projects, since the start camera
 * looks at a point of it), then ReframeOnImageExtent(). The cylinder of TurntableCamera bounds every sample a
 * voxel can reach at every angle; a translucent object draws less (a turntable frame may fill a third less of the image
 * than a still), and one scale must still hold every frame, hence the union. Only the horizontal extent
 * is made symmetric, so the camera moves within the plane of the axis and the turn stays centred. Throws
 * obscura::Error for fewer than two previews. */
Camera
TightenedTurntable(const VolumeRenderer & renderer, const Camera & start, const glm::dvec3 & centre,
                   const glm::dvec3 & axis, const RenderSettings & settings, double zoom = 1.0, int previews = 12);

/** \brief Renders a turntable: `frames` images with `renderer` as it is set up (volume, classification, gradient and
 * every hook computed once by the caller), frame k from `start` turned by 2 pi k / frames about the line through
 * `centre` along `axis`, so frame 0 is the start view and the last frame leads back to it. Each image goes to
 * `frame(k, rgba)` in order, as VolumeRenderer::Render gives it; frames are rendered one after another, each
 * threaded over its pixels (or by the renderer's device, VolumeRenderer::SetDevice, with the volume uploaded once
 * for all frames), so the images are the same for any thread count. Throws obscura::Error for fewer than
 * two frames. */
void
RenderTurntable(const VolumeRenderer & renderer, const Camera & start, const glm::dvec3 & centre,
                const glm::dvec3 & axis, int frames, const RenderSettings & settings,
                const std::function<void(int k, const std::vector<float> & rgba)> & frame);
} // namespace obscura
#endif
