// SPDX-License-Identifier: BSD-3-Clause
#include "vtkObscuraVolumeIllumination.h"
#include "obscuraAmbientMode.h"
#include "obscuraIlluminationShader.h"
#include "obscuraSegmentFocusTexels.h"
#include "obscuraHostFailure.h"
#include "obscuraError.h"
#include "obscuraFocusContextColors.h"
#include "obscuraImageTypes.h"
#include "obscuraSegmentation.h"
#include "obscuraVTKConversions.h"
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

using namespace obscura::host; // the effect textures and their shader code

namespace
{
using AmbientMode = obscura::kernels::AmbientMode;
static_assert(vtkObscuraVolumeIllumination::AmbientScale == static_cast<int>(AmbientMode::Scale) &&
              vtkObscuraVolumeIllumination::AmbientAdditive == static_cast<int>(AmbientMode::Additive) &&
              vtkObscuraVolumeIllumination::AmbientOnly == static_cast<int>(AmbientMode::Only) &&
              vtkObscuraVolumeIllumination::AmbientObscurance == static_cast<int>(AmbientMode::Obscurance));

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
    const std::vector<int> selection = host::FocusSelection(map, focusLabels);
    newColours.bytes = host::SegmentColourTexels(volume, map, selection, in.segmentColours);
    newColours.components = 4;
    newColours.uploadPending = true;
    newFocus.values = host::FocusDistanceTexels(map, selection);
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
