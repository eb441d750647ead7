// SPDX-License-Identifier: BSD-3-Clause
#ifndef itkVisibilityChannelImageFilter_h
#define itkVisibilityChannelImageFilter_h
#include "itkWholeImageFilter.h"
#include "obscuraVisibilityChannel.h"
#include "obscuraViewpointSphere.h"

namespace itk
{
/** \class VisibilityChannelImageFilter
 * \brief Voxel mutual information (VOMI), ambient occlusion and colour ambient occlusion of a volume seen from a
 * sphere of viewpoints (thesis ch. 3, eqs. 3.5, 3.8), plus the viewpoint measures VE, VMI and INF.
 *
 * Output 0 is I(z;V) in bits (float). Output 1, when ComputeAmbientOcclusion is on, is AO = 1 - normalised VOMI.
 * Output 2, when ComputeColorAmbientOcclusion is on (viewpoint colours required), is the RGB colour AO, each channel
 * normalised by its own maximum. Voxels no viewpoint sees and voxels outside the mask are neutral in every output:
 * VOMI 0, AO 1, colour AO white (obscura::VisibilityChannel). Only the
 * accumulators and passes the requested outputs need are computed (obscura::VisibilityChannel): the viewpoint
 * mutual information and informativeness need a second pass and are computed only with
 * ComputeViewpointInformation. The optional second input is a label map on the volume's grid restricting the
 * voxel set Z to the selected labels. All outputs keep the input's geometry; bit-identical for any number of work
 * units. The engine runs on the filter's multi-threader with its number of work units, each viewpoint's cast a
 * share of the filter's progress, and AbortGenerateData stops it (itk::ProcessAborted) after the current strip phase.
 * \ingroup Obscura
 */
template <typename TInputImage = obscura::VolumeType, typename TOutputImage = itk::Image<float, 3>>
class ITK_TEMPLATE_EXPORT VisibilityChannelImageFilter : public WholeImageFilter<TInputImage, TOutputImage>
{
public:
  ITK_DISALLOW_COPY_AND_MOVE(VisibilityChannelImageFilter);

  using Self = VisibilityChannelImageFilter;
  using Superclass = WholeImageFilter<TInputImage, TOutputImage>;
  using Pointer = SmartPointer<Self>;
  using ConstPointer = SmartPointer<const Self>;
  using RGBImageType = obscura::RGBVolumeType;
  using LabelImageType = obscura::LabelMapType;
  static_assert(std::is_same<typename TInputImage::PixelType, float>::value && TInputImage::ImageDimension == 3,
                "VisibilityChannelImageFilter samples float 3D volumes (obscura::VolumeType)");

  itkNewMacro(Self);
  itkTypeMacro(VisibilityChannelImageFilter, WholeImageFilter);

  /** Size of the viewpoint sphere (12, 42, 162, 642 or 2562); ignored when SetViewpoints gave directions. */
  itkSetMacro(NumberOfViewpoints, int);
  itkGetConstMacro(NumberOfViewpoints, int);
  itkSetMacro(RaySpacing, double);
  itkGetConstMacro(RaySpacing, double);
  itkSetMacro(SampleDistance, double);
  itkGetConstMacro(SampleDistance, double);
  itkSetMacro(ComputeAmbientOcclusion, bool);
  itkGetConstMacro(ComputeAmbientOcclusion, bool);
  itkBooleanMacro(ComputeAmbientOcclusion);
  itkSetMacro(ComputeColorAmbientOcclusion, bool);
  itkGetConstMacro(ComputeColorAmbientOcclusion, bool);
  itkBooleanMacro(ComputeColorAmbientOcclusion);
  itkSetMacro(ComputeViewpointEntropy, bool);
  itkGetConstMacro(ComputeViewpointEntropy, bool);
  itkBooleanMacro(ComputeViewpointEntropy);
  itkSetMacro(ComputeViewpointInformation, bool);
  itkGetConstMacro(ComputeViewpointInformation, bool);
  itkBooleanMacro(ComputeViewpointInformation);

  void
  SetClassification(const obscura::Classification & c)
  {
    m_Classification = c;
    this->Modified();
  }
  const obscura::Classification &
  GetClassification() const
  {
    return m_Classification;
  }
  /** Explicit viewpoint directions (e.g. one viewpoint and its neighbours: VOMI from a subset, sec. 3.4.3). */
  void
  SetViewpoints(const std::vector<glm::dvec3> & d)
  {
    m_Viewpoints = d;
    this->Modified();
  }
  const std::vector<glm::dvec3> &
  GetViewpoints() const
  {
    return m_Viewpoints;
  }
  /** One colour per viewpoint for colour AO (see obscura::InterpolateViewpointColors). */
  void
  SetViewpointColors(const std::vector<glm::dvec3> & c)
  {
    m_Colors = c;
    this->Modified();
  }
  const std::vector<glm::dvec3> &
  GetViewpointColors() const
  {
    return m_Colors;
  }
  /** The label map restricting Z (second input; nullptr: every voxel) and the labels selected in it. */
  void
  SetMaskImage(const LabelImageType * labels, const std::vector<unsigned short> & selection)
  {
    this->SetNthInput(1, const_cast<LabelImageType *>(labels));
    m_Selection = selection;
    this->Modified();
  }
  const LabelImageType *
  GetMaskImage() const
  {
    return dynamic_cast<const LabelImageType *>(this->ProcessObject::GetInput(1));
  }
  const std::vector<unsigned short> &
  GetMaskSelection() const
  {
    return m_Selection;
  }
  /** A focus inside Z (third input; nullptr: none) whose viewpoint measures come from the same casts
   * (obscura::VisibilityChannel::SetFocus); needs ComputeViewpointInformation. */
  void
  SetFocusImage(const LabelImageType * labels, const std::vector<unsigned short> & selection)
  {
    this->SetNthInput(2, const_cast<LabelImageType *>(labels));
    m_FocusSelection = selection;
    this->Modified();
  }
  const LabelImageType *
  GetFocusImage() const
  {
    return dynamic_cast<const LabelImageType *>(this->ProcessObject::GetInput(2));
  }
  /** The directions used (the sphere's, or those given). */
  std::vector<glm::dvec3>
  GetViewpointDirections() const;

  TOutputImage *
  GetAmbientOcclusionOutput()
  {
    return dynamic_cast<TOutputImage *>(this->GetOutput(1));
  }
  RGBImageType *
  GetColorAmbientOcclusionOutput()
  {
    return dynamic_cast<RGBImageType *>(this->ProcessObject::GetOutput(2));
  }
  const obscura::ViewpointMeasures &
  GetViewpointMeasures() const
  {
    return m_Measures;
  }
  const obscura::ViewpointMeasures &
  GetFocusViewpointMeasures() const
  {
    return m_FocusMeasures;
  }
  itkGetConstMacro(MutualInformation, double);
  itkGetConstMacro(MaximumVoxelInformation, double);

  using DataObjectPointerArraySizeType = ProcessObject::DataObjectPointerArraySizeType;
  using Superclass::MakeOutput;
  DataObject::Pointer
  MakeOutput(DataObjectPointerArraySizeType idx) override;

  /** The device of the run (default the CPU threads): with kernels, each viewpoint's cast runs the visibility
   * kernel (obscura::VisibilityRayCaster::SetDevice), vis(z|v) within its fixed-point bound of the CPU's. */
  void
  SetDevice(const obscura::DeviceChoice & device)
  {
    m_Device = device;
    this->Modified();
  }
  const obscura::DeviceChoice &
  GetDevice() const
  {
    return m_Device;
  }

protected:
  VisibilityChannelImageFilter();
  ~VisibilityChannelImageFilter() override = default;
  void
  PrintSelf(std::ostream & os, Indent indent) const override;
  /** Viewpoint passes run in the engine (ray strips, voxel chunks), on this filter's threads; every input (the
   * label map too) is read whole and every output written whole (WholeImageFilter). */
  void
  GenerateData() override;

private:
  int                         m_NumberOfViewpoints{ 42 };
  double                      m_RaySpacing{ 0.0 };
  double                      m_SampleDistance{ 0.0 };
  bool                        m_ComputeAmbientOcclusion{ false };
  bool                        m_ComputeColorAmbientOcclusion{ false };
  bool                        m_ComputeViewpointEntropy{ false };
  bool                        m_ComputeViewpointInformation{ false };
  double                      m_MutualInformation{ 0.0 };
  double                      m_MaximumVoxelInformation{ 0.0 };
  obscura::Classification     m_Classification;
  std::vector<glm::dvec3>     m_Viewpoints, m_Colors;
  std::vector<unsigned short> m_Selection, m_FocusSelection;
  obscura::ViewpointMeasures  m_Measures, m_FocusMeasures;
  obscura::DeviceChoice       m_Device;
};
} // namespace itk

#ifndef ITK_MANUAL_INSTANTIATION
#  include "itkVisibilityChannelImageFilter.hxx"
#endif
#endif
