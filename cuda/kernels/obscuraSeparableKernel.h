// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraSeparableKernel_h
#define obscuraSeparableKernel_h
/** \file
 * \brief The separable passes of Logic/Core/obscuraSeparableFilterPasses.h as kernels: the clamped Gaussian
 * (ClampedGaussianImageFilter, SpatialImportanceImageFilter), the van Herk / Gil-Werman box minimum and maximum
 * (BoxMinimumMaximumImageFilter) and the shifted box moments (BoxMeanVarianceImageFilter).
 *
 * The CPU computes every output value by the same operations in the same order whatever its partition into lanes
 * and work units; the kernels keep that order, so they give the CPU's bits (nvcc builds with --fmad=false):
 * - the Gaussian is one thread per voxel and pass: w0 c + w1 (a1 + b1) + ... in float, neighbours clamped;
 * - a window reduction (min, max, sum) is one thread per line of the pass's axis running the CPU's block
 *   recurrence (WindowReduceLine), its two running buffers g and h in scratch interleaved by thread so that
 *   neighbouring threads touch neighbouring addresses;
 * - the slice and column references of the moments are one thread per slice or column, summed in the CPU's
 *   order (no reduction across threads, so nothing depends on scheduling). */
#include "obscuraKernelLaunch.h"

#include <cmath>

namespace obscura::kernels
{
/** std::min's, std::max's and the sum's results, operands in the CPU's order (min and max pick an operand, so the
 * sign of a zero depends on it). */
struct MinOf
{
  template <class T>
  OBSCURA_HD static T
  Apply(T a, T b)
  {
    return b < a ? b : a;
  }
};
struct MaxOf
{
  template <class T>
  OBSCURA_HD static T
  Apply(T a, T b)
  {
    return a < b ? b : a;
  }
};
struct SumOf
{
  template <class T>
  OBSCURA_HD static T
  Apply(T a, T b)
  {
    return a + b;
  }
};

/** One lane of obscura::separable::WindowReduceRows: out(i) = Op over read(j), j in [i - R, i + R] truncated to
 * [0, n), by the same block recurrence, padding and order. g and h hold n + 2R values each, element j at
 * j * stride. Every read happens before the first write, so write may overwrite what read reads (in place). */
template <class Op, class T, class Read, class Write>
OBSCURA_HD void
WindowReduceLine(int n, int radius, T identity, const Read & read, const Write & write, T * g, T * h,
                 std::size_t stride)
{
  if (radius == 0)
  {
    for (int i = 0; i < n; ++i)
      write(i, read(i));
    return;
  }
  const int w = 2 * radius + 1, m = n + 2 * radius;
  auto      padding = [&](int j) { return j < radius || j >= radius + n; };
  for (int j = 0, phase = 0; j < m; ++j, phase = phase + 1 == w ? 0 : phase + 1)
  {
    T & gj = g[j * stride];
    if (phase == 0)
      gj = padding(j) ? identity : read(j - radius);
    else
      gj = padding(j) ? g[(j - 1) * stride] : Op::Apply(g[(j - 1) * stride], read(j - radius));
  }
  for (int j = m - 1, phase = (m - 1) % w; j >= 0; --j, phase = phase == 0 ? w - 1 : phase - 1)
  {
    T & hj = h[j * stride];
    if (phase == w - 1 || j == m - 1)
      hj = padding(j) ? identity : read(j - radius);
    else
      hj = padding(j) ? h[(j + 1) * stride] : Op::Apply(read(j - radius), h[(j + 1) * stride]);
  }
  for (int i = 0, phase = 0; i < n; ++i, phase = phase + 1 == w ? 0 : phase + 1)
    write(i, phase == 0 ? h[i * stride] : Op::Apply(h[i * stride], g[(i + 2 * radius) * stride]));
}

/** The lines of a pass along \p axis: their count, and where line t starts and how far apart its values are.
 * Lines are numbered with the lower remaining axis fastest, so neighbouring threads read neighbouring voxels
 * for the y and z passes. */
struct AxisLines
{
  Extent3 extent;
  int     axis = 0;
  OBSCURA_HD int
  Length() const
  {
    return axis == 0 ? extent.x : axis == 1 ? extent.y : extent.z;
  }
  OBSCURA_HD std::size_t
             Count() const
  {
    return extent.Count() / static_cast<std::size_t>(Length());
  }
  OBSCURA_HD std::size_t
             Stride() const
  {
    return axis == 0   ? 1
           : axis == 1 ? static_cast<std::size_t>(extent.x)
                       : static_cast<std::size_t>(extent.x) * extent.y;
  }
  /** Offset of line t's first voxel, and its two other coordinates (u fastest). */
  OBSCURA_HD std::size_t
             Start(std::size_t t, int & u, int & v) const
  {
    const int nu = axis == 0 ? extent.y : extent.x;
    u = static_cast<int>(t % static_cast<std::size_t>(nu));
    v = static_cast<int>(t / static_cast<std::size_t>(nu));
    return axis == 0 ? extent.Offset(0, u, v) : axis == 1 ? extent.Offset(u, 0, v) : extent.Offset(u, v, 0);
  }
};

/** The number of indices of [i - R, i + R] inside [0, n) (obscura::separable::WindowCount). */
OBSCURA_HD inline int
WindowCount(int i, int n, int radius)
{
  const int lo = i > radius ? i - radius : 0;
  const int hi = i + radius < n - 1 ? i + radius : n - 1;
  return hi - lo + 1;
}

/** One pass of the clamped Gaussian along \p axis, one thread per voxel: out = w[0] c + sum_k w[k] (a_k + b_k) in
 * float (SymmetricTaps), a_k and b_k the neighbours at -k and +k clamped to the volume; minus \p subtract's voxel
 * when given (the spatial importance, on the last pass). */
struct GaussianPassKernel
{
  const float * input = nullptr;
  const float * weights = nullptr; ///< the half kernel, radius + 1 taps
  const float * subtract = nullptr;
  float *       output = nullptr;
  Extent3       extent;
  int           axis = 0, radius = 0;

  OBSCURA_HD void
  operator()(const Index3 & i) const
  {
    if (!extent.Contains(i))
      return;
    const int         p = axis == 0 ? i.x : axis == 1 ? i.y : i.z;
    const int         n = axis == 0 ? extent.x : axis == 1 ? extent.y : extent.z;
    const std::size_t self = extent.Offset(i.x, i.y, i.z);
    const std::size_t stride = AxisLines{ extent, axis }.Stride();
    const std::size_t base = self - static_cast<std::size_t>(p) * stride;
    float             sum = weights[0] * input[self];
    for (int k = 1; k <= radius; ++k)
    {
      const int lo = p - k > 0 ? p - k : 0, hi = p + k < n - 1 ? p + k : n - 1;
      sum += weights[k] * (input[base + lo * stride] + input[base + hi * stride]);
    }
    output[self] = subtract ? sum - subtract[self] : sum;
  }
};

/** A box minimum and maximum pass along \p axis, one thread per line: from \p input (the volume, the x pass: an
 * excluded voxel is each reduction's identity) or in place in \p minimum and \p maximum (the y and z passes). */
struct BoxMinMaxLineKernel
{
  const float * input = nullptr; ///< null: in place
  float *       minimum = nullptr;
  float *       maximum = nullptr;
  float *       g = nullptr; ///< scratch, (length + 2R) * lines
  float *       h = nullptr;
  AxisLines     lines;
  int           radius = 0;
  bool          exclude = false;
  double        excluded = 0.0;

  OBSCURA_HD void
  operator()(const Index3 & t) const
  {
    const std::size_t count = lines.Count();
    if (static_cast<std::size_t>(t.x) >= count)
      return;
    int               u, v;
    const std::size_t start = lines.Start(t.x, u, v), stride = lines.Stride();
    const int         n = lines.Length();
    const float       inf = INFINITY;
    float *           gt = g + t.x;
    float *           ht = h + t.x;
    for (int pass = 0; pass < 2; ++pass)
    {
      float *     out = pass == 0 ? minimum : maximum;
      const float identity = pass == 0 ? inf : -inf;
      auto        read = [&](int j) {
        if (!input)
          return out[start + j * stride];
        const float value = input[start + j * stride];
        return exclude && static_cast<double>(value) == excluded ? identity : value;
      };
      auto write = [&](int j, float value) { out[start + j * stride] = value; };
      if (pass == 0)
        WindowReduceLine<MinOf>(n, radius, identity, read, write, gt, ht, count);
      else
        WindowReduceLine<MaxOf>(n, radius, identity, read, write, gt, ht, count);
    }
  }
};

/** The value the moments are taken of: the voxel (as double), or the indicator [voxel == tie] (the tie share). */
struct MomentValue
{
  const float * input = nullptr;
  bool          indicator = false;
  double        tie = 0.0;
  OBSCURA_HD double
  operator()(std::size_t i) const
  {
    const double v = static_cast<double>(input[i]);
    return indicator ? (v == tie ? 1.0 : 0.0) : v;
  }
};

/** What every line pass of the moments holds: the value, the lines and radius of its axis, its window scratch. */
struct MomentLines
{
  MomentValue value;
  AxisLines   lines;
  int         radius = 0;
  double *    g = nullptr;
  double *    h = nullptr;
  /** A window sum along the line of thread t, in place in \p s (buffer layout). */
  OBSCURA_HD void
  SumInPlace(double * s, std::size_t t, std::size_t start) const
  {
    const std::size_t stride = lines.Stride();
    WindowReduceLine<SumOf>(
      lines.Length(),
      radius,
      0.0,
      [&](int i) { return s[start + i * stride]; },
      [&](int i, double v) { s[start + i * stride] = v; },
      g + t,
      h + t,
      lines.Count());
  }
};

/** Pass 1's reference of slice z, one thread per slice: the slice's mean, summed in buffer order in double. */
struct SliceMeanKernel
{
  MomentValue value;
  double *    reference = nullptr;
  Extent3     extent;
  OBSCURA_HD void
  operator()(const Index3 & t) const
  {
    if (t.x >= extent.z)
      return;
    const std::size_t slice = static_cast<std::size_t>(extent.x) * extent.y, first = t.x * slice;
    double            total = 0.0;
    for (std::size_t i = 0; i < slice; ++i)
      total += value(first + i);
    reference[t.x] = total / static_cast<double>(slice);
  }
};

/** Pass 1 along x, one thread per x line: box sums of d = v - reference(z) and d^2 into s1 and s2 (double). */
struct MomentXLineKernel : MomentLines
{
  const double * reference = nullptr;
  double *       s1 = nullptr;
  double *       s2 = nullptr; ///< null: the mean only
  OBSCURA_HD void
  operator()(const Index3 & t) const
  {
    const std::size_t count = lines.Count();
    if (static_cast<std::size_t>(t.x) >= count)
      return;
    int               y, z;
    const std::size_t start = lines.Start(t.x, y, z);
    const double      r = reference[z];
    auto              shifted = [&](int x) { return value(start + x) - r; };
    WindowReduceLine<SumOf>(
      lines.Length(), radius, 0.0, shifted, [&](int x, double s) { s1[start + x] = s; }, g + t.x, h + t.x, count);
    if (s2)
      WindowReduceLine<SumOf>(
        lines.Length(),
        radius,
        0.0,
        [&](int x) {
          const double d = shifted(x);
          return d * d;
        },
        [&](int x, double s) { s2[start + x] = s; },
        g + t.x,
        h + t.x,
        count);
  }
};

/** Pass 1 along y, one thread per y line, in place in s1 and s2; then the slice pass's outputs for the line: the
 * xy-box mean as its deviation from the voxel (m - v, float) and the xy-box variance (float). */
struct MomentYLineKernel : MomentLines
{
  const double * reference = nullptr;
  double *       s1 = nullptr;
  double *       s2 = nullptr;
  float *        meanOut = nullptr;
  float *        varOut = nullptr;
  int            radiusX = 0;
  OBSCURA_HD void
  operator()(const Index3 & t) const
  {
    const std::size_t count = lines.Count();
    if (static_cast<std::size_t>(t.x) >= count)
      return;
    int               x, z;
    const std::size_t start = lines.Start(t.x, x, z), stride = lines.Stride();
    const int         ny = lines.Length();
    double * const    sums[2] = { s1, s2 };
    for (double * s : sums)
      if (s)
        SumInPlace(s, t.x, start);
    const double countX = static_cast<double>(WindowCount(x, lines.extent.x, radiusX));
    for (int y = 0; y < ny; ++y)
    {
      const std::size_t i = start + y * stride;
      const double      n = countX * static_cast<double>(WindowCount(y, ny, radius));
      const double      m = s1[i] / n;
      meanOut[i] = static_cast<float>(reference[z] + m - value(i));
      if (varOut)
      {
        const double var = s2[i] / n - m * m;
        varOut[i] = static_cast<float>(0.0 < var ? var : 0.0);
      }
    }
  }
};

/** Pass 2, one thread per z column: the xy-boxes combined along z in double, shifted by the column's mean, as the
 * mean of the variances plus the variance of the means. b, a and c are scratch volumes (buffer layout). */
struct MomentZColumnKernel : MomentLines
{
  double * b = nullptr;
  double * a = nullptr;
  double * c = nullptr;
  float *  meanOut = nullptr;
  float *  varOut = nullptr;
  OBSCURA_HD void
  operator()(const Index3 & t) const
  {
    const std::size_t count = lines.Count();
    if (static_cast<std::size_t>(t.x) >= count)
      return;
    int               x, y;
    const std::size_t start = lines.Start(t.x, x, y), stride = lines.Stride();
    const int         nz = lines.Length();
    double            reference = 0.0;
    for (int z = 0; z < nz; ++z)
    {
      const std::size_t o = start + z * stride;
      b[o] = value(o) + static_cast<double>(meanOut[o]);
      reference += b[o];
      if (varOut)
        a[o] = varOut[o];
    }
    reference /= static_cast<double>(nz);
    for (int z = 0; z < nz; ++z)
    {
      const std::size_t o = start + z * stride;
      const double      d = b[o] - reference;
      b[o] = d;
      if (varOut)
        c[o] = d * d;
    }
    double * const sums[3] = { b, a, c };
    for (double * s : sums)
      if (s)
        SumInPlace(s, t.x, start);
    for (int z = 0; z < nz; ++z)
    {
      const std::size_t o = start + z * stride;
      const double      n = static_cast<double>(WindowCount(z, nz, radius));
      const double      m = b[o] / n;
      meanOut[o] = static_cast<float>(reference + m);
      if (varOut)
      {
        const double var = a[o] / n + (c[o] / n - m * m);
        varOut[o] = static_cast<float>(0.0 < var ? var : 0.0);
      }
    }
  }
};

/** A kernel over the lines of a pass: one thread each. */
inline LaunchShape
CoverLines(const AxisLines & lines)
{
  return LaunchShape::Cover({ static_cast<int>(lines.Count()), 1, 1 }, { 128, 1, 1 });
}

/** The clamped Gaussian (minus the input when \p subtractInput) of \p volume (a device buffer of the executor)
 * into \p output (a device buffer), with the half kernels \p half[a] of radius[a] + 1 taps (device buffers). */
template <class Executor>
void
ClampedGaussianOn(Executor & ex, const Extent3 & extent, const float * volume, const float * const half[3],
                  const int radius[3], bool subtractInput, float * output)
{
  const std::size_t  n = extent.Count();
  float *            scratch = ex.template Scratch<float>(n);
  const bool         lastPassXY = radius[2] == 0;
  const LaunchShape  shape = LaunchShape::Cover(extent, { 128, 1, 1 });
  GaussianPassKernel k;
  k.extent = extent;
  // x, then y, then z (when its radius is not 0), the difference on the last pass, as the CPU does.
  float * const from[3] = { nullptr, lastPassXY ? scratch : output, scratch };
  float * const to[3] = { lastPassXY ? scratch : output, lastPassXY ? output : scratch, output };
  for (int axis = 0; axis < (lastPassXY ? 2 : 3); ++axis)
  {
    k.axis = axis;
    k.radius = radius[axis];
    k.weights = half[axis];
    k.input = axis == 0 ? volume : from[axis];
    k.output = to[axis];
    k.subtract = subtractInput && axis == (lastPassXY ? 1 : 2) ? volume : nullptr;
    ex.Launch(shape, k);
  }
}

/** Scratch for the g and h buffers of the window reductions of the passes along the axes in \p axes. */
template <class T, class Executor>
T *
WindowScratchFor(Executor & ex, const Extent3 & extent, const int radius[3], bool axes[3])
{
  std::size_t most = 1;
  for (int axis = 0; axis < 3; ++axis)
    if (axes[axis])
    {
      const AxisLines   lines{ extent, axis };
      const std::size_t size = (static_cast<std::size_t>(lines.Length()) + 2 * radius[axis]) * lines.Count();
      most = size > most ? size : most;
    }
  return ex.template Scratch<T>(2 * most);
}

/** The box minimum and maximum of \p volume (device buffers throughout); voxels equal to \p excluded left out
 * when \p exclude (BoxMinimumMaximumPasses). */
template <class Executor>
void
BoxMinimumMaximumOn(Executor & ex, const Extent3 & extent, const float * volume, const int radius[3], float * minimum,
                    float * maximum, bool exclude, double excluded)
{
  bool                axes[3] = { true, true, radius[2] != 0 };
  float *             scratch = WindowScratchFor<float>(ex, extent, radius, axes);
  BoxMinMaxLineKernel k;
  k.minimum = minimum;
  k.maximum = maximum;
  k.exclude = exclude;
  k.excluded = excluded;
  for (int axis = 0; axis < 3; ++axis)
  {
    if (!axes[axis])
      continue;
    k.lines = { extent, axis };
    k.radius = radius[axis];
    k.input = axis == 0 ? volume : nullptr;
    k.g = scratch;
    k.h = scratch + (static_cast<std::size_t>(k.lines.Length()) + 2 * radius[axis]) * k.lines.Count();
    ex.Launch(CoverLines(k.lines), k);
  }
}

/** The box mean (and variance when \p variance is not null) of \p value (BoxMomentPasses); device buffers. */
template <class Executor>
void
BoxMomentsOn(Executor & ex, const Extent3 & extent, const MomentValue & value, const int radius[3], float * mean,
             float * variance)
{
  const std::size_t n = extent.Count();
  bool              axes[3] = { true, true, true };
  double *          window = WindowScratchFor<double>(ex, extent, radius, axes);
  double *          reference = ex.template Scratch<double>(static_cast<std::size_t>(extent.z));
  double *          s1 = ex.template Scratch<double>(n);
  double *          s2 = variance ? ex.template Scratch<double>(n) : nullptr;
  // Each pass's lines, radius and window scratch (one scratch, the passes run one after the other).
  auto along = [&](MomentLines & k, int axis) {
    k.value = value;
    k.lines = { extent, axis };
    k.radius = radius[axis];
    k.g = window;
    k.h = window + (static_cast<std::size_t>(k.lines.Length()) + 2 * radius[axis]) * k.lines.Count();
  };

  SliceMeanKernel slice;
  slice.value = value;
  slice.reference = reference;
  slice.extent = extent;
  ex.Launch(LaunchShape::Cover({ extent.z, 1, 1 }, { 32, 1, 1 }), slice);

  MomentXLineKernel kx;
  along(kx, 0);
  kx.reference = reference;
  kx.s1 = s1;
  kx.s2 = s2;
  ex.Launch(CoverLines(kx.lines), kx);

  MomentYLineKernel ky;
  along(ky, 1);
  ky.reference = reference;
  ky.s1 = s1;
  ky.s2 = s2;
  ky.meanOut = mean;
  ky.varOut = variance;
  ky.radiusX = radius[0];
  ex.Launch(CoverLines(ky.lines), ky);

  // The slice sums are spent: their buffers hold the columns' b and c, one more the variances a.
  MomentZColumnKernel kz;
  along(kz, 2);
  kz.b = s1;
  kz.c = s2;
  kz.a = variance ? ex.template Scratch<double>(n) : nullptr;
  kz.meanOut = mean;
  kz.varOut = variance;
  ex.Launch(CoverLines(kz.lines), kz);
}

/** The whole Gaussian on one executor: uploads, the passes, download into \p output (host memory). */
template <class Executor>
void
RunClampedGaussian(Executor & ex, const Extent3 & extent, const float * volume, const float * const half[3],
                   const int radius[3], bool subtractInput, float * output)
{
  const std::size_t n = extent.Count();
  const float *     in = ex.Input(volume, n);
  const float *     taps[3];
  for (int a = 0; a < 3; ++a)
    taps[a] = ex.Input(half[a], static_cast<std::size_t>(radius[a]) + 1);
  float * out = ex.OutputFor(output, n);
  ClampedGaussianOn(ex, extent, in, taps, radius, subtractInput, out);
  ex.Download(output, out, n);
}

template <class Executor>
void
RunBoxMinimumMaximum(Executor & ex, const Extent3 & extent, const float * volume, const int radius[3], float * minimum,
                     float * maximum)
{
  const std::size_t n = extent.Count();
  const float *     in = ex.Input(volume, n);
  float *           lo = ex.OutputFor(minimum, n);
  float *           hi = ex.OutputFor(maximum, n);
  BoxMinimumMaximumOn(ex, extent, in, radius, lo, hi, false, 0.0);
  ex.Download(minimum, lo, n);
  ex.Download(maximum, hi, n);
}

template <class Executor>
void
RunBoxMeanVariance(Executor & ex, const Extent3 & extent, const float * volume, const int radius[3], float * mean,
                   float * variance)
{
  const std::size_t n = extent.Count();
  MomentValue       value;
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
