# Optional GPU kernels. ObscuraCuda always exists: with no CUDA compiler it is the CPU-only stub
# (obscuraCudaDevice.cxx reports "no device"), so callers never need #ifdefs.
if(OBSCURA_HAVE_CUDA)
  add_library(ObscuraCuda STATIC obscuraCudaDevice.cu)
  set_target_properties(ObscuraCuda PROPERTIES CUDA_ARCHITECTURES "80;90" POSITION_INDEPENDENT_CODE ON)
  target_compile_definitions(ObscuraCuda PUBLIC OBSCURA_HAVE_CUDA=1)
  find_package(CUDAToolkit REQUIRED)
  target_link_libraries(ObscuraCuda PUBLIC CUDA::cudart_static)
else()
  add_library(ObscuraCuda STATIC obscuraCudaDeviceStub.cxx)
endif()
target_include_directories(ObscuraCuda PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${OBSCURA_INCLUDE_DIR}>)
obscura_install_library(ObscuraCuda ${CMAKE_CURRENT_SOURCE_DIR})
