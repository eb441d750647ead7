// SPDX-License-Identifier: BSD-3-Clause
#ifndef vtkObscuraVolumeIllumination_h
#define vtkObscuraVolumeIllumination_h
#include "vtkObscuraHostModule.h" // the export macro
#include <vtkObject.h>

#include <memory>
#include <string>
#include <vector>

class vtkImageData;
class vtkRenderer;
class vtkVolume;

/** \class vtkObscuraVolumeIllumination
 * \brief Obscura's precomputed illumination volumes on a host's vtkVolume, drawn by VTK's own
 * vtkOpenGLGPUVolumeRayCastMapper (VTK 9.1) through its extension points: shader replacements (vtkShaderProperty),
 * and a vtkOpenGLRenderPass in the volume's RenderPasses() key that binds the volumes' 3D textures and sets the
 * uniforms on every frame's program; so the host's interactive view shows what ObscuraRender shows.
 *
 * - An ambient volume A (VOMI ambient occlusion, volumetric AO, obscurance; one component in [0, 1], or three for
 *   colour bleeding, an RGB ambient) enters the lit colour as RenderSettings::AmbientMode does (thesis eqs. 3.6,
 *   3.7, 5.5, with the sec. 5.5.1 low/high remap).
 * - An opacity modulation volume (VOMI focus+context eq. 3.9, saliency, AO gradient, importance opacity eq. 7.5)
 *   multiplies the transfer function's opacity per unit distance, and a colour offset volume D adds
 *   ColorOffsetScale * D to every channel (eqs. 7.3-7.4).
 * - Segment focus+context from a label map: the focus segments in their colours over a grey ramp of the context's
 *   intensity (the colours interpolated, so borders are smooth), the context cut away where it hides them (the
 *   cutaway of RenderSettings::FocusContext: at most ContextOpacity in front of the focus, rising smoothly to 1
 *   over CutawayMargin of the view around its silhouette, measured as the ray's distance to the focus).
 *
 * The volumes must lie on the mapper input's grid. The ambient volume is sampled as 8-bit texels (clamped to
 * [0, 1], the ambient terms' range; half a level, 0.002, at most off), the others as floats. Each is uploaded once, as
 * a 3D texture, on the first render after it is set; switching an effect on or off, or changing a weight, only changes
 * uniforms: no upload, no new shader. The shading takes the host's vtkVolumeProperty coefficients (ambient, diffuse,
 * specular, power) under a two-sided headlight, as Obscura's (along the view for a parallel camera). Failures are
 * reported the VTK way: ErrorEvent with a one-line message, false returned, GetLastErrorMessage(). Thesis: M. Ruiz
 * 2011, chs. 3, 5, 7, 8.
 *
 * \sa vtkObscuraLogic, obscura::VolumeRenderer */
class VTKOBSCURAHOST_EXPORT vtkObscuraVolumeIllumination : public vtkObject
{
public:
  static vtkObscuraVolumeIllumination *
  New();
  vtkTypeMacro(vtkObscuraVolumeIllumination, vtkObject);
  void
  PrintSelf(ostream & os, vtkIndent indent) override;

  /** The host's volume, rendered by a vtkOpenGLGPUVolumeRayCastMapper in \a renderer (whose context the textures
   * live in). Installs the shader replacements and observers; nullptrs detach. False for a volume without that
   * mapper or without an input image. */
  bool
  Attach(vtkRenderer * renderer, vtkVolume * volume);
  void
  Detach();

  /** The volumes (nullptr clears one). False when the image is not on the mapper input's grid or has the wrong
   * number of components (ambient 1 or 3, others 1). Setting the ambient volume switches the ambient effect on. */
  bool
  SetAmbientVolume(vtkImageData * ambient);
  bool
  SetOpacityModulationVolume(vtkImageData * factor);
  bool
  SetColorOffsetVolume(vtkImageData * offset);
  /** A label map on the grid and its focus labels (empty: every non-zero label), each coloured by
   * SetSegmentColor() or else the categorical palette in order; the context gets the grey ramp of
   * obscura::FocusColorModulation over the input's intensity range. Switches the focus effect on. */
  bool
  SetSegmentation(vtkImageData * labels, const std::vector<int> & focusLabels);
  void
  SetSegmentColor(int label, double r, double g, double b);

  /** How the ambient volume enters: scale the ambient coefficient, additive (eq. 3.7), only the ambient term
   * (unshaded, eq. 3.6), obscurance (eq. 5.5: the local lighting times A). The values of the one definition,
   * obscura::kernels::AmbientMode (asserted in the .cxx), as plain constants for VTK's wrapping. */
  enum AmbientModes
  {
    AmbientScale = 0,
    AmbientAdditive = 1,
    AmbientOnly = 2,
    AmbientObscurance = 3
  };
  vtkSetClampMacro(AmbientMode, int, AmbientScale, AmbientObscurance);
  vtkGetMacro(AmbientMode, int);
  vtkSetMacro(AmbientEnabled, bool);
  vtkGetMacro(AmbientEnabled, bool);
  vtkBooleanMacro(AmbientEnabled, bool);
  vtkSetClampMacro(AmbientWeight, double, 0.0, 1.0); ///< w of eq. 3.7
  vtkGetMacro(AmbientWeight, double);
  vtkSetClampMacro(AmbientIntensity, double, 0.0, VTK_DOUBLE_MAX); ///< k_i of eqs. 3.6-3.7
  vtkGetMacro(AmbientIntensity, double);
  vtkSetClampMacro(AmbientLow, double, 0.0, 1.0); ///< sec. 5.5.1: A below low becomes 0
  vtkGetMacro(AmbientLow, double);
  vtkSetClampMacro(AmbientHigh, double, 0.0, 1.0); ///< A above high becomes 1
  vtkGetMacro(AmbientHigh, double);

  vtkSetMacro(OpacityModulationEnabled, bool);
  vtkGetMacro(OpacityModulationEnabled, bool);
  vtkBooleanMacro(OpacityModulationEnabled, bool);
  /** The factor applied is 1 - w + w m: 0 leaves the transfer function as it is, 1 applies m. */
  vtkSetClampMacro(OpacityModulationWeight, double, 0.0, 1.0);
  vtkGetMacro(OpacityModulationWeight, double);

  vtkSetMacro(ColorOffsetEnabled, bool);
  vtkGetMacro(ColorOffsetEnabled, bool);
  vtkBooleanMacro(ColorOffsetEnabled, bool);
  vtkSetMacro(ColorOffsetScale, double);
  vtkGetMacro(ColorOffsetScale, double);

  vtkSetMacro(SegmentFocusEnabled, bool);
  vtkGetMacro(SegmentFocusEnabled, bool);
  vtkBooleanMacro(SegmentFocusEnabled, bool);
  vtkSetMacro(CutawayEnabled, bool); ///< off: the focus colours without thinning the context
  vtkGetMacro(CutawayEnabled, bool);
  vtkBooleanMacro(CutawayEnabled, bool);
  vtkSetClampMacro(ContextOpacity, double, 0.0, 1.0);
  vtkGetMacro(ContextOpacity, double);
  /** The funnel's width as a fraction of the view's smaller side (ObscuraRender's cutawayMargin). */
  vtkSetClampMacro(CutawayMargin, double, 0.0, 1.0);
  vtkGetMacro(CutawayMargin, double);

  /** Draws the focus measures instead of the image: red the opacity the focus segments give, green the total
   * opacity, blue 1 where the ray reaches the focus (its silhouette); for obscura::FocusMeasures on the host's
   * own render. */
  vtkSetMacro(FocusMeasuresOutput, bool);
  vtkGetMacro(FocusMeasuresOutput, bool);

  /** Texture uploads and shader programs seen so far (what a switch must not change). */
  int
  GetNumberOfUploads() const;
  int
  GetNumberOfShaderBuilds() const;
  std::string
  GetLastErrorMessage() const;

protected:
  vtkObscuraVolumeIllumination();
  ~vtkObscuraVolumeIllumination() override;

private:
  vtkObscuraVolumeIllumination(const vtkObscuraVolumeIllumination &) = delete;
  void
  operator=(const vtkObscuraVolumeIllumination &) = delete;

  struct Internals;
  std::unique_ptr<Internals> Internal;
  bool
  Fail(const std::string & message);
  bool
  SetEffectVolume(int which, vtkImageData * image);
  void
  UpdateReplacements();
  void
  OnRenderStart();
  void
  OnUpdateShader(void * program);
  void
  OnRenderEnd();

  int    AmbientMode = AmbientScale;
  bool   AmbientEnabled = false;
  double AmbientWeight = 0.5;
  double AmbientIntensity = 1.0;
  double AmbientLow = 0.0;
  double AmbientHigh = 1.0;
  bool   OpacityModulationEnabled = false;
  double OpacityModulationWeight = 1.0;
  bool   ColorOffsetEnabled = false;
  double ColorOffsetScale = 0.0;
  bool   SegmentFocusEnabled = false;
  bool   CutawayEnabled = true;
  double ContextOpacity = 0.15;
  double CutawayMargin = 0.05;
  bool   FocusMeasuresOutput = false;
};
#endif
