// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraTransferFunctionOptimizer_h
#define obscuraTransferFunctionOptimizer_h
#include "obscuraBinVisibilityRayCaster.h"
#include "obscuraEnumNames.h"
#include <functional>
#include <string>
#include <vector>

namespace obscura
{
/** Floor on the target in the divergence: q_b = 0 where p_b > 0 would make D_KL infinite (eq. 8.6); the term
 * becomes p_b log2(p_b / 1e-12) (at most ~40 bits times p_b), finite, and its gradient drives alpha_b to 0. */
constexpr double kTargetFloor = 1e-12;
/** Opacity at which the gradient of a bin with alpha_b = 0 is evaluated: p_b log2 p_b has an infinite slope at 0,
 * so the limit is taken at p_b = (e_b / E) * 1e-9 instead, a finite push out of zero when the target wants the bin. */
constexpr double kOpacityFloor = 1e-9;

/** Opacity a step is scaled by for a bin at alpha = 0 (see TransferFunctionOptimizer). */
constexpr double kStepOpacityFloor = 1e-3;

/** \brief Per-bin statistics of the volume the targets are built from (sec. 8.4.1). */
struct BinStatistics
{
  std::vector<double> occurrence;               ///< voxels per bin
  std::vector<double> maximumDistance;          ///< max |z - c| (mm) of the bin's voxels (eq. 8.9); 0 for empty bins
  double              maximumDistanceAll = 0.0; ///< d_max
};
/** Counts the bins of every voxel (the voxel's own intensity, gradient and slot). */
BinStatistics
ComputeBinStatistics(const VolumeType * volume, const VolumeType * gradient, const std::vector<std::uint8_t> * slots,
                     const BinLayout & layout);

/** Global target factors (eqs. 8.7-8.11); a target is a product of them, e.g. occurrence*gradient. */
enum class TargetFactor
{
  Uniform,    ///< 1 on bins with voxels (eq. 8.7 over the bins that exist: an empty bin cannot be seen)
  Occurrence, ///< eq. 8.8
  Depth,      ///< d_max - max |z - c| (eq. 8.9)
  Intensity,  ///< bin centre - lowest bin edge (eq. 8.10, shifted so that CT's negative HU weigh >= 0)
  Gradient    ///< gradient bin centre (eq. 8.11, needs gradient bins)
};
/** Parses "occurrence*gradient*depth" (names: uniform, occurrence, depth, intensity, gradient). */
std::vector<TargetFactor>
ParseTarget(const std::string & text, const std::string & origin = "--target");
/** q(b) = prod factors * importance(b), normalised (sec. 8.4.1.2). Throws obscura::Error when it sums to 0. */
std::vector<double>
BuildTarget(const std::vector<TargetFactor> & factors, const BinStatistics & stats, const BinLayout & layout,
            const std::vector<double> & importance);

/** The distance between the visibility distribution p and the target q. */
enum class DivergenceKind
{
  Global,    ///< GID, eq. 8.12 on p(B) = sum_v p(v) p(B|v)
  Viewpoint, ///< VID, eq. 8.13 on p(B|v) of one viewpoint
  Euclidean  ///< Correa and Ma: ||p - q||_2
};
template <>
struct EnumNames<DivergenceKind>
{
  static constexpr EnumName<DivergenceKind> entries[] = { { DivergenceKind::Global, "global" },
                                                          { DivergenceKind::Viewpoint, "viewpoint" },
                                                          { DivergenceKind::Euclidean, "euclidean" } };
};

/** D_KL(p||q) in bits with 0 log 0 = 0 and the target floor kTargetFloor. */
double
KullbackLeibler(const std::vector<double> & p, const std::vector<double> & q);
double
EuclideanDistance(const std::vector<double> & p, const std::vector<double> & q);

/** \brief dD/dalpha_i under the thesis' model p_i = e_i alpha_i / E (eqs. 8.17-8.24):
 *  KL: p_i / (alpha_i (1 - p_i)) (log2(p_i / q_i) - D); Euclidean: the same derivation for ||p - q||:
 *  p_i / (alpha_i (1 - p_i)) ((p_i - q_i) - sum_j (p_j - q_j) p_j) / D.
 * p_i / alpha_i is taken as e_i / E (its value at any alpha_i, so alpha_i = 0 is no division), the one bin with
 * p_i > 1/2 gets 1 - p_i and its sums over the other bins directly (no cancellation as p_i -> 1; exactly 1: 0),
 * and alpha_i = 0 is evaluated at kOpacityFloor. `coverage` is e, `alpha` the opacities, E = sum alpha e. */
std::vector<double>
DivergenceGradient(DivergenceKind kind, const std::vector<double> & coverage, const std::vector<double> & alpha,
                   const std::vector<double> & q);

/** Which gradient the objective gives. */
enum class GradientModel
{
  Thesis, ///< eqs. 8.16-8.26: the transparencies in front of every sample are taken as fixed (eq. 8.18)
  Exact   ///< the exact derivative of the rendered objective, occlusion included (one more cast, reverse mode)
};
template <>
struct EnumNames<GradientModel>
{
  static constexpr EnumName<GradientModel> entries[] = { { GradientModel::Exact, "exact" },
                                                         { GradientModel::Thesis, "thesis" } };
};
/** Largest opacity the optimiser gives a bin: at exactly 1 nothing behind a sample is marched, and the exact
 * gradient's occlusion term (which divides by 1 - alpha) would be lost. */
constexpr double kMaximumOpacity = 1.0 - 1e-6;

/** \brief The objective F(A) = (1 - beta) D - beta E / E_max (eq. 8.14) and its gradient (eq. 8.16, 8.26), from a
 * caster and a set of viewpoints. */
class TransferFunctionObjective
{
public:
  struct Value
  {
    double              objective = 0.0, divergence = 0.0, energy = 0.0, maximumEnergy = 0.0;
    std::vector<double> p;        ///< visibility distribution over the bins
    std::vector<double> coverage; ///< e (pooled over viewpoints for GID and Euclidean)
    std::vector<double> gradient; ///< dF/dalpha
  };
  void
  SetCaster(const BinVisibilityRayCaster * caster)
  {
    m_Caster = caster;
  }
  void
  SetViewpoints(const std::vector<glm::dvec3> & directions)
  {
    m_Directions = directions;
  }
  void
  SetTarget(const std::vector<double> & q)
  {
    m_Target = q;
  }
  void
  SetDivergence(DivergenceKind kind, int viewpoint = 0);
  void
  SetBeta(double beta)
  {
    m_Beta = beta;
  }
  void
  SetGradientModel(GradientModel m)
  {
    m_Gradient = m;
  }
  GradientModel
  GetGradientModel() const
  {
    return m_Gradient;
  }
  double
  GetBeta() const
  {
    return m_Beta;
  }
  const std::vector<double> &
  GetTarget() const
  {
    return m_Target;
  }
  DivergenceKind
  GetDivergence() const
  {
    return m_Kind;
  }
  /** Renders every viewpoint (only the chosen one for VID) under alpha and evaluates F; with `gradient` also dF. */
  Value
  Evaluate(const std::vector<double> & alpha, bool gradient = true) const;
  /** Visibility distribution of each viewpoint p(B|v) under alpha (for reports). */
  std::vector<std::vector<double>>
  ViewpointDistributions(const std::vector<double> & alpha) const;

private:
  const BinVisibilityRayCaster * m_Caster = nullptr;
  std::vector<glm::dvec3>        m_Directions;
  std::vector<double>            m_Target;
  DivergenceKind                 m_Kind = DivergenceKind::Global;
  int                            m_Viewpoint = 0;
  double                         m_Beta = 0.0;
  GradientModel                  m_Gradient = GradientModel::Thesis;
};

/** \brief Steepest descent on the opacity vector (sec. 8.4.3): A_t = A_{t-1} - s * grad F with a step per bin,
 * s_i = eta_i alpha_i (1 - p_i) E / e_i, the inverse of the scale of the bin's own gradient (eq. 8.24), so that the
 * step is the same for 256 or 4096 bins; eta_i (initialStep) is halved when the bin's gradient changes sign (the
 * minimum was passed, as the thesis) and grows by stepGrowth (up to 1) while it keeps its sign. Opacities are clamped
 * to [0, kMaximumOpacity]; the best A so far is kept (the thesis' global minimum). Stops when D <= threshold (beta =
 * 0: F <= threshold, as the thesis), when no step can change anything, or after maxIterations.
 *
 * Beyond sec. 8.4.3, each switchable for the convergence table (ObscuraBenchTransferFunction, "optimiser_extras"):
 * stepGrowth > 1 (on); restart (off: an iteration that makes F worse than the best goes back to the best with
 * every eta halved, exactly: the iteration after a restart neither grows nor halves, since it repeats the best's
 * gradient); stallWindow (on: for beta > 0, where F has no known floor, stop when the best F improved by less than
 * `threshold` over that many iterations). Without restart a worse iteration is stepped from, as the thesis. Pinned bins
 * (Options::pinned) keep their starting opacity exactly: they take no step. */
class TransferFunctionOptimizer
{
public:
  struct Options
  {
    double threshold = 0.001;
    int    maxIterations = 100;
    double initialStep = 0.5; ///< eta: the fraction of the model's exact correction taken at first
    double stepGrowth = 1.2;  ///< eta grows while the bin's gradient keeps its sign, up to 1; 1 = fixed eta
    /** A worse iteration goes back to the best with eta halved. Off: it converged no faster in the optimiser
     * benchmark (`optimiser_extras`, README: where Obscura departs from the thesis), and the thesis keeps the best
     * without going back to it. */
    bool restart = false;
    int  stallWindow = 5; ///< beta > 0: stop after this many iterations gaining < threshold; 0 = never
    /** Per bin, 1 = held at its starting opacity (a design's background bins, at 0); empty pins nothing, else one
     * entry per bin (Run throws obscura::Error otherwise). */
    std::vector<std::uint8_t> pinned;
  };
  struct Iteration
  {
    int                 iteration;
    double              objective, divergence, energy, seconds;
    std::vector<double> alpha; ///< the opacities this iteration evaluated (a restart's return to the best is not one)
  };
  struct Result
  {
    std::vector<double>              alpha; ///< the best opacity vector
    TransferFunctionObjective::Value best, initial;
    std::vector<Iteration>           history;
    int                              iterations = 0;
    bool                             converged = false;
    std::string                      stopReason;
  };
  void
  SetOptions(const Options & o)
  {
    m_Options = o;
  }
  const Options &
  GetOptions() const
  {
    return m_Options;
  }
  Result
  Run(const TransferFunctionObjective & objective, std::vector<double> alpha,
      const std::function<void(const Iteration &)> & observer = {}) const;

private:
  Options m_Options;
};
} // namespace obscura
#endif
