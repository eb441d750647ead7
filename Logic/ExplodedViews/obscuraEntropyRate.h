// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraEntropyRate_h
#define obscuraEntropyRate_h
#include "obscuraCudaDevice.h"
#include "obscuraEntropyRateKernel.h"
#include "obscuraImageTypes.h"
#include "obscuraRayGeometry.h"
#include "obscuraViewpointSphere.h"
#include <algorithm>
#include <cstdint>
#include <vector>

namespace obscura
{
/** Trilinear interpolation in float at a continuous index inside the sampled box [-0.5, n - 0.5], with the edge
 * clamping of TrilinearStencil but without its offset and weight tables: the inner loop of the chapter-4 probes,
 * the one the CUDA probe runs too (kernels::SampleTrilinear). */
inline float
SampleTrilinear(const float * values, const int size[3], const glm::dvec3 & ci)
{
  const double c[3] = { ci.x, ci.y, ci.z };
  return kernels::SampleTrilinear(values, size, c);
}

/** \brief Block entropies H(X^L) and H(X^{L-1}) of symbol sequences and the entropy-rate estimate
 * h = H(X^L) - H(X^{L-1}) (thesis eq. 4.4).
 *
 * Every run of consecutive symbols contributes all its L-blocks and (L-1)-blocks (a run of m symbols gives m-L+1
 * and m-L+2 of them, fig. 4.1c). A block is coded as a base-N number; the histogram is a dense array of counts
 * when N^L is small (32^3 = 32768 for the thesis' setting) and a sorted vector of block codes otherwise. Counts
 * are integers, so merging counters in any order gives the same histogram and entropies are summed in code order:
 * the result does not depend on how sequences were split between threads. Logs are base 2, 0 log 0 = 0. */
class BlockEntropyCounter
{
public:
  /** bins >= 1, blockLength >= 1 and bins^blockLength < 2^63; throws obscura::Error otherwise. */
  BlockEntropyCounter(int bins, int blockLength);

  /** Starts a new sequence: blocks never span two sequences (a new ray, or a gap in a mask). */
  void
  Break()
  {
    m_Coder.Break();
  }
  void
  Push(int symbol)
  {
    m_Coder.Push(symbol, *this);
  }
  /** Adds another counter's blocks (same bins and block length). */
  void
  Merge(const BlockEntropyCounter & other);

  std::uint64_t
  LongBlocks() const
  {
    return m_LongTotal;
  }
  std::uint64_t
  ShortBlocks() const
  {
    return m_ShortTotal;
  }
  /** H(X^L) in bits (0 without blocks). */
  double
  LongBlockEntropy() const;
  /** H(X^{L-1}) in bits (0 for L = 1, or without blocks). */
  double
  ShortBlockEntropy() const;
  /** H(X^L) - H(X^{L-1}); 0 when no L-block was seen (nothing to predict). */
  double
  EntropyRate() const
  {
    return m_LongTotal ? LongBlockEntropy() - ShortBlockEntropy() : 0.0;
  }

  /** The dense histograms (N^L and N^(L-1) counts; empty when the codes are kept sparse). */
  const std::vector<std::uint32_t> &
  LongCounts() const
  {
    return m_LongCounts;
  }
  const std::vector<std::uint32_t> &
  ShortCounts() const
  {
    return m_ShortCounts;
  }
  bool
  Dense() const
  {
    return m_Dense;
  }

  /** The block coder's sink (kernels::BlockCoder::Push). */
  void
  AddLong(std::uint64_t code)
  {
    ++m_LongTotal;
    if (m_Dense)
      ++m_LongCounts[code];
    else
      m_LongCodes.push_back(code);
  }
  void
  AddShort(std::uint64_t code)
  {
    ++m_ShortTotal;
    if (m_Dense)
      ++m_ShortCounts[code];
    else
      m_ShortCodes.push_back(code);
  }

private:
  std::uint64_t                      m_Bins, m_ShortSpace; ///< N and N^(L-1)
  int                                m_Length;
  bool                               m_Dense;
  kernels::BlockCoder                m_Coder;
  std::uint64_t                      m_LongTotal = 0, m_ShortTotal = 0;
  std::vector<std::uint32_t>         m_LongCounts, m_ShortCounts;
  mutable std::vector<std::uint64_t> m_LongCodes, m_ShortCodes;
};

/** Shannon entropy in bits of a histogram of integer counts (0 log 0 = 0; 0 for an empty histogram). */
double
EntropyOfCounts(const std::uint64_t * counts, std::size_t n);

/** \brief Parameters of the entropy-rate probe (thesis sec. 4.4): ray spacing x and sample distance y in mm (0:
 * twice the smallest voxel spacing for x, the smallest voxel spacing for y), N intensity bins over the volume's (or the
 * mask's) intensity range, block length L. */
struct EntropyRateParameters
{
  double raySpacing = 0.0;
  double sampleDistance = 0.0;
  int    bins = 32;
  int    blockLength = 3;
};

/** \brief Entropy rate of a volume along viewing directions: the most structured view (thesis sec. 4.3-4.4).
 *
 * For a direction v a bundle of parallel rays, `raySpacing` apart, covers the disc of the volume's bounding sphere;
 * samples sit on planes `sampleDistance` apart that are symmetric about the volume centre, so the directions v and
 * -v sample exactly the same points in reverse order. Reversing every sequence reverses every block, which leaves
 * block histograms (as multisets of counts) and so the entropy rate unchanged: Sphere() evaluates each antipodal
 * pair once. Samples are trilinear (obscuraRayGeometry), quantised to N bins; with a mask, samples whose nearest
 * voxel is outside the selected labels break the sequence.
 *
 * One source for every device (cuda/kernels/obscuraEntropyRateKernel.h, kernels::EntropyRateRay). On the CPU (the
 * default) Sphere() runs one direction per work item on ITK's threader (ThreaderExecutor), each counting into its
 * own BlockEntropyCounter, so results are bit-identical for any thread count. With SetDevice() given a choice with
 * kernels it runs one thread per ray into dense histograms through integer atomics, on the GPU or emulated: the
 * same counts, so the same rates, bit for bit. Block spaces too large for dense histograms (N^L above 2^22) stay
 * on the CPU; SphereRates::kernels says which ran. */
class EntropyRateEstimator
{
public:
  void
  SetVolume(const VolumeType * volume);
  /** Optional: a label map on the volume's grid and the labels that count (empty: every non-zero label). */
  void
  SetMask(const LabelMapType * labels, const std::vector<unsigned short> & selection);
  void
  SetParameters(const EntropyRateParameters & p);
  const EntropyRateParameters &
  GetParameters() const
  {
    return m_Parameters;
  }
  double
  GetRaySpacing() const;
  double
  GetSampleDistance() const;
  /** The intensity range quantised into bins: of the finite values of the volume (or of the masked voxels). */
  double
  GetIntensityMin() const
  {
    return m_Min / m_Scale;
  }
  double
  GetIntensityMax() const
  {
    return m_Max / m_Scale;
  }

  /** The block counts of one direction (single-threaded; the rays of kernels::EntropyRateRay). */
  BlockEntropyCounter
  Count(const glm::dvec3 & direction, std::size_t * samples = nullptr) const;
  double
  Rate(const glm::dvec3 & direction) const
  {
    return Count(direction).EntropyRate();
  }

  /** The device of Sphere() (default the CPU threads). */
  void
  SetDevice(const DeviceChoice & device)
  {
    m_Device = device;
  }

  /** The probe in plain arrays, as Count() resolves it (what the CUDA probe reads). */
  kernels::EntropyRateGrid
  KernelGrid() const;
  kernels::EntropyRateProbe
  KernelProbe() const;
  kernels::EntropyRateBundle
  KernelBundle(const glm::dvec3 & direction) const;
  /** The probe's rays over this volume (and mask), host memory. */
  kernels::EntropyRateRay
  KernelRay() const;

  struct SphereRates
  {
    std::vector<double> rate;          ///< per viewpoint (antipodes equal)
    int                 best = 0;      ///< lowest rate; ties go to the lowest index (a constant volume gives 0)
    int                 evaluated = 0; ///< directions actually cast (half the sphere)
    std::size_t         samples = 0;
    bool                kernels = false; ///< the blocks were counted by the CUDA kernels
    DeviceChoice        device;          ///< what counted them: the device, or the CPU (with why, after a fallback)
  };
  SphereRates
  Sphere(const ViewpointSphere & sphere) const;

private:
  const VolumeType *        m_Volume = nullptr;
  const LabelMapType *      m_Labels = nullptr;
  std::vector<bool>         m_Selected; ///< by label value
  VolumeGeometry            m_Geometry;
  EntropyRateParameters     m_Parameters;
  double                    m_Min = 0.0, m_Max = 0.0; ///< of the finite values of m_Values
  double                    m_Scale = 1.0;            ///< the power of two m_Values are the volume's voxels times
  const float *             m_Values = nullptr;       ///< the voxels the probe samples: the volume's, or m_Scaled
  std::vector<float>        m_Scaled;
  DeviceChoice              m_Device;
  std::vector<std::uint8_t> m_SelectedBytes; ///< m_Selected as bytes, for the kernel
  void
  UpdateRange();
  /** Sphere()'s counts by the CUDA probe, into r. */
  void
  SphereWithKernels(const ViewpointSphere & sphere, const std::vector<int> & firsts, SphereRates & r) const;
};
} // namespace obscura
#endif
