# SPDX-License-Identifier: BSD-3-Clause
find_package(GTest REQUIRED)
include(GoogleTest)
find_program(OBSCURA_PYTHON NAMES python3 HINTS /usr/bin NO_DEFAULT_PATH)
if(NOT OBSCURA_PYTHON)
  find_program(OBSCURA_PYTHON NAMES python3 REQUIRED)
endif()

# Where the real data lives: Debian packages the set-up installs, and ../shared when present (tests skip without it).
# The paths go into one generated source (obscuraTestDataPaths.cxx, the library ObscuraTestData) that every test and
# benchmark program links, so no other test object depends on where the clone is and ccache reuses them all.
set(OBSCURA_ITK_DATA /usr/share/doc/insighttoolkit5-examples/examples/Data)
set(OBSCURA_MRICRON_DATA /usr/share/mricron/templates)
set(OBSCURA_PYDICOM_DATA /usr/lib/python3/dist-packages/pydicom/data/test_files)
get_filename_component(OBSCURA_SHARED_DIR ${CMAKE_SOURCE_DIR}/../shared ABSOLUTE)
configure_file(obscuraTestDataPaths.cxx.in ${CMAKE_CURRENT_BINARY_DIR}/obscuraTestDataPaths.cxx @ONLY)
add_library(ObscuraTestData STATIC ${CMAKE_CURRENT_BINARY_DIR}/obscuraTestDataPaths.cxx)
# Test helpers live beside the tests that use them (a folder's Testing/, Testing/Cxx); benchmarks may use them too.
file(GLOB _test_dirs LIST_DIRECTORIES true ${CMAKE_SOURCE_DIR}/Logic/*/Testing)
target_include_directories(ObscuraTestData PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/Cxx ${_test_dirs})

# Tests of bit-identical results for any thread or work-unit count (what the ThreadSanitizer build runs).
set(OBSCURA_DETERMINISM_TESTS "BitIdentical|ThreadSafe|WorkUnits" CACHE STRING "Regular expression of determinism test names")

# One GoogleTest driver per library (ITK's CreateTestDriver shape: a handful of programs to link, each test still a
# ctest entry of its own): the <Name>Test.cxx files of Logic/<Folder>/Testing/ build Obscura<Folder>Tests, linked to
# that folder's library; those of Testing/Cxx build ObscuraTests, linked to ObscuraWidgets (hence everything); the
# *AcceptanceTest.cxx files (whole jobs on real data, Release build only) build ObscuraAcceptanceTests. A file's
# first line `// obscura-test-links: <targets>` adds the libraries it needs beyond its folder's.
set(_folder_targets Core ObscuraCore IO ObscuraIO TransferFunction ObscuraTransferFunctions RayCasting ObscuraRayCasting
  Study ObscuraStudy Host Obscura::Host)
set(_chapters ${OBSCURA_CHAPTERS})
while(_chapters)
  list(POP_FRONT _chapters _number _chapter)
  list(APPEND _folder_targets ${_chapter} ObscuraCh${_number}${_chapter})
endwhile()
file(GLOB _tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/Cxx/*Test.cxx ${CMAKE_SOURCE_DIR}/Logic/*/Testing/*Test.cxx)
set(_drivers "")
foreach(_src ${_tests})
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_src}) # its first lines are read here
  if(_src MATCHES "AcceptanceTest\\.cxx$")
    set(_driver ObscuraAcceptanceTests)
    set(_links ObscuraWidgets)
  elseif(_src MATCHES "/Logic/([A-Za-z]+)/Testing/")
    set(_driver Obscura${CMAKE_MATCH_1}Tests)
    list(FIND _folder_targets ${CMAKE_MATCH_1} _at)
    math(EXPR _at "${_at} + 1")
    list(GET _folder_targets ${_at} _links)
  else()
    set(_driver ObscuraTests)
    set(_links ObscuraWidgets)
  endif()
  file(STRINGS ${_src} _more LIMIT_COUNT 1 REGEX "^// obscura-test-links: ")
  string(REPLACE "// obscura-test-links: " "" _more "${_more}")
  separate_arguments(_more)
  if(NOT _driver IN_LIST _drivers)
    list(APPEND _drivers ${_driver})
    set(_sources_${_driver} "")
    set(_links_${_driver} "")
    set(_realdata_${_driver} "")
  endif()
  list(APPEND _sources_${_driver} ${_src})
  list(APPEND _links_${_driver} ${_links} ${_more})
  # Tests on whole real volumes (brain templates and atlases, CT and MR studies) carry the label realdata: the
  # Release ctest runs them, the sanitizer builds run the rest (synthetic volumes, small files). Every test of a
  # *RealDataTest.cxx file is one; another file names its own on lines `// obscura-real-data: <gtest patterns>`.
  if(_src MATCHES "RealDataTest\\.cxx$")
    file(STRINGS ${_src} _cases REGEX "^TEST(_F|_P)?\\(")
    foreach(_case ${_cases})
      string(REGEX REPLACE "^TEST[_FP]*\\(([A-Za-z0-9_]+),.*" "\\1.*" _case "${_case}")
      list(APPEND _realdata_${_driver} ${_case})
    endforeach()
  endif()
  file(STRINGS ${_src} _listed REGEX "^// obscura-real-data: ")
  foreach(_line ${_listed})
    string(REPLACE "// obscura-real-data: " "" _line "${_line}")
    separate_arguments(_line)
    list(APPEND _realdata_${_driver} ${_line})
  endforeach()
  # The drivers holding thread-count determinism tests, for the ThreadSanitizer build.
  file(STRINGS ${_src} _determinism REGEX "${OBSCURA_DETERMINISM_TESTS}")
  if(_determinism AND NOT _driver IN_LIST _determinism_tests)
    list(APPEND _determinism_tests ${_driver})
  endif()
endforeach()
foreach(_driver ${_drivers})
  list(REMOVE_DUPLICATES _links_${_driver})
  add_executable(${_driver} ${_sources_${_driver}})
  target_link_libraries(${_driver} PRIVATE ${_links_${_driver}} ObscuraTestData GTest::gtest GTest::gtest_main)
  # GoogleTest, the test helpers and ITK's image headers parsed once per driver of four files or more (the
  # RayCasting driver's Release compile 164 -> 84 s); a precompiled header costs about two files' compile time.
  list(LENGTH _sources_${_driver} _files)
  if(_files GREATER_EQUAL 4)
    target_precompile_headers(${_driver} PRIVATE <gtest/gtest.h> <obscuraTestVolumes.h> <obscuraTestErrors.h>
      <obscuraTestData.h> <itkMultiThreaderBase.h> <algorithm> <cmath> <cstring> <functional> <random>)
  endif()
  # COST orders ctest -j's start: a long test started last runs alone at the end (seconds on a 2-core machine).
  set(_label unit)
  set(_cost 1)
  if(_driver STREQUAL ObscuraAcceptanceTests)
    set(_label acceptance)
    set(_cost 60)
  endif()
  # The host-view tests draw with VTK's GPU ray caster in an X window: each runs (and is listed) through
  # with-display.sh, which starts a private Xvfb without a display. Label hostview: the Release run only (Mesa under
  # a sanitizer measures Mesa).
  if(_driver STREQUAL ObscuraHostTests)
    set(_label hostview)
    set(_cost 5)
    set_property(TARGET ${_driver} PROPERTY CROSSCOMPILING_EMULATOR ${CMAKE_CURRENT_SOURCE_DIR}/Scripts/with-display.sh)
  endif()
  set(_environment "OBSCURA_TEST_TMP=${CMAKE_CURRENT_BINARY_DIR}/tmp")
  set(_others "")
  if(_realdata_${_driver} AND _label STREQUAL unit)
    list(REMOVE_DUPLICATES _realdata_${_driver})
    list(JOIN _realdata_${_driver} ":" _realdata)
    gtest_discover_tests(${_driver} TEST_FILTER "${_realdata}" DISCOVERY_TIMEOUT 120
      PROPERTIES LABELS realdata COST 5 ENVIRONMENT "${_environment}")
    set(_others "-${_realdata}")
  endif()
  gtest_discover_tests(${_driver} TEST_FILTER "${_others}" DISCOVERY_TIMEOUT 120
    PROPERTIES LABELS ${_label} COST ${_cost} ENVIRONMENT "${_environment}")
  if(NOT _driver STREQUAL ObscuraAcceptanceTests AND NOT _driver STREQUAL ObscuraHostTests)
    list(APPEND _unit_tests ${_driver})
  endif()
endforeach()
# What the sanitizer configurations build (./obscura test --ci): every unit test, and the determinism tests.
add_custom_target(obscura_unit_tests DEPENDS ${_unit_tests} ${OBSCURA_MODULES}) # host-logic tests run the modules
add_custom_target(obscura_determinism_tests DEPENDS ${_determinism_tests})

# Python tests drive the module executables as an Execution-Model host would (Testing/Python/test_*.py), from the
# module folder. test_package*.py install the build (cmake --install, cpack) and build against it: label package.
file(GLOB _pytests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/Python/test_*.py)
set(_downstream_ccache "${OBSCURA_CCACHE}") # the top level's; not "...-NOTFOUND", which the downstream build
if(NOT OBSCURA_CCACHE)                       # would take for its launcher
  set(_downstream_ccache "")
endif()
# Each file runs once (py.<file>, which fails when any of its methods fails); each method is then its own ctest entry
# (py.<file>.<Class>.<method>) that reads the file's recorded outcome, so a skipped method shows as skipped in ctest's
# summary without running the file's class set-up once per method (obscura_unittest.py).
foreach(_py ${_pytests})
  get_filename_component(_name ${_py} NAME_WE)
  set(_results ${CMAKE_CURRENT_BINARY_DIR}/py-results/${_name}.json)
  add_test(NAME py.${_name} COMMAND ${OBSCURA_PYTHON} obscura_unittest.py run ${_name} ${_results}
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/Python)
  set(_label host)
  if(_name MATCHES "^test_package")
    set(_label package)
  endif()
  set_tests_properties(py.${_name} PROPERTIES LABELS ${_label} FIXTURES_SETUP py.${_name} SKIP_RETURN_CODE 77
    ENVIRONMENT
    "OBSCURA_BIN=${CMAKE_BINARY_DIR}/${OBSCURA_MODULE_DIR};OBSCURA_PYTHONPATH=${CMAKE_BINARY_DIR}/${OBSCURA_PYTHON_DIR};OBSCURA_PROGRAMS=${CMAKE_BINARY_DIR}/bin;OBSCURA_MODULE_DIR=${OBSCURA_MODULE_DIR};OBSCURA_BUILD=${CMAKE_BINARY_DIR};OBSCURA_CMAKE=${CMAKE_COMMAND};OBSCURA_CPACK=${CMAKE_CPACK_COMMAND};OBSCURA_CCACHE=${_downstream_ccache};OBSCURA_SOURCE=${CMAKE_SOURCE_DIR};OBSCURA_SHARED=${OBSCURA_SHARED_DIR};OBSCURA_TEST_TMP=${CMAKE_CURRENT_BINARY_DIR}/tmp;OBSCURA_PYDICOM_DATA=${OBSCURA_PYDICOM_DATA};OBSCURA_ITK_DATA=${OBSCURA_ITK_DATA};OBSCURA_MRICRON_DATA=${OBSCURA_MRICRON_DATA}")
  # Methods of the classes written as unittest.TestCase subclasses; a mixin's methods (classes made from it at run
  # time, as test_module_descriptions makes one per module) are covered by the file's own entry.
  file(STRINGS ${_py} _defs REGEX "^class [A-Za-z0-9_]+|^    def test_[A-Za-z0-9_]+")
  set(_class "")
  foreach(_def ${_defs})
    if(_def MATCHES "^class ([A-Za-z0-9_]+)\\(.*TestCase.*\\):")
      set(_class ${CMAKE_MATCH_1})
    elseif(_def MATCHES "^class ")
      set(_class "")
    elseif(_def MATCHES "^    def (test_[A-Za-z0-9_]+)" AND _class)
      set(_id ${_name}.${_class}.${CMAKE_MATCH_1})
      add_test(NAME py.${_id} COMMAND ${OBSCURA_PYTHON} obscura_unittest.py check ${_results} ${_id}
        WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/Python)
      set_tests_properties(py.${_id} PROPERTIES LABELS ${_label} FIXTURES_REQUIRED py.${_name} SKIP_RETURN_CODE 77)
    endif()
  endforeach()
endforeach()
# The long Python files, started first (their seconds on a 2-core machine; see COST above).
foreach(_long study_corpus:240 module_descriptions:70 accuracy_screenshot:40 real_data_modules:36 accuracy_quick:30
    device_visibility:30
    package_deb:30 snakemake_workflow:23 device_obscurance:20 device_separable:20 package_install:18)
  string(REPLACE ":" ";" _long ${_long})
  list(GET _long 0 _file)
  list(GET _long 1 _seconds)
  set_tests_properties(py.test_${_file} PROPERTIES COST ${_seconds})
endforeach()
# The two package tests both run the install step; one at a time.
set_tests_properties(py.test_package_install py.test_package_deb PROPERTIES RESOURCE_LOCK obscura_install TIMEOUT 300)

# Benchmarks are programs, never timed tests: one per Testing/Benchmarks/<Name>.cxx (./obscura bench runs them all).
file(GLOB _benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/Benchmarks/*.cxx)
foreach(_src ${_benches})
  get_filename_component(_name ${_src} NAME_WE)
  add_executable(${_name} ${_src})
  # The programs that render with VTK register its OpenGL classes themselves (VTK_MODULE_INIT).
  target_link_libraries(${_name} PRIVATE ObscuraWidgets ObscuraTestData VTK::RenderingVolume VTK::RenderingOpenGL2 VTK::RenderingVolumeOpenGL2)
endforeach()
target_link_libraries(ObscuraBenchWholeProcess PRIVATE VTK::IOImage) # its VTK program's NIfTI reader and PNG writer
target_link_libraries(ObscuraBenchHostView PRIVATE Obscura::Host) # the host classes it measures

# The kernel check (cuda/, issue 16): test vectors made by the production CPU path on real data, then each case of
# obscura-kernel-check through the CPU-emulated launch (label cuda-emulated) and on the device (label cuda: SKIP
# where this build or machine has no GPU). The GPU machine runs the same check from Testing/Device/run.sh.
file(GLOB _vector_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/Device/*.cxx)
add_executable(ObscuraMakeDeviceVectors ${_vector_sources})
target_include_directories(ObscuraMakeDeviceVectors PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/Device)
target_link_libraries(ObscuraMakeDeviceVectors PRIVATE ObscuraWidgets ObscuraTestData)
set(_device_vectors ${CMAKE_BINARY_DIR}/device-vectors)
add_test(NAME cuda.vectors COMMAND ObscuraMakeDeviceVectors ${_device_vectors})
set_tests_properties(cuda.vectors PROPERTIES FIXTURES_SETUP device_vectors SKIP_RETURN_CODE 77 TIMEOUT 900 COST 20
  LABELS "cuda-emulated;cuda")
add_test(NAME cuda.vectors.stale COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/Scripts/stale-vectors-test.sh
  $<TARGET_FILE:obscura-kernel-check>)
set_tests_properties(cuda.vectors.stale PROPERTIES LABELS "cuda-emulated;cuda" TIMEOUT 60)
file(GLOB _check_sources CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/cuda/check/obscuraCheck*.cxx)
foreach(_src ${_check_sources})
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_src})
  file(STRINGS ${_src} _cases REGEX "^OBSCURA_KERNEL_CHECK\\(\"")
  foreach(_line ${_cases})
    string(REGEX REPLACE "^OBSCURA_KERNEL_CHECK\\(\"([^\"]+)\".*" "\\1" _case "${_line}")
    add_test(NAME cuda.emulated.${_case} COMMAND obscura-kernel-check --vectors ${_device_vectors} ${_case})
    add_test(NAME cuda.device.${_case} COMMAND obscura-kernel-check --backend device --vectors ${_device_vectors} ${_case})
    set_tests_properties(cuda.emulated.${_case} PROPERTIES FIXTURES_REQUIRED device_vectors SKIP_RETURN_CODE 77
      LABELS cuda-emulated TIMEOUT 600)
    set_tests_properties(cuda.device.${_case} PROPERTIES FIXTURES_REQUIRED device_vectors SKIP_RETURN_CODE 77
      LABELS cuda TIMEOUT 600 RESOURCE_LOCK cuda_device)
  endforeach()
endforeach()

# The readers' fuzz targets, replayed on their seeds and regression files (Testing/Fuzz).
add_subdirectory(Fuzz)
