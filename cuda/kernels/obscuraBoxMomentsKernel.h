// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraBoxMomentsKernel_h
#define obscuraBoxMomentsKernel_h
/** \file
 * \brief The shifted box moments (BoxMeanVarianceImageFilter, the moments and tie share of
 * VolumetricAmbientOcclusionImageFilter), the one source of the CPU and the GPU. x and y run per column of each
 * slice in double on v - r, r the slice mean (one thread per slice, summed in buffer order); between the passes a
 * voxel keeps its xy-box mean as its deviation from its own value and the xy-box variance (float); z combines the
 * slices in double per z column, shifted by the column mean, as the mean of the variances plus the variance of the
 * means. Window sums are van Herk / Gil-Werman (WindowReduceLanes), so no sum runs over more than two blocks of
 * 2R + 1 terms. \sa obscuraSeparableLines.h */
#include "obscuraSeparableLines.h"

namespace obscura::kernels
{
/** The value the moments are taken of: the voxel (as double), or the indicator [voxel == tie] (the tie share). */
template <class TIn = float>
struct MomentValue
{
  const TIn * input = nullptr;
  bool        indicator = false;
  double      tie = 0.0;
  OBSCURA_HD double
  operator()(std::size_t i) const
  {
    const double v = static_cast<double>(input[i]);
    return indicator ? (v == tie ? 1.0 : 0.0) : v;
  }
};

/** The window sums of WindowReduceLanes<1, SumOf> (identity 0) of S lines of \p n values (read(j, v) sets their
 * values v[0 .. S) at j) at positions x0 ... x0 + count - 1 only, into write(i - x0, sums): the same operations on
 * the same values, the running sums g and h computed over the blocks those windows touch (at most count + 2R
 * values each); the S lines side by side, so their chains of sums overlap. */
template <int W, int S, class Read, class Write>
OBSCURA_HD void
WindowSumsAt(int n, int radius, int x0, int count, const Read & read, const Write & write)
{
  double v[S] = {};
  if (radius == 0)
  {
    for (int i = 0; i < count; ++i)
    {
      read(x0 + i, v);
      write(i, v);
    }
    return;
  }
  const int w = 2 * radius + 1, m = n + 2 * radius, end = x0 + count - 1;
  double    h[W][S] = {}, hv[S] = {}, gv[S] = {}, out[S];
  const int blockEnd = (end / w) * w + w - 1, hEnd = blockEnd < m - 1 ? blockEnd : m - 1;
  for (int j = hEnd, phase = hEnd % w; j >= x0; --j, phase = phase == 0 ? w - 1 : phase - 1)
  {
    const bool first = phase == w - 1 || j == m - 1, padding = j < radius || j >= radius + n;
    if (!padding)
      read(j - radius, v);
    if (first && padding) // the branches are the same for every k, so the loops over k vectorise
      for (int k = 0; k < S; ++k)
        hv[k] = 0.0;
    else if (first)
      for (int k = 0; k < S; ++k)
        hv[k] = v[k];
    else if (!padding)
      for (int k = 0; k < S; ++k)
        hv[k] = v[k] + hv[k];
    if (j <= end)
      for (int k = 0; k < S; ++k)
        h[j - x0][k] = hv[k];
  }
  for (int j = ((x0 + 2 * radius) / w) * w, phase = 0; j <= end + 2 * radius;
       ++j, phase = phase + 1 == w ? 0 : phase + 1)
  {
    const bool padding = j < radius || j >= radius + n;
    if (!padding)
      read(j - radius, v);
    if (phase == 0 && padding)
      for (int k = 0; k < S; ++k)
        gv[k] = 0.0;
    else if (phase == 0)
      for (int k = 0; k < S; ++k)
        gv[k] = v[k];
    else if (!padding)
      for (int k = 0; k < S; ++k)
        gv[k] = gv[k] + v[k];
    const int i = j - 2 * radius;
    if (i < x0)
      continue;
    if (phase == w - 1) // i starts a block: h alone
      for (int k = 0; k < S; ++k)
        out[k] = h[i - x0][k];
    else
      for (int k = 0; k < S; ++k)
        out[k] = h[i - x0][k] + gv[k];
    write(i - x0, out);
  }
}

/** Whether \p v is finite (v - v is NaN for NaN and +-inf). */
OBSCURA_HD inline bool
IsFiniteMoment(double v)
{
  return v - v == 0.0;
}
/** A variance below 0 by rounding as 0; NaN (a non-finite voxel in the box) stays NaN. */
OBSCURA_HD inline float
StoredVariance(double var)
{
  return static_cast<float>(0.0 < var ? var : IsFiniteMoment(var) ? 0.0 : var);
}

/** Pass 1's reference of slice z, one thread per slice: the mean of the slice's finite values (0 when there are
 * none), summed in buffer order in double; a non-finite voxel then spoils only the boxes that hold it. */
template <class TIn = float>
struct SliceMeanKernel
{
  MomentValue<TIn> value;
  double *         reference = nullptr;
  Extent3          extent;
  OBSCURA_HD void
  operator()(const Index3 & t) const
  {
    if (t.x >= extent.z)
      return;
    const std::size_t slice = static_cast<std::size_t>(extent.x) * extent.y, first = t.x * slice;
    double            total = 0.0;
    std::size_t       finite = 0;
    for (std::size_t i = 0; i < slice; ++i)
    {
      const double v = value(first + i);
      if (IsFiniteMoment(v))
      {
        total += v;
        ++finite;
      }
    }
    reference[t.x] = finite ? total / static_cast<double>(finite) : 0.0;
  }
};

/** Pass 1, one thread per y column (x, z) (LineThreads of axis 1): for each row, the box sums along x of
 * d = v - reference(z) and d^2 at the column (WindowSumsAt) into its thread scratch s1 and s2; their box sums along
 * y in place; then the slice pass's outputs for the column: the xy-box mean as its deviation from the voxel (m - v,
 * float) and the xy-box variance (float). Lanes past the last column repeat it (computed, not written). */
template <class TIn = float>
struct MomentXYKernel : LineKernel<MomentXYKernel<TIn>>
{
  static constexpr int  kLanes = 32;
  static constexpr int  kMostSums = 16; ///< the x sums a chunk computes side by side: 8 rows, d and d^2
  MomentValue<TIn>      value;
  const double *        reference = nullptr;
  float *               meanOut = nullptr;
  float *               varOut = nullptr; ///< null: the mean only
  ThreadScratch<double> scratch;          ///< s1, s2 (with the variance), g and h of the y sums
  LineThreads           lines;            ///< axis 1
  int                   radius[2] = { 0, 0 };

  /** The thread scratch of a column; \p gathered: with a chunk's share of its rows' segments (RowSums). */
  static std::size_t
  ScratchValues(const Extent3 & extent, const int radius[2], bool variance, bool gathered)
  {
    const std::size_t segment = gathered ? ((kLanes + 2 * radius[0]) * kMostSums + kLanes - 1) / kLanes : 0;
    return (variance ? 2 : 1) * static_cast<std::size_t>(extent.y) + 2 * (extent.y + 2 * radius[1]) + segment;
  }
  template <int W>
  OBSCURA_HD void
  Chunk(const Index3 & first, int lanes) const
  {
    const Extent3 &   e = lines.extent;
    const std::size_t threads = scratch.threads;
    const int         ny = e.y, z = first.y;
    double *          s1 = scratch.For(first.y * lines.RowThreads() + first.x);
    double *          s2 = varOut ? s1 + ny * threads : nullptr;
    double *          g = s1 + (varOut ? 2 : 1) * ny * threads;
    const double      r = reference[z];
    double *          segment = g + 2 * (static_cast<std::size_t>(ny) + 2 * radius[1]) * threads; // a chunk's
    for (int y = 0; y < ny;)
      y += RowBlockSums<W>(y, z, first.x, lanes, r, s1 + y * threads, s2 ? s2 + y * threads : nullptr, segment);
    double * const sums[2] = { s1, s2 };
    for (double * s : sums)
      if (s)
        WindowReduceLanes<W, SumOf>(
          ny,
          radius[1],
          0.0,
          [&](int y, int l) { return s[y * threads + l]; },
          [&](int y, int l, double v) { s[y * threads + l] = v; },
          g,
          g + (static_cast<std::size_t>(ny) + 2 * radius[1]) * threads,
          threads);
    for (int y = 0; y < ny; ++y)
      for (int l = 0; l < lanes; ++l)
      {
        const std::size_t i = e.Offset(first.x + l, y, z), s = y * threads + l;
        const double      n = static_cast<double>(WindowCount(first.x + l, e.x, radius[0])) *
                         static_cast<double>(WindowCount(y, ny, radius[1]));
        const double m = s1[s] / n;
        meanOut[i] = static_cast<float>(r + m - value(i));
        if (varOut)
        {
          varOut[i] = StoredVariance(s2[s] / n - m * m);
        }
      }
  }

private:
  /** The x sums of rows y ... y + Rows - 1 at the lanes' columns into s1 and s2 (row q's lane l at
   * [q threads + l]), the rows side by side; lanes past the last repeat it. A GPU thread reads the volume in
   * WindowSumsAt; a chunk of lanes first copies the rows' values that its windows' blocks touch into \p segment
   * (each computed once, read a row at a time). */
  template <int W, int Rows, bool Variance>
  OBSCURA_HD void
  RowSums(int y, int z, int x0, int lanes, double r, double * s1, double * s2, double * segment) const
  {
    constexpr int     K = Variance ? 2 : 1, S = Rows * K;
    const int         nx = lines.extent.x, rx = radius[0];
    const std::size_t row = lines.extent.Offset(0, y, z), threads = scratch.threads;
    auto              read = [&](int x, double * v) {
      for (int q = 0; q < Rows; ++q)
      {
        v[q * K] = value(row + q * static_cast<std::size_t>(nx) + x) - r;
        if (Variance)
          v[q * K + K - 1] = v[q * K] * v[q * K];
      }
    };
    auto write = [&](int l, const double * v) {
      for (int q = 0; q < Rows; ++q)
      {
        s1[q * threads + l] = v[q * K];
        if (Variance)
          s2[q * threads + l] = v[q * K + K - 1];
      }
    };
    if (W == 1)
      WindowSumsAt<W, S>(nx, rx, x0, lanes, read, write);
    else
    {
      // The columns that WindowSumsAt reads: x0 - R ... x0 + lanes - 1 + R, those in the volume (at most W + 2R).
      const int from = x0 - rx > 0 ? x0 - rx : 0, last = x0 + lanes - 1 + rx, to = last < nx - 1 ? last : nx - 1;
      double *  at = segment - static_cast<std::ptrdiff_t>(from) * S; // column x's values at at + x S
      for (int x = from; x <= to; ++x)
        read(x, at + x * S);
      WindowSumsAt<W, S>(
        nx,
        rx,
        x0,
        lanes,
        [at](int x, double * v) {
          for (int k = 0; k < S; ++k)
            v[k] = at[x * S + k];
        },
        write);
    }
    for (int q = 0; q < Rows; ++q)
      for (int l = lanes; l < W; ++l)
      {
        s1[q * threads + l] = s1[q * threads + lanes - 1];
        if (Variance)
          s2[q * threads + l] = s2[q * threads + lanes - 1];
      }
  }
  /** Rows y ... y + Rows - 1 of the column's x sums side by side (y alone when fewer remain): on the CPU 8 (more
   * sums in flight), on a GPU 4 (its registers); returns the rows done. */
  template <int W>
  OBSCURA_HD int
  RowBlockSums(int y, int z, int x0, int lanes, double r, double * s1, double * s2, double * segment) const
  {
    constexpr int Rows = W > 1 ? kMostSums / 2 : 4;
    const bool    block = y + Rows <= lines.extent.y;
    if (block && s2)
      RowSums<W, Rows, true>(y, z, x0, lanes, r, s1, s2, segment);
    else if (block)
      RowSums<W, Rows, false>(y, z, x0, lanes, r, s1, s2, segment);
    else if (s2)
      RowSums<W, 1, true>(y, z, x0, lanes, r, s1, s2, segment);
    else
      RowSums<W, 1, false>(y, z, x0, lanes, r, s1, s2, segment);
    return block ? Rows : 1;
  }
};

/** Pass 2, one thread per z column (x, y) (LineThreads of axis 2): the xy-boxes combined along z in double,
 * shifted by the column's mean, as the mean of the variances plus the variance of the means. The column's b, a and
 * c follow the window's g and h in its thread scratch (nz values each; a and c only with the variance). Lanes past
 * the last column repeat it (computed, not written). */
template <class TIn = float>
struct MomentZColumnKernel : LineKernel<MomentZColumnKernel<TIn>>
{
  static constexpr int  kLanes = 32;
  MomentValue<TIn>      value;
  float *               meanOut = nullptr;
  float *               varOut = nullptr;
  ThreadScratch<double> scratch;
  LineThreads           lines; ///< axis 2
  int                   radius = 0;

  static std::size_t
  ScratchValues(const Extent3 & extent, int radiusZ, bool variance)
  {
    return 2 * (static_cast<std::size_t>(extent.z) + 2 * radiusZ) + (variance ? 3 : 1) * extent.z;
  }
  template <int W>
  OBSCURA_HD void
  Chunk(const Index3 & first, int lanes) const
  {
    if (lanes == W)
      Column<W, true>(first, lanes);
    else
      Column<W, false>(first, lanes);
  }

private:
  /** Lanes first.x ... first.x + W - 1, of which \p lanes are columns (all of them when Full). */
  template <int W, bool Full>
  OBSCURA_HD void
  Column(const Index3 & first, int lanes) const
  {
    const std::size_t start = lines.Start(first.x, first.y), stride = lines.Stride(), threads = scratch.threads;
    const int         nz = lines.Length();
    double *          g = scratch.For(first.y * lines.RowThreads() + first.x);
    double *          h = g + (static_cast<std::size_t>(nz) + 2 * radius) * threads;
    double *          b = h + (static_cast<std::size_t>(nz) + 2 * radius) * threads; // lane l's z at [z threads + l]
    double *          a = b + nz * threads;
    double *          c = a + nz * threads;
    double            reference[W];
    int               finite[W];
    for (int l = 0; l < W; ++l)
    {
      reference[l] = 0.0;
      finite[l] = 0;
    }
    for (int z = 0; z < nz; ++z)
      for (int l = 0; l < W; ++l)
      {
        const std::size_t o = start + (Full || l < lanes ? l : lanes - 1) + z * stride, s = z * threads + l;
        b[s] = value(o) + static_cast<double>(meanOut[o]);
        if (IsFiniteMoment(b[s])) // the column's finite xy-box means (as pass 1's reference)
        {
          reference[l] += b[s];
          ++finite[l];
        }
        if (varOut)
          a[s] = varOut[o];
      }
    for (int l = 0; l < W; ++l)
      reference[l] = finite[l] ? reference[l] / static_cast<double>(finite[l]) : 0.0;
    for (int z = 0; z < nz; ++z)
      for (int l = 0; l < W; ++l)
      {
        const std::size_t s = z * threads + l;
        const double      d = b[s] - reference[l];
        b[s] = d;
        if (varOut)
          c[s] = d * d;
      }
    double * const sums[3] = { b, varOut ? a : nullptr, varOut ? c : nullptr };
    for (double * s : sums)
      if (s)
        WindowReduceLanes<W, SumOf>(
          nz,
          radius,
          0.0,
          [&](int z, int l) { return s[z * threads + l]; },
          [&](int z, int l, double v) { s[z * threads + l] = v; },
          g,
          h,
          threads);
    for (int z = 0; z < nz; ++z)
    {
      const double n = static_cast<double>(WindowCount(z, nz, radius));
      for (int l = 0; l < lanes; ++l)
      {
        const std::size_t o = start + l + z * stride, s = z * threads + l;
        const double      m = b[s] / n;
        meanOut[o] = static_cast<float>(reference[l] + m);
        if (varOut)
        {
          varOut[o] = StoredVariance(a[s] / n + (c[s] / n - m * m));
        }
      }
    }
  }
};

/** The launches of BoxMomentsOn (a share of progress each). */
constexpr int kBoxMomentsLaunches = 3;

/** The box mean (and variance when \p variance is not null) of \p value into \p mean and \p variance; device
 * buffers: the slice references, x and y per column, then z per column. */
template <class Executor, class TIn>
void
BoxMomentsOn(Executor & ex, const Extent3 & extent, const MomentValue<TIn> & value, const int boxRadius[3],
             float * mean, float * variance)
{
  const int                 radius[3] = { BoxRadiusOn(boxRadius[0], extent.x),
                                          BoxRadiusOn(boxRadius[1], extent.y),
                                          BoxRadiusOn(boxRadius[2], extent.z) };
  const bool                withVariance = variance != nullptr;
  const LineThreads         columns[2] = { { extent, 1 }, { extent, 2 } };
  const std::size_t         values[2] = { MomentXYKernel<TIn>::ScratchValues(
                                    extent, radius, withVariance, BindsWorkerScratch<Executor>::value),
                                          MomentZColumnKernel<TIn>::ScratchValues(extent, radius[2], withVariance) };
  double *                  reference = ex.template Scratch<double>(static_cast<std::size_t>(extent.z));
  const LineScratch<double> memory =
    LineScratchMemory<double>(ex, columns, 2, [&](const LineThreads & c) { return values[c.axis - 1]; });

  SliceMeanKernel<TIn> slice;
  slice.value = value;
  slice.reference = reference;
  slice.extent = extent;
  ex.Launch(LaunchShape::Cover({ extent.z, 1, 1 }, { 32, 1, 1 }), slice);

  MomentXYKernel<TIn> xy;
  xy.value = value;
  xy.reference = reference;
  xy.meanOut = mean;
  xy.varOut = variance;
  xy.lines = columns[0];
  xy.radius[0] = radius[0];
  xy.radius[1] = radius[1];
  xy.scratch = memory.For(columns[0], values[0]);
  LaunchLines(ex, xy);

  MomentZColumnKernel<TIn> z;
  z.value = value;
  z.meanOut = mean;
  z.varOut = variance;
  z.lines = columns[1];
  z.radius = radius[2];
  z.scratch = memory.For(columns[1], values[1]);
  LaunchLines(ex, z);
  ReleaseLineScratch(ex, memory);
}

template <class Executor, class TIn>
void
RunBoxMeanVariance(Executor & ex, const Extent3 & extent, const TIn * volume, const int radius[3], float * mean,
                   float * variance)
{
  const std::size_t n = extent.Count();
  MomentValue<TIn>  value;
  value.input = ex.Input(volume, n);
  float * m = ex.OutputFor(mean, n);
  float * v = variance ? ex.OutputFor(variance, n) : nullptr;
  BoxMomentsOn(ex, extent, value, radius, m, v);
  ex.Download(mean, m, n);
  if (variance)
    ex.Download(variance, v, n);
}
} // namespace obscura::kernels
#endif
