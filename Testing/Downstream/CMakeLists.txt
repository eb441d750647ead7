# SPDX-License-Identifier: BSD-3-Clause
# A project outside Obscura's tree that uses an installed Obscura (Testing/Python/test_package_install.py builds it
# against a scratch install): find_package(Obscura) alone brings the libraries, their headers and ITK/VTK.
cmake_minimum_required(VERSION 3.20)
project(ObscuraDownstream LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(Obscura 0.1 REQUIRED)

add_executable(ObscuraDownstream ObscuraDownstream.cxx)
target_link_libraries(ObscuraDownstream PRIVATE Obscura::Logic Obscura::Host) # Host: vtkObscuraLogic
# Installed beside the modules' prefix (<prefix>/bin), from where it finds the presets as they do.
install(TARGETS ObscuraDownstream RUNTIME DESTINATION bin)
# Obscura::Host is a shared library (libvtkObscuraHost.so, in the prefix's lib/): the installed program keeps its path.
set_target_properties(ObscuraDownstream PROPERTIES INSTALL_RPATH_USE_LINK_PATH ON)
