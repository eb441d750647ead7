// SPDX-License-Identifier: BSD-3-Clause
#ifndef itkVolumetricAmbientOcclusionImageFilter_h
#define itkVolumetricAmbientOcclusionImageFilter_h
#include "itkSeparableNeighborhoodImageFilter.h"
#include "obscuraAmbientOcclusionEstimators.h"
#include "obscuraEnumNames.h"
#include <array>
#include <limits>
#include <ostream>
#include <vector>

namespace itk
{
/** \brief Enumerations of VolumetricAmbientOcclusionImageFilter. */
class VolumetricAmbientOcclusionEnums
{
public:
  /** How VAO(p) is estimated (see the filter): the kernel's enum, so that the filter's two paths share it. */
  using Method = obscura::kernels::AmbientOcclusionMethod;
  /** Which sphere eq. 6.4 counts over (see the filter). */
  enum class Neighbourhood : uint8_t
  {
    Centred,
    Tangent
  };
};
inline std::ostream &
operator<<(std::ostream & os, VolumetricAmbientOcclusionEnums::Neighbourhood n)
{
  return os << (n == VolumetricAmbientOcclusionEnums::Neighbourhood::Centred ? "Centred" : "Tangent");
}
} // namespace itk

namespace obscura
{
namespace kernels
{
/** For PrintSelf and test messages; beside the kernel's enum (in its namespace) for argument-dependent lookup. */
inline std::ostream &
operator<<(std::ostream & os, AmbientOcclusionMethod m)
{
  static const char * names[] = { "CDFReconstruction", "GaussianCDF", "Chebyshev", "Exact" };
  return os << names[int(m)];
}
} // namespace kernels

/** The options' names in files and on command lines (ObscuraVolumetricAO --method, --neighbourhood). */
template <>
struct EnumNames<itk::VolumetricAmbientOcclusionEnums::Method>
{
  using Method = itk::VolumetricAmbientOcclusionEnums::Method;
  static constexpr EnumName<Method> entries[] = { { Method::CDFReconstruction, "cdf" },
                                                  { Method::GaussianCDF, "gaussian" },
                                                  { Method::Chebyshev, "chebyshev" },
                                                  { Method::Exact, "exact" } };
};
template <>
struct EnumNames<itk::VolumetricAmbientOcclusionEnums::Neighbourhood>
{
  using Neighbourhood = itk::VolumetricAmbientOcclusionEnums::Neighbourhood;
  static constexpr EnumName<Neighbourhood> entries[] = { { Neighbourhood::Centred, "centred" },
                                                         { Neighbourhood::Tangent, "tangent" } };
};
} // namespace obscura

namespace itk
{

/** \class VolumetricAmbientOcclusionImageFilter
 * \brief Volumetric ambient occlusion VAO(p) = Pr[v <= v_p] over the sphere of radius R around each voxel
 * (thesis ch. 6, eq. 6.4): the unoccluded share of the neighbourhood, in [0, 1] (1: nothing denser around).
 *
 * Methods (obscura/obscuraAmbientOcclusionEstimators.h for the formulas and the treatment of ties):
 * - CDFReconstruction: t^beta from v_min, v_max, E[v] of the (2R+1)^3 box (eqs. 6.5-6.8);
 * - GaussianCDF: Phi((v_p - E[v]) / sigma) from the box mean and variance (eq. 6.9), erf by Winitzki's
 *   approximation (eqs. 6.10-6.11, ApproximateErf on, the thesis' choice) or std::erf;
 * - Chebyshev: Penner's one-sided Chebyshev estimate (the baseline the thesis compares with);
 * - Exact: the count of eq. 6.4 over the voxels inside the sphere (ellipsoid in voxels when the radius is in mm on
 *   a non-cubic grid), O(R^3) per voxel: the reference for tests and error tables.
 * The box estimates use the box that bounds the sphere (sec. 6.3.1: separable filtering), truncated to the
 * volume, as is the sphere of the exact count. With TieCorrection (default on) the CDF reconstruction and the
 * Gaussian add the exact share of the box at TieValue (default: the input's minimum, CT air or MRI background)
 * as a point mass; one box mean of [v == TieValue] more, and t^beta of the rest runs between the box minimum and
 * maximum of the voxels not at TieValue (the same two passes, the tied voxels left out). TieCorrection off is the
 * thesis' estimator as published.
 *
 * Neighbourhood. Centred (default): the sphere of radius R around p. Tangent: the tangent sphere of eq. 6.4, of
 * diameter R (sec. 6.4.1: the filter's radius is the sphere's diameter) touching p, its centre c = p + (R/2) n
 * with n = -grad v / |grad v| (central differences, physical units: towards lower values, the side light comes
 * from); the box estimates read the statistics of the box of radius round(R/2) at the voxel nearest c (clamped to
 * the volume), the exact count counts the voxels inside that sphere. Where the gradient is 0, c = p.
 *
 * Memory: the box statistics the method needs (2 or 3 float volumes, plus the tie share) and the output is
 * written over the mean (with the tangent sphere, one float volume more). Bit-identical for any thread count.
 *
 * Device: with SetDevice() given a choice with kernels, the box estimates run as CUDA kernels on the whole image
 * (cuda/obscuraAmbientOcclusion.h; the same estimator functions, bit-identical emulated, within one float rounding
 * on a GPU whose pow/erf/expm1 are not glibc's); Method::Exact stays on the threads.
 * \ingroup Obscura
 */
template <typename TInputImage, typename TOutputImage = Image<float, 3>>
class ITK_TEMPLATE_EXPORT VolumetricAmbientOcclusionImageFilter
  : public SeparableNeighborhoodImageFilter<TInputImage, TOutputImage>
{
public:
  ITK_DISALLOW_COPY_AND_MOVE(VolumetricAmbientOcclusionImageFilter);

  using Self = VolumetricAmbientOcclusionImageFilter;
  using Superclass = SeparableNeighborhoodImageFilter<TInputImage, TOutputImage>;
  using Pointer = SmartPointer<Self>;
  using ConstPointer = SmartPointer<const Self>;
  using typename Superclass::RadiusType;
  using FloatImageType = TOutputImage;

  static_assert(std::is_same<typename TOutputImage::PixelType, float>::value, "the output is float");

  using Method = VolumetricAmbientOcclusionEnums::Method;
  using Neighbourhood = VolumetricAmbientOcclusionEnums::Neighbourhood;
  using CentreType = std::array<double, 3>;

  itkNewMacro(Self);
  itkTypeMacro(VolumetricAmbientOcclusionImageFilter, SeparableNeighborhoodImageFilter);

  itkSetEnumMacro(Method, Method);
  itkGetEnumMacro(Method, Method);
  /** Centred (default) or the tangent sphere (see the class comment). */
  itkSetEnumMacro(Neighbourhood, Neighbourhood);
  itkGetEnumMacro(Neighbourhood, Neighbourhood);
  /** Winitzki's erf (true, default) or std::erf, for GaussianCDF. */
  itkSetMacro(ApproximateErf, bool);
  itkGetConstMacro(ApproximateErf, bool);
  itkBooleanMacro(ApproximateErf);
  itkSetMacro(TieCorrection, bool);
  itkGetConstMacro(TieCorrection, bool);
  itkBooleanMacro(TieCorrection);
  /** The value whose exact share is a point mass; NaN (default): the input's minimum. */
  itkSetMacro(TieValue, double);
  itkGetConstMacro(TieValue, double);
  /** The tie value used by the last update (NaN when no tie correction ran). */
  itkGetConstMacro(TieValueUsed, double);

  /** One row of the exact count's neighbourhood: the offsets (dx + i, dy, dz) for i in [0, count). */
  struct SphereRow
  {
    long dx, dy, dz, count;
  };
  /** The offsets of the exact count, a row along x per (dy, dz): inside the ellipsoid sum (d_i / R_i)^2 <= 1 (an
   * axis of radius 0 contributes offset 0 only). */
  static std::vector<SphereRow>
  SphereRows(const RadiusType & radius);
  /** The exact AO of eq. 6.4 at voxel (x, y, z) of \p input: the share of the voxels at the offsets of \p rows
   * inside the volume whose value is <= v_p (what Method::Exact computes everywhere; for error tables on a sample). */
  static double
  ExactOcclusionAt(const TInputImage * input, const std::vector<SphereRow> & rows, long x, long y, long z);

  /** The centre of the tangent sphere of voxel (x, y, z) for the filter's radius \p radius, in continuous voxel
   * indices: p + (radius / 2) n, n the unit outward normal -grad v / |grad v| in physical space (p where the
   * gradient is 0). */
  static CentreType
  TangentCentre(const TInputImage * input, const RadiusType & radius, long x, long y, long z);
  /** The exact AO of eq. 6.4 over the tangent sphere of voxel (x, y, z): the share of the voxels q inside the
   * volume with sum ((q_d - c_d) / (radius_d / 2))^2 <= 1 whose value is <= v_p (p itself is on the sphere). */
  static double
  ExactTangentOcclusionAt(const TInputImage * input, const RadiusType & radius, long x, long y, long z);

protected:
  VolumetricAmbientOcclusionImageFilter() = default;
  ~VolumetricAmbientOcclusionImageFilter() override = default;
  void
  PrintSelf(std::ostream & os, Indent indent) const override;
  void
  GenerateData() override;

private:
  void
  ExactCount(const RadiusType & radius);
  /** The box estimates by the kernels of obscuraAmbientOcclusionKernel.h: on the filter's threads
   * (obscura::ThreaderExecutor), or on the device of SetDevice() when it has kernels. */
  void
  BoxEstimate(const RadiusType & sphereRadius);

  Method        m_Method{ Method::CDFReconstruction };
  Neighbourhood m_Neighbourhood{ Neighbourhood::Centred };
  bool          m_ApproximateErf{ true };
  bool          m_TieCorrection{ true };
  double        m_TieValue{ std::numeric_limits<double>::quiet_NaN() };
  double        m_TieValueUsed{ std::numeric_limits<double>::quiet_NaN() };
};
} // namespace itk

#ifndef ITK_MANUAL_INSTANTIATION
#  include "itkVolumetricAmbientOcclusionImageFilter.hxx"
#endif
#endif
