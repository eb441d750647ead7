// SPDX-License-Identifier: BSD-3-Clause
// obscura-real-data: VisibilityChannel.Ch2betUniformColourAndHippocampusMask
#include "itkImageRegionIteratorWithIndex.h"
#include "itkMultiThreaderBase.h"
#include "obscuraError.h"
#include "obscuraInputs.h"
#include "obscuraTestData.h"
#include "obscuraTestErrors.h"
#include "obscuraTestVolumes.h"
#include "obscuraViewpointSphere.h"
#include "obscuraVolumeIO.h"
#include "itkVisibilityChannelImageFilter.h"
#include "obscuraVisibilityChannel.h"
#include "obscuraVisibilityChannelLogic.h"
#include <gtest/gtest.h>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <array>
#include <iostream>
#include <random>

using namespace obscura;
using obscura_test::MakeClassification;
using obscura_test::MakeVolume;

namespace
{
/** The thesis' definitions applied literally, with p(Z|V) stored: the reference the one-pass channel must match. */
struct BruteForce
{
  std::vector<std::vector<double>>   w; // w[v][z] = vis(z|v)
  std::vector<double>                vomi, entropy, vmi, inf, pv;
  std::vector<std::array<double, 3>> cao;
  double                             mi = 0.0;

  BruteForce(const VisibilityRayCaster & caster, const std::vector<glm::dvec3> & views,
             const std::vector<glm::dvec3> & colours)
  {
    const std::size_t V = views.size();
    for (const auto & d : views)
    {
      const VisibilityResult r = caster.Cast(d, VisibilityRequest{});
      w.emplace_back(r.voxelVisibility.begin(), r.voxelVisibility.end());
    }
    const std::size_t   N = w[0].size();
    std::vector<double> W(V, 0.0);
    double              T = 0.0;
    for (std::size_t v = 0; v < V; ++v)
    {
      for (double x : w[v])
        W[v] += x;
      T += W[v];
    }
    for (std::size_t v = 0; v < V; ++v)
      pv.push_back(W[v] / T);
    std::vector<double> pz(N, 0.0);
    for (std::size_t z = 0; z < N; ++z)
      for (std::size_t v = 0; v < V; ++v)
        pz[z] += pv[v] * (W[v] > 0 ? w[v][z] / W[v] : 0.0);
    vomi.assign(N, 0.0);
    cao.assign(N, { 0, 0, 0 });
    for (std::size_t z = 0; z < N; ++z)
    {
      if (pz[z] == 0.0)
        continue;
      for (std::size_t v = 0; v < V; ++v)
      {
        const double pzv = W[v] > 0 ? w[v][z] / W[v] : 0.0;
        const double pvz = pv[v] * pzv / pz[z];
        if (pvz > 0.0)
        {
          const double Izv = pvz * std::log2(pvz / pv[v]); // an element of the mutual information matrix
          vomi[z] += Izv;
          if (!colours.empty())
            for (int a = 0; a < 3; ++a)
              cao[z][a] += Izv * (1.0 - colours[v][a]);
        }
      }
      mi += pz[z] * vomi[z];
    }
    for (std::size_t v = 0; v < V; ++v)
    {
      double h = 0.0, m = 0.0, f = 0.0;
      for (std::size_t z = 0; z < N; ++z)
      {
        const double pzv = W[v] > 0 ? w[v][z] / W[v] : 0.0;
        if (pzv > 0.0)
        {
          h -= pzv * std::log2(pzv);
          m += pzv * std::log2(pzv / pz[z]);
          f += pv[v] * pzv / pz[z] * vomi[z];
        }
      }
      entropy.push_back(h);
      vmi.push_back(m);
      inf.push_back(f);
    }
  }
};

struct CasterSetup
{
  VolumeType::Pointer volume;
  VisibilityRayCaster caster;
  CasterSetup(VolumeType::Pointer v, const Classification & c)
    : volume(v)
  {
    caster.SetVolume(volume);
    caster.SetClassification(c);
    caster.SetEarlyTerminationTransparency(0.0);
  }
};

/** A label map on the volume's grid: `label` on the slices z0 <= z < z1, 0 elsewhere. */
LabelMapType::Pointer
SlabLabels(const VolumeType * volume, int z0, int z1, unsigned short label)
{
  auto labels = LabelMapType::New();
  labels->CopyInformation(volume);
  labels->SetRegions(volume->GetLargestPossibleRegion());
  labels->Allocate();
  for (itk::ImageRegionIteratorWithIndex<LabelMapType> it(labels, labels->GetLargestPossibleRegion()); !it.IsAtEnd();
       ++it)
    it.Set(it.GetIndex()[2] >= z0 && it.GetIndex()[2] < z1 ? label : 0);
  return labels;
}

ChannelRequest
Everything()
{
  ChannelRequest r;
  r.colorAmbientOcclusion = true;
  r.viewpointEntropy = true;
  r.viewpointInformation = true;
  return r;
}

void
ExpectRelative(double actual, double expected, double tolerance, const std::string & what)
{
  EXPECT_NEAR(actual, expected, tolerance * std::max(1e-300, std::abs(expected)) + 1e-13) << what;
}
} // namespace

TEST(VisibilityChannel, OnePassEqualsTheDefinitionsAppliedLiterally)
{
  std::mt19937                          rng(1);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  CasterSetup                           s(MakeVolume(10, 9, 8, 1.0, [&](int, int, int) { return u(rng); }),
                MakeClassification(0, 1, 64, [](double x) { return float(0.4 * x); }));
  const ViewpointSphere                 sphere(42);
  const std::vector<glm::dvec3>         colours = InterpolateViewpointColors(
    sphere.Directions(), { { 1, 0, 0 }, { -1, 0, 0 }, { 0, 0, 1 } }, { { 1, 0.2, 0.2 }, { 0.2, 0.2, 1 }, { 1, 1, 1 } });
  VisibilityChannel channel;
  channel.SetCaster(&s.caster);
  channel.SetViewpoints(sphere.Directions());
  channel.SetViewpointColors(colours);
  channel.Compute(Everything());
  const BruteForce ref(s.caster, sphere.Directions(), colours);
  const auto &     vomi = channel.VoxelInformation();
  double           maxRef = 0.0;
  for (double x : ref.vomi)
    maxRef = std::max(maxRef, x);
  for (std::size_t z = 0; z < vomi.size(); ++z)
    ExpectRelative(vomi[z], ref.vomi[z], 1e-9, "VOMI at " + std::to_string(z));
  ExpectRelative(channel.MaximumVoxelInformation(), maxRef, 1e-9, "max VOMI");
  ExpectRelative(channel.MutualInformation(), ref.mi, 1e-9, "I(V;Z)");
  const auto &          cao = channel.ColorAmbientOcclusion();
  std::array<double, 3> caoMax{ 0, 0, 0 }; // each channel is normalised by its own maximum over the voxels
  for (const auto & c : ref.cao)
    for (int a = 0; a < 3; ++a)
      caoMax[a] = std::max(caoMax[a], c[a]);
  std::size_t negative = 0;
  for (std::size_t z = 0; z < vomi.size(); ++z)
    for (int a = 0; a < 3; ++a)
    {
      // Stored as float; a sum of I(z;v) weighted by one channel can be negative (p(v|z) < p(v) for the
      // viewpoints of that colour), so the displayed value is clamped to [0, 1].
      EXPECT_NEAR(cao[3 * z + a], std::clamp(1.0 - ref.cao[z][a] / caoMax[a], 0.0, 1.0), 1e-6) << z;
      negative += ref.cao[z][a] < 0.0;
    }
  EXPECT_GT(negative, 0u); // the clamp is exercised: some channel sums are negative here
  const ViewpointMeasures & m = channel.Measures();
  double                    sumPvVmi = 0.0;
  for (int v = 0; v < sphere.Size(); ++v)
  {
    ExpectRelative(m.probability[v], ref.pv[v], 1e-12, "p(v)");
    ExpectRelative(m.entropy[v], ref.entropy[v], 1e-9, "VE");
    ExpectRelative(m.mutualInformation[v], ref.vmi[v], 1e-9, "VMI");
    ExpectRelative(m.informativeness[v], ref.inf[v], 1e-9, "INF");
    EXPECT_GE(m.entropy[v], 0.0);
    EXPECT_GE(m.mutualInformation[v], 0.0);
    EXPECT_GE(m.informativeness[v], 0.0);
    sumPvVmi += m.probability[v] * m.mutualInformation[v];
  }
  // I(V;Z) = sum_z p(z) I(z;V) = sum_v p(v) I(v;Z) (eqs. 3.1, 3.4).
  ExpectRelative(sumPvVmi, channel.MutualInformation(), 1e-9, "sum_v p(v) I(v;Z)");
  double sumPvInf = 0.0; // sum_v INF(v) = sum_z I(z;V) over seen voxels
  for (int v = 0; v < sphere.Size(); ++v)
    sumPvInf += m.informativeness[v];
  double sumVomi = 0.0;
  for (double x : ref.vomi)
    sumVomi += x;
  ExpectRelative(sumPvInf, sumVomi, 1e-9, "sum_v INF(v)");
}

TEST(VisibilityChannel, FocusMeasuresEqualAChannelMaskedToTheFocus)
{
  // The focus' measures come from the whole channel's casts; they must be what a channel restricted to the focus
  // computes, bit for bit, and the whole channel's own results must not change.
  std::mt19937                          rng(7);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  CasterSetup                           s(MakeVolume(10, 9, 8, 1.0, [&](int, int, int) { return u(rng); }),
                MakeClassification(0, 1, 64, [](double x) { return float(0.4 * x); }));
  const ViewpointSphere                 sphere(42);
  const auto                            labels = SlabLabels(s.volume, 2, 5, 3);
  VisibilityChannel                     whole, focused, masked;
  for (VisibilityChannel * c : { &whole, &focused, &masked })
  {
    c->SetCaster(&s.caster);
    c->SetViewpoints(sphere.Directions());
  }
  focused.SetFocus(labels, { 3 });
  masked.SetMask(labels, { 3 });
  ChannelRequest measures;
  measures.viewpointEntropy = measures.viewpointInformation = true;
  for (VisibilityChannel * c : { &whole, &focused, &masked })
    c->Compute(measures);
  const ViewpointMeasures & f = focused.FocusMeasures();
  EXPECT_EQ(f.visibility, masked.Measures().visibility);
  EXPECT_EQ(f.probability, masked.Measures().probability);
  EXPECT_EQ(f.mutualInformation, masked.Measures().mutualInformation);
  ASSERT_EQ(f.mutualInformation.size(), std::size_t(sphere.Size()));
  EXPECT_GT(*std::max_element(f.mutualInformation.begin(), f.mutualInformation.end()), 0.0);
  EXPECT_EQ(focused.Measures().mutualInformation, whole.Measures().mutualInformation);
  EXPECT_EQ(focused.Measures().entropy, whole.Measures().entropy);
  EXPECT_EQ(focused.VoxelInformation(), whole.VoxelInformation());
  EXPECT_TRUE(whole.FocusMeasures().visibility.empty()); // no focus, no focus measures

  // A focus no voxel carries: seen from nowhere, no I(v;F) and p(v) 0, not NaN.
  VisibilityChannel absent;
  absent.SetCaster(&s.caster);
  absent.SetViewpoints(sphere.Directions());
  absent.SetFocus(labels, { 9 });
  absent.Compute(measures);
  EXPECT_TRUE(absent.FocusMeasures().mutualInformation.empty());
  for (double p : absent.FocusMeasures().probability)
    EXPECT_EQ(p, 0.0);
  // I(v;F) needs the second pass.
  ChannelRequest firstPassOnly;
  obscura_test::ExpectMessage(obscura_test::ErrorOf([&] { focused.Compute(firstPassOnly); }),
                              { "visibility channel", "second pass" });
}

TEST(VisibilityChannel, OccludedInnerObjectCarriesMoreInformation)
{
  // A dense cube hidden inside a translucent shell: the inner voxels are seen through few directions' worth of
  // remaining transparency, unevenly, so their VOMI is higher than the shell's.
  const int             n = 20;
  CasterSetup           s(MakeVolume(n,
                           n,
                           n,
                           1.0,
                           [](int x, int y, int z) {
                             const int d = std::max({ std::abs(x - 10), std::abs(y - 10), std::abs(z - 10) });
                             return d <= 3 ? 1.f : (d <= 8 ? 0.5f : 0.f);
                           }),
                MakeClassification(0, 1, 3, [](double x) { return x >= 1 ? 0.9f : (x > 0 ? 0.15f : 0.f); }));
  const ViewpointSphere sphere(42);
  VisibilityChannel     channel;
  channel.SetCaster(&s.caster);
  channel.SetViewpoints(sphere.Directions());
  channel.Compute(ChannelRequest{});
  const auto & I = channel.VoxelInformation();
  auto         at = [&](int x, int y, int z) { return I[(std::size_t(z) * n + y) * n + x]; };
  EXPECT_GT(at(10, 10, 13), at(10, 10, 18)); // the inner cube's face vs the shell's outer layer
  const auto ao = channel.AmbientOcclusion();
  EXPECT_LT(ao[(std::size_t(13) * n + 10) * n + 10], ao[(std::size_t(18) * n + 10) * n + 10]);
  for (float a : ao)
  {
    EXPECT_GE(a, 0.0f);
    EXPECT_LE(a, 1.0f);
  }
}

TEST(VisibilityChannel, SymmetricPhantomHasEvenViewpointMeasures)
{
  // A ball seen from every direction alike: VE and VMI vary only with the sampling of the ray grid.
  const int   n = 24;
  CasterSetup s(
    MakeVolume(
      n, n, n, 1.0, [](int x, int y, int z) { return std::hypot(x - 11.5, y - 11.5, z - 11.5) < 9.0 ? 1.f : 0.f; }),
    MakeClassification(0, 1, 3, [](double x) { return float(0.3 * x); }));
  s.caster.SetRaySpacing(0.5); // finer rays than voxels: less sampling noise between oblique and axial views
  const ViewpointSphere sphere(42);
  VisibilityChannel     channel;
  channel.SetCaster(&s.caster);
  channel.SetViewpoints(sphere.Directions());
  ChannelRequest r;
  r.viewpointEntropy = true;
  r.viewpointInformation = true;
  channel.Compute(r);
  const auto & m = channel.Measures();
  const auto [emin, emax] = std::minmax_element(m.entropy.begin(), m.entropy.end());
  std::cout << "VE range " << *emin << " .. " << *emax << ", VMI range "
            << *std::min_element(m.mutualInformation.begin(), m.mutualInformation.end()) << " .. "
            << *std::max_element(m.mutualInformation.begin(), m.mutualInformation.end()) << std::endl;
  EXPECT_LT(*emax - *emin, 0.005 * *emax);
  const auto [vmin, vmax] = std::minmax_element(m.mutualInformation.begin(), m.mutualInformation.end());
  EXPECT_LT(*vmax - *vmin, 0.02 * *vmax);
}

TEST(VisibilityChannel, StiffCasesStayFinite)
{
  // A voxel seen from one viewpoint only, visibilities spanning 1e-12..1, a viewpoint that sees nothing.
  const int n = 12;
  // Near-opaque front slab (z = 0, 1) and a faint rest: behind the slab visibilities fall to ~1e-12.
  CasterSetup             s(MakeVolume(n, n, n, 1.0, [](int, int, int z) { return z <= 1 ? 1.f : 0.5f; }),
                MakeClassification(0, 1, 3, [](double x) { return x >= 1 ? float(1.0 - 1e-6) : 0.3f; }));
  std::vector<glm::dvec3> views = { { 0, 0, -1 }, { 0, 0, 1 }, { 1, 0, 0 } };
  VisibilityChannel       channel;
  channel.SetCaster(&s.caster);
  channel.SetViewpoints(views);
  // Mask: only the slab z = 0 counts; from +z it lies behind 11 faint voxels and is seen faintly.
  auto labels = SlabLabels(s.volume, 0, 1, 3);
  channel.SetMask(labels, { 3 });
  ChannelRequest r;
  r.viewpointEntropy = true;
  r.viewpointInformation = true;
  channel.Compute(r);
  for (double I : channel.VoxelInformation())
  {
    EXPECT_TRUE(std::isfinite(I));
    EXPECT_GE(I, 0.0);
  }
  for (const auto * list :
       { &channel.Measures().entropy, &channel.Measures().mutualInformation, &channel.Measures().informativeness })
    for (double x : *list)
      EXPECT_TRUE(std::isfinite(x));
  // Voxels outside the mask are not in Z: unseen by definition, no information (VOMI 0, AO 1).
  EXPECT_EQ(channel.VoxelInformation()[std::size_t(5) * n * n + 60], 0.0);
  EXPECT_EQ(channel.AmbientOcclusion()[std::size_t(5) * n * n + 60], 1.0f);
}

TEST(VisibilityChannel, ATransparentTransferFunctionIsAClearError)
{
  CasterSetup       s(MakeVolume(8, 8, 8, 1.0, [](int, int, int) { return 0.2f; }),
                MakeClassification(0, 1, 3, [](double) { return 0.f; }));
  VisibilityChannel channel;
  channel.SetCaster(&s.caster);
  channel.SetViewpoints(ViewpointSphere(12).Directions());
  try
  {
    channel.Compute(ChannelRequest{});
    FAIL() << "no error";
  }
  catch (const Error & e)
  {
    EXPECT_NE(std::string(e.what()).find("no viewpoint sees any voxel"), std::string::npos) << e.what();
  }
}

TEST(VisibilityChannel, BitIdenticalForAnyThreadCountWith2562Viewpoints)
{
  std::mt19937                          rng(2);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  CasterSetup                           s(MakeVolume(32, 32, 32, 1.0, [&](int, int, int) { return u(rng); }),
                MakeClassification(0, 1, 64, [](double x) { return float(0.05 * x); }));
  s.caster.SetRaySpacing(2.0); // coarse rays keep 2562 viewpoints quick
  s.caster.SetSampleDistance(1.0);
  const ViewpointSphere            sphere(2562);
  std::vector<std::vector<double>> runs;
  const auto                       saved = itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads();
  for (int threads : { 1, 3 })
  {
    itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(threads);
    VisibilityChannel channel;
    channel.SetCaster(&s.caster);
    channel.SetViewpoints(sphere.Directions());
    channel.Compute(ChannelRequest{});
    runs.emplace_back(channel.VoxelInformation().begin(), channel.VoxelInformation().end());
    for (double I : runs.back())
      ASSERT_TRUE(std::isfinite(I) && I >= 0.0);
  }
  itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(saved);
  EXPECT_EQ(0, std::memcmp(runs[0].data(), runs[1].data(), runs[0].size() * sizeof(double)));
}

TEST(VisibilityChannel, UniformViewpointColourGivesBackThePlainAmbientOcclusion)
{
  // Sec. 3.4.2: "when all sources have the same colour we recover the original AO". One colour c on every
  // viewpoint gives CAO_a = (1 - c_a) I(z;V): each channel normalised by its own maximum is the AO, whatever c
  // (white: no weight at all, the channel's limit). Normalised by max I(z;V) instead (the old rule), white gave 1
  // and grey half the occlusion.
  std::mt19937                          rng(3);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  CasterSetup                           s(MakeVolume(12, 12, 12, 1.0, [&](int, int, int) { return u(rng); }),
                MakeClassification(0, 1, 64, [](double x) { return float(0.5 * x); }));
  const ViewpointSphere                 sphere(12);
  for (const glm::dvec3 colour : { glm::dvec3(1, 1, 1),       // white
                                   glm::dvec3(0, 0, 0),       // black
                                   glm::dvec3(0.5, 0.5, 0.5), // grey
                                   glm::dvec3(1, 0, 0),       // saturated red
                                   glm::dvec3(0.1, 0.9, 0.3) })
  {
    VisibilityChannel channel;
    channel.SetCaster(&s.caster);
    channel.SetViewpoints(sphere.Directions());
    channel.SetViewpointColors(std::vector<glm::dvec3>(12, colour));
    ChannelRequest r;
    r.colorAmbientOcclusion = true;
    channel.Compute(r);
    const auto   ao = channel.AmbientOcclusion();
    const auto & cao = channel.ColorAmbientOcclusion();
    float        lowest = 1.0f;
    for (std::size_t z = 0; z < ao.size(); ++z)
    {
      lowest = std::min(lowest, ao[z]);
      for (int a = 0; a < 3; ++a)
        ASSERT_NEAR(cao[3 * z + a], ao[z], 1e-6)
          << "colour " << colour.x << "," << colour.y << "," << colour.z << " channel " << a << " voxel " << z;
    }
    EXPECT_LT(lowest, 1e-6f); // the AO spans [0, 1]: the comparison covers the most occluded voxel too
  }
}

TEST(VisibilityChannel, FocusContextFactorFollowsEquation39)
{
  EXPECT_FLOAT_EQ(FocusContextFactor(0.1f, 0.2, 0.8, 0.5, 2.0), 0.05f);
  EXPECT_FLOAT_EQ(FocusContextFactor(0.9f, 0.2, 0.8, 0.5, 2.0), 1.8f);
  EXPECT_FLOAT_EQ(FocusContextFactor(0.5f, 0.2, 0.8, 0.5, 2.0), 1.0f);
}

TEST(VisibilityChannelImageFilter, OutputsKeepGeometryAndMatchTheEngine)
{
  std::mt19937                          rng(4);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  auto                                  volume = MakeVolume(12, 10, 9, 1.5, [&](int, int, int) { return u(rng); });
  VolumeType::PointType                 origin;
  origin[0] = 10;
  origin[1] = -20;
  origin[2] = 3;
  volume->SetOrigin(origin);
  const Classification cls = MakeClassification(0, 1, 64, [](double x) { return float(0.3 * x); });
  using Filter = itk::VisibilityChannelImageFilter<>;
  auto filter = Filter::New();
  filter->SetInput(volume);
  filter->SetClassification(cls);
  filter->SetNumberOfViewpoints(12);
  filter->ComputeAmbientOcclusionOn();
  filter->Update();
  auto vomi = filter->GetOutput();
  auto ao = filter->GetAmbientOcclusionOutput();
  EXPECT_EQ(vomi->GetOrigin(), volume->GetOrigin());
  EXPECT_EQ(ao->GetSpacing(), volume->GetSpacing());
  // The same computation through the engine.
  VisibilityRayCaster caster;
  caster.SetVolume(volume);
  caster.SetClassification(cls);
  VisibilityChannel channel;
  channel.SetCaster(&caster);
  channel.SetViewpoints(ViewpointSphere(12).Directions());
  channel.Compute(ChannelRequest{});
  const auto expectedAO = channel.AmbientOcclusion();
  for (std::size_t z = 0; z < expectedAO.size(); ++z)
  {
    EXPECT_EQ(vomi->GetBufferPointer()[z], float(channel.VoxelInformation()[z]));
    EXPECT_EQ(ao->GetBufferPointer()[z], expectedAO[z]);
  }
  EXPECT_TRUE(filter->GetViewpointMeasures().mutualInformation.empty()); // not asked for: no second pass
}

TEST(VisibilityChannel, VoxelsSeenFromOneViewpointOnlyHaveMinusLogPv)
{
  // Two opposite viewpoints and an opaque middle wall: each half is seen from one viewpoint only, where
  // p(v|z) = 1 and I(z;V) = -log2 p(v) exactly. A third viewpoint looks along the wall's normal too but the mask
  // keeps only the front half, which it cannot see past the wall: it sees nothing (vis(v) = 0).
  const int   n = 16;
  CasterSetup s(MakeVolume(n, n, n, 1.0, [](int, int, int z) { return (z == 7 || z == 8) ? 1.f : 0.3f; }),
                MakeClassification(0, 1, 3, [](double x) { return x >= 1 ? 1.f : 0.2f; }));
  const std::vector<glm::dvec3> views = { { 0, 0, -1 }, { 0, 0, 1 }, { 0, 0.001, 1 } };
  VisibilityChannel             channel;
  channel.SetCaster(&s.caster);
  channel.SetViewpoints(views);
  auto labels = SlabLabels(s.volume, 0, 6, 1); // the half in front of viewpoint 0, behind the wall for 1 and 2
  channel.SetMask(labels, { 1 });
  ChannelRequest r;
  r.viewpointEntropy = true;
  r.viewpointInformation = true;
  channel.Compute(r);
  const auto & m = channel.Measures();
  EXPECT_GT(m.visibility[0], 0.0);
  EXPECT_EQ(m.visibility[1], 0.0);
  EXPECT_EQ(m.visibility[2], 0.0);
  EXPECT_EQ(m.probability[0], 1.0);
  for (int v = 1; v < 3; ++v) // a viewpoint that sees nothing: every measure defined, zero
  {
    EXPECT_EQ(m.entropy[v], 0.0);
    EXPECT_EQ(m.mutualInformation[v], 0.0);
    EXPECT_EQ(m.informativeness[v], 0.0);
  }
  // Only viewpoint 0 sees the masked voxels: p(v) = 1 and every seen voxel has I(z;V) = -log2 1 = 0.
  for (int z = 1; z < 5; ++z)
    EXPECT_EQ(channel.VoxelInformation()[(std::size_t(z) * n + 8) * n + 8], 0.0);
  EXPECT_EQ(channel.MutualInformation(), 0.0);

  // Without the mask both halves are seen, each from one viewpoint: I(z;V) = -log2 p(v) of its viewpoint.
  VisibilityChannel open;
  open.SetCaster(&s.caster);
  open.SetViewpoints({ views[0], views[1] });
  open.Compute(r);
  const auto & p = open.Measures().probability;
  EXPECT_NEAR(open.VoxelInformation()[(std::size_t(2) * n + 8) * n + 8], -std::log2(p[0]), 1e-12);
  EXPECT_NEAR(open.VoxelInformation()[(std::size_t(13) * n + 8) * n + 8], -std::log2(p[1]), 1e-12);
}

TEST(VisibilityChannel, UnseenAndMaskedOutVoxelsAreNeutralAndTheAOIsDividedByTheMaximum)
{
  // An opaque wall (z = 9, 10) between two opposite viewpoints, a transparent block (x < 6) and a mask made of
  // the two ends (z < 4, in front of viewpoint 0; z >= 13, in front of viewpoint 1). Each end is seen from one
  // viewpoint only: I(z;V) = -log2 p(v) of its viewpoint, in closed form. Unseen voxels (the transparent block)
  // and voxels outside the mask get no information: VOMI 0, AO 1, colour AO white. The old rule gave them the
  // largest VOMI (AO 0, black). The AO divides by the largest VOMI without subtracting the smallest: the end
  // seen more (larger p(v), smaller VOMI) keeps 1 - log2 p_large / log2 p_small < 1, where min-max would give 1.
  const int   n = 16;
  CasterSetup s(
    MakeVolume(n, n, n, 1.0, [](int x, int, int z) { return x < 6                 ? 0.f
                                                            : (z == 9 || z == 10) ? 1.f
                                                                                  : 0.3f; }),
    MakeClassification(0, 1, 3, [](double x) { return x >= 1 ? 1.f : (x > 0 ? 0.2f : 0.f); }));
  auto labels = SlabLabels(s.volume, 0, 4, 1);
  for (itk::ImageRegionIteratorWithIndex<LabelMapType> it(labels, labels->GetLargestPossibleRegion()); !it.IsAtEnd();
       ++it)
    if (it.GetIndex()[2] >= 13)
      it.Set(1);
  const std::vector<glm::dvec3> views = { { 0, 0, -1 }, { 0, 0, 1 } };
  VisibilityChannel             channel;
  channel.SetCaster(&s.caster);
  channel.SetViewpoints(views);
  channel.SetViewpointColors({ { 1, 0, 0 }, { 0, 0, 1 } }); // viewpoint 0 red, viewpoint 1 blue
  channel.SetMask(labels, { 1 });
  ChannelRequest r;
  r.colorAmbientOcclusion = true;
  channel.Compute(r);
  const auto & p = channel.Measures().probability;
  ASSERT_GT(std::abs(p[0] - p[1]), 0.05); // the ends differ in thickness: p(v) differ
  const double l0 = -std::log2(p[0]), l1 = -std::log2(p[1]), top = std::max(l0, l1);
  EXPECT_NEAR(channel.MaximumVoxelInformation(), top, 1e-12);
  const auto   I = channel.VoxelInformation();
  const auto   ao = channel.AmbientOcclusion();
  const auto & cao = channel.ColorAmbientOcclusion();
  auto         at = [&](int x, int y, int z) { return (std::size_t(z) * n + y) * n + x; };
  auto         expectColour = [&](std::size_t z, double rr, double gg, double bb, const std::string & what) {
    EXPECT_NEAR(cao[3 * z], rr, 1e-6) << what;
    EXPECT_NEAR(cao[3 * z + 1], gg, 1e-6) << what;
    EXPECT_NEAR(cao[3 * z + 2], bb, 1e-6) << what;
  };
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
      {
        const std::string where = std::to_string(x) + "," + std::to_string(y) + "," + std::to_string(z);
        if (x <= 3 || (z >= 4 && z < 13)) // unseen (transparent) or outside the mask
        {
          ASSERT_EQ(I[at(x, y, z)], 0.0) << where;
          ASSERT_EQ(ao[at(x, y, z)], 1.0f) << where;
          expectColour(at(x, y, z), 1, 1, 1, where);
        }
        else if (x >= 7 && z <= 2) // the end seen from viewpoint 0 (red) only
        {
          ASSERT_NEAR(I[at(x, y, z)], l0, 1e-12) << where;
          ASSERT_NEAR(ao[at(x, y, z)], 1.0 - l0 / top, 1e-6) << where;
          // CAO = I(z;v0) (1 - red): channels R 0, G l0, B l0; maxima R l1, G top, B l0.
          expectColour(at(x, y, z), 1, 1 - l0 / top, 0, where);
        }
        else if (x >= 7 && z >= 14) // the end seen from viewpoint 1 (blue) only
        {
          ASSERT_NEAR(I[at(x, y, z)], l1, 1e-12) << where;
          ASSERT_NEAR(ao[at(x, y, z)], 1.0 - l1 / top, 1e-6) << where;
          expectColour(at(x, y, z), 0, 1 - l1 / top, 1, where);
        }
      }
  // The end with the larger p(v) is the less informative one: AO below 1 by log2 p_large / log2 p_small.
  const double lessInformative = 1.0 - std::min(l0, l1) / top;
  EXPECT_GT(lessInformative, 0.05);
  EXPECT_LT(lessInformative, 0.95);
  EXPECT_LT(channel.SeenVoxels(), std::size_t(n) * n * n);
}

TEST(VisibilityChannel, BadInputsAreOneLineErrors)
{
  using obscura_test::ErrorOf;
  using obscura_test::ExpectMessage;
  CasterSetup       s(MakeVolume(6, 6, 6, 1.0, [](int, int, int) { return 0.5f; }),
                MakeClassification(0, 1, 3, [](double x) { return float(0.3 * x); }));
  VisibilityChannel none;
  ExpectMessage(ErrorOf([&] { none.Compute(ChannelRequest{}); }), { "visibility channel", "no ray caster" });
  VisibilityChannel empty;
  empty.SetCaster(&s.caster);
  ExpectMessage(ErrorOf([&] { empty.Compute(ChannelRequest{}); }), { "visibility channel", "no viewpoints" });
  VisibilityChannel colours;
  colours.SetCaster(&s.caster);
  colours.SetViewpoints(ViewpointSphere(12).Directions());
  colours.SetViewpointColors({ { 1, 0, 0 } });
  ChannelRequest r;
  r.colorAmbientOcclusion = true;
  ExpectMessage(ErrorOf([&] { colours.Compute(r); }), { "visibility channel", "one colour per viewpoint" });
  ExpectMessage(ErrorOf([] {
                  InterpolateViewpointColors({ { 0, 0, 1 } }, {}, {});
                }),
                { "viewpoint colours", "as many colours as directions" });
  ExpectMessage(ErrorOf([] { ParseViewpointColors("1,0,0=1,2,0", "viewpointColors"); }),
                { "viewpointColors", "'1,0,0=1,2,0'", "[0, 1]" });
  ExpectMessage(ErrorOf([] { ParseViewpointColors("1,0=1,1,1", "viewpointColors"); }),
                { "viewpointColors", "not x,y,z=r,g,b" });
  ExpectMessage(ErrorOf([] { ParseViewpointColors("0,0,0=1,1,1", "viewpointColors"); }),
                { "viewpointColors", "zero vector" });
  ExpectMessage(ErrorOf([] { ParseViewpointColors("", "viewpointColors"); }), { "viewpointColors", "no colours" });
  VisibilityChannelJob job;
  job.viewpoints = 100;
  ExpectMessage(ErrorOf([&] { RunVisibilityChannel(job); }), { "viewpoints", "100", "12, 42, 162, 642, 2562" });
  job.viewpoints = 12;
  job.subsetViewpoint = 12;
  ExpectMessage(ErrorOf([&] { RunVisibilityChannel(job); }), { "subsetViewpoint", "outside the sphere of 12" });
}

TEST(VisibilityChannel, Ch2betUniformColourAndHippocampusMask)
{
  // Real data: ch2bet under MR-Brain. One colour on every viewpoint gives back the AO voxel for voxel; with the AAL
  // hippocampi (37, 38) as the mask, every voxel outside it has VOMI 0 and AO 1 (the old rule: AO 0, the context
  // black) while the hippocampi carry the occlusion.
  const std::string ch2 = obscura_test::kMricronData + "/ch2bet.nii.gz",
                    aal = obscura_test::kMricronData + "/aal.nii.gz";
  if (!obscura_test::FileExists(ch2) || !obscura_test::FileExists(aal))
    GTEST_SKIP() << "no mricron templates (ch2bet.nii.gz, aal.nii.gz)";
  const VolumeType::Pointer volume = ReadVolume(ch2);
  const Classification      cls = ClassifyVolume(LoadTransferFunction("MR-Brain"), volume, "MR-Brain", ch2);
  VisibilityChannelSettings settings;
  settings.directions = ViewpointSphere(12).Directions();
  settings.raySpacing = 2.0; // coarse rays keep the test short; the rules do not depend on the sampling
  settings.vomi = settings.ambientOcclusion = true;
  for (const glm::dvec3 colour : { glm::dvec3(0.5, 0.5, 0.5), glm::dvec3(1, 0.2, 0) })
  {
    settings.viewpointColors.assign(settings.directions.size(), colour);
    const VisibilityChannelOutputs out = ComputeVisibilityChannel(volume, cls, nullptr, {}, settings);
    const float *                  ao = out.ambientOcclusion->GetBufferPointer();
    const auto *                   cao = out.colorAmbientOcclusion->GetBufferPointer();
    const std::size_t              n = volume->GetLargestPossibleRegion().GetNumberOfPixels();
    float                          lowest = 1.0f;
    for (std::size_t z = 0; z < n; ++z)
    {
      lowest = std::min(lowest, ao[z]);
      for (int a = 0; a < 3; ++a)
        ASSERT_NEAR(cao[z][a], ao[z], 1e-6) << "voxel " << z << " channel " << a;
    }
    EXPECT_LT(lowest, 1e-6f);
  }
  std::vector<unsigned short> selection;
  const auto                  labels = LoadMask(aal, "37,38", volume, selection);
  settings.viewpointColors.clear();
  const VisibilityChannelOutputs masked = ComputeVisibilityChannel(volume, cls, labels, selection, settings);
  const unsigned short *         label = labels->GetBufferPointer();
  const float *                  vomi = masked.vomi->GetBufferPointer();
  const float *                  ao = masked.ambientOcclusion->GetBufferPointer();
  std::size_t                    inside = 0, occluded = 0;
  for (std::size_t z = 0; z < labels->GetLargestPossibleRegion().GetNumberOfPixels(); ++z)
    if (label[z] == 37 || label[z] == 38)
    {
      ++inside;
      occluded += ao[z] < 0.5f;
    }
    else
    {
      ASSERT_EQ(vomi[z], 0.0f) << z;
      ASSERT_EQ(ao[z], 1.0f) << z;
    }
  EXPECT_GT(inside, 1000u);
  EXPECT_GT(occluded, 0u);
}
