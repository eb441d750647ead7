// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraTransferFunctionOptimizer.h"
#include "obscuraError.h"
#include <glm/geometric.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

namespace obscura
{
BinStatistics
ComputeBinStatistics(const VolumeType * volume, const VolumeType * gradient, const std::vector<std::uint8_t> * slots,
                     const BinLayout & layout)
{
  const VolumeGeometry g = VolumeGeometry::FromImage(volume);
  BinStatistics        s;
  s.occurrence.assign(layout.BinCount(), 0.0);
  s.maximumDistance.assign(layout.BinCount(), 0.0);
  const float * v = volume->GetBufferPointer();
  const float * gm = layout.gradientBins > 1 ? gradient->GetBufferPointer() : nullptr;
  std::size_t   z = 0;
  for (int k = 0; k < g.size[2]; ++k)
    for (int j = 0; j < g.size[1]; ++j)
      for (int i = 0; i < g.size[0]; ++i, ++z)
      {
        const int b = layout.Bin(v[z], gm ? gm[z] : 0.0, slots && layout.slotCount > 1 ? (*slots)[z] : 0);
        s.occurrence[b] += 1.0;
        const double d = glm::length(g.IndexToPhysical(glm::dvec3(i, j, k)) - g.centre);
        s.maximumDistance[b] = std::max(s.maximumDistance[b], d);
        s.maximumDistanceAll = std::max(s.maximumDistanceAll, d);
      }
  return s;
}

std::vector<TargetFactor>
ParseTarget(const std::string & text, const std::string & origin)
{
  std::vector<TargetFactor> out;
  std::istringstream        in(text);
  std::string               item;
  while (std::getline(in, item, '*'))
  {
    item.erase(0, item.find_first_not_of(" \t"));
    item.erase(item.find_last_not_of(" \t") + 1);
    if (item == "uniform")
      out.push_back(TargetFactor::Uniform);
    else if (item == "occurrence")
      out.push_back(TargetFactor::Occurrence);
    else if (item == "depth")
      out.push_back(TargetFactor::Depth);
    else if (item == "intensity")
      out.push_back(TargetFactor::Intensity);
    else if (item == "gradient")
      out.push_back(TargetFactor::Gradient);
    else
      throw Error(origin,
                  "target '" + item + "' is not one of uniform, occurrence, depth, intensity, gradient (joined by *)");
  }
  if (out.empty())
    throw Error(origin, "empty target");
  return out;
}

std::vector<double>
BuildTarget(const std::vector<TargetFactor> & factors, const BinStatistics & stats, const BinLayout & layout,
            const std::vector<double> & importance)
{
  const int           n = layout.BinCount();
  std::vector<double> q(n, 0.0);
  double              sum = 0.0;
  for (int b = 0; b < n; ++b)
  {
    if (stats.occurrence[b] <= 0.0)
      continue; // a bin without voxels can never be seen
    double w = importance.empty() ? 1.0 : importance[b];
    for (TargetFactor f : factors)
      switch (f)
      {
        case TargetFactor::Uniform:
          break;
        case TargetFactor::Occurrence:
          w *= stats.occurrence[b];
          break;
        case TargetFactor::Depth:
          w *= stats.maximumDistanceAll - stats.maximumDistance[b];
          break;
        case TargetFactor::Intensity:
          w *= layout.IntensityCentre(b) - layout.intensityLow;
          break;
        case TargetFactor::Gradient:
          if (layout.gradientBins < 2)
            throw Error("target", "the gradient factor (eq. 8.11) needs gradient bins (2D binning)");
          w *= layout.GradientCentre(b);
          break;
      }
    q[b] = w;
    sum += w;
  }
  if (!(sum > 0.0))
    throw Error("target", "the target distribution is zero on every bin (importance 0 everywhere?)");
  for (double & v : q)
    v /= sum;
  return q;
}

double
KullbackLeibler(const std::vector<double> & p, const std::vector<double> & q)
{
  double d = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p[i] > 0.0)
      d += p[i] * std::log2(p[i] / std::max(q[i], kTargetFloor));
  return d;
}

double
EuclideanDistance(const std::vector<double> & p, const std::vector<double> & q)
{
  double s = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    s += (p[i] - q[i]) * (p[i] - q[i]);
  return std::sqrt(s);
}

namespace
{
/** p = alpha e / E; when nothing is visible (E = 0) the limit of equal vanishing opacities, e / sum e. */
std::vector<double>
Distribution(const std::vector<double> & e, const std::vector<double> & alpha, double & E)
{
  E = 0.0;
  for (std::size_t i = 0; i < e.size(); ++i)
    E += alpha[i] * e[i];
  std::vector<double> p(e.size(), 0.0);
  if (E > 0.0)
    for (std::size_t i = 0; i < e.size(); ++i)
      p[i] = alpha[i] * e[i] / E;
  else
  {
    double s = 0.0;
    for (double v : e)
      s += v;
    for (std::size_t i = 0; s > 0.0 && i < e.size(); ++i)
      p[i] = e[i] / s;
  }
  return p;
}
} // namespace

std::vector<double>
DivergenceGradient(DivergenceKind kind, const std::vector<double> & coverage, const std::vector<double> & alpha,
                   const std::vector<double> & q)
{
  const std::size_t         n = coverage.size();
  double                    E = 0.0;
  const std::vector<double> p = Distribution(coverage, alpha, E);
  double                    eSum = 0.0;
  for (double v : coverage)
    eSum += v;
  const double        norm = E > 0.0 ? E : eSum * kOpacityFloor; // e / norm = p / alpha
  std::vector<double> grad(n, 0.0);
  if (!(norm > 0.0))
    return grad; // nothing is reachable at all
  const bool kl = kind != DivergenceKind::Euclidean;
  auto       term = [&](std::size_t j) { // the summand whose weighted mean is subtracted
    return kl ? (p[j] > 0.0 ? std::log2(p[j] / std::max(q[j], kTargetFloor)) : 0.0) : p[j] - q[j];
  };
  double      D = 0.0, S = 0.0; // D: divergence (KL) or ||p - q||; S: sum_j p_j term_j
  std::size_t major = n;
  for (std::size_t j = 0; j < n; ++j)
  {
    S += p[j] * term(j);
    if (p[j] > 0.5)
      major = j;
  }
  D = kl ? S : EuclideanDistance(p, q);
  if (!kl && !(D > 0.0))
    return grad; // at the minimum
  for (std::size_t i = 0; i < n; ++i)
  {
    if (!(coverage[i] > 0.0))
      continue; // never reached by a ray: alpha_i changes nothing
    const double r = coverage[i] / norm;
    double       ti = term(i);
    if (kl && !(p[i] > 0.0)) // alpha_i = 0: the limit at a vanishing opacity
      ti = std::log2(r * kOpacityFloor / std::max(q[i], kTargetFloor));
    double g;
    if (i == major)
    {
      double rest = 0.0, restTerms = 0.0;
      for (std::size_t j = 0; j < n; ++j)
        if (j != i)
        {
          rest += p[j];
          restTerms += p[j] * term(j);
        }
      g = rest > 0.0 ? r * (ti - restTerms / rest) : 0.0;
    }
    else
      g = r / (1.0 - p[i]) * (ti - S);
    grad[i] = kl ? g : g / D;
  }
  return grad;
}

void
TransferFunctionObjective::SetDivergence(DivergenceKind kind, int viewpoint)
{
  m_Kind = kind;
  m_Viewpoint = viewpoint;
}

TransferFunctionObjective::Value
TransferFunctionObjective::Evaluate(const std::vector<double> & alpha, bool gradient) const
{
  if (!m_Caster || m_Directions.empty())
    throw Error("transfer function objective", "no caster or no viewpoints");
  if (m_Kind == DivergenceKind::Viewpoint && (m_Viewpoint < 0 || m_Viewpoint >= int(m_Directions.size())))
    throw Error("viewpoint",
                std::to_string(m_Viewpoint) + " is outside the " + std::to_string(m_Directions.size()) + " viewpoints");
  if (m_Target.size() != alpha.size())
    throw Error("transfer function objective", "target and opacity vector differ in size");
  Value v;
  v.coverage.assign(alpha.size(), 0.0);
  BinVisibilityRayCaster::Result r;
  for (std::size_t d = 0; d < m_Directions.size(); ++d)
  {
    if (m_Kind == DivergenceKind::Viewpoint && int(d) != m_Viewpoint)
      continue;
    m_Caster->Cast(m_Directions[d], alpha, r);
    for (std::size_t b = 0; b < alpha.size(); ++b)
      v.coverage[b] += r.coverage[b];
    v.maximumEnergy += r.maximumEnergy;
  }
  v.p = Distribution(v.coverage, alpha, v.energy);
  v.divergence =
    m_Kind == DivergenceKind::Euclidean ? EuclideanDistance(v.p, m_Target) : KullbackLeibler(v.p, m_Target);
  const double emax = v.maximumEnergy > 0.0 ? v.maximumEnergy : 1.0;
  v.objective = (1.0 - m_Beta) * v.divergence - m_Beta * v.energy / emax;
  if (gradient && m_Gradient == GradientModel::Thesis)
  {
    v.gradient = DivergenceGradient(m_Kind, v.coverage, alpha, m_Target);
    for (std::size_t b = 0; b < alpha.size(); ++b) // eq. 8.16 with dE/dalpha_i = e_i (eq. 8.26)
      v.gradient[b] = (1.0 - m_Beta) * v.gradient[b] - m_Beta * v.coverage[b] / emax;
  }
  else if (gradient)
  {
    // dF/dvis_j = W_j; dF/dalpha_i = W_i e_i - O_i / (1 - alpha_i), O from a second, adjoint cast.
    const std::size_t   n = alpha.size();
    const double        E = v.energy > 0.0 ? v.energy : 1.0;
    std::vector<double> direct(n, 0.0), weight(n, 0.0);
    const bool          kl = m_Kind != DivergenceKind::Euclidean;
    double              S = 0.0;
    for (std::size_t j = 0; j < n; ++j)
      S += v.p[j] * (v.p[j] - m_Target[j]);
    for (std::size_t j = 0; j < n; ++j)
    {
      double wd;
      if (kl)
      {
        const double qj = std::max(m_Target[j], kTargetFloor);
        // p_j = 0 with e_j > 0: the limit at a vanishing opacity, as in DivergenceGradient.
        const double pj = v.p[j] > 0.0 ? v.p[j] : v.coverage[j] / E * kOpacityFloor;
        wd = pj > 0.0 ? (std::log2(pj / qj) - v.divergence) / E : 0.0;
      }
      else
        wd = v.divergence > 0.0 ? ((v.p[j] - m_Target[j]) - S) / (E * v.divergence) : 0.0;
      direct[j] = (1.0 - m_Beta) * wd - m_Beta / emax;
      weight[j] = v.p[j] > 0.0 ? direct[j] : 0.0; // a bin nothing sees adds no visibility behind anything
    }
    std::vector<double> occlusion(n, 0.0);
    for (std::size_t d = 0; d < m_Directions.size(); ++d)
    {
      if (m_Kind == DivergenceKind::Viewpoint && int(d) != m_Viewpoint)
        continue;
      m_Caster->Cast(m_Directions[d], alpha, r, &weight);
      for (std::size_t b = 0; b < n; ++b)
        occlusion[b] += r.occlusion[b];
    }
    v.gradient.assign(n, 0.0);
    for (std::size_t i = 0; i < n; ++i)
    {
      const double open = 1.0 - alpha[i];
      v.gradient[i] = direct[i] * v.coverage[i] - (open > 0.0 ? occlusion[i] / open : 0.0);
    }
  }
  return v;
}

std::vector<std::vector<double>>
TransferFunctionObjective::ViewpointDistributions(const std::vector<double> & alpha) const
{
  std::vector<std::vector<double>> out;
  BinVisibilityRayCaster::Result   r;
  for (const glm::dvec3 & d : m_Directions)
  {
    m_Caster->Cast(d, alpha, r);
    double E;
    out.push_back(Distribution(r.coverage, alpha, E));
  }
  return out;
}

namespace
{
/** Throws obscura::Error for a step growth below 1 or not finite, a negative stall window, or pinned flags that are
 * not one per bin of the `n`. */
void
CheckOptions(const TransferFunctionOptimizer::Options & o, std::size_t n)
{
  if (!(o.stepGrowth >= 1.0) || !std::isfinite(o.stepGrowth))
    throw Error("transfer function optimiser",
                "step growth must be a finite number >= 1, not " + std::to_string(o.stepGrowth));
  if (o.stallWindow < 0)
    throw Error("transfer function optimiser",
                "stall window must be >= 0 iterations, not " + std::to_string(o.stallWindow));
  if (!o.pinned.empty() && o.pinned.size() != n)
    throw Error("transfer function optimiser",
                std::to_string(o.pinned.size()) + " pinned flags for " + std::to_string(n) + " bins");
}

/** One descent step of every bin that is reached, has a gradient and is not pinned; each bin's eta halved on a sign
 * change of its gradient, grown while it keeps its sign. False when no opacity changed.
 *
 * The step of bin i, s_i = eta_i * alpha_i (1 - p_i) / (p_i / alpha_i) (times D / max(p_i, q_i) for the Euclidean
 * distance), undoes the gradient's own scale: the first move of a bin is -eta_i alpha_i (log2(p_i / q_i) - D), the
 * change that would put p_i on q_i if the transparencies in front stayed as they are. alpha_i is floored at
 * kStepOpacityFloor so a bin at 0 can leave it. */
bool
StepOpacities(const TransferFunctionOptimizer::Options & o, const TransferFunctionObjective::Value & current,
              const std::vector<double> & q, bool euclidean, std::vector<double> & alpha, std::vector<double> & eta,
              std::vector<double> & previous)
{
  const std::size_t n = alpha.size();
  auto              pinned = [&](std::size_t i) { return !o.pinned.empty() && o.pinned[i]; };
  double            E = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    E += alpha[i] * current.coverage[i];
  if (!(E > 0.0))
    E = 1.0;
  bool moved = false;
  for (std::size_t i = 0; i < n; ++i)
  {
    const double g = current.gradient[i];
    if (g == 0.0 || !(current.coverage[i] > 0.0) || pinned(i))
      continue;
    if (g * previous[i] < 0.0)
      eta[i] *= 0.5; // passed this bin's minimum
    else if (g * previous[i] > 0.0)
      eta[i] = std::min(eta[i] * o.stepGrowth, 1.0); // at most the model's full correction
    previous[i] = g;
    const double p = current.p[i], r = current.coverage[i] / E;
    double       s = eta[i] * std::max(alpha[i], kStepOpacityFloor) * std::max(1.0 - p, 1e-12) / r;
    if (euclidean)
      s *= current.divergence / std::max(std::max(p, q[i]), 1e-12);
    const double a = std::clamp(alpha[i] - s * g, 0.0, kMaximumOpacity);
    moved |= a != alpha[i];
    alpha[i] = a;
  }
  return moved;
}
} // namespace

TransferFunctionOptimizer::Result
TransferFunctionOptimizer::Run(const TransferFunctionObjective & objective, std::vector<double> alpha,
                               const std::function<void(const Iteration &)> & observer) const
{
  const Options &   o = m_Options;
  const std::size_t n = alpha.size();
  CheckOptions(o, n);
  for (double & a : alpha)
    a = std::clamp(std::isfinite(a) ? a : 0.0, 0.0, kMaximumOpacity);
  const auto t0 = std::chrono::steady_clock::now();
  auto       record = [&](Result & res, int it, const TransferFunctionObjective::Value & v) {
    const Iteration rec{ it,
                         v.objective,
                         v.divergence,
                         v.energy,
                         std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                         alpha };
    res.history.push_back(rec);
    if (observer)
      observer(rec);
  };
  Result                           res;
  TransferFunctionObjective::Value current = objective.Evaluate(alpha);
  res.initial = current;
  res.best = current;
  res.alpha = alpha;
  record(res, 0, current);
  std::vector<double>         eta(n, o.initialStep), previous(n, 0.0);
  const bool                  beta0 = objective.GetBeta() <= 0.0;
  const bool                  euclidean = objective.GetDivergence() == DivergenceKind::Euclidean;
  const std::vector<double> & q = objective.GetTarget();
  auto done = [&](const TransferFunctionObjective::Value & v) { return beta0 && v.divergence <= o.threshold; };
  if (done(current))
  {
    res.converged = true;
    res.stopReason = "below threshold";
    return res;
  }
  double bestFiveAgo = res.best.objective;
  res.stopReason = "iteration cap";
  for (int it = 1; it <= o.maxIterations; ++it)
  {
    if (!StepOpacities(o, current, q, euclidean, alpha, eta, previous))
    {
      res.stopReason = "no opacity can change";
      break;
    }
    current = objective.Evaluate(alpha);
    res.iterations = it;
    record(res, it, current);
    if (current.objective < res.best.objective)
    {
      res.best = current;
      res.alpha = alpha;
    }
    else if (o.restart)
    {
      // Worse than the best: go back there with every step halved. The next iteration repeats the best's gradient,
      // so no sign is compared (previous = 0): growing there would make the cut 0.5 * stepGrowth, not 0.5.
      alpha = res.alpha;
      current = res.best;
      for (std::size_t i = 0; i < n; ++i)
      {
        eta[i] *= 0.5;
        previous[i] = 0.0;
      }
    }
    if (done(res.best))
    {
      res.converged = true;
      res.stopReason = "below threshold";
      break;
    }
    if (!beta0 && o.stallWindow > 0 && it % o.stallWindow == 0)
    {
      if (bestFiveAgo - res.best.objective < o.threshold)
      {
        res.converged = true;
        res.stopReason =
          "objective changed less than the threshold in " + std::to_string(o.stallWindow) + " iterations";
        break;
      }
      bestFiveAgo = res.best.objective;
    }
  }
  return res;
}
} // namespace obscura
