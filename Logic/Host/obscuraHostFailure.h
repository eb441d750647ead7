// SPDX-License-Identifier: BSD-3-Clause
#ifndef obscuraHostFailure_h
#define obscuraHostFailure_h
// The host classes' one way of turning what the library throws into VTK's way of failing (a line for ErrorEvent).
#include <itkMacro.h>
#include <new>
#include <stdexcept>
#include <string>

namespace obscura
{
/** The one line a module prints after "<Module>: error: " for what \a body threw, or empty when it threw nothing:
 * the same mapping as obscura::Module::Run(), so a host and a module word a failure alike. */
template <class TBody>
inline std::string
FailureOf(TBody && body)
{
  try
  {
    body();
    return "";
  }
  catch (const itk::ExceptionObject & e)
  {
    std::string       description = e.GetDescription();
    const std::string prefix = "ITK ERROR: ";
    if (description.rfind(prefix, 0) == 0)
      description.erase(0, prefix.size());
    return description.substr(0, description.find('\n'));
  }
  catch (const std::bad_alloc &)
  {
    return "out of memory";
  }
  catch (const std::exception & e)
  {
    const std::string what = e.what();
    return what.substr(0, what.find('\n'));
  }
  catch (...)
  {
    return "unknown error";
  }
}

} // namespace obscura
#endif
