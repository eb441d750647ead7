// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraVisibilityChannel_h
#define obscuraVisibilityChannel_h
#include "obscuraHugePageAllocator.h"
#include "obscuraImageTypes.h"
#include "obscuraOpacityModulation.h"
#include "obscuraVisibilityRayCaster.h"
#include <glm/vec3.hpp>
#include <functional>
#include <vector>

namespace obscura
{
/** \brief What a visibility-channel computation should produce; each part costs only when asked for. */
struct ChannelRequest
{
  bool voxelInformation = true;       ///< VOMI I(z;V) (and from it AO = 1 - normalised VOMI)
  bool colorAmbientOcclusion = false; ///< CAO per colour channel (needs viewpoint colours): 6 more doubles per voxel
  bool viewpointEntropy = false;      ///< H(Z|v) per viewpoint: from the first pass, no extra memory
  bool viewpointInformation = false;  ///< I(v;Z) and INF(v) per viewpoint: a second pass over the viewpoints
};

/** \brief Per-viewpoint measures (thesis eqs. 3.2, 3.3, 3.10); entries are empty unless requested. */
struct ViewpointMeasures
{
  std::vector<double> visibility;        ///< vis(v) = sum_z vis(z|v)
  std::vector<double> probability;       ///< p(v) = vis(v) / sum_v vis(v)
  std::vector<double> entropy;           ///< H(Z|v), bits
  std::vector<double> mutualInformation; ///< I(v;Z), bits
  std::vector<double> informativeness;   ///< INF(v) = sum_z p(v|z) I(z;V), bits
};

/** \brief The information channel V -> Z between a set of viewpoints and the voxels, and its reversal Z -> V
 * (thesis sec. 2.9 and chapter 3), computed without ever storing p(Z|V).
 *
 * With w_v(z) = vis(z|v), W_v = vis(v) and T = sum_v W_v: p(v) = W_v / T, p(z|v) = w_v(z) / W_v,
 * p(z) = S(z) / T with S(z) = sum_v w_v(z), and p(v|z) = w_v(z) / S(z). Then
 *   I(z;V) = sum_v p(v|z) log(p(v|z)/p(v)) = sum_v p(v|z) log p(z|v) - log p(z) = C(z)/S(z) - log(S(z)/T)
 * with C(z) = sum_v w_v(z) log w_v(z)/W_v. S and C are accumulated in ONE ray-casting pass per viewpoint (two
 * doubles per voxel, plus the caster's per-viewpoint buffer). Colour ambient occlusion (eq. 3.8),
 *   CAO_a(z) = sum_v I(z;v)(1 - c_a(v)) = (C_a(z) - S_a(z) log p(z)) / S(z)
 * with C_a = sum_v w_v (1 - c_a(v)) log p(z|v) and S_a = sum_v w_v (1 - c_a(v)), comes from the same pass.
 * I(v;Z) = -H(Z|v) - sum_z p(z|v) log p(z) and INF(v) pair each viewpoint with the final p(Z) and I(Z;V), so they
 * need a second pass (the only one).
 *
 * Cancellation: C/S is a weighted mean of log p(z|v), about -log(number of visible voxels) (-20 to -30 bits), and
 * log p(z) is of the same size; their difference I(z;V) is small for voxels seen evenly from everywhere, so its
 * absolute error is about 30 * 2^-52 bits. Values within that of zero are clamped to 0 (I(z;V) is a divergence).
 * Terms with w_v(z) = 0 are left out (0 log 0 = 0). Logarithms are base 2.
 *
 * Unseen voxels (S(z) = 0, p(z) = 0: no viewpoint sees them; the thesis' sums leave them undefined) get
 * I(z;V) = 0, i.e. AO 1 and colour AO white: no information, as in the authors' code (experimental3d,
 * ViewpointInformationChannel::computeVomiCpu skips p(v|z) = 0/0), never NaN. Most unseen voxels are transparent
 * ones next to the visible surface; a renderer interpolating the AO there would darken that surface if they were
 * black. A transfer function under which no viewpoint sees anything (T = 0) is an obscura::Error.
 *
 * A mask restricts Z to a segment: rays still composite every voxel (occluders outside the segment still
 * occlude), but only voxels inside count; voxels outside are not in Z and get the same neutral values (VOMI 0,
 * AO 1, colour AO white). Results are bit-identical for any number of threads. */
class VisibilityChannel
{
public:
  using Progress = std::function<void(double)>;

  /** The caster must be configured (volume, transfer function, spacing); it is used as is. */
  void
  SetCaster(const VisibilityRayCaster * caster)
  {
    m_Caster = caster;
  }
  /** Viewpoint directions (from the volume centre to the viewer), e.g. a ViewpointSphere or a subset of it. */
  void
  SetViewpoints(const std::vector<glm::dvec3> & directions)
  {
    m_Viewpoints = directions;
  }
  /** One RGB colour in [0,1] per viewpoint, for colour ambient occlusion. */
  void
  SetViewpointColors(const std::vector<glm::dvec3> & colors)
  {
    m_Colors = colors;
  }
  /** Restrict Z to voxels whose label is selected (labels on the volume's grid); nullptr: every voxel. */
  void
  SetMask(const LabelMapType * labels, const std::vector<unsigned short> & selection);
  /** A focus F inside Z (labels on the volume's grid; nullptr: none) whose own viewpoint measures FocusMeasures()
   * are computed in the same casts: p(z|v) = w_v(z) / W^F_v over F with the same S(z) (a voxel's sum over the
   * viewpoints), hence exactly what a channel masked to F gives, bit for bit, at no extra cast. Needs
   * viewpointInformation (its I(v;F) comes from the second pass). */
  void
  SetFocus(const LabelMapType * labels, const std::vector<unsigned short> & selection);

  /** `progress` hears the fraction done after each viewpoint. `filter`, when given, is the ITK filter the
   * computation runs for: every loop runs on its threader with its number of work units, each viewpoint's cast is
   * that viewpoint's share of the filter's progress, and the filter's AbortGenerateData stops the casts with
   * itk::ProcessAborted (see obscuraFilterThreading.h). */
  void
  Compute(const ChannelRequest & request, const Progress & progress = {}, itk::ProcessObject * filter = nullptr);

  using VoxelValues = std::vector<double, HugePageAllocator<double>>;
  /** I(z;V) in bits per voxel (x fastest), with the unseen-voxel rule above. Double: with S, C and the caster's
   * buffer that is 4 doubles per voxel at the peak (6 more with colour AO). */
  const VoxelValues &
  VoxelInformation() const
  {
    return m_Vomi;
  }
  double
  MaximumVoxelInformation() const
  {
    return m_MaxVomi;
  }
  /** 1 - I(z;V) / max I: the ambient occlusion of sec. 3.4.1 (1: unoccluded). "Normalised between 0 and 1" is
   * read as a division by the maximum: I(z;V) = 0 is an absolute zero (p(V|z) = p(V), seen exactly like the
   * average), and the authors' min-max (experimental3d VomiVoxelShader) takes the minimum over every voxel,
   * unseen ones included, which is 0 on any volume with an unseen voxel. */
  std::vector<float>
  AmbientOcclusion() const;
  /** Per voxel r,g,b: 1 - CAO_a(z) / max_z CAO_a(z), each channel normalised by its own maximum (a channel whose
   * maximum is 0, white on every viewpoint, gives the AO), clamped to [0, 1] (CAO_a may be negative). One colour c
   * on every viewpoint gives CAO_a = (1 - c_a) I(z;V), hence the plain AO in every channel, as sec. 3.4.2 says.
   * Unseen voxels and voxels outside the mask: 1. */
  const std::vector<float> &
  ColorAmbientOcclusion() const
  {
    return m_Cao;
  }
  const ViewpointMeasures &
  Measures() const
  {
    return m_Measures;
  }
  /** With a focus: visibility and probability per viewpoint, and mutualInformation I(v;F) (empty when no viewpoint
   * sees the focus; probability then all 0). Entropy and informativeness are not computed for the focus. */
  const ViewpointMeasures &
  FocusMeasures() const
  {
    return m_FocusMeasures;
  }
  /** I(V;Z) = sum_z p(z) I(z;V), bits. */
  double
  MutualInformation() const
  {
    return m_MutualInformation;
  }
  std::size_t
  SeenVoxels() const
  {
    return m_Seen;
  }

private:
  /** Casts viewpoint v into `buffer` (reused across viewpoints), zeroes voxels outside the mask, returns vis(v). */
  double
  CastViewpoint(std::size_t v, VisibilityResult & buffer, itk::ProcessObject * filter = nullptr) const;

  /** Compute()'s steps: the first pass over the viewpoints, then what is computed from its sums (the second pass,
   * with viewpointInformation, casts every viewpoint again). */
  struct ViewpointSums;
  ViewpointSums
  SumViewpoints(const ChannelRequest & request, const Progress & progress, itk::ProcessObject * filter) const;
  void
  ComputeVomi(const ViewpointSums & sums, itk::ProcessObject * filter);
  void
  ComputeColorAmbientOcclusion(const ViewpointSums & sums, itk::ProcessObject * filter);
  void
  SetViewpointMeasures(const ViewpointSums & sums);
  void
  ComputeViewpointInformation(const ViewpointSums & sums, const Progress & progress, itk::ProcessObject * filter);

  const VisibilityRayCaster * m_Caster = nullptr;
  std::vector<glm::dvec3>     m_Viewpoints, m_Colors;
  const LabelMapType *        m_Labels = nullptr, *m_FocusLabels = nullptr;
  std::vector<unsigned char>  m_Selected, m_FocusSelected;
  VoxelValues                 m_Vomi;
  std::vector<float>          m_Cao;
  double                      m_MaxVomi = 0.0, m_MutualInformation = 0.0;
  std::size_t                 m_Seen = 0;
  ViewpointMeasures           m_Measures, m_FocusMeasures;
};

/** \brief Colours for every viewpoint from colours given at a few directions: inverse angular-distance weighting
 * (power 2) on the sphere, exact at the given directions. */
std::vector<glm::dvec3>
InterpolateViewpointColors(const std::vector<glm::dvec3> & viewpoints, const std::vector<glm::dvec3> & directions,
                           const std::vector<glm::dvec3> & colors);

/** \brief Focus+context opacity factor from normalised VOMI (thesis eq. 3.9): k_l * I if I < t_l, k_h * I if
 * I > t_h, else 1. Multiplying a transfer function's opacity by it (any transfer function, not only the one the
 * VOMI was computed with) gives A'(z). */
inline float
FocusContextFactor(float normalizedVomi, double tl, double th, double kl, double kh)
{
  return ThresholdedOpacityFactor(normalizedVomi, tl, th, kl, kh);
}
} // namespace obscura
#endif
