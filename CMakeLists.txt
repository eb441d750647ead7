# SPDX-License-Identifier: BSD-3-Clause
cmake_minimum_required(VERSION 3.20)
# ITK's CMake configuration needs the C language.
project(Obscura VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# Tests and benchmarks go into bin/; the command-line modules into a folder of their own (Slicer's extension layout,
# the same relative path in the build tree and under an install prefix), which a host may probe whole.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(OBSCURA_MODULE_DIR lib/Obscura/cli-modules)
# Install layout, relative to the prefix. TransferFunction::PresetDirectory() finds share/obscura/Presets from a
# module's own path through these, so they move together.
set(OBSCURA_LIBRARY_DIR lib)
set(OBSCURA_INCLUDE_DIR include/Obscura)
set(OBSCURA_SHARE_DIR share/obscura)
set(OBSCURA_CMAKE_DIR lib/cmake/Obscura)
# The Python package `obscura` (the wrapped host classes), where Debian's python3 finds packaged modules.
set(OBSCURA_PYTHON_DIR lib/python3/dist-packages)
# The static libraries link into the host's shared VTK module (and so into the Python module) too.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
# No -ffast-math anywhere: results must be bit-identical across thread counts and runs.
add_compile_options("$<$<COMPILE_LANGUAGE:CXX>:-Wall;-Wextra;-Wno-unused-parameter>")
option(OBSCURA_WERROR "Treat compiler warnings as errors (CI builds)" OFF)
if(OBSCURA_WERROR)
  add_compile_options("$<$<COMPILE_LANGUAGE:CXX>:-Werror>")
endif()
# Sanitizer builds (CI): "address,undefined" or "thread". Every failure is fatal, with a symbolised stack.
set(OBSCURA_SANITIZE "" CACHE STRING "Sanitizers to build with: address,undefined or thread")
if(OBSCURA_SANITIZE)
  set(_sanitize -fsanitize=${OBSCURA_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  # GCC 12's flow analysis under the sanitizers' instrumentation reports libstdc++'s own std::function (inside
  # std::regex) as maybe-uninitialized at -O1: a known false positive, so that warning alone stays a warning.
  add_compile_options("$<$<COMPILE_LANGUAGE:CXX>:${_sanitize};-Wno-error=maybe-uninitialized>")
  add_link_options(${_sanitize})
endif()

# The fuzz build (./obscura fuzz, folder build-fuzz/): clang's libFuzzer coverage and ASan+UBSan in every object, and
# only the fuzz targets and the libraries they read through (Testing/Fuzz, target obscura_fuzzers).
option(OBSCURA_FUZZ "Build the libFuzzer targets of the readers (clang only; nothing else is built)" OFF)
if(OBSCURA_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "OBSCURA_FUZZ needs clang (CMAKE_CXX_COMPILER=clang++), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  add_compile_options("$<$<COMPILE_LANGUAGE:CXX>:-fsanitize=fuzzer-no-link,address,undefined;-fno-sanitize-recover=all;-fno-omit-frame-pointer>")
  add_link_options(-fsanitize=address,undefined)
endif()

# ccache for every build folder when it is installed (./obscura's set-up installs it). Its cache lives outside the
# clone; paths under the source folder are hashed relative to it and the working folder not at all, so a fresh clone
# elsewhere reuses the objects another clone compiled (its debug information then names the first clone's folders).
option(OBSCURA_USE_CCACHE "Compile through ccache when it is found" ON)
find_program(OBSCURA_CCACHE ccache)
if(OBSCURA_USE_CCACHE AND OBSCURA_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  # The precompiled headers are cached too (ccache's pch_defines and time_macros sloppiness, as its manual says).
  set(_launcher ${CMAKE_COMMAND} -E env CCACHE_BASEDIR=${CMAKE_SOURCE_DIR} CCACHE_NOHASHDIR=1
    CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime ${OBSCURA_CCACHE})
  set(CMAKE_C_COMPILER_LAUNCHER ${_launcher})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${_launcher})
  set(CMAKE_CUDA_COMPILER_LAUNCHER ${_launcher})
endif()

# The components are listed once: ObscuraConfig.cmake finds the same for a downstream project.
set(OBSCURA_ITK_COMPONENTS ITKCommon ITKIOImageBase ITKIONRRD ITKIONIFTI ITKIOMeta ITKIOGDCM ITKIOPNG ITKIOJPEG
  ITKIOTIFF ITKImageGrid ITKImageFunction ITKImageIntensity ITKImageGradient ITKDistanceMap)
include(${CMAKE_SOURCE_DIR}/cmake/ObscuraInstall.cmake)

find_package(ITK 5.2 REQUIRED COMPONENTS ${OBSCURA_ITK_COMPONENTS})
include(${ITK_USE_FILE})
if(OBSCURA_FUZZ)
  # Debian's ITK was configured with GCC and its itk_compiler_detection.h knows no other compiler ("Unsupported
  # compiler"): its macros as GCC defines them are included first, under the header's own guard.
  find_program(OBSCURA_GXX NAMES g++ REQUIRED)
  find_file(OBSCURA_ITK_DETECTION itk_compiler_detection.h PATHS ${ITK_INCLUDE_DIRS} NO_DEFAULT_PATH REQUIRED)
  execute_process(COMMAND ${OBSCURA_GXX} -std=c++17 -dM -E -x c++ ${OBSCURA_ITK_DETECTION}
    OUTPUT_VARIABLE _itk_macros COMMAND_ERROR_IS_FATAL ANY)
  string(REGEX MATCHALL "#define ITK_[^\n]*" _itk_macros "${_itk_macros}")
  list(JOIN _itk_macros "\n" _itk_macros)
  file(WRITE ${CMAKE_BINARY_DIR}/obscuraItkCompilerDetection.h "${_itk_macros}\n")
  add_compile_options("$<$<COMPILE_LANGUAGE:CXX>:SHELL:-include ${CMAKE_BINARY_DIR}/obscuraItkCompilerDetection.h>")
endif()
# Debian's VTK exports rendering targets that name X11, OpenGL and GLEW targets: find those first.
find_package(X11 REQUIRED)
find_package(OpenGL REQUIRED)
find_package(GLEW REQUIRED)
set(OBSCURA_VTK_COMPONENTS CommonCore CommonDataModel CommonMath CommonTransforms FiltersSources RenderingCore IOXML
  RenderingVolume RenderingOpenGL2 RenderingVolumeOpenGL2)
find_package(VTK 9.1 REQUIRED COMPONENTS ${OBSCURA_VTK_COMPONENTS})
# VTK's Python wrapping, for the host module's Python package (Logic/CMakeLists.txt; Debian's python3-vtk9 and
# python3-dev). Not among the components a downstream project finds: only the Python package needs it.
find_package(VTK 9.1 REQUIRED COMPONENTS Python WrappingPythonCore)
# The viewer's interactor style, text and screenshots (Widgets/Viewer); not among the components a downstream
# project finds. Found here, not in Widgets/: InteractionStyle's dependencies name MPI's targets, which must be
# visible where VTK's targets are imported.
find_package(VTK 9.1 REQUIRED COMPONENTS InteractionStyle RenderingFreeType IOImage)
# PNG renders through libpng and animations through giflib, each the reference library for its format. Not
# OpenImageIO: its 260 transitive libraries (OpenCV, FFmpeg, OpenVDB...) cost every module 0.25 s of dynamic
# symbol lookup at start-up, more than the whole computation of several modules, for two formats it itself writes
# with libpng and giflib.
find_package(PNG 1.6 REQUIRED)
find_package(GIF 5 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 QUIET)
find_package(GDCM REQUIRED)

# Optional CUDA: built when a compiler is found; never required at run time.
option(OBSCURA_USE_CUDA "Build the CUDA kernels when a CUDA compiler is found" ON)
set(OBSCURA_HAVE_CUDA OFF)
if(OBSCURA_USE_CUDA)
  if(NOT CMAKE_CUDA_COMPILER AND EXISTS /usr/local/cuda/bin/nvcc)
    set(CMAKE_CUDA_COMPILER /usr/local/cuda/bin/nvcc)
  endif()
  include(CheckLanguage)
  check_language(CUDA)
  if(CMAKE_CUDA_COMPILER)
    include(${CMAKE_SOURCE_DIR}/cuda/ObscuraCudaArchitectures.cmake)
    enable_language(CUDA)
    set(OBSCURA_HAVE_CUDA ON)
  endif()
endif()
message(STATUS "Obscura CUDA kernels: ${OBSCURA_HAVE_CUDA}")

set(OBSCURA_RESOURCES_DIR ${CMAKE_SOURCE_DIR}/Resources)
add_subdirectory(cuda)
add_subdirectory(Logic)
if(OBSCURA_FUZZ)
  add_subdirectory(Testing/Fuzz)
  return()
endif()
add_subdirectory(Widgets)
include(${CMAKE_SOURCE_DIR}/cmake/ObscuraPackage.cmake)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(Testing)
endif()
