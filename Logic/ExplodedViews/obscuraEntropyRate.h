#ifndef obscuraEntropyRate_h
#define obscuraEntropyRate_h
#include "obscuraImageTypes.h"
#include "obscuraRayGeometry.h"
#include "obscuraViewpointSphere.h"
#include <algorithm>
#include <cstdint>
#include <vector>

namespace obscura
{
/** Trilinear interpolation in float at a continuous index inside the sampled box [-0.5, n - 0.5], with the edge
 * clamping of TrilinearStencil but without its offset and weight tables: the inner loop of the chapter-4 probes. */
inline float
SampleTrilinear(const float * values, const int size[3], const glm::dvec3 & ci)
{
  const std::size_t sy = std::size_t(size[0]), sz = sy * size[1];
  int               x0 = static_cast<int>(ci.x + 1.0) - 1, y0 = static_cast<int>(ci.y + 1.0) - 1,
      z0 = static_cast<int>(ci.z + 1.0) - 1;
  const float fx = float(ci.x - x0), fy = float(ci.y - y0), fz = float(ci.z - z0);
  const int x1 = std::min(x0 + 1, size[0] - 1), y1 = std::min(y0 + 1, size[1] - 1), z1 = std::min(z0 + 1, size[2] - 1);
  x0 = std::max(x0, 0);
  y0 = std::max(y0, 0);
  z0 = std::max(z0, 0);
  const float *p00 = values + z0 * sz + y0 * sy, *p01 = values + z0 * sz + y1 * sy;
  const float *p10 = values + z1 * sz + y0 * sy, *p11 = values + z1 * sz + y1 * sy;
  const float  c00 = p00[x0] + fx * (p00[x1] - p00[x0]), c01 = p01[x0] + fx * (p01[x1] - p01[x0]);
  const float  c10 = p10[x0] + fx * (p10[x1] - p10[x0]), c11 = p11[x0] + fx * (p11[x1] - p11[x0]);
  const float  c0 = c00 + fy * (c01 - c00), c1 = c10 + fy * (c11 - c10);
  return c0 + fz * (c1 - c0);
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
    m_Run = 0;
    m_Short = 0;
    m_Pos = 0;
  }
  void
  Push(int symbol)
  {
    // The last L-1 symbols are kept as a code and in a ring, so dropping the oldest is a multiply, not a division.
    const std::uint64_t code = m_Short * m_Bins + std::uint64_t(symbol);
    ++m_Run;
    if (m_Length == 1)
    {
      AddLong(code);
      return;
    }
    std::uint64_t shortCode = code;
    if (m_Run >= m_Length)
    {
      AddLong(code);
      shortCode = code - std::uint64_t(m_Ring[m_Pos]) * m_ShortSpace;
    }
    m_Ring[m_Pos] = symbol;
    m_Pos = m_Pos + 1 == m_Length - 1 ? 0 : m_Pos + 1;
    if (m_Run >= m_Length - 1)
      AddShort(shortCode);
    m_Short = shortCode;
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

private:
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

  std::uint64_t                      m_Bins, m_ShortSpace; ///< N and N^(L-1)
  int                                m_Length;
  bool                               m_Dense;
  int                                m_Run = 0, m_Pos = 0;
  std::uint64_t                      m_Short = 0;
  int                                m_Ring[64] = {};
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
 * voxel is outside the selected labels break the sequence. Directions of a sphere run in parallel, one direction
 * per work item, so results are bit-identical for any thread count. */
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
  /** The intensity range quantised into bins (volume or masked voxels). */
  double
  GetIntensityMin() const
  {
    return m_Min;
  }
  double
  GetIntensityMax() const
  {
    return m_Max;
  }

  /** The block counts of one direction (single-threaded). */
  BlockEntropyCounter
  Count(const glm::dvec3 & direction, std::size_t * samples = nullptr) const;
  double
  Rate(const glm::dvec3 & direction) const
  {
    return Count(direction).EntropyRate();
  }

  struct SphereRates
  {
    std::vector<double> rate;          ///< per viewpoint (antipodes equal)
    int                 best = 0;      ///< lowest rate; ties go to the lowest index (a constant volume gives 0)
    int                 evaluated = 0; ///< directions actually cast (half the sphere)
    std::size_t         samples = 0;
  };
  SphereRates
  Sphere(const ViewpointSphere & sphere) const;

private:
  const VolumeType *    m_Volume = nullptr;
  const LabelMapType *  m_Labels = nullptr;
  std::vector<bool>     m_Selected; ///< by label value
  VolumeGeometry        m_Geometry;
  EntropyRateParameters m_Parameters;
  double                m_Min = 0.0, m_Max = 0.0;
  void
  UpdateRange();
};
} // namespace obscura
#endif
