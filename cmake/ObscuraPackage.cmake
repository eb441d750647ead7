# SPDX-License-Identifier: BSD-3-Clause
# What `cmake --install` adds beside the libraries and modules (which their folders install): the resources, the
# package configuration for find_package(Obscura), and the Debian package CPack makes of the whole install.
include(CMakePackageConfigHelpers)

# Presets, colour maps, scenes, module descriptions and the workflow, found at run time from the modules' own path.
foreach(_resource Presets ColorMaps Scenes Modules Workflow)
  install(DIRECTORY ${OBSCURA_RESOURCES_DIR}/${_resource} DESTINATION ${OBSCURA_SHARE_DIR})
endforeach()
install(FILES ${OBSCURA_RESOURCES_DIR}/README.md ${CMAKE_SOURCE_DIR}/LICENSE DESTINATION ${OBSCURA_SHARE_DIR})

install(EXPORT ObscuraTargets NAMESPACE Obscura:: DESTINATION ${OBSCURA_CMAKE_DIR})
# The configuration finds what the exported targets name (ITK, VTK, GDCM, ...) as this build found it.
set(OBSCURA_HAVE_CLI11 ${CLI11_FOUND})
configure_package_config_file(${CMAKE_SOURCE_DIR}/cmake/ObscuraConfig.cmake.in
  ${CMAKE_BINARY_DIR}/ObscuraConfig.cmake
  INSTALL_DESTINATION ${OBSCURA_CMAKE_DIR}
  PATH_VARS OBSCURA_MODULE_DIR OBSCURA_INCLUDE_DIR OBSCURA_SHARE_DIR)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/ObscuraConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/ObscuraConfig.cmake ${CMAKE_BINARY_DIR}/ObscuraConfigVersion.cmake
  DESTINATION ${OBSCURA_CMAKE_DIR})

# `cpack -G DEB` in the build tree: one package holding the whole install under /usr, so the modules land in
# /usr/lib/Obscura/cli-modules. Its run-time dependencies come from dpkg-shlibdeps on the modules.
# CPack installs what is built, as `cmake --install` does, instead of first building every test and benchmark.
set(CMAKE_SKIP_INSTALL_ALL_DEPENDENCY ON)
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME obscura)
set(CPACK_PACKAGE_VENDOR "Obscura project")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
  "Illumination and view selection for direct volume rendering: Execution-Model modules, libraries, resources")
set(CPACK_PACKAGE_CONTACT "Obscura project <obscura@invalid>")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# The headers and static libraries are for building against it (find_package(Obscura)), which needs these too.
set(CPACK_DEBIAN_PACKAGE_SUGGESTS
  "libinsighttoolkit5-dev, libvtk9-dev, libgdcm-dev, libpng-dev, libgif-dev, libplplot-dev, nlohmann-json3-dev, libpugixml-dev, libcli11-dev")
include(CPack)
