# SPDX-License-Identifier: BSD-3-Clause
# Widgets: Qt-free reporting (progress, return parameters, reports) and the command-line module front ends.
file(GLOB _widgets_src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cxx)
add_library(ObscuraWidgets STATIC ${_widgets_src})
target_include_directories(ObscuraWidgets PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${OBSCURA_INCLUDE_DIR}>)
# PLplot for plots (its CMake export names every binding and driver; the C library is all we need).
find_library(PLPLOT_LIBRARY plplot REQUIRED)
target_link_libraries(ObscuraWidgets PUBLIC ObscuraLogic nlohmann_json::nlohmann_json ${PLPLOT_LIBRARY})
if(TARGET CLI11::CLI11)
  target_link_libraries(ObscuraWidgets PUBLIC CLI11::CLI11)
endif()
# pugixml reads a module's description, from which obscura::Module builds its command line (Debian libpugixml-dev).
find_package(pugixml REQUIRED)
target_link_libraries(ObscuraWidgets PRIVATE pugixml::pugixml)
obscura_install_library(ObscuraWidgets ${CMAKE_CURRENT_SOURCE_DIR})

# One executable per Widgets/CLI/<Module>.cxx, in the module folder (build/lib/Obscura/cli-modules, installed to
# <prefix>/lib/Obscura/cli-modules); its Execution-Model description Resources/Modules/<Module>.xml is compiled in,
# so `<Module> --xml` never depends on where the binary was installed.
file(GLOB _modules CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/CLI/*.cxx)
set(OBSCURA_MODULES "")
foreach(_src ${_modules})
  get_filename_component(_name ${_src} NAME_WE)
  set(_xml ${OBSCURA_RESOURCES_DIR}/Modules/${_name}.xml)
  if(NOT EXISTS ${_xml})
    message(FATAL_ERROR "Module ${_name} has no description ${_xml}")
  endif()
  set(_gen ${CMAKE_CURRENT_BINARY_DIR}/generated/${_name}Description.h)
  add_custom_command(OUTPUT ${_gen}
    COMMAND ${CMAKE_COMMAND} -DIN=${_xml} -DOUT=${_gen} -P ${CMAKE_CURRENT_SOURCE_DIR}/EmbedDescription.cmake
    DEPENDS ${_xml} ${CMAKE_CURRENT_SOURCE_DIR}/EmbedDescription.cmake)
  add_executable(${_name} ${_src} ${_gen})
  target_include_directories(${_name} PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
  target_link_libraries(${_name} PRIVATE ObscuraWidgets)
  obscura_install_module(${_name})
  list(APPEND OBSCURA_MODULES ${_name})
endforeach()
set(OBSCURA_MODULES ${OBSCURA_MODULES} PARENT_SCOPE)

# ObscuraView (Viewer/): the interactive viewer (./obscura view), a program in the build's bin/, not a module (no
# Execution-Model description: it opens a window).
add_executable(ObscuraView ${CMAKE_CURRENT_SOURCE_DIR}/Viewer/ObscuraView.cxx ${CMAKE_CURRENT_SOURCE_DIR}/Viewer/obscuraViewer.cxx
  ${CMAKE_CURRENT_SOURCE_DIR}/Viewer/obscuraViewerEffects.cxx)
target_link_libraries(ObscuraView PRIVATE ObscuraWidgets Obscura::Host VTK::RenderingOpenGL2
  VTK::RenderingVolumeOpenGL2 VTK::InteractionStyle VTK::RenderingFreeType VTK::IOImage)
