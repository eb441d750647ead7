#ifndef vtkObscuraLogic_h
#define vtkObscuraLogic_h
#include "obscuraClassification.h"
#include "obscuraExplodedViewLogic.h"
#include "obscuraObscuranceLogic.h"
#include "obscuraSpatialImportanceLogic.h"
#include "obscuraVisibilityChannelLogic.h"
#include "obscuraVolumetricAOLogic.h"
#include "obscuraTransferFunctionDesignLogic.h"
#include "obscuraImageTypes.h"
#include "obscuraTransferFunction.h"
#include <vtkObject.h>
#include <vtkSmartPointer.h>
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
 * vtkVolumeProperty. Every computation is the same code the command-line modules run (obscura::Compute*), so a
 * host and a module get identical voxels; each computes only what its call returns. */
class vtkObscuraLogic : public vtkObject
{
public:
  static vtkObscuraLogic *
  New();
  vtkTypeMacro(vtkObscuraLogic, vtkObject);
  void
  PrintSelf(ostream & os, vtkIndent indent) override;

  /** The volume (one scalar component). Throws obscura::Error for an empty, 2D or multi-component image. */
  void
  SetVolume(vtkImageData * volume);
  /** A label map on the volume's grid; `selectedLabels` empty selects every non-zero label. nullptr clears it. */
  void
  SetLabelMap(vtkImageData * labels, const std::vector<unsigned short> & selectedLabels = {});
  /** The transfer function: a VTK volume property (component 0) or a preset name (MR-Brain, CT-Bone, ...). */
  void
  SetVolumeProperty(vtkVolumeProperty * property);
  void
  SetTransferFunctionPreset(const std::string & name);
  /** The transfer function in use, as a new vtkVolumeProperty. */
  vtkSmartPointer<vtkVolumeProperty>
  GetVolumeProperty() const;

  vtkSetMacro(Viewpoints, int); ///< viewpoint sphere size (12, 42, 162, 642, 2562)
  vtkGetMacro(Viewpoints, int);
  vtkSetMacro(RaySpacing, double); ///< visibility rays, mm; 0: the smallest spacing
  vtkGetMacro(RaySpacing, double);
  vtkSetMacro(SampleDistance, double); ///< mm; 0: half the smallest spacing
  vtkGetMacro(SampleDistance, double);

  /** Ambient occlusion from VOMI, 1 - I(z;V)/max (thesis ch. 3). */
  vtkSmartPointer<vtkImageData>
  ComputeAmbientOcclusion();
  /** Viewpoint entropy, mutual information and informativeness per viewpoint (columns index, x, y, z,
   * visibility, p_v, VE, VMI, INF; thesis eqs. 3.2, 3.3, 3.10). */
  vtkSmartPointer<vtkTable>
  ComputeViewpointMeasures();
  /** The camera at the best viewpoint of a measures table: VE or INF largest, VMI smallest (thesis sec. 3.5). */
  void
  GetBestViewCamera(vtkTable * measures, const std::string & measure, vtkCamera * camera) const;
  /** The row index of that best viewpoint. */
  static vtkIdType
  BestViewRow(vtkTable * measures, const std::string & measure);
  /** The viewpoint sphere around the volume, its points carrying the table's measures as point data. */
  vtkSmartPointer<vtkPolyData>
  GetViewpointSphere(vtkTable * measures) const;

  /** Obscurances (thesis ch. 5): the obscurance volume; colour bleeding and saliency when asked. */
  struct ObscuranceImages
  {
    vtkSmartPointer<vtkImageData> obscurance, colorBleeding, saliency;
  };
  ObscuranceImages
  ComputeObscurances(const obscura::ObscuranceSettings & settings);
  /** Volumetric ambient occlusion (thesis ch. 6). */
  vtkSmartPointer<vtkImageData>
  ComputeVolumetricAmbientOcclusion(const obscura::VolumetricAOSettings & settings);
  /** Spatial importance ΔD = G*V - V (thesis ch. 7). */
  vtkSmartPointer<vtkImageData>
  ComputeSpatialImportance(unsigned int radius, double radiusMm = 0.0);

  /** Automatic transfer function (thesis ch. 8) by the job's target, divergence, importance and stopping rule
   * (its paths are ignored; segments refer to the label map set here, by value, e.g. "37=1,38=1,*=0.2"). With
   * segments, the property maps the augmented volume (value + segment offset), returned beside it. */
  struct DesignedTransferFunction
  {
    vtkSmartPointer<vtkVolumeProperty> property;
    vtkSmartPointer<vtkImageData>      augmentedVolume; ///< only with segments
    vtkSmartPointer<vtkTable>          history;         ///< iteration, objective, divergence, energy, seconds
    double                             divergence = 0.0;
    bool                               converged = false;
  };
  DesignedTransferFunction
  DesignTransferFunction(const obscura::TransferFunctionDesignJob & settings);

  /** Exploded view (thesis ch. 4) of the volume, restricted to the label map's selection when one is set: the
   * most structured view's axis, the cutting planes and the per-slab translations, the planes as vtkPolyData and
   * the entropy rate per viewpoint (columns index, x, y, z, entropyRate). */
  struct ExplodedViewParts
  {
    obscura::SlabTable                         table;
    std::vector<vtkSmartPointer<vtkPlane>>     planes;
    std::vector<vtkSmartPointer<vtkTransform>> transforms;
    vtkSmartPointer<vtkPolyData>               planesPolyData;
    vtkSmartPointer<vtkTable>                  entropyRates;
  };
  ExplodedViewParts
  ComputeExplodedView(const obscura::ExplodedViewJob & settings);

protected:
  vtkObscuraLogic();
  ~vtkObscuraLogic() override = default;

private:
  vtkObscuraLogic(const vtkObscuraLogic &) = delete;
  void
  operator=(const vtkObscuraLogic &) = delete;
  const obscura::Classification &
  Classification();
  void
  RequireVolume(const char * what) const;

  obscura::VolumeType::Pointer   Volume;
  obscura::LabelMapType::Pointer Labels;
  std::vector<unsigned short>    Selection;
  obscura::TransferFunction      TransferFunction;
  std::string                    TransferFunctionName = "MR-Brain";
  obscura::Classification        Classes;
  bool                           ClassesValid = false;
  int                            Viewpoints = 42;
  double                         RaySpacing = 0.0, SampleDistance = 0.0;
};
#endif
