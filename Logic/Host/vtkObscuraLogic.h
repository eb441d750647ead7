// SPDX-License-Identifier: BSD-3-Clause
#ifndef vtkObscuraLogic_h
#define vtkObscuraLogic_h
#include "vtkObscuraHostModule.h" // the export macro
#include <vtkObject.h>
#include <vtkSmartPointer.h>

#include <functional>
#include <memory>
#include <string>
#include <vector>

class vtkCamera;
class vtkImageData;
class vtkPlane;
class vtkPolyData;
class vtkTransform;
class vtkTable;
class vtkVolumeProperty;

/** \class vtkObscuraLogic
 * \brief What a C++ host (a Slicer-style module widget, a VTK application) calls to use Obscura without files, in
 * the spirit of Slicer's vtkSlicer*Logic classes.
 *
 * In: a vtkImageData volume (origin, spacing and direction matrix in patient LPS, as Slicer's RAS-to-IJK gives once
 * flipped), optionally a label map on the same grid with the selected labels, and a transfer function (a
 * vtkVolumeProperty or a preset). Out: illumination volumes as vtkImageData (same geometry), per-viewpoint measures
 * as vtkTable, best views as vtkCamera, the viewpoint sphere as vtkPolyData and the transfer function as
 * vtkVolumeProperty. As a vtkAlgorithm's outputs, every result is owned by the logic and returned as a borrowed
 * pointer, valid until the same computation runs again (hold a vtkSmartPointer to keep it longer); so the class wraps
 * for Python as it is (`import obscura`, VTK 9.1's wrapping). Every computation is the same code the command-line
 * modules run, so a host and a module get identical voxels; each computes only what its call returns. Options are typed
 * properties (enumerations, clamped ranges) read by the computations.
 *
 * Failures are reported the VTK way, and no exception leaves this class: a call that fails returns false, nullptr
 * (or a result whose images are nullptr), invokes vtkCommand::ErrorEvent with the one-line message as call data
 * (a `const char *`: the message a command-line module prints after "<Module>: error: ", e.g. "label map: is not on
 * the volume's voxel grid"), and keeps the message for GetLastErrorMessage(). Every call that can fail clears the
 * message first, so after a success it is empty. */
class VTKOBSCURAHOST_EXPORT vtkObscuraLogic : public vtkObject
{
public:
  static vtkObscuraLogic *
  New();
  vtkTypeMacro(vtkObscuraLogic, vtkObject);
  void
  PrintSelf(ostream & os, vtkIndent indent) override;

  /** The one-line message of the last failed call; empty after a call that succeeded. */
  std::string
  GetLastErrorMessage() const;

  /** The volume (one scalar component, 3D). False for none, an empty, 2D or multi-component image. */
  bool
  SetVolume(vtkImageData * volume);
  /** A label map on the volume's grid; \a selectedLabels empty selects every non-zero label. nullptr clears it.
   * False without a volume or for a map on another grid. */
  bool
  SetLabelMap(vtkImageData * labels, const std::vector<unsigned short> & selectedLabels = {});
  /** The transfer function: a VTK volume property (component 0). False for none. */
  bool
  SetVolumeProperty(vtkVolumeProperty * property);
  /** The transfer function: a preset by name (MR-Brain, CT-Bone, CT-Angio, CT-Bone-Gradient, MRA-Vessels); false
   * for another name. */
  bool
  SetTransferFunctionPreset(const std::string & name);
  /** The transfer function in use, as a vtkVolumeProperty (made anew by each call). */
  vtkVolumeProperty *
  GetVolumeProperty() const;

  /** Viewpoint sphere size of the visibility channel (12, 42, 162, 642, 2562; another count fails the call). */
  vtkSetMacro(Viewpoints, int);
  vtkGetMacro(Viewpoints, int);
  /** Spacing of the visibility rays (mm); 0: the smallest voxel spacing. */
  vtkSetClampMacro(RaySpacing, double, 0.0, VTK_DOUBLE_MAX);
  vtkGetMacro(RaySpacing, double);
  /** Step along the rays (mm); 0: half the smallest voxel spacing. */
  vtkSetClampMacro(SampleDistance, double, 0.0, VTK_DOUBLE_MAX);
  vtkGetMacro(SampleDistance, double);

  /** Ambient occlusion from VOMI, 1 - I(z;V)/max (thesis ch. 3); nullptr on failure. */
  vtkImageData *
  ComputeAmbientOcclusion();
  /** The focus+context opacity factor from normalised VOMI (thesis eq. 3.9): k_l I below t_l, k_h I above t_h,
   * else 1 (1 outside the label map's selection, when one is set): ObscuraVisibilityChannel --focusContext, for
   * vtkObscuraVolumeIllumination::SetOpacityModulationVolume. Computes the channel's AO; nullptr on failure. */
  vtkImageData *
  ComputeFocusContextOpacity(double tl, double th, double kl, double kh);
  /** Viewpoint entropy, mutual information and informativeness per viewpoint (columns index, x, y, z,
   * visibility, p_v, VE, VMI, INF; thesis eqs. 3.2, 3.3, 3.10); nullptr on failure. */
  vtkTable *
  ComputeViewpointMeasures();

  /** What makes a viewpoint best (thesis sec. 3.5). */
  enum ViewMeasure
  {
    ViewpointEntropy = 0,           ///< VE, largest is best
    ViewpointMutualInformation = 1, ///< VMI, smallest is best
    Informativeness = 2             ///< INF, largest is best
  };
  /** The row of the best viewpoint of a measures table (the lowest row on ties, as the modules report); -1 for a
   * table without that column or a measure outside ViewMeasure. */
  vtkIdType
  GetBestViewRow(vtkTable * measures, int measure);
  /** Sets \a camera at the best viewpoint of a measures table, looking at the volume centre; false on failure. */
  bool
  GetBestViewCamera(vtkTable * measures, int measure, vtkCamera * camera);
  /** The viewpoint sphere around the volume, its points carrying the table's measures (if any) as point data;
   * nullptr without a volume or for a table of another size. */
  vtkPolyData *
  GetViewpointSphere(vtkTable * measures);

  /** Obscurances (thesis ch. 5). The options mirror ObscuraObscurances'. The int constants of each option are the
   * values of its one definition (itk::ObscuranceEnums and the others; vtkObscuraLogic.cxx asserts it), so that
   * VTK's wrapping sees plain constants. */
  enum ObscuranceRho
  {
    RhoAllOrNothing = 0, ///< ambient occlusion
    RhoLinear = 1,       ///< d / d_max
    RhoExponential = 2,  ///< 1 - exp(-d / d_max)
    RhoSquareRoot = 3    ///< sqrt(d / d_max), the thesis' choice
  };
  enum ObscuranceDensity
  {
    DensityIntensity = 0, ///< the voxel values
    DensityOpacity = 1    ///< the transfer function's opacity
  };
  /** Directions of the obscurance sweep (12, 42, 162, 642, 2562; another count fails the call). */
  vtkSetMacro(ObscuranceDirections, int);
  vtkGetMacro(ObscuranceDirections, int);
  /** d_max (mm), the obscurance range; must be above 0. */
  vtkSetClampMacro(ObscuranceMaximumDistance, double, 0.0, VTK_DOUBLE_MAX);
  vtkGetMacro(ObscuranceMaximumDistance, double);
  vtkSetClampMacro(ObscuranceRhoFunction, int, RhoAllOrNothing, RhoSquareRoot);
  vtkGetMacro(ObscuranceRhoFunction, int);
  vtkSetClampMacro(ObscuranceDensityKind, int, DensityIntensity, DensityOpacity);
  vtkGetMacro(ObscuranceDensityKind, int);
  /** The ambient colour of colour bleeding, each component in [0, 1]. */
  vtkSetVector3Macro(AmbientColor, double);
  vtkGetVector3Macro(AmbientColor, double);

  /** Computes the obscurance volume, and colour bleeding (three components) and saliency when asked; false on
   * failure, when every image below is nullptr. */
  bool
  ComputeObscurances(bool colorBleeding = false, bool saliency = false);
  /** The last ComputeObscurances' images (nullptr for one not asked). */
  vtkImageData *
  GetObscurance();
  vtkImageData *
  GetColorBleeding();
  vtkImageData *
  GetSaliency();

  /** Volumetric ambient occlusion (thesis ch. 6). */
  enum AmbientOcclusionMethod
  {
    MethodCDFReconstruction = 0,
    MethodGaussianCDF = 1,
    MethodChebyshev = 2,
    MethodExact = 3
  };
  vtkSetClampMacro(VolumetricAOMethod, int, MethodCDFReconstruction, MethodExact);
  vtkGetMacro(VolumetricAOMethod, int);
  /** Radius in voxels (used when the radius in mm is 0). */
  vtkSetClampMacro(VolumetricAORadius, int, 0, 200);
  vtkGetMacro(VolumetricAORadius, int);
  /** Radius in mm; above 0 it replaces the radius in voxels. */
  vtkSetClampMacro(VolumetricAORadiusMm, double, 0.0, VTK_DOUBLE_MAX);
  vtkGetMacro(VolumetricAORadiusMm, double);
  vtkSetMacro(ApproximateErf, bool);
  vtkGetMacro(ApproximateErf, bool);
  vtkBooleanMacro(ApproximateErf, bool);
  vtkSetMacro(TieCorrection, bool);
  vtkGetMacro(TieCorrection, bool);
  vtkBooleanMacro(TieCorrection, bool);
  /** The ambient occlusion volume; nullptr on failure. */
  vtkImageData *
  ComputeVolumetricAmbientOcclusion();

  /** |grad AO| of volumetric AO in [0, 1] (sec. 6.4.2; ObscuraVolumetricAO --aoGradient), with the same options;
   * nullptr on failure. */
  vtkImageData *
  ComputeVolumetricAOGradient();

  /** Opacity factors for vtkObscuraVolumeIllumination::SetOpacityModulationVolume, on the measure's grid; nullptr
   * (and an ErrorEvent) for none or a multi-component image. Saliency-driven opacity (sec. 5.5.2) from a measure
   * in [0, 1], the obscurance saliency (GetSaliency) or the AO gradient: 0 below \a threshold, rising from 1 to
   * \a gain at 1 (ObscuraRender --saliency). */
  vtkImageData *
  ComputeSaliencyOpacity(vtkImageData * measure, double threshold, double gain);
  /** Importance opacity (eq. 7.5) from Delta D (ComputeSpatialImportance): with x = |Delta D| / max |Delta D|,
   * k_l x below t_l, k_h x above t_h, else 1. */
  vtkImageData *
  ComputeImportanceOpacity(vtkImageData * importance, double tl, double th, double kl, double kh);

  /** Spatial importance Delta D = G*V - V (thesis ch. 7), a radius of \a radius voxels, or of \a radiusMm mm when
   * above 0; nullptr on failure. */
  vtkImageData *
  ComputeSpatialImportance(unsigned int radius, double radiusMm = 0.0);

  /** Automatic transfer function (thesis ch. 8): the options mirror ObscuraTransferFunction's, the target is the
   * occurrence (eq. 8.8). */
  enum DesignDivergence
  {
    DivergenceGlobal = 0,    ///< GID, eq. 8.12
    DivergenceViewpoint = 1, ///< VID, eq. 8.13, of DesignViewpoint
    DivergenceEuclidean = 2  ///< ||p - q||
  };
  enum DesignGradient
  {
    GradientThesis = 0, ///< eqs. 8.16-8.26
    GradientExact = 1   ///< occlusion included
  };
  vtkSetClampMacro(DesignDivergenceKind, int, DivergenceGlobal, DivergenceEuclidean);
  vtkGetMacro(DesignDivergenceKind, int);
  vtkSetClampMacro(DesignGradientModel, int, GradientThesis, GradientExact);
  vtkGetMacro(DesignGradientModel, int);
  /** The viewpoint of the viewpoint divergence (a row of the design's sphere). */
  vtkSetClampMacro(DesignViewpoint, int, 0, VTK_INT_MAX);
  vtkGetMacro(DesignViewpoint, int);
  /** Viewpoints of the design (6, 12, 20, 42, 162, 642; another count fails the call). */
  vtkSetMacro(DesignViewpoints, int);
  vtkGetMacro(DesignViewpoints, int);
  /** beta of the objective (eq. 8.14). */
  vtkSetClampMacro(DesignBeta, double, 0.0, 1.0);
  vtkGetMacro(DesignBeta, double);
  vtkSetClampMacro(DesignMaxIterations, int, 0, VTK_INT_MAX);
  vtkGetMacro(DesignMaxIterations, int);
  /** Stopping threshold on the objective's decrease; must be above 0. */
  vtkSetClampMacro(DesignThreshold, double, 0.0, VTK_DOUBLE_MAX);
  vtkGetMacro(DesignThreshold, double);
  /** The importance of the label \a label of the label map set here (a listed segment). */
  void
  SetSegmentImportance(unsigned short label, double importance);
  /** The importance of every voxel outside the listed segments (the context, "*" of the module). */
  void
  SetContextImportance(double importance);
  /** No listed segments and no context importance: the design weighs every bin alike. */
  void
  RemoveAllSegmentImportances();

  /** The designed transfer function; nullptr on failure. With segment importances it maps the augmented volume
   * (value + segment offset), GetDesignAugmentedVolume(). */
  vtkVolumeProperty *
  DesignTransferFunction();
  /** Of the last design: the augmented volume (only with segments), the history (columns iteration, objective,
   * divergence, energy, seconds), the final divergence and whether it converged. */
  vtkImageData *
  GetDesignAugmentedVolume();
  vtkTable *
  GetDesignHistory();
  vtkGetMacro(DesignDivergence, double);
  vtkGetMacro(DesignConverged, bool);

  /** Exploded view (thesis ch. 4) of the volume, restricted to the label map's selection when one is set. */
  enum SlabStrategy
  {
    SlabsTopDown = 0, ///< cuts of largest information gain
    SlabsBottomUp = 1 ///< merges of largest normalised mutual information
  };
  vtkSetClampMacro(ExplodedSlabStrategy, int, SlabsTopDown, SlabsBottomUp);
  vtkGetMacro(ExplodedSlabStrategy, int);
  vtkSetClampMacro(Slabs, int, 1, 1000);
  vtkGetMacro(Slabs, int);
  /** Top-down: the minimum gain of a cut; bottom-up: the minimum NMI of a merge. */
  vtkSetClampMacro(SlabThreshold, double, 0.0, VTK_DOUBLE_MAX);
  vtkGetMacro(SlabThreshold, double);
  /** Viewpoints searched for the most structured view (12, 42, 162, 642, 2562; another count fails the call). */
  vtkSetMacro(ExplodedViewpoints, int);
  vtkGetMacro(ExplodedViewpoints, int);
  /** mm between displaced slabs; 0: a tenth of the volume's bounding radius. */
  vtkSetClampMacro(SlabGap, double, 0.0, VTK_DOUBLE_MAX);
  vtkGetMacro(SlabGap, double);

  /** Computes the exploded view; returns the slabs (table columns start, end: mm along the axis from the centre;
   * firstSlice, sliceCount, voxels, translation), nullptr on failure. */
  vtkTable *
  ComputeExplodedView();
  /** Of the last exploded view: the most structured view's axis and the volume centre (LPS mm), the cutting planes
   * (one fewer than the slabs) and per-slab translations, the planes as vtkPolyData, and the entropy rate per
   * viewpoint (columns index, x, y, z, entropyRate). */
  vtkGetVector3Macro(ExplodedAxis, double);
  vtkGetVector3Macro(ExplodedCentre, double);
  int
  GetNumberOfCuttingPlanes();
  vtkPlane *
  GetCuttingPlane(int index);
  int
  GetNumberOfSlabTransforms();
  vtkTransform *
  GetSlabTransform(int index);
  vtkPolyData *
  GetCuttingPlanesPolyData();
  vtkTable *
  GetEntropyRates();

protected:
  vtkObscuraLogic();
  ~vtkObscuraLogic() override;

private:
  vtkObscuraLogic(const vtkObscuraLogic &) = delete;
  void
  operator=(const vtkObscuraLogic &) = delete;

  /** Clears the last error and runs \a body; false, after Fail(), when it throws. */
  bool
  Guard(const std::function<void()> & body);
  /** Reports \a message: kept, and sent with an ErrorEvent. */
  void
  Fail(const std::string & message);

  struct Internals; // the volumes, the transfer function and the cached classification
  std::unique_ptr<Internals> Internal;

  int    Viewpoints = 42;
  double RaySpacing = 0.0;
  double SampleDistance = 0.0;
  int    ObscuranceDirections = 162;
  double ObscuranceMaximumDistance = 64.0;
  int    ObscuranceRhoFunction = RhoSquareRoot;
  int    ObscuranceDensityKind = DensityIntensity;
  double AmbientColor[3] = { 1.0, 1.0, 1.0 };
  int    VolumetricAOMethod = MethodCDFReconstruction;
  int    VolumetricAORadius = 10;
  double VolumetricAORadiusMm = 0.0;
  bool   ApproximateErf = true;
  bool   TieCorrection = true;
  int    DesignDivergenceKind = DivergenceGlobal;
  int    DesignGradientModel = GradientThesis;
  int    DesignViewpoint = 0;
  int    DesignViewpoints = 6;
  double DesignBeta = 0.0;
  int    DesignMaxIterations = 100;
  double DesignThreshold = 0.001;
  int    ExplodedSlabStrategy = SlabsTopDown;
  int    Slabs = 4;
  double SlabThreshold = 0.0;
  int    ExplodedViewpoints = 42;
  double SlabGap = 0.0;
  // Results of the last design and exploded view.
  double DesignDivergence = 0.0;
  bool   DesignConverged = false;
  double ExplodedAxis[3] = { 0.0, 0.0, 1.0 };
  double ExplodedCentre[3] = { 0.0, 0.0, 0.0 };
};
#endif
