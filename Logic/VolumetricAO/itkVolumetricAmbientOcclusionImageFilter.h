#ifndef itkVolumetricAmbientOcclusionImageFilter_h
#define itkVolumetricAmbientOcclusionImageFilter_h
#include "itkSeparableNeighborhoodImageFilter.h"
#include "obscuraAmbientOcclusionEstimators.h"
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
  /** How VAO(p) is estimated (see the filter). */
  enum class Method : uint8_t
  {
    CDFReconstruction,
    GaussianCDF,
    Chebyshev,
    Exact
  };
};
inline std::ostream &
operator<<(std::ostream & os, VolumetricAmbientOcclusionEnums::Method m)
{
  static const char * names[] = { "CDFReconstruction", "GaussianCDF", "Chebyshev", "Exact" };
  return os << names[int(m)];
}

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
 * as a point mass; one box mean of [v == TieValue] more.
 *
 * Memory: the box statistics the method needs (2 or 3 float volumes, plus the tie share) and the output is
 * written over the mean. Bit-identical for any thread count.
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

  itkNewMacro(Self);
  itkTypeMacro(VolumetricAmbientOcclusionImageFilter, SeparableNeighborhoodImageFilter);

  void
  SetMethod(Method m)
  {
    if (m != m_Method)
    {
      m_Method = m;
      this->Modified();
    }
  }
  Method
  GetMethod() const
  {
    return m_Method;
  }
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

  /** The offsets of the exact count: inside the ellipsoid sum (d_i / R_i)^2 <= 1 (an axis of radius 0
   * contributes offset 0 only). */
  static std::vector<std::array<long, 3>>
  SphereOffsets(const RadiusType & radius);
  /** The exact AO of eq. 6.4 at voxel (x, y, z) of \p input: the share of the voxels at \p offsets inside the
   * volume whose value is <= v_p (what Method::Exact computes everywhere; for error tables on a sample). */
  static double
  ExactOcclusionAt(const TInputImage * input, const std::vector<std::array<long, 3>> & offsets, long x, long y, long z);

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

  Method m_Method{ Method::CDFReconstruction };
  bool   m_ApproximateErf{ true };
  bool   m_TieCorrection{ true };
  double m_TieValue{ std::numeric_limits<double>::quiet_NaN() };
  double m_TieValueUsed{ std::numeric_limits<double>::quiet_NaN() };
};
} // namespace itk

#ifndef ITK_MANUAL_INSTANTIATION
#  include "itkVolumetricAmbientOcclusionImageFilter.hxx"
#endif
#endif
