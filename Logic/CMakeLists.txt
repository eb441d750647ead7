# SPDX-License-Identifier: BSD-3-Clause
# One library per folder, lowest first. A folder may include only from the folders below it (Testing's
# py.test_layering checks every include against these ranks):
#   Core  <-  IO  <-  TransferFunction  <-  RayCasting  <-  Study  <-  the chapters  <-  Logic (scenes, sessions, host)
# The chapters (VisibilityChannel ch. 3, ExplodedViews ch. 4, Obscurances ch. 5, VolumetricAO ch. 6,
# SpatialImportance ch. 7, TransferFunctionDesign ch. 8) are ranked in thesis order: a chapter may build on an
# earlier one, as the thesis does (ch. 6's AO gradient is the saliency of sec. 5.4), never on a later one.
# Sources are picked up by glob so a folder can grow; a folder's tests live in its Testing/ (see Testing/).
# Each is installed and exported (cmake/ObscuraInstall.cmake): its headers go to one flat include folder.
function(obscura_library name dir)
  file(GLOB _src CONFIGURE_DEPENDS ${dir}/*.cxx)
  set(_include $<BUILD_INTERFACE:${dir}> $<INSTALL_INTERFACE:${OBSCURA_INCLUDE_DIR}>)
  if(_src)
    add_library(${name} STATIC ${_src})
    target_include_directories(${name} PUBLIC ${_include})
    target_link_libraries(${name} PUBLIC ${ARGN})
    # ITK's image headers and the standard library parsed once per library, not once per file. A precompiled
    # header costs about two files' compile time, so only libraries of four files or more get one. Private: what the
    # library's installed headers include is still theirs to say.
    list(LENGTH _src _files)
    if(_files GREATER_EQUAL 4)
      target_precompile_headers(${name} PRIVATE <obscuraImageTypes.h> <obscuraError.h> <itkMultiThreaderBase.h>
        <algorithm> <cmath> <limits> <sstream> <string> <vector>)
    endif()
  else() # header-only (Core's ITK filter templates)
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE ${_include})
    target_link_libraries(${name} INTERFACE ${ARGN})
  endif()
  obscura_install_library(${name} ${dir})
endfunction()
set(_here ${CMAKE_CURRENT_SOURCE_DIR})

# Images, errors, allocators, classification, the separable passes and their ITK filters, the device choice.
obscura_library(ObscuraCore ${_here}/Core ${ITK_LIBRARIES} ObscuraCuda) # its filters call the kernels
# Volumes, DICOM studies, segmentations, PNG renders and slices.
obscura_library(ObscuraIO ${_here}/IO ObscuraCore gdcmMSFF gdcmDSED gdcmCommon nlohmann_json::nlohmann_json PNG::PNG GIF::GIF)
# ResourceDirectory(): an installed program finds presets and colour maps from its own path through the install
# layout, a build-tree one in the source's Resources/. Only that file gets the clone's absolute path, so every other
# object is the same in any clone (ccache reuses it).
set_source_files_properties(${_here}/IO/obscuraResources.cxx PROPERTIES COMPILE_DEFINITIONS
  "OBSCURA_RESOURCES_DIR=\"${OBSCURA_RESOURCES_DIR}\";OBSCURA_MODULE_DIR=\"${OBSCURA_MODULE_DIR}\";OBSCURA_SHARE_DIR=\"${OBSCURA_SHARE_DIR}\"")
# Slicer volume properties (.vp.json) and their presets.
obscura_library(ObscuraTransferFunctions ${_here}/TransferFunction ObscuraCore ObscuraIO
  VTK::CommonCore VTK::CommonDataModel VTK::RenderingCore nlohmann_json::nlohmann_json)
# Ray geometry, the viewpoint sphere, the visibility casters, the empty-space map and the volume renderer.
obscura_library(ObscuraRayCasting ${_here}/RayCasting ObscuraCore)
# A study's inputs as the logic takes them (volume, mask, transfer function) and their VTK forms.
obscura_library(ObscuraStudy ${_here}/Study ObscuraIO ObscuraTransferFunctions ObscuraRayCasting
  VTK::CommonCore VTK::CommonDataModel VTK::RenderingCore VTK::IOXML nlohmann_json::nlohmann_json)

# The thesis chapters: each one's filters and engines, and its logic.
obscura_library(ObscuraCh3VisibilityChannel ${_here}/VisibilityChannel ObscuraStudy VTK::IOXML)
obscura_library(ObscuraCh4ExplodedViews ${_here}/ExplodedViews ObscuraStudy VTK::CommonTransforms VTK::CommonMath VTK::IOXML)
obscura_library(ObscuraCh5Obscurances ${_here}/Obscurances ObscuraRayCasting)
obscura_library(ObscuraCh6VolumetricAO ${_here}/VolumetricAO ObscuraCh5Obscurances) # the AO gradient is sec. 5.4's
obscura_library(ObscuraCh7SpatialImportance ${_here}/SpatialImportance ObscuraCore)
obscura_library(ObscuraCh8TransferFunctionDesign ${_here}/TransferFunctionDesign ObscuraStudy)
# Folder and library of each chapter, for the tests (a folder's tests link its library).
set(OBSCURA_CHAPTERS 3 VisibilityChannel 4 ExplodedViews 5 Obscurances 6 VolumetricAO 7 SpatialImportance
  8 TransferFunctionDesign PARENT_SCOPE)

# Scenes, sessions and the VTK-facing host logic: what the modules and a host call.
obscura_library(ObscuraLogic ${_here} ObscuraCh3VisibilityChannel ObscuraCh4ExplodedViews ObscuraCh5Obscurances
  ObscuraCh6VolumetricAO ObscuraCh7SpatialImportance ObscuraCh8TransferFunctionDesign ObscuraCuda
  VTK::CommonCore VTK::CommonDataModel VTK::CommonMath VTK::CommonTransforms VTK::FiltersSources VTK::RenderingCore
  VTK::IOXML nlohmann_json::nlohmann_json)

# The host classes (vtkObscuraLogic) as the VTK module Obscura::Host (Host/vtk.module; a shared library,
# vtkObscuraHost, as a Python module needs), and their Python wrapping, the package `obscura`: what a Slicer scripted
# module, ParaView or a VTK Python script imports. Debian's VTK 9.1 brings the module system and the wrapping tools.
set(BUILD_SHARED_LIBS ON) # this folder's VTK module only: obscura_library() makes static libraries by name
vtk_module_scan(MODULE_FILES ${_here}/Host/vtk.module REQUEST_MODULES Obscura::Host PROVIDES_MODULES _host_modules
  HIDE_MODULES_FROM_CACHE ON)
# Installed into Obscura's own export set (Obscura::Host downstream), its headers into the flat include folder; its
# tests (Host/Testing) are built by Testing/CMakeLists.txt with every other folder's, not by VTK's test layout.
vtk_module_build(MODULES ${_host_modules} ENABLE_WRAPPING ON INSTALL_HEADERS OFF TEST_DIRECTORY_NAME NONE INSTALL_EXPORT ObscuraTargets
  LIBRARY_DESTINATION ${OBSCURA_LIBRARY_DIR} ARCHIVE_DESTINATION ${OBSCURA_LIBRARY_DIR} RUNTIME_DESTINATION bin
  HEADERS_DESTINATION ${OBSCURA_INCLUDE_DIR} CMAKE_DESTINATION ${OBSCURA_CMAKE_DIR}
  LICENSE_DESTINATION ${OBSCURA_SHARE_DIR} HIERARCHY_DESTINATION ${OBSCURA_LIBRARY_DIR}/vtk/hierarchy/Obscura)
install(FILES ${_here}/Host/vtkObscuraLogic.h ${_here}/Host/vtkObscuraVolumeIllumination.h ${CMAKE_CURRENT_BINARY_DIR}/Host/vtkObscuraHostModule.h
  DESTINATION ${OBSCURA_INCLUDE_DIR})
vtk_module_wrap_python(MODULES ${_host_modules} TARGET Obscura::HostPython PYTHON_PACKAGE obscura
  MODULE_DESTINATION ${OBSCURA_PYTHON_DIR} LIBRARY_DESTINATION ${OBSCURA_LIBRARY_DIR} BUILD_STATIC OFF
  INSTALL_HEADERS OFF)
# `import obscura` gives the wrapped classes at the package's top level, as `import vtk` does.
set(_init ${CMAKE_BINARY_DIR}/${OBSCURA_PYTHON_DIR}/obscura/__init__.py)
file(WRITE ${_init} "\"\"\"Obscura's host classes (vtkObscuraLogic) for VTK's Python.\"\"\"\nfrom .vtkObscuraHost import *  # noqa: F401,F403\n")
install(FILES ${_init} DESTINATION ${OBSCURA_PYTHON_DIR}/obscura)
