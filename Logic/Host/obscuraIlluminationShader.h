// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraIlluminationShader_h
#define obscuraIlluminationShader_h
/** \file
 * \brief The GLSL vtkObscuraVolumeIllumination puts into VTK's volume mapper: its samplers and uniforms, the
 * opacity wrapper (modulation, cutaway) and the lighting of obscura::VolumeRenderer (thesis eqs. 3.6, 3.7, 5.5).
 * \sa vtkObscuraVolumeIllumination */
#include <string>

namespace obscura::host
{
/** The effect volumes, each a 3D texture bound to its sampler. */
enum Texture
{
  AmbientTexture, ///< RGBA bytes: the ambient term, one value replicated or the three of colour bleeding
  OpacityTexture,
  OffsetTexture,
  SegmentColourTexture, ///< RGBA bytes: the focus colours and the context's grey (FocusColorModulation), interpolated
  FocusTexture,         ///< R: 1 on focus voxels (read at texel centres: the nearest-voxel rule), G: mm to the focus
  TextureCount
};
inline constexpr const char * kSamplers[TextureCount] = { "obscura_ambient",
                                                          "obscura_opacity",
                                                          "obscura_offset",
                                                          "obscura_segmentColour",
                                                          "obscura_focus" };

/** The GLSL that goes where the mapper declares its opacity function, for the textures \a present. */
std::string
OpacityDeclarations(const bool present[TextureCount]);

/** The lighting function that replaces the mapper's; \a shade: Blinn-Phong, else the unshaded colour. */
std::string
LightingDeclaration(const bool present[TextureCount], bool shade);
} // namespace obscura::host
#endif
