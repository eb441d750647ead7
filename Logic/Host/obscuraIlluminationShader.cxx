// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraIlluminationShader.h"
#include "obscuraAmbientMode.h"
#include <sstream>

namespace obscura::host
{
namespace
{
/** "obscura_ambientMode == <mode>" in the shader: the uniform holds the property's int. */
std::string
AmbientModeIs(kernels::AmbientMode mode)
{
  return "obscura_ambientMode == " + std::to_string(static_cast<int>(mode));
}
} // namespace

/** The GLSL that goes where the mapper declares its opacity function (before the lighting): Obscura's samplers and
 * uniforms, the per-ray cutaway and the opacity wrapper. The mapper's own function is renamed
 * obscuraHostOpacity by a replacement after its code is in. */
std::string
OpacityDeclarations(const bool present[TextureCount])
{
  std::ostringstream s;
  s << "//VTK::ComputeOpacity::Dec\n"
       "// Obscura's illumination volumes (vtkObscuraVolumeIllumination).\n"
       "uniform vec3 obscura_dims;\n"
       "uniform int obscura_ambientOn, obscura_ambientMode, obscura_ambientComponents;\n"
       "uniform float obscura_ambientWeight, obscura_ambientIntensity, obscura_ambientLow, obscura_ambientHigh;\n"
       "uniform int obscura_opacityOn; uniform float obscura_opacityWeight, obscura_unitDistance;\n"
       "uniform int obscura_offsetOn; uniform float obscura_offsetScale;\n"
       "uniform int obscura_segmentsOn, obscura_cutawayOn, obscura_measures;\n"
       "uniform float obscura_contextOpacity, obscura_marginMm;\n"
       "uniform int obscura_parallel; uniform vec3 obscura_towardCamera;\n";
  for (int t = 0; t < TextureCount; ++t)
    if (present[t])
      s << "uniform sampler3D " << kSamplers[t] << ";\n";
  s << "float obscuraHostOpacity(vec4 scalar);\n"
       "float obscura_inFocus = 0.0;\n"
       "bool obscura_rayReady = false;\n"
       "float obscura_cutT = -1.0, obscura_cutFloor = 0.0, obscura_hit = 0.0;\n";
  if (present[FocusTexture])
    s << "bool obscuraFocusVoxel(vec3 p)\n"
         "{\n"
         "  return texture3D(obscura_focus, (floor(p * obscura_dims) + 0.5) / obscura_dims).r > 0.5;\n"
         "}\n"
         "// The cut of this ray (ObscuraRender's FocusCutaway, in 3D): where the ray first samples the focus, the\n"
         "// context in front may keep contextOpacity; a ray that misses it keeps a limit rising smoothly to 1 with\n"
         "// its closest distance to the focus over the margin, in front of that closest point.\n"
         "void obscuraPrepareCut()\n"
         "{\n"
         "  obscura_rayReady = true;\n"
         "  vec3 p = g_dataPos;\n"
         "  float dmin = 1.0e30, kmin = 0.0, entry = -1.0;\n"
         "  for (float k = 0.0; k <= g_terminatePointMax + 0.5; k += 1.0)\n"
         "  {\n"
         "    if (any(lessThan(p, in_texMin[0])) || any(greaterThan(p, in_texMax[0]))) break;\n"
         "    if (obscuraFocusVoxel(p)) { entry = k; break; }\n"
         "    float d = texture3D(obscura_focus, p).g;\n"
         "    if (d < dmin) { dmin = d; kmin = k; }\n"
         "    p += g_dirStep;\n"
         "  }\n"
         "  if (entry >= 0.0) { obscura_cutT = entry; obscura_cutFloor = 1.0 - obscura_contextOpacity; obscura_hit = "
         "1.0; }\n"
         "  else\n"
         "  {\n"
         "    float x = obscura_marginMm > 0.0 ? clamp(dmin / obscura_marginMm, 0.0, 1.0) : 1.0;\n"
         "    float limit = obscura_contextOpacity + (1.0 - obscura_contextOpacity) * x * x * (3.0 - 2.0 * x);\n"
         "    obscura_cutT = kmin; obscura_cutFloor = 1.0 - limit;\n"
         "  }\n"
         "}\n";
  s << "float computeOpacity(vec4 s)\n"
       "{\n"
       "  float a = obscuraHostOpacity(s);\n";
  if (present[OpacityTexture])
    s << "  if (obscura_opacityOn != 0 && a > 0.0)\n"
         "  {\n"
         "    // The table holds the opacity of one sample step; the factor scales the opacity per unit distance.\n"
         "    float ratio = in_sampleDistance / obscura_unitDistance;\n"
         "    float m = 1.0 - obscura_opacityWeight + obscura_opacityWeight * texture3D(obscura_opacity, "
         "g_dataPos).r;\n"
         "    float perUnit = a >= 1.0 ? 1.0 : 1.0 - pow(1.0 - a, 1.0 / ratio);\n"
         "    float modulated = clamp(perUnit * max(m, 0.0), 0.0, 1.0);\n"
         "    a = modulated >= 1.0 ? 1.0 : 1.0 - pow(1.0 - modulated, ratio);\n"
         "  }\n";
  if (present[FocusTexture])
    s << "  obscura_inFocus = 0.0;\n"
         "  if (obscura_segmentsOn != 0)\n"
         "  {\n"
         "    obscura_inFocus = obscuraFocusVoxel(g_dataPos) ? 1.0 : 0.0;\n"
         "    if (!obscura_rayReady) obscuraPrepareCut();\n"
         "    float T = 1.0 - g_fragColor.a;\n"
         "    // The context share 1 - w of a sample is thinned (w: kernels::FocusShare of the interpolated map).\n"
         "    float w = clamp(2.0 * texture3D(obscura_focus, g_dataPos).r - 1.0, 0.0, 1.0);\n"
         "    if (obscura_cutawayOn != 0 && w < 1.0 && g_currentT < obscura_cutT && T * (1.0 - a) < obscura_cutFloor)\n"
         "      a = w * a + (1.0 - w) * (T > obscura_cutFloor ? 1.0 - obscura_cutFloor / T : 0.0);\n"
         "  }\n";
  s << "  return a;\n"
       "}\n";
  return s.str();
}

/** The lighting (replacing the mapper's): Obscura's renderer's shading (VolumeRenderer::Render) with the host's
 * coefficients: two-sided Blinn-Phong under a headlight, the ambient volume in the chosen mode, the colour offset. */
std::string
LightingDeclaration(const bool present[TextureCount], bool shade)
{
  std::ostringstream s;
  s << "vec4 computeLighting(vec4 color, int component, float label)\n"
       "{\n"
       "  vec3 c = color.rgb;\n";
  if (present[SegmentColourTexture])
    s << "  if (obscura_segmentsOn != 0) c = texture3D(obscura_segmentColour, g_dataPos).rgb;\n";
  if (present[FocusTexture])
    s << "  if (obscura_measures != 0) return vec4(obscura_inFocus, 1.0, obscura_hit, color.a);\n";
  s << "  vec3 A = vec3(1.0);\n"
       "  bool ambient = false;\n";
  if (present[AmbientTexture])
    s << "  if (obscura_ambientOn != 0)\n"
         "  {\n"
         "    ambient = true;\n"
         "    vec4 t = texture3D(obscura_ambient, g_dataPos);\n"
         "    A = obscura_ambientComponents == 3 ? t.rgb : vec3(t.r);\n"
         "    A = mix(A, vec3(0.0), vec3(lessThan(A, vec3(obscura_ambientLow))));\n"
         "    A = mix(A, vec3(1.0), vec3(greaterThan(A, vec3(obscura_ambientHigh))));\n"
         "  }\n";
  s << "  vec3 lit;\n";
  if (shade)
    s << "  if (ambient && " << AmbientModeIs(kernels::AmbientMode::Only)
      << ") lit = obscura_ambientIntensity * A * c;\n"
         "  else\n"
         "  {\n"
         "    vec3 n = computeGradient(g_dataPos, component, in_volume[0], 0).xyz;\n"
         "    float len = length(n);\n"
         "    // The headlight: along the view for a parallel camera (Obscura's), from the eye for a perspective one.\n"
         "    vec3 l = obscura_parallel != 0\n"
         "               ? normalize((in_inverseVolumeMatrix[0] * vec4(obscura_towardCamera, 0.0)).xyz)\n"
         "               : normalize(g_eyePosObj.xyz - ip_vertexPos);\n"
         "    float nl = len > 0.0 ? abs(dot(n / len, l)) : 0.0;\n"
         "    vec3 diffuse = in_diffuse[component].x * nl * c;\n"
         "    vec3 specular = vec3(in_specular[component].x * pow(nl, in_shininess[component]));\n"
         "    float ka = in_ambient[component].x;\n"
         "    if (ambient && "
      << AmbientModeIs(kernels::AmbientMode::Additive)
      << ")\n"
         "      lit = (1.0 - obscura_ambientWeight) * (diffuse + specular) +\n"
         "            obscura_ambientWeight * obscura_ambientIntensity * A * c;\n"
         "    else if (ambient && "
      << AmbientModeIs(kernels::AmbientMode::Obscurance)
      << ") lit = (diffuse + specular) * A;\n"
         "    else lit = ka * A * c + diffuse + specular;\n"
         "  }\n";
  else
    s << "  lit = ambient ? obscura_ambientIntensity * A * c : c;\n";
  if (present[OffsetTexture])
    s << "  if (obscura_offsetOn != 0)\n"
         "    lit = max(lit + vec3(obscura_offsetScale * texture3D(obscura_offset, g_dataPos).r), vec3(0.0));\n";
  s << "  return vec4(lit, color.a);\n"
       "}\n";
  return s.str();
}
} // namespace obscura::host
