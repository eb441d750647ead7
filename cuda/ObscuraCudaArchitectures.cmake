# SPDX-License-Identifier: BSD-3-Clause
# The GPUs the kernels are built for, set before CUDA is enabled (CMake otherwise fills CMAKE_CUDA_ARCHITECTURES
# with nvcc's oldest target, and every newer card would run JIT-compiled PTX of it). Native code for Turing, Ampere
# and Hopper (a card runs native code built for its major version and a lower minor one: sm_86 and sm_89 run
# sm_80's), and Hopper's PTX, which the driver compiles for the cards after it. A CMAKE_CUDA_ARCHITECTURES or a
# CUDAARCHS given by the user wins.
set(OBSCURA_DEFAULT_CUDA_ARCHITECTURES "75-real;80-real;90-real;90-virtual")
if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES AND NOT DEFINED ENV{CUDAARCHS})
  set(CMAKE_CUDA_ARCHITECTURES "${OBSCURA_DEFAULT_CUDA_ARCHITECTURES}" CACHE STRING
    "CUDA architectures of the kernels (Obscura's default: ${OBSCURA_DEFAULT_CUDA_ARCHITECTURES})")
endif()
