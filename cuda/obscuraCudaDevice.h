#ifndef obscuraCudaDevice_h
#define obscuraCudaDevice_h
#include <string>

namespace obscura
{
/** Whether a usable CUDA device is present at run time. Always safe to call: a build without CUDA, or a
 * machine without a GPU, answers false and fills `reason` with a one-line explanation for the fallback notice. */
bool
CudaDeviceAvailable(std::string & reason);
/** Whether this build contains CUDA kernels at all. */
bool
CudaCompiledIn();
} // namespace obscura
#endif
