// SPDX-License-Identifier: BSD-3-Clause
#include "vtkObscuraVolumeIllumination.h"
#include "obscuraHostFailure.h"
#include "obscuraError.h"
#include "obscuraFocusContextColors.h"
#include "obscuraImageTypes.h"
#include "obscuraSegmentation.h"
#include "obscuraVTKConversions.h"
#include <itkSignedMaurerDistanceMapImageFilter.h>
#include <vtkAlgorithm.h>
#include <vtkCallbackCommand.h>
#include <vtkCamera.h>
#include <vtkCommand.h>
#include <vtkDataArray.h>
#include <vtkImageData.h>
#include <vtkObjectFactory.h>
#include <vtkOpenGLGPUVolumeRayCastMapper.h>
#include <vtkInformation.h>
#include <vtkInformationObjectBaseVectorKey.h>
#include <vtkOpenGLRenderPass.h>
#include <vtkOpenGLRenderWindow.h>
#include <vtkPointData.h>
#include <vtkRenderer.h>
#include <vtkShaderProgram.h>
#include <vtkShaderProperty.h>
#include <vtkSmartPointer.h>
#include <vtkTextureObject.h>
#include <vtkVolume.h>
#include <vtkVolumeProperty.h>
#include <vtkWeakPointer.h>
#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <map>
#include <sstream>

vtkStandardNewMacro(vtkObscuraVolumeIllumination);

namespace
{
enum Texture
{
  AmbientTexture, ///< RGBA bytes: the ambient term, one value replicated or the three of colour bleeding
  OpacityTexture,
  OffsetTexture,
  SegmentColourTexture, ///< RGBA bytes: the focus colours and the context's grey (FocusColorModulation), interpolated
  FocusTexture,         ///< R: 1 on focus voxels (read at texel centres: the nearest-voxel rule), G: mm to the focus
  TextureCount
};
const char * const kSamplers[TextureCount] = { "obscura_ambient",
                                               "obscura_opacity",
                                               "obscura_offset",
                                               "obscura_segmentColour",
                                               "obscura_focus" };

/** One effect volume: its voxels in texture layout (x fastest, as vtkImageData) and its texture once uploaded. */
struct EffectTexture
{
  std::vector<float>                values; ///< float effects
  std::vector<unsigned char>        bytes;  ///< RGBA bytes: the ambient and the segment colours
  int                               components = 0;
  bool                              uploadPending = false;
  vtkSmartPointer<vtkTextureObject> texture;
  bool
  Present() const
  {
    return this->components > 0;
  }
};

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
    s << "  if (ambient && obscura_ambientMode == 2) lit = obscura_ambientIntensity * A * c;\n"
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
         "    if (ambient && obscura_ambientMode == 1)\n"
         "      lit = (1.0 - obscura_ambientWeight) * (diffuse + specular) +\n"
         "            obscura_ambientWeight * obscura_ambientIntensity * A * c;\n"
         "    else if (ambient && obscura_ambientMode == 3) lit = (diffuse + specular) * A;\n"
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

} // namespace

namespace
{
/** The hook that sets Obscura's uniforms on the program the mapper draws with, every frame. VTK 9.1's volume mapper
 * fires UpdateShaderEvent only on frames that reuse a program, never on the frame that builds one, but calls every
 * render pass in the volume's RenderPasses() key on each; without the uniforms a new program's samplers all read
 * unit 0 and the draw fails. Draws nothing itself. */
class IlluminationUniformsPass : public vtkOpenGLRenderPass
{
public:
  static IlluminationUniformsPass *
  New()
  {
    auto * pass = new IlluminationUniformsPass;
    pass->InitializeObjectBase();
    return pass;
  }
  vtkTypeMacro(IlluminationUniformsPass, vtkOpenGLRenderPass);
  void
  Render(const vtkRenderState *) override
  {}
  bool
  SetShaderParameters(vtkShaderProgram * program, vtkAbstractMapper *, vtkProp *, vtkOpenGLVertexArrayObject *) override
  {
    if (this->Update)
      this->Update(program);
    return true;
  }
  std::function<void(vtkShaderProgram *)> Update;

protected:
  IlluminationUniformsPass() { this->SetActiveDrawBuffers(1); } // the mapper's one colour attachment
};
} // namespace

struct vtkObscuraVolumeIllumination::Internals
{
  vtkWeakPointer<vtkRenderer>                     renderer;
  vtkWeakPointer<vtkVolume>                       volume;
  vtkWeakPointer<vtkOpenGLGPUVolumeRayCastMapper> mapper;
  vtkWeakPointer<vtkOpenGLRenderWindow>           window; ///< where the textures live
  unsigned long                                   startTag = 0, endTag = 0;
  vtkSmartPointer<IlluminationUniformsPass>       pass;
  std::array<EffectTexture, TextureCount>         textures;
  std::map<int, std::array<double, 3>>            segmentColours;
  std::array<int, 3>                              dims{ 0, 0, 0 };
  int                                             uploads = 0, shaderBuilds = 0;
  void *                                          lastProgram = nullptr;
  std::string                                     installedKey; ///< which replacements are installed
  std::string                                     lastError;

  vtkImageData *
  Input() const
  {
    if (!this->mapper)
      return nullptr;
    if (this->mapper->GetInputAlgorithm())
      this->mapper->GetInputAlgorithm()->Update();
    return vtkImageData::SafeDownCast(this->mapper->GetInput());
  }
};

vtkObscuraVolumeIllumination::vtkObscuraVolumeIllumination()
  : Internal(new Internals)
{}

vtkObscuraVolumeIllumination::~vtkObscuraVolumeIllumination()
{
  this->Detach();
}

void
vtkObscuraVolumeIllumination::PrintSelf(ostream & os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  const Internals & in = *this->Internal;
  os << indent << "Volume: " << (in.volume ? "attached" : "(none)") << "\n";
  for (int t = 0; t < TextureCount; ++t)
    os << indent << kSamplers[t] << ": " << (in.textures[t].Present() ? "set" : "(none)") << "\n";
  os << indent << "AmbientEnabled: " << this->AmbientEnabled << " mode " << this->AmbientMode << " weight "
     << this->AmbientWeight << " intensity " << this->AmbientIntensity << " low " << this->AmbientLow << " high "
     << this->AmbientHigh << "\n";
  os << indent << "OpacityModulationEnabled: " << this->OpacityModulationEnabled << " weight "
     << this->OpacityModulationWeight << "\n";
  os << indent << "ColorOffsetEnabled: " << this->ColorOffsetEnabled << " scale " << this->ColorOffsetScale << "\n";
  os << indent << "SegmentFocusEnabled: " << this->SegmentFocusEnabled << " cutaway " << this->CutawayEnabled
     << " contextOpacity " << this->ContextOpacity << " margin " << this->CutawayMargin << "\n";
  os << indent << "Uploads: " << in.uploads << ", shader builds: " << in.shaderBuilds << "\n";
}

bool
vtkObscuraVolumeIllumination::Fail(const std::string & message)
{
  this->Internal->lastError = message;
  this->InvokeEvent(vtkCommand::ErrorEvent, const_cast<char *>(this->Internal->lastError.c_str()));
  return false;
}

std::string
vtkObscuraVolumeIllumination::GetLastErrorMessage() const
{
  return this->Internal->lastError;
}
int
vtkObscuraVolumeIllumination::GetNumberOfUploads() const
{
  return this->Internal->uploads;
}
int
vtkObscuraVolumeIllumination::GetNumberOfShaderBuilds() const
{
  return this->Internal->shaderBuilds;
}

bool
vtkObscuraVolumeIllumination::Attach(vtkRenderer * renderer, vtkVolume * volume)
{
  this->Detach();
  Internals & in = *this->Internal;
  in.lastError.clear();
  if (!renderer || !volume)
    return true;
  auto * mapper = vtkOpenGLGPUVolumeRayCastMapper::SafeDownCast(volume->GetMapper());
  if (!mapper)
    return this->Fail("volume: not rendered by vtkOpenGLGPUVolumeRayCastMapper (vtkGPUVolumeRayCastMapper's OpenGL "
                      "implementation)");
  in.mapper = mapper;
  vtkImageData * input = in.Input();
  if (!input || input->GetNumberOfPoints() == 0)
  {
    in.mapper = nullptr;
    return this->Fail("volume: its mapper has no input image");
  }
  input->GetDimensions(in.dims.data());
  in.renderer = renderer;
  in.volume = volume;
  auto observe = [this, mapper](unsigned long event, void (*call)(vtkObject *, unsigned long, void *, void *)) {
    vtkNew<vtkCallbackCommand> command;
    command->SetClientData(this);
    command->SetCallback(call);
    return mapper->AddObserver(event, command);
  };
  in.startTag = observe(vtkCommand::VolumeMapperRenderStartEvent, [](vtkObject *, unsigned long, void * self, void *) {
    static_cast<vtkObscuraVolumeIllumination *>(self)->OnRenderStart();
  });
  in.pass = vtkSmartPointer<IlluminationUniformsPass>::New();
  in.pass->Update = [this](vtkShaderProgram * program) { this->OnUpdateShader(program); };
  if (!volume->GetPropertyKeys())
  {
    vtkNew<vtkInformation> keys;
    volume->SetPropertyKeys(keys);
  }
  volume->GetPropertyKeys()->Append(vtkOpenGLRenderPass::RenderPasses(), in.pass);
  in.endTag = observe(vtkCommand::VolumeMapperRenderEndEvent, [](vtkObject *, unsigned long, void * self, void *) {
    static_cast<vtkObscuraVolumeIllumination *>(self)->OnRenderEnd();
  });
  for (EffectTexture & t : in.textures)
    t.uploadPending = t.Present();
  this->UpdateReplacements();
  return true;
}

void
vtkObscuraVolumeIllumination::Detach()
{
  Internals & in = *this->Internal;
  if (in.mapper)
  {
    in.mapper->RemoveObserver(in.startTag);
    in.mapper->RemoveObserver(in.endTag);
  }
  if (in.volume && in.pass && in.volume->GetPropertyKeys())
    in.volume->GetPropertyKeys()->Remove(vtkOpenGLRenderPass::RenderPasses(), in.pass);
  if (in.pass)
    in.pass->Update = nullptr;
  in.pass = nullptr;
  if (in.volume && !in.installedKey.empty())
  {
    vtkShaderProperty * sp = in.volume->GetShaderProperty();
    sp->ClearFragmentShaderReplacement("//VTK::ComputeOpacity::Dec", true);
    sp->ClearFragmentShaderReplacement("//VTK::ComputeLighting::Dec", true);
    sp->ClearFragmentShaderReplacement("float computeOpacity(vec4 scalar)", false);
  }
  for (EffectTexture & t : in.textures)
  {
    if (t.texture && in.window)
      t.texture->ReleaseGraphicsResources(in.window);
    t.texture = nullptr;
  }
  in.installedKey.clear();
  in.mapper = nullptr;
  in.volume = nullptr;
  in.renderer = nullptr;
  in.window = nullptr;
}

bool
vtkObscuraVolumeIllumination::SetEffectVolume(int which, vtkImageData * image)
{
  Internals & in = *this->Internal;
  in.lastError.clear();
  EffectTexture & t = in.textures[which];
  const char *    name = which == AmbientTexture   ? "ambient volume"
                         : which == OpacityTexture ? "opacity modulation volume"
                                                   : "colour offset volume";
  if (!image)
  {
    t = EffectTexture();
    this->UpdateReplacements();
    this->Modified();
    return true;
  }
  if (!in.mapper)
    return this->Fail(std::string(name) + ": attach a volume first");
  int dims[3];
  image->GetDimensions(dims);
  if (dims[0] != in.dims[0] || dims[1] != in.dims[1] || dims[2] != in.dims[2])
    return this->Fail(std::string(name) + ": " + std::to_string(dims[0]) + "x" + std::to_string(dims[1]) + "x" +
                      std::to_string(dims[2]) + " voxels, not the volume's " + std::to_string(in.dims[0]) + "x" +
                      std::to_string(in.dims[1]) + "x" + std::to_string(in.dims[2]));
  vtkDataArray * scalars = image->GetPointData() ? image->GetPointData()->GetScalars() : nullptr;
  const int      components = scalars ? scalars->GetNumberOfComponents() : 0;
  if (components != 1 && !(which == AmbientTexture && components == 3))
    return this->Fail(std::string(name) + ": " + std::to_string(components) + " components; " +
                      (which == AmbientTexture ? "1 or 3 (colour bleeding)" : "1") + " needed");
  // Read into a new texture: a failure leaves the effect as it was.
  EffectTexture read;
  read.components = components;
  read.values.resize(std::size_t(scalars->GetNumberOfTuples()) * components);
  for (vtkIdType i = 0; i < scalars->GetNumberOfTuples(); ++i)
    for (int c = 0; c < components; ++c)
    {
      const double v = scalars->GetComponent(i, c);
      if (!std::isfinite(v))
        return this->Fail(std::string(name) + ": voxel " + std::to_string(i) + " is not a finite number");
      read.values[std::size_t(i) * components + c] = float(v);
    }
  if (which == AmbientTexture)
  {
    // RGBA bytes: an ambient term lies in [0, 1], and 8-bit texels are the cheapest a software renderer samples.
    read.bytes.assign(4 * std::size_t(scalars->GetNumberOfTuples()), 255);
    for (std::size_t i = 0; i < std::size_t(scalars->GetNumberOfTuples()); ++i)
      for (int ch = 0; ch < 3; ++ch)
        read.bytes[4 * i + ch] = static_cast<unsigned char>(
          std::lround(std::clamp(read.values[i * components + (components == 3 ? ch : 0)], 0.0f, 1.0f) * 255.0f));
    read.values.clear();
  }
  read.uploadPending = true;
  read.texture = t.texture; // released when replaced at the next upload
  t = std::move(read);
  if (which == AmbientTexture)
    this->AmbientEnabled = true;
  if (which == OpacityTexture)
    this->OpacityModulationEnabled = true;
  if (which == OffsetTexture)
    this->ColorOffsetEnabled = true;
  this->UpdateReplacements();
  this->Modified();
  return true;
}

bool
vtkObscuraVolumeIllumination::SetAmbientVolume(vtkImageData * ambient)
{
  return this->SetEffectVolume(AmbientTexture, ambient);
}
bool
vtkObscuraVolumeIllumination::SetOpacityModulationVolume(vtkImageData * factor)
{
  return this->SetEffectVolume(OpacityTexture, factor);
}
bool
vtkObscuraVolumeIllumination::SetColorOffsetVolume(vtkImageData * offset)
{
  return this->SetEffectVolume(OffsetTexture, offset);
}

void
vtkObscuraVolumeIllumination::SetSegmentColor(int label, double r, double g, double b)
{
  this->Internal->segmentColours[label] = { std::clamp(r, 0.0, 1.0), std::clamp(g, 0.0, 1.0), std::clamp(b, 0.0, 1.0) };
  this->Modified();
}

bool
vtkObscuraVolumeIllumination::SetSegmentation(vtkImageData * labels, const std::vector<int> & focusLabels)
{
  Internals & in = *this->Internal;
  in.lastError.clear();
  EffectTexture & colours = in.textures[SegmentColourTexture];
  EffectTexture & focus = in.textures[FocusTexture];
  if (!labels)
  {
    colours = EffectTexture();
    focus = EffectTexture();
    this->UpdateReplacements();
    this->Modified();
    return true;
  }
  if (!in.mapper)
    return this->Fail("label map: attach a volume first");
  // Built aside: a failure leaves the focus as it was.
  EffectTexture     newColours, newFocus;
  const std::string failure = obscura::FailureOf([&] {
    using namespace obscura;
    const VolumeType::Pointer   volume = FromVTKImage(in.Input(), "volume");
    const LabelMapType::Pointer map = LabelMapFromVTKImage(labels, "label map");
    if (map->GetLargestPossibleRegion().GetSize() != volume->GetLargestPossibleRegion().GetSize())
      throw Error("label map", "is not on the volume's voxel grid");
    const unsigned short * l = map->GetBufferPointer();
    const std::size_t      n = map->GetLargestPossibleRegion().GetNumberOfPixels();
    std::vector<int>       selection = focusLabels;
    if (selection.empty())
    {
      std::vector<bool> seen(65536, false);
      for (std::size_t i = 0; i < n; ++i)
        seen[l[i]] = true;
      for (int v = 1; v < 65536; ++v)
        if (seen[v])
          selection.push_back(v);
    }
    // Each focus segment's colour: the caller's, else the palette's in selection order (as ObscuraRender without
    // a colour table).
    const auto &         palette = CategoricalPalette();
    std::vector<Segment> segments;
    for (std::size_t k = 0; k < selection.size(); ++k)
    {
      if (selection[k] <= 0 || selection[k] > 65535)
        throw Error("label map", "focus label " + std::to_string(selection[k]) + " is not a label value");
      Segment s;
      s.label = static_cast<unsigned short>(selection[k]);
      s.name = std::to_string(selection[k]);
      const auto given = in.segmentColours.find(selection[k]);
      s.color = given != in.segmentColours.end() ? given->second : palette[k % palette.size()];
      segments.push_back(s);
    }
    const float * v = volume->GetBufferPointer();
    const auto [lo, hi] = std::minmax_element(v, v + n);
    const RGBVolumeType::Pointer rgb =
      FocusColorModulation(volume, map, segments, IntensityAxis::Uniform(*lo, *hi > *lo ? *hi : *lo + 1.0, 256));
    const float * c = reinterpret_cast<const float *>(rgb->GetBufferPointer());
    // RGBA bytes (alpha unused): four-byte texels keep every row aligned for the upload.
    newColours.bytes.assign(4 * n, 255);
    for (std::size_t i = 0; i < n; ++i)
      for (int ch = 0; ch < 3; ++ch)
        newColours.bytes[4 * i + ch] =
          static_cast<unsigned char>(std::lround(std::clamp(c[3 * i + ch], 0.0f, 1.0f) * 255.0f));
    newColours.components = 4;
    newColours.uploadPending = true;

    // The focus voxels and, around them, the distance (mm) to the nearest one: the cutaway's margin.
    std::vector<bool> inFocus(65536, false);
    for (int s : selection)
      inFocus[s] = true;
    using MaskType = itk::Image<unsigned char, 3>;
    auto mask = MaskType::New();
    mask->CopyInformation(map);
    mask->SetRegions(map->GetLargestPossibleRegion());
    mask->Allocate();
    for (std::size_t i = 0; i < n; ++i)
      mask->GetBufferPointer()[i] = inFocus[l[i]] ? 1 : 0;
    using DistanceType = itk::Image<float, 3>;
    auto distance = itk::SignedMaurerDistanceMapImageFilter<MaskType, DistanceType>::New();
    distance->SetInput(mask);
    distance->SetUseImageSpacing(true);
    distance->SetSquaredDistance(false);
    distance->SetInsideIsPositive(false);
    distance->Update();
    const float * d = distance->GetOutput()->GetBufferPointer();
    newFocus.values.resize(2 * n);
    for (std::size_t i = 0; i < n; ++i)
    {
      newFocus.values[2 * i] = mask->GetBufferPointer()[i] ? 1.0f : 0.0f;
      newFocus.values[2 * i + 1] = mask->GetBufferPointer()[i] ? 0.0f : std::max(d[i], 0.0f);
    }
    newFocus.components = 2;
    newFocus.uploadPending = true;
  });
  if (!failure.empty())
    return this->Fail(failure);
  colours = std::move(newColours);
  focus = std::move(newFocus);
  this->SegmentFocusEnabled = true;
  this->UpdateReplacements();
  this->Modified();
  return true;
}

void
vtkObscuraVolumeIllumination::UpdateReplacements()
{
  Internals & in = *this->Internal;
  if (!in.volume)
    return;
  // A host that gives the mapper another grid leaves the volumes nowhere to lie: they are dropped, once, loudly.
  if (vtkImageData * input = in.mapper ? vtkImageData::SafeDownCast(in.mapper->GetInput()) : nullptr)
  {
    std::array<int, 3> dims;
    input->GetDimensions(dims.data());
    if (dims != in.dims)
    {
      const bool had =
        std::any_of(in.textures.begin(), in.textures.end(), [](const EffectTexture & t) { return t.Present(); });
      for (EffectTexture & t : in.textures)
        t = EffectTexture();
      in.dims = dims;
      if (had)
        this->Fail("volume: the mapper's input is now " + std::to_string(dims[0]) + "x" + std::to_string(dims[1]) +
                   "x" + std::to_string(dims[2]) + " voxels; the effect volumes were dropped, set them again");
    }
  }
  bool present[TextureCount];
  for (int t = 0; t < TextureCount; ++t)
    present[t] = in.textures[t].Present();
  const bool  shade = in.volume->GetProperty() && in.volume->GetProperty()->GetShade();
  std::string key = shade ? "shade" : "flat";
  for (int t = 0; t < TextureCount; ++t)
    key += present[t] ? "1" : "0";
  if (key == in.installedKey)
    return; // the shader stays as it is: a switch or a weight is a uniform
  vtkShaderProperty * sp = in.volume->GetShaderProperty();
  sp->AddFragmentShaderReplacement("//VTK::ComputeOpacity::Dec", true, OpacityDeclarations(present), false);
  sp->AddFragmentShaderReplacement("//VTK::ComputeLighting::Dec", true, LightingDeclaration(present, shade), false);
  // The mapper's opacity function becomes the one Obscura's wraps (its first definition only).
  sp->AddFragmentShaderReplacement(
    "float computeOpacity(vec4 scalar)", false, "float obscuraHostOpacity(vec4 scalar)", false);
  in.installedKey = key;
}

void
vtkObscuraVolumeIllumination::OnRenderStart()
{
  this->UpdateReplacements();
  // Uploads here, before the mapper binds its own textures: creating a texture binds it to the active unit, which
  // during the mapper's draw is one of the mapper's.
  Internals & in = *this->Internal;
  if (!in.renderer)
    return;
  auto * window = vtkOpenGLRenderWindow::SafeDownCast(in.renderer->GetRenderWindow());
  if (!window)
    return;
  if (window != in.window)
  {
    for (EffectTexture & t : in.textures)
    {
      t.texture = nullptr;
      t.uploadPending = t.Present();
    }
    in.window = window;
  }
  for (int k = 0; k < TextureCount; ++k)
  {
    EffectTexture & t = in.textures[k];
    if (!t.Present())
      continue;
    if (t.uploadPending || !t.texture)
    {
      t.texture = vtkSmartPointer<vtkTextureObject>::New();
      t.texture->SetContext(window);
      t.texture->SetWrapS(vtkTextureObject::ClampToEdge);
      t.texture->SetWrapT(vtkTextureObject::ClampToEdge);
      t.texture->SetWrapR(vtkTextureObject::ClampToEdge);
      t.texture->SetMinificationFilter(vtkTextureObject::Linear);
      t.texture->SetMagnificationFilter(vtkTextureObject::Linear);
      const bool ok =
        !t.bytes.empty()
          ? t.texture->Create3DFromRaw(in.dims[0], in.dims[1], in.dims[2], 4, VTK_UNSIGNED_CHAR, t.bytes.data())
          : t.texture->Create3DFromRaw(in.dims[0], in.dims[1], in.dims[2], t.components, VTK_FLOAT, t.values.data());
      if (!ok)
      {
        this->Fail(std::string(kSamplers[k]) + ": the 3D texture could not be created");
        continue;
      }
      t.uploadPending = false;
      ++in.uploads;
    }
  }
}

void
vtkObscuraVolumeIllumination::OnUpdateShader(void * data)
{
  Internals & in = *this->Internal;
  auto *      program = static_cast<vtkShaderProgram *>(data);
  if (!program || !in.renderer)
    return;
  if (program != in.lastProgram)
  {
    ++in.shaderBuilds;
    in.lastProgram = program;
  }
  const float dims[3] = { float(in.dims[0]), float(in.dims[1]), float(in.dims[2]) };
  program->SetUniform3f("obscura_dims", dims);
  for (int k = 0; k < TextureCount; ++k)
  {
    EffectTexture & t = in.textures[k];
    if (!t.texture)
      continue;
    t.texture->Activate();
    program->SetUniformi(kSamplers[k], t.texture->GetTextureUnit());
  }
  vtkVolumeProperty * property = in.volume ? in.volume->GetProperty() : nullptr;
  program->SetUniformi("obscura_ambientOn", this->AmbientEnabled ? 1 : 0);
  // Internally 1 additive, 2 only the ambient term, 3 obscurance; 0 scales the ambient coefficient.
  program->SetUniformi("obscura_ambientMode", this->AmbientMode);
  program->SetUniformi("obscura_ambientComponents", in.textures[AmbientTexture].components);
  program->SetUniformf("obscura_ambientWeight", float(this->AmbientWeight));
  program->SetUniformf("obscura_ambientIntensity", float(this->AmbientIntensity));
  program->SetUniformf("obscura_ambientLow", float(this->AmbientLow));
  program->SetUniformf("obscura_ambientHigh", float(this->AmbientHigh));
  program->SetUniformi("obscura_opacityOn", this->OpacityModulationEnabled ? 1 : 0);
  program->SetUniformf("obscura_opacityWeight", float(this->OpacityModulationWeight));
  program->SetUniformf("obscura_unitDistance", float(property ? property->GetScalarOpacityUnitDistance() : 1.0));
  program->SetUniformi("obscura_offsetOn", this->ColorOffsetEnabled ? 1 : 0);
  program->SetUniformf("obscura_offsetScale", float(this->ColorOffsetScale));
  program->SetUniformi("obscura_segmentsOn", this->SegmentFocusEnabled ? 1 : 0);
  program->SetUniformi("obscura_cutawayOn", this->CutawayEnabled ? 1 : 0);
  program->SetUniformi("obscura_measures", this->FocusMeasuresOutput ? 1 : 0);
  program->SetUniformf("obscura_contextOpacity", float(this->ContextOpacity));
  // The margin as ObscuraRender sets it, a fraction of the image's smaller side, in mm at the focal point.
  vtkCamera * camera = in.renderer->GetActiveCamera();
  int         size[2] = { 1, 1 };
  in.renderer->GetTiledSize(&size[0], &size[1]);
  const double height = camera->GetParallelProjection()
                          ? 2.0 * camera->GetParallelScale()
                          : 2.0 * camera->GetDistance() * std::tan(0.5 * camera->GetViewAngle() * M_PI / 180.0);
  double       toward[3];
  camera->GetDirectionOfProjection(toward);
  for (double & x : toward)
    x = -x;
  program->SetUniformi("obscura_parallel", camera->GetParallelProjection() ? 1 : 0);
  program->SetUniform3f("obscura_towardCamera", toward);
  const double smallerSide = height * std::min(1.0, double(size[0]) / std::max(size[1], 1));
  program->SetUniformf("obscura_marginMm", float(this->CutawayMargin * smallerSide));
}

void
vtkObscuraVolumeIllumination::OnRenderEnd()
{
  for (EffectTexture & t : this->Internal->textures)
    if (t.texture)
      t.texture->Deactivate();
}
