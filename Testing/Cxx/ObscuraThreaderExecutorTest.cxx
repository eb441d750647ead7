// SPDX-License-Identifier: BSD-3-Clause
// ThreaderExecutor, the production CPU executor of the kernels: the same bytes as the emulated launch for any number
// of work units, every thread of the launch run once, progress shares reported, and the abort obeyed.
#include "obscuraThreaderExecutor.h"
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
