# SPDX-License-Identifier: BSD-3-Clause
# Install and export rules shared by the folders' CMakeLists: a library goes into the export set ObscuraTargets
# (imported downstream as Obscura::<Name>, its "Obscura" prefix dropped) with its headers in one flat include
# folder, as the build includes them by file name.
function(obscura_install_library target header_dir)
  string(REGEX REPLACE "^Obscura" "" _export_name ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${_export_name})
  install(TARGETS ${target} EXPORT ObscuraTargets
    ARCHIVE DESTINATION ${OBSCURA_LIBRARY_DIR}
    INCLUDES DESTINATION ${OBSCURA_INCLUDE_DIR})
  if(header_dir)
    file(GLOB _headers ${header_dir}/*.h ${header_dir}/*.hxx)
    install(FILES ${_headers} DESTINATION ${OBSCURA_INCLUDE_DIR})
  endif()
endfunction()

# A command-line module: built into the module folder (a host probes every executable there, so nothing else goes
# in) and installed into the same folder under the prefix.
function(obscura_install_module target)
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/${OBSCURA_MODULE_DIR})
  install(TARGETS ${target} EXPORT ObscuraTargets RUNTIME DESTINATION ${OBSCURA_MODULE_DIR})
endfunction()
