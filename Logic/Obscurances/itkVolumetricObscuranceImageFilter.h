// SPDX-License-Identifier: BSD-3-Clause
#ifndef itkVolumetricObscuranceImageFilter_h
#define itkVolumetricObscuranceImageFilter_h
#include "itkWholeImageFilter.h"
#include "obscuraClassification.h"
#include "obscuraEnumNames.h"
#include "obscuraFilterDevice.h"
#include "obscuraImageTypes.h"
#include "obscuraObscuranceKernel.h"
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>
#include <cstdint>
#include <ostream>

namespace itk
{
/** \brief Enumerations of VolumetricObscuranceImageFilter. */
class ObscuranceEnums
{
public:
  /** The distance function rho(d): AllOrNothing (0: ambient occlusion), Linear (d / d_max, vicinity shading),
   * Exponential (1 - exp(-d / d_max), not normalised) or SquareRoot (sqrt(d / d_max), the thesis' choice); the
   * kernel's enum, so that the sweep's two paths share it. */
  using Rho = obscura::kernels::ObscuranceRho;
  /** What "density" the occlusion test compares. */
  enum class Density : uint8_t
  {
    Intensity, ///< the voxel values (independent of the transfer function)
    Opacity    ///< the scalar opacity the classification assigns
  };
  /** Which directions eq. 5.1 integrates, and with what weight. */
  enum class Domain : uint8_t
  {
    Hemisphere, ///< eq. 5.1: the hemisphere around the surface normal, weighted by cos(theta) (default)
    Sphere      ///< every direction with weight 1, no normal (Obscura before issue 15)
  };
};
} // namespace itk

namespace obscura::kernels
{
/** For PrintSelf and test messages; beside the kernel's enum (in its namespace) for argument-dependent lookup. */
inline std::ostream &
operator<<(std::ostream & os, ObscuranceRho r)
{
  static const char * names[] = { "AllOrNothing", "Linear", "Exponential", "SquareRoot" };
  return os << names[int(r)];
}
} // namespace obscura::kernels

namespace itk
{
inline std::ostream &
operator<<(std::ostream & os, ObscuranceEnums::Density d)
{
  return os << (d == ObscuranceEnums::Density::Intensity ? "Intensity" : "Opacity");
}
inline std::ostream &
operator<<(std::ostream & os, ObscuranceEnums::Domain d)
{
  return os << (d == ObscuranceEnums::Domain::Hemisphere ? "Hemisphere" : "Sphere");
}

/** \class VolumetricObscuranceImageFilter
 * \brief Volumetric obscurances O(p) and, optionally, colour bleeding W(p) (thesis sec. 5.3.1, eqs. 5.1, 5.3).
 *
 * For each direction w of the viewpoint sphere (12 ... 2562 directions, obscura::ViewpointSphere, physical space),
 * the volume is swept with parallel 3D Bresenham lines (obscura::VoxelLines: every voxel on exactly one line). A
 * voxel q occludes p in direction w when q is the first voxel along w from p whose density is strictly greater
 * than p's (equal density does not occlude: a uniform region, the air included, would otherwise be occluded by its
 * own neighbour one step away). With d the distance from p to q, the direction's term is rho(d) when d <= d_max and
 * 1 otherwise. Along a line the nearest occluder of every voxel is found with the thesis' stack of still-unoccluded
 * voxels in decreasing density: the current voxel pops (and occludes) every stacked voxel of lower density, then is
 * pushed. Each voxel is pushed and popped once, so a line costs O(its length) whatever d_max.
 *
 * Domain (eq. 5.1): O(p) = sum_w c(p, w) term(w) / sum_w c(p, w). With Hemisphere (default), c = max(0, n . w),
 * n = -grad D / |grad D| the unit normal of the density D towards lower density (the outside of a dense object),
 * so only the open hemisphere counts, each direction by its cosine; the denominator is the discrete form of the
 * thesis' 1/pi (the cosine's integral over the hemisphere), so an unoccluded voxel gets exactly 1 and an open flat
 * surface about 1. Where grad D is exactly 0 (inside a uniform region, where eq. 5.1's "surface point" has no
 * normal) and with Domain Sphere, c = 1: the mean over the whole sphere. The authors' code (experimental3d,
 * ObscuranceThread::runDensity) weights by the cosine to the gradient normal too but divides by the global maximum
 * (Obscurance::normalize), which makes a voxel's value depend on the rest of the volume; the per-voxel sum does not.
 * grad D: central differences on the index grid (one-sided at the border), mapped to physical space by the
 * image's direction and spacing; n is stored as int16 (n_i rounded to 1/32767), which
 * kernels::ObscuranceNormalWeight() reads.
 *
 * Distances: one line step is the vector Step() of obscura::VoxelLines; its physical length is the distance
 * travelled per step, so d = steps * |spacing (.) step| mm. MaximumDistance is given in voxels of the smallest
 * spacing (d_max mm = MaximumDistance * min spacing): for isotropic volumes, voxels.
 *
 * Colour bleeding (spectral obscurances, eq. 5.3, second output, RGB): an occluded direction contributes the
 * occluder's colour (from the classification) times rho(d); an unoccluded one contributes AmbientColor; the same
 * weights c(p, w) and denominator as O. It needs
 * a classification. With Density == Opacity the classification's scalar opacity (per unit distance; gradient
 * opacity is not used) is the density; opacity is monotone in the per-step opacity, so the unit does not matter.
 *
 * Accumulation is in 32-bit fixed point (each direction's weighted term c * term rounded to 1 / floor((2^32 - 1) /
 * directions) by kernels::ObscuranceQuantize(), the denominator as the sum of the rounded weights), so sums are
 * exact integers and the
 * output is bit-identical for any thread count. Memory beyond the input: the density, its uint32 accumulator and
 * its int16 normal in one 16-byte cell per voxel (one cache line per line step), the uint32 denominator and the
 * float output; colour bleeding adds three uint32 accumulators and the RGB output.
 *
 * The computation is the kernel runner kernels::RunObscurance (cuda/kernels/obscuraObscuranceKernel.h: one thread
 * per line). By default it runs on the filter's multi-threader with the filter's number of work units
 * (obscura::ThreaderExecutor), directions one after the other, the lines of one direction in parallel (no two
 * lines share a voxel); each direction is an equal share of the progress, and AbortGenerateData stops the sweep
 * (itk::ProcessAborted) at the end of the current direction. With SetDevice() given a choice with kernels
 * (obscuraFilterDevice.h) it runs on the GPU or emulated: the same bits. A GPU thread's stack holds
 * kernels::kObscuranceStack entries, so a device run needs MaximumDistance + 1 below that (in voxels of the
 * smallest spacing); a larger d_max is refused with a one-line error rather than silently run on the CPU, whose
 * stack has no bound.
 * \ingroup Obscura
 */
template <typename TInputImage = obscura::VolumeType, typename TOutputImage = obscura::VolumeType>
class ITK_TEMPLATE_EXPORT VolumetricObscuranceImageFilter : public WholeImageFilter<TInputImage, TOutputImage>
{
public:
  ITK_DISALLOW_COPY_AND_MOVE(VolumetricObscuranceImageFilter);

  using Self = VolumetricObscuranceImageFilter;
  using Superclass = WholeImageFilter<TInputImage, TOutputImage>;
  using Pointer = SmartPointer<Self>;
  using ConstPointer = SmartPointer<const Self>;
  using InputImageType = TInputImage;
  using OutputImageType = TOutputImage;
  using ColorImageType = obscura::RGBVolumeType;
  using ColorType = typename ColorImageType::PixelType;
  using RhoEnum = ObscuranceEnums::Rho;
  using DensityEnum = ObscuranceEnums::Density;
  using DomainEnum = ObscuranceEnums::Domain;
  using DataObjectPointerArraySizeType = typename Superclass::DataObjectPointerArraySizeType;

  static_assert(std::is_same<typename TInputImage::PixelType, float>::value && TInputImage::ImageDimension == 3,
                "VolumetricObscuranceImageFilter reads float 3D volumes (obscura::VolumeType)");

  itkNewMacro(Self);
  itkTypeMacro(VolumetricObscuranceImageFilter, WholeImageFilter);

  /** Directions of the viewpoint sphere: 12, 42, 162 (default), 642 or 2562. */
  itkSetMacro(NumberOfDirections, unsigned int);
  itkGetConstMacro(NumberOfDirections, unsigned int);
  /** d_max in voxels of the smallest spacing (default 64). */
  itkSetMacro(MaximumDistance, double);
  itkGetConstMacro(MaximumDistance, double);
  itkSetEnumMacro(Rho, RhoEnum);
  itkGetEnumMacro(Rho, RhoEnum);
  itkSetEnumMacro(Density, DensityEnum);
  itkGetEnumMacro(Density, DensityEnum);
  /** Hemisphere (eq. 5.1, default) or Sphere. */
  itkSetEnumMacro(Domain, DomainEnum);
  itkGetEnumMacro(Domain, DomainEnum);
  /** Produce the RGB colour-bleeding output (GetColorOutput()); needs a classification. */
  itkSetMacro(ColorBleeding, bool);
  itkGetConstMacro(ColorBleeding, bool);
  itkBooleanMacro(ColorBleeding);
  /** Colour of unoccluded directions (default white, as in the thesis). */
  itkSetMacro(AmbientColor, ColorType);
  itkGetConstMacro(AmbientColor, ColorType);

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

  /** The device of the run (default the CPU threads). */
  itkSetMacro(Device, obscura::DeviceChoice);
  itkGetConstReferenceMacro(Device, obscura::DeviceChoice);
  /** What ran the last Update(): Device, or the CPU with the one-line notice of why its kernels gave way. */
  itkGetConstReferenceMacro(DeviceUsed, obscura::DeviceChoice);

  /** The colour-bleeding volume W (valid after Update() with ColorBleeding on). */
  ColorImageType *
  GetColorOutput();

  /** rho at x = d / d_max in (0, 1]. */
  static double
  Rho(RhoEnum rho, double x);

protected:
  VolumetricObscuranceImageFilter();
  ~VolumetricObscuranceImageFilter() override = default;
  void
  PrintSelf(std::ostream & os, Indent indent) const override;
  using Superclass::MakeOutput;
  DataObject::Pointer
  MakeOutput(DataObjectPointerArraySizeType idx) override;
  void
  VerifyPreconditions() ITKv5_CONST override;
  /** The sweep runs the lines of one direction in parallel, direction after direction (each direction a share of
   * the progress), on the filter's multi-threader with its number of work units; lines cross the whole volume, so
   * the whole input is read and the whole output written (WholeImageFilter). */
  void
  GenerateData() override;

private:
  unsigned int            m_NumberOfDirections{ 162 };
  double                  m_MaximumDistance{ 64.0 };
  RhoEnum                 m_Rho{ RhoEnum::SquareRoot };
  DensityEnum             m_Density{ DensityEnum::Intensity };
  DomainEnum              m_Domain{ DomainEnum::Hemisphere };
  bool                    m_ColorBleeding{ false };
  ColorType               m_AmbientColor;
  obscura::Classification m_Classification;
  obscura::DeviceChoice   m_Device;
  obscura::DeviceChoice   m_DeviceUsed;

  /** The kernel runner's view of the input and the settings; `omega` holds the directions p.omega points to. */
  void
  KernelInputs(obscura::kernels::ObscuranceGrid & grid, obscura::kernels::ObscuranceParameters & p,
               std::vector<double> & omega) const;
};
} // namespace itk

namespace obscura
{
/** The options' names in files and on command lines (ObscuraObscurances --rho, --density, --domain). */
template <>
struct EnumNames<itk::ObscuranceEnums::Rho>
{
  using Rho = itk::ObscuranceEnums::Rho;
  static constexpr EnumName<Rho> entries[] = { { Rho::SquareRoot, "sqrt" },
                                               { Rho::Linear, "linear" },
                                               { Rho::Exponential, "exponential" },
                                               { Rho::AllOrNothing, "all-or-nothing" } };
};
template <>
struct EnumNames<itk::ObscuranceEnums::Density>
{
  using Density = itk::ObscuranceEnums::Density;
  static constexpr EnumName<Density> entries[] = { { Density::Intensity, "intensity" },
                                                   { Density::Opacity, "opacity" } };
};
template <>
struct EnumNames<itk::ObscuranceEnums::Domain>
{
  using Domain = itk::ObscuranceEnums::Domain;
  static constexpr EnumName<Domain> entries[] = { { Domain::Hemisphere, "hemisphere" }, { Domain::Sphere, "sphere" } };
};
} // namespace obscura

#ifndef ITK_MANUAL_INSTANTIATION
#  include "itkVolumetricObscuranceImageFilter.hxx"
#endif
#endif
