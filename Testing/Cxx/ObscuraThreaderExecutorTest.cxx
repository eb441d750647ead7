// SPDX-License-Identifier: BSD-3-Clause
// ThreaderExecutor, the production CPU executor of the kernels: the same bytes as the emulated launch for any number
// of work units, every thread of the launch run once, progress shares reported, and the abort obeyed.
#include "obscuraThreaderExecutor.h"
#include "obscuraEmulatedExecutor.h"
#include "obscuraSeparableKernel.h"
#include <gtest/gtest.h>
#include <cstdint>
#include <vector>

namespace
{
/** A filter for the executor to run for: it only holds a threader, work units, progress and abort. */
class ProbeFilter : public itk::ProcessObject
{
public:
  using Self = ProbeFilter;
  using Pointer = itk::SmartPointer<Self>;
  itkNewMacro(Self);
};

/** One thread's work: its own output (a hash of its index) and a fixed-point sum over all threads (atomics). */
struct HashKernel
{
  obscura::kernels::Extent3 extent;
  std::uint32_t *           out;
  unsigned long long *      sum;
  void
  operator()(const obscura::kernels::Index3 & i) const
  {
    if (!extent.Contains(i))
      return;
    std::uint32_t h = std::uint32_t(i.x) * 73856093u ^ std::uint32_t(i.y) * 19349663u ^ std::uint32_t(i.z) * 83492791u;
    h ^= h >> 13;
    out[extent.Offset(i.x, i.y, i.z)] = h + 1u;
    obscura::kernels::AtomicAdd(sum, (unsigned long long)(h % 1000u));
  }
};

template <class Executor>
std::vector<std::uint32_t>
RunHash(Executor & ex, const obscura::kernels::Extent3 & extent, unsigned long long & sum)
{
  std::vector<std::uint32_t> out(extent.Count(), 0u);
  unsigned long long *       total = ex.template Scratch<unsigned long long>(1);
  ex.Launch(obscura::kernels::LaunchShape::Cover(extent, { 16, 4, 1 }), HashKernel{ extent, out.data(), total });
  ex.Download(&sum, total, 1);
  return out;
}
} // namespace

TEST(ThreaderExecutor, SameBytesAsTheEmulatedLaunchForAnyWorkUnits)
{
  const obscura::kernels::Extent3    extent{ 37, 11, 5 }; // not a multiple of the block: the kernel skips the rest
  obscura::kernels::EmulatedExecutor emulated(2);
  unsigned long long                 referenceSum = 0;
  const std::vector<std::uint32_t>   reference = RunHash(emulated, extent, referenceSum);
  for (std::uint32_t v : reference)
    ASSERT_NE(v, 0u) << "a thread of the extent did not run";
  for (unsigned int workUnits : { 1u, 3u, 7u })
  {
    auto filter = ProbeFilter::New();
    filter->SetNumberOfWorkUnits(workUnits);
    obscura::ThreaderExecutor ex(filter);
    unsigned long long        sum = 0;
    EXPECT_EQ(RunHash(ex, extent, sum), reference) << workUnits << " work units";
    EXPECT_EQ(sum, referenceSum) << workUnits << " work units";
    EXPECT_GE(ex.KernelMilliseconds(), 0.0);
  }
  // One work unit per block (the pool takes blocks as threads free up), with and without a filter: the same bytes,
  // and the filter's own work units are back in its threader for its next loop.
  auto filter = ProbeFilter::New();
  filter->SetNumberOfWorkUnits(3);
  for (itk::ProcessObject * owner :
       { static_cast<itk::ProcessObject *>(filter.GetPointer()), static_cast<itk::ProcessObject *>(nullptr) })
  {
    obscura::ThreaderExecutor ex(owner);
    ex.SetWorkUnitPerBlock(true);
    unsigned long long sum = 0;
    EXPECT_EQ(RunHash(ex, extent, sum), reference) << "a work unit per block";
    EXPECT_EQ(sum, referenceSum);
  }
  EXPECT_EQ(obscura::FilterThreader(filter)->GetNumberOfWorkUnits(), 3u);
}

TEST(ThreaderExecutor, ReportsItsShareOfProgressAndObeysTheAbort)
{
  auto filter = ProbeFilter::New();
  filter->SetNumberOfWorkUnits(4);
  std::vector<float> seen;
  filter->AddObserver(itk::ProgressEvent(), [&](const itk::EventObject &) { seen.push_back(filter->GetProgress()); });
  const obscura::kernels::Extent3 extent{ 64, 64, 4 };
  obscura::ThreaderExecutor       ex(filter);
  ex.ShareProgress(0.25f, 0.5f);
  unsigned long long sum = 0;
  RunHash(ex, extent, sum);
  ASSERT_FALSE(seen.empty());
  for (float p : seen)
  {
    EXPECT_GE(p, 0.25f);
    EXPECT_LE(p, 0.5f);
  }
  EXPECT_FLOAT_EQ(seen.back(), 0.5f);

  filter->AbortGenerateDataOn(); // a host's cancel before the next launch
  EXPECT_THROW(RunHash(ex, extent, sum), itk::ProcessAborted);
}

namespace
{
/** A kernel that computes neighbouring threads together (Lanes) and keeps per-thread values in thread scratch:
 * thread t writes t * k + 1 for k < values, then sums them backwards. It declines every other chunk of lanes, so
 * lanes and single threads mix. */
struct LaneScratchKernel
{
  static constexpr int                    kLanes = 4;
  obscura::kernels::ThreadScratch<double> scratch;
  std::size_t                             threads = 0;
  double *                                out = nullptr;
  void
  operator()(const obscura::kernels::Index3 & i) const
  {
    Lanes<1>(i);
  }
  template <int W>
  bool
  Lanes(const obscura::kernels::Index3 & first) const
  {
    const std::size_t t = static_cast<std::size_t>(first.x);
    if (W > 1 && (t + W > threads || t % (2 * W) != 0))
      return false;
    if (t >= threads)
      return true;
    double * s = scratch.For(t);
    for (std::size_t k = 0; k < scratch.values; ++k)
      for (int l = 0; l < W; ++l)
        s[k * scratch.threads + l] = double((t + l) * k + 1);
    for (int l = 0; l < W; ++l)
    {
      double sum = 0.0;
      for (std::size_t k = scratch.values; k-- > 0;)
        sum += s[k * scratch.threads + l];
      out[t + l] = sum;
    }
    return true;
  }
};

template <class Executor>
std::vector<double>
RunLaneScratch(Executor & ex, std::size_t threads)
{
  std::vector<double> out(threads, 0.0);
  LaneScratchKernel   k;
  k.threads = threads;
  k.out = out.data();
  k.scratch = { obscura::kernels::ThreadScratchMemory<double>(ex, 7 * threads), threads, 7 };
  ex.Launch(obscura::kernels::LaunchShape::Cover({ int(threads), 1, 1 }, { 32, 1, 1 }), k);
  return out;
}
} // namespace

TEST(ThreaderExecutor, LanesAndWorkerScratchGiveTheOneThreadLaunchBytes)
{
  obscura::kernels::EmulatedExecutor emulated(2);
  for (std::size_t threads : { 1, 5, 37, 200 })
  {
    const std::vector<double> reference = RunLaneScratch(emulated, threads);
    for (std::size_t t = 0; t < threads; ++t)
      ASSERT_EQ(reference[t], 7.0 + 21.0 * double(t)) << "sum over k < 7 of t k + 1";
    for (unsigned int workUnits : { 1u, 3u })
    {
      auto filter = ProbeFilter::New();
      filter->SetNumberOfWorkUnits(workUnits);
      obscura::ThreaderExecutor ex(filter);
      EXPECT_EQ(RunLaneScratch(ex, threads), reference) << threads << " threads, " << workUnits << " work units";
    }
  }
}

TEST(ThreaderExecutor, LaunchesShareTheirPartsOfProgressInTurn)
{
  auto filter = ProbeFilter::New();
  filter->SetNumberOfWorkUnits(3);
  std::vector<float> seen;
  filter->AddObserver(itk::ProgressEvent(), [&](const itk::EventObject &) { seen.push_back(filter->GetProgress()); });
  obscura::ThreaderExecutor ex(filter);
  ex.ShareProgress(0.0f, 0.75f, 3);
  unsigned long long sum = 0;
  for (int launch = 0; launch < 3; ++launch)
  {
    RunHash(ex, { 64, 64, 4 }, sum);
    ASSERT_FALSE(seen.empty());
    EXPECT_FLOAT_EQ(seen.back(), 0.25f * float(launch + 1)) << "launch " << launch;
  }
  for (std::size_t i = 1; i < seen.size(); ++i)
    EXPECT_LE(seen[i - 1], seen[i]) << "progress went back at event " << i;
}
