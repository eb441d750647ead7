// SPDX-License-Identifier: BSD-3-Clause
#include "obscuraVisibilityChannel.h"
#include "obscuraError.h"
#include "obscuraFilterThreading.h"
#include <glm/geometric.hpp>
#include <algorithm>
#include <cmath>

namespace obscura
{
namespace
{
/** Runs fn(chunk, begin, end) over fixed chunks of [0, n) in parallel, on the threads of `filter` (FilterThreader;
 * these loops report no progress: the casts do). Chunks are the same for any thread count, so per-chunk partial
 * sums reduced in chunk order are bit-identical however the work was shared. */
constexpr std::size_t kChunk = std::size_t(1) << 16;
template <class F>
std::size_t
ForChunks(const itk::ProcessObject * filter, std::size_t n, F && fn)
{
  const std::size_t chunks = (n + kChunk - 1) / kChunk;
  FilterThreader(filter)->ParallelizeArray(
    0,
    chunks,
    [&](itk::SizeValueType c) {
      const std::size_t begin = std::size_t(c) * kChunk;
      fn(std::size_t(c), begin, std::min(n, begin + kChunk));
    },
    nullptr);
  return chunks;
}
double
SumInOrder(const std::vector<double> & partials)
{
  double s = 0.0;
  for (double p : partials)
    s += p;
  return s;
}

/** A lookup table over every label value: 1 for the selected ones. */
std::vector<unsigned char>
SelectedLabels(const std::vector<unsigned short> & selection)
{
  std::vector<unsigned char> selected(65536, 0);
  for (unsigned short l : selection)
    selected[l] = 1;
  return selected;
}
} // namespace

void
VisibilityChannel::SetMask(const LabelMapType * labels, const std::vector<unsigned short> & selection)
{
  m_Labels = labels;
  m_Selected = SelectedLabels(selection);
}

void
VisibilityChannel::SetFocus(const LabelMapType * labels, const std::vector<unsigned short> & selection)
{
  m_FocusLabels = labels;
  m_FocusSelected = SelectedLabels(selection);
}

double
VisibilityChannel::CastViewpoint(std::size_t v, VisibilityResult & buffer, itk::ProcessObject * filter) const
{
  VisibilityRequest request;
  request.voxelVisibility = true;
  m_Caster->Cast(m_Viewpoints[v], request, buffer, filter);
  double *               w = buffer.voxelVisibility.data();
  const unsigned short * labels = m_Labels ? m_Labels->GetBufferPointer() : nullptr;
  // vis(v) as the sum over the (masked) voxels, so that sum_z p(z|v) = 1 over the same set the channel uses.
  std::vector<double> partial((buffer.voxelVisibility.size() + kChunk - 1) / kChunk, 0.0);
  ForChunks(filter, buffer.voxelVisibility.size(), [&](std::size_t c, std::size_t b, std::size_t e) {
    double s = 0.0;
    for (std::size_t z = b; z < e; ++z)
    {
      if (labels && !m_Selected[labels[z]])
        w[z] = 0.0;
      s += w[z];
    }
    partial[c] = s;
  });
  return SumInOrder(partial);
}

/** What the first pass over the viewpoints sums, for the measures computed from it. */
struct VisibilityChannel::ViewpointSums
{
  VoxelValues            S, C;    ///< per voxel: sum_v w_v(z), sum_v w_v(z) log p(z|v)
  VoxelValues            Sa, Ca;  ///< the same weighted by 1 - c_a(v), three per voxel (colour ambient occlusion)
  std::vector<double>    W;       ///< vis(v)
  std::vector<double>    entropy; ///< H(Z|v), with viewpointEntropy
  std::vector<double>    WF;      ///< vis(v) over the focus, with a focus
  const unsigned short * focus = nullptr;
  double                 T = 0.0, logT = 0.0; ///< sum_v vis(v) and its log2
  int                    passes = 1;
};

namespace
{
/** I(z;V) = C/S - log2(S/T), clamped at 0 (see the cancellation note in the header). */
double
VomiOf(const VisibilityChannel::VoxelValues & C, const VisibilityChannel::VoxelValues & S, double logT, std::size_t z)
{
  return std::max(0.0, C[z] / S[z] - (std::log2(S[z]) - logT));
}
} // namespace

void
VisibilityChannel::Compute(const ChannelRequest & request, const Progress & progress, itk::ProcessObject * filter)
{
  if (!m_Caster)
    throw Error("visibility channel", "no ray caster set");
  if (m_Viewpoints.empty())
    throw Error("visibility channel", "no viewpoints");
  if (request.colorAmbientOcclusion && m_Colors.size() != m_Viewpoints.size())
    throw Error("visibility channel", "colour ambient occlusion needs one colour per viewpoint");
  if (m_FocusLabels && !request.viewpointInformation)
    throw Error("visibility channel", "the focus' viewpoint measures come from the second pass (viewpointInformation)");
  const ViewpointSums sums = SumViewpoints(request, progress, filter);
  ComputeVomi(sums, filter);
  m_Cao.clear();
  if (request.colorAmbientOcclusion)
    ComputeColorAmbientOcclusion(sums, filter);
  SetViewpointMeasures(sums);
  if (request.viewpointInformation)
    ComputeViewpointInformation(sums, progress, filter);
}

VisibilityChannel::ViewpointSums
VisibilityChannel::SumViewpoints(const ChannelRequest & request, const Progress & progress,
                                 itk::ProcessObject * filter) const
{
  const std::size_t V = m_Viewpoints.size();
  const std::size_t N = m_Caster->GetGeometry().VoxelCount();
  const bool        cao = request.colorAmbientOcclusion;
  ViewpointSums     sums;
  sums.passes = request.viewpointInformation ? 2 : 1;
  // The focus F: its voxels' p(z|v) = w_v(z) / W^F_v, with the same S(z) (a sum over viewpoints, voxel by voxel).
  const unsigned short * focus = sums.focus = m_FocusLabels ? m_FocusLabels->GetBufferPointer() : nullptr;
  VoxelValues &          S = sums.S, &C = sums.C, &Sa = sums.Sa, &Ca = sums.Ca;
  S.assign(N, 0.0);
  C.assign(N, 0.0);
  Sa.assign(cao ? 3 * N : 0, 0.0);
  Ca.assign(cao ? 3 * N : 0, 0.0);
  sums.W.assign(V, 0.0);
  sums.entropy.assign(request.viewpointEntropy ? V : 0, 0.0);
  sums.WF.assign(focus ? V : 0, 0.0);
  const int        passes = sums.passes;
  VisibilityResult buffer;
  for (std::size_t v = 0; v < V; ++v)
  {
    const double W =
      CastViewpoint(v, buffer, ProgressShare::New(filter, float(v) / (passes * V), float(v + 1) / (passes * V)));
    sums.W[v] = W;
    if (W > 0.0)
    {
      const double * w = buffer.voxelVisibility.data();
      const double   logW = std::log2(W);
      const double   k[3] = { cao ? 1.0 - m_Colors[v].x : 0.0,
                            cao ? 1.0 - m_Colors[v].y : 0.0,
                            cao ? 1.0 - m_Colors[v].z : 0.0 };
      std::vector<double> partial((N + kChunk - 1) / kChunk, 0.0), focusPartial(focus ? partial.size() : 0, 0.0);
      ForChunks(filter, N, [&](std::size_t c, std::size_t b, std::size_t e) {
        double wlogp = 0.0, wF = 0.0;
        for (std::size_t z = b; z < e; ++z)
        {
          if (!(w[z] > 0.0))
            continue;                                 // 0 log 0 = 0
          const double logp = std::log2(w[z]) - logW; // log p(z|v)
          S[z] += w[z];
          C[z] += w[z] * logp;
          wlogp += w[z] * logp;
          if (focus && m_FocusSelected[focus[z]] != 0)
            wF += w[z];
          if (cao)
            for (int a = 0; a < 3; ++a)
            {
              Sa[3 * z + a] += w[z] * k[a];
              Ca[3 * z + a] += w[z] * k[a] * logp;
            }
        }
        partial[c] = wlogp;
        if (focus)
          focusPartial[c] = wF;
      });
      if (request.viewpointEntropy)
        sums.entropy[v] = -SumInOrder(partial) / W;
      if (focus)
        sums.WF[v] = SumInOrder(focusPartial);
    }
    if (progress)
      progress(double(v + 1) / (passes * V));
  }
  for (double wv : sums.W)
    sums.T += wv;
  if (!(sums.T > 0.0))
    throw Error("transfer function", "no viewpoint sees any voxel (fully transparent over the volume or the mask)");
  sums.logT = std::log2(sums.T);
  return sums;
}

void
VisibilityChannel::ComputeVomi(const ViewpointSums & sums, itk::ProcessObject * filter)
{
  const std::size_t   N = sums.S.size();
  const VoxelValues & S = sums.S;
  const double        T = sums.T;
  m_Vomi.assign(N, 0.0);
  std::vector<double> maxPartial((N + kChunk - 1) / kChunk, 0.0), miPartial(maxPartial.size(), 0.0),
    seenPartial(maxPartial.size(), 0.0);
  ForChunks(filter, N, [&](std::size_t c, std::size_t b, std::size_t e) {
    double mx = 0.0, mi = 0.0, seen = 0.0;
    for (std::size_t z = b; z < e; ++z)
      if (S[z] > 0.0)
      {
        const double I = VomiOf(sums.C, S, sums.logT, z);
        m_Vomi[z] = I;
        mx = std::max(mx, I);
        mi += S[z] / T * I;
        seen += 1.0;
      }
    maxPartial[c] = mx;
    miPartial[c] = mi;
    seenPartial[c] = seen;
  });
  m_MaxVomi = *std::max_element(maxPartial.begin(), maxPartial.end());
  m_MutualInformation = SumInOrder(miPartial);
  m_Seen = static_cast<std::size_t>(SumInOrder(seenPartial));
  // Unseen voxels (and those outside the mask) keep I(z;V) = 0: no information, hence AO 1 (see the header).
}

void
VisibilityChannel::ComputeColorAmbientOcclusion(const ViewpointSums & sums, itk::ProcessObject * filter)
{
  // CAO_a(z) = sum_v I(z;v)(1 - c_a(v)) for seen voxels; each channel is then divided by its own largest value
  // (eq. 3.8 normalised per channel, as the AO is): one colour on every viewpoint scales every channel alike,
  // so the AO comes back. Computed twice (for the peak, then for the value) rather than stored: 3 doubles less
  // per voxel.
  const std::size_t   N = sums.S.size();
  const VoxelValues & S = sums.S;
  const double        logT = sums.logT;
  auto                caoOf = [&](std::size_t z, int a) {
    return (sums.Ca[3 * z + a] - sums.Sa[3 * z + a] * (std::log2(S[z]) - logT)) / S[z];
  };
  std::vector<double> channelMax(3 * ((N + kChunk - 1) / kChunk), 0.0);
  ForChunks(filter, N, [&](std::size_t c, std::size_t b, std::size_t e) {
    for (std::size_t z = b; z < e; ++z)
      if (S[z] > 0.0)
        for (int a = 0; a < 3; ++a)
          channelMax[3 * c + a] = std::max(channelMax[3 * c + a], caoOf(z, a));
  });
  // sum_z p(z) CAO_a(z) = sum_v (1 - c_a(v)) p(v) I(v;Z) >= 0, so the peak is >= 0; it is 0 only when no
  // viewpoint that carries information has a weight in the channel (white on every viewpoint): that channel
  // has nothing to normalise and gives the AO, the limit of a uniform colour tending to white.
  double peak[3] = { 0.0, 0.0, 0.0 };
  for (std::size_t i = 0; i < channelMax.size(); ++i)
    peak[i % 3] = std::max(peak[i % 3], channelMax[i]);
  const double aoScale = m_MaxVomi > 0.0 ? 1.0 / m_MaxVomi : 0.0;
  m_Cao.assign(3 * N, 1.0f); // unseen voxels and voxels outside the mask: white, unoccluded
  ForChunks(filter, N, [&](std::size_t, std::size_t b, std::size_t e) {
    for (std::size_t z = b; z < e; ++z)
      for (int a = 0; a < 3 && S[z] > 0.0; ++a)
        // A channel's sum is negative where the voxel is seen less than on average from the viewpoints that
        // weigh in that channel: 1 - CAO/peak > 1 there, clamped to [0, 1] for display.
        m_Cao[3 * z + a] = static_cast<float>(
          std::clamp(peak[a] > 0.0 ? 1.0 - caoOf(z, a) / peak[a] : 1.0 - m_Vomi[z] * aoScale, 0.0, 1.0));
  });
}

void
VisibilityChannel::SetViewpointMeasures(const ViewpointSums & sums)
{
  const std::size_t V = sums.W.size();
  m_Measures = ViewpointMeasures{};
  m_Measures.visibility = sums.W;
  m_Measures.probability.resize(V);
  for (std::size_t v = 0; v < V; ++v)
    m_Measures.probability[v] = sums.W[v] / sums.T;
  m_Measures.entropy = sums.entropy;
  m_FocusMeasures = ViewpointMeasures{};
  double TF = 0.0;
  for (double wv : sums.WF)
    TF += wv;
  if (sums.focus)
  {
    m_FocusMeasures.visibility = sums.WF;
    m_FocusMeasures.probability.assign(V, 0.0);
    for (std::size_t v = 0; v < V && TF > 0.0; ++v)
      m_FocusMeasures.probability[v] = sums.WF[v] / TF;
  }
}

void
VisibilityChannel::ComputeViewpointInformation(const ViewpointSums & sums, const Progress & progress,
                                               itk::ProcessObject * filter)
{
  const std::size_t   V = sums.W.size(), N = sums.S.size();
  const VoxelValues & S = sums.S;
  const double        logT = sums.logT;
  const int           passes = sums.passes;
  double              TF = 0.0;
  for (double wv : sums.WF)
    TF += wv;
  const bool   focusSeen = TF > 0.0;
  const double logTF = focusSeen ? std::log2(TF) : 0.0;
  auto         inFocus = [&](std::size_t z) { return m_FocusSelected[sums.focus[z]] != 0; };
  m_Measures.mutualInformation.assign(V, 0.0);
  m_Measures.informativeness.assign(V, 0.0);
  if (focusSeen)
    m_FocusMeasures.mutualInformation.assign(V, 0.0);
  VisibilityResult buffer;
  for (std::size_t v = 0; v < V; ++v)
  {
    itk::ProcessObject::Pointer share =
      ProgressShare::New(filter, float(V + v) / (passes * V), float(V + v + 1) / (passes * V)).GetPointer();
    if (CastViewpoint(v, buffer, share) > 0.0) // the same cast as in the first pass, bit for bit
    {
      const double *      w = buffer.voxelVisibility.data();
      const double        logW = std::log2(sums.W[v]);
      const bool          focusHere = focusSeen && sums.WF[v] > 0.0;
      const double        logWF = focusHere ? std::log2(sums.WF[v]) : 0.0;
      std::vector<double> vmi((N + kChunk - 1) / kChunk, 0.0), inf(vmi.size(), 0.0),
        focusVmi(focusHere ? vmi.size() : 0, 0.0);
      ForChunks(filter, N, [&](std::size_t c, std::size_t b, std::size_t e) {
        double a = 0.0, f = 0.0, aF = 0.0;
        for (std::size_t z = b; z < e; ++z)
        {
          if (!(w[z] > 0.0))
            continue;
          a += w[z] * ((std::log2(w[z]) - logW) - (std::log2(S[z]) - logT)); // w log(p(z|v) / p(z))
          f += w[z] / S[z] * VomiOf(sums.C, S, logT, z);                     // p(v|z) I(z;V)
          if (focusHere && inFocus(z))                                       // the same over F alone
            aF += w[z] * ((std::log2(w[z]) - logWF) - (std::log2(S[z]) - logTF));
        }
        vmi[c] = a;
        inf[c] = f;
        if (focusHere)
          focusVmi[c] = aF;
      });
      m_Measures.mutualInformation[v] = std::max(0.0, SumInOrder(vmi) / sums.W[v]);
      m_Measures.informativeness[v] = SumInOrder(inf);
      if (focusHere)
        m_FocusMeasures.mutualInformation[v] = std::max(0.0, SumInOrder(focusVmi) / sums.WF[v]);
    }
    if (progress)
      progress(double(V + v + 1) / (passes * V));
  }
}

std::vector<float>
VisibilityChannel::AmbientOcclusion() const
{
  std::vector<float> ao(m_Vomi.size());
  const double       scale = m_MaxVomi > 0.0 ? 1.0 / m_MaxVomi : 0.0;
  std::transform(m_Vomi.begin(), m_Vomi.end(), ao.begin(), [&](double I) {
    return static_cast<float>(std::clamp(1.0 - I * scale, 0.0, 1.0));
  });
  return ao;
}

std::vector<glm::dvec3>
InterpolateViewpointColors(const std::vector<glm::dvec3> & viewpoints, const std::vector<glm::dvec3> & directions,
                           const std::vector<glm::dvec3> & colors)
{
  if (directions.empty() || directions.size() != colors.size())
    throw Error("viewpoint colours", "need as many colours as directions, and at least one");
  std::vector<glm::dvec3> out(viewpoints.size());
  for (std::size_t i = 0; i < viewpoints.size(); ++i)
  {
    const glm::dvec3 v = glm::normalize(viewpoints[i]);
    glm::dvec3       sum(0.0);
    double           weights = 0.0;
    bool             exact = false;
    for (std::size_t k = 0; k < directions.size() && !exact; ++k)
    {
      const double angle = std::acos(std::clamp(glm::dot(v, glm::normalize(directions[k])), -1.0, 1.0));
      if (angle < 1e-9)
      {
        out[i] = colors[k];
        exact = true;
        break;
      }
      const double wk = 1.0 / (angle * angle);
      sum += wk * colors[k];
      weights += wk;
    }
    if (!exact)
      out[i] = sum / weights;
  }
  return out;
}
} // namespace obscura
