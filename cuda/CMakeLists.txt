# SPDX-License-Identifier: BSD-3-Clause
# The CUDA kernels and their CPU-emulated launch. Two ways in:
#  - as part of Obscura (add_subdirectory): nvcc compiles the kernel files when the top level found it
#    (OBSCURA_HAVE_CUDA); otherwise the same files compile as C++ and only the emulated launch runs;
#  - on its own (cmake -S cuda), CUDA toolkit and the C++ standard library only: what the GPU machine builds
#    (Testing/Device/run.sh), which has no ITK or VTK.
# ObscuraCuda always exists, so callers never need #ifdefs.
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  cmake_minimum_required(VERSION 3.20)
  include(${CMAKE_CURRENT_SOURCE_DIR}/ObscuraCudaArchitectures.cmake)
  project(ObscuraCuda LANGUAGES CXX CUDA)
  set(CMAKE_CXX_STANDARD 17)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  endif()
  set(OBSCURA_HAVE_CUDA ON)
  set(_standalone ON)
  set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
else()
  set(_standalone OFF)
endif()

# One file per kernel family (obscura<Family>.cu: its entry points, emulated and device), plus the device probe.
file(GLOB _kernel_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/obscura*.cu)
list(REMOVE_ITEM _kernel_sources ${CMAKE_CURRENT_SOURCE_DIR}/obscuraCudaDevice.cu)
if(OBSCURA_HAVE_CUDA)
  set(_probe obscuraCudaDevice.cu)
else()
  set(_probe obscuraCudaDeviceStub.cxx)
  # Without nvcc the kernel files are C++ (obscuraKernelDevice.cuh is then empty and the device entries throw).
  set_source_files_properties(${_kernel_sources} PROPERTIES LANGUAGE CXX COMPILE_OPTIONS "-xc++")
endif()
# The kernels' source checksum, regenerated when a kernel source changes (obscuraKernelStamp.h).
get_filename_component(_tree ${CMAKE_CURRENT_SOURCE_DIR} DIRECTORY)
file(GLOB _stamped CONFIGURE_DEPENDS ${_tree}/cuda/kernels/*.h ${_tree}/cuda/*.cu ${_tree}/cuda/*.cuh
  ${_tree}/cuda/*.h ${_tree}/Testing/Device/*.cxx ${_tree}/Testing/Device/*.h)
set(_stamp ${CMAKE_CURRENT_BINARY_DIR}/obscuraKernelStamp.cxx)
add_custom_command(OUTPUT ${_stamp}
  COMMAND ${CMAKE_COMMAND} -DROOT=${_tree} -DOUT=${_stamp} -P ${CMAKE_CURRENT_SOURCE_DIR}/ObscuraKernelStamp.cmake
  DEPENDS ${_stamped} ${CMAKE_CURRENT_SOURCE_DIR}/ObscuraKernelStamp.cmake
  COMMENT "Checksumming the kernel sources" VERBATIM)
set_source_files_properties(${_stamp} PROPERTIES LANGUAGE CXX)
add_library(ObscuraCuda STATIC ${_probe} obscuraComputeDevice.cxx obscuraKernelCompare.cxx obscuraKernelSelfCheck.cxx
  ${_stamp} ${_kernel_sources})
target_include_directories(ObscuraCuda PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/kernels> $<INSTALL_INTERFACE:${OBSCURA_INCLUDE_DIR}>)
set_target_properties(ObscuraCuda PROPERTIES POSITION_INDEPENDENT_CODE ON)
find_package(Threads REQUIRED)
target_link_libraries(ObscuraCuda PUBLIC Threads::Threads)
if(OBSCURA_HAVE_CUDA)
  message(STATUS "Obscura CUDA architectures: ${CMAKE_CUDA_ARCHITECTURES}")
  set_target_properties(ObscuraCuda PROPERTIES CUDA_ARCHITECTURES "${CMAKE_CUDA_ARCHITECTURES}")
  target_compile_definitions(ObscuraCuda PUBLIC OBSCURA_HAVE_CUDA=1)
  # What the probe compares a card's compute capability with (obscuraCudaDevice.cu).
  string(REPLACE ";" "," _architectures "${CMAKE_CUDA_ARCHITECTURES}")
  set_property(SOURCE obscuraCudaDevice.cu APPEND PROPERTY COMPILE_DEFINITIONS
    "OBSCURA_CUDA_ARCHITECTURES=\"${_architectures}\"")
  # No fused multiply-add contraction: the kernels do the CPU path's operations in its order, and an FMA rounds
  # once where the CPU rounds twice, which would break the bit-identical checks.
  target_compile_options(ObscuraCuda PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:--fmad=false;-Xcudafe;--diag_suppress=20012>)
  find_package(CUDAToolkit REQUIRED)
  target_link_libraries(ObscuraCuda PUBLIC CUDA::cudart_static)
else()
  target_compile_definitions(ObscuraCuda PUBLIC OBSCURA_HAVE_CUDA=0)
endif()
if(NOT _standalone)
  obscura_install_library(ObscuraCuda ${CMAKE_CURRENT_SOURCE_DIR})
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/kernels/ DESTINATION ${OBSCURA_INCLUDE_DIR} FILES_MATCHING PATTERN "*.h")
endif()

# The kernel check: every family's cases (check/obscuraCheck<Family>.cxx) against the CPU build's test vectors.
file(GLOB _check_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/check/*.cxx)
add_executable(obscura-kernel-check ${_check_sources})
target_include_directories(obscura-kernel-check PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/check)
target_link_libraries(obscura-kernel-check PRIVATE ObscuraCuda)
