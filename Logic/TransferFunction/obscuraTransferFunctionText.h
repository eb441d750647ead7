// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraTransferFunctionText_h
#define obscuraTransferFunctionText_h
#include <cstddef>
#include <string>

namespace obscura
{
/** How TransferFunction's messages write numbers and JSON locations: one definition for its invariant checks, its
 * `.vp.json` reader and its sampling (obscuraTransferFunction*.cxx). \sa TransferFunction */
namespace TransferFunctionText
{
/** A number as JSON writes it (shortest text that reads back to the same double); non-finite ones as a stream
 * writes them. */
std::string
Number(double v);
/** The location of member `key` of the object at `where` (`key` alone at the top level). */
std::string
Child(const std::string & where, const std::string & key);
/** The location of item `i` of the array at `where`. */
std::string
Item(const std::string & where, std::size_t i);
} // namespace TransferFunctionText
} // namespace obscura
#endif
