// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraTableIndex_h
#define obscuraTableIndex_h
/** \file
 * \brief The entry of a transfer-function table for a value, for obscura::Classification (Logic/Core) and the
 * kernels alike (one definition, so the CPU engines and the kernels classify every sample the same way). */
#include "obscuraKernelLaunch.h"

#include <cstddef>

namespace obscura::kernels
{
/** The table position t (in entries, 0 ... last) rounded to the nearest entry: 0 for t <= 0 and for NaN, `last`
 * from `last` on. */
OBSCURA_HD inline std::size_t
TableIndex(double t, std::size_t last)
{
  if (!(t > 0.0))
    return 0; // also NaN
  if (t >= double(last))
    return last;
  return static_cast<std::size_t>(t + 0.5);
}

/** \brief A scalar's table entry with the division hoisted out of the sample loop: TableIndex of
 * (s - minimum) * scale, scale = last / (scalar maximum - minimum) (Classification::Indexer). */
struct ScalarIndexer
{
  double      minimum = 0.0, scale = 0.0;
  std::size_t last = 0;
  OBSCURA_HD  std::size_t
              operator()(double s) const
  {
    return TableIndex((s - minimum) * scale, last);
  }
};
} // namespace obscura::kernels
#endif
