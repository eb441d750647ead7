# SPDX-License-Identifier: BSD-3-Clause
# One fuzz target per reader and parser (README, "Fuzzing"). With OBSCURA_FUZZ=ON (clang, its own build folder, see
# ./obscura fuzz) each is a libFuzzer program under ASan+UBSan, built by obscura_fuzzers with only the libraries it
# reads through; in the normal build the same source is linked to obscuraFuzzReplay.cxx instead, and ctest replays
# the target's seed corpus (corpus/<target>/) and regression files (Testing/Data/fuzz/<target>/) through it.
set(OBSCURA_FUZZ_DIR ${CMAKE_CURRENT_SOURCE_DIR})
set(_regressions ${CMAKE_SOURCE_DIR}/Testing/Data/fuzz)
set(_fuzzers "")
# obscura_fuzz_target(NAME SOURCE LIBRARY [DEFINITIONS...]): program obscura-fuzz-NAME reading through LIBRARY.
function(obscura_fuzz_target name source library)
  set(_target obscura-fuzz-${name})
  if(OBSCURA_FUZZ)
    add_executable(${_target} ${source})
    target_link_options(${_target} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(${_target} ${source} obscuraFuzzReplay.cxx)
    add_test(NAME fuzz.${name} COMMAND ${_target} ${OBSCURA_FUZZ_DIR}/corpus/${name} ${_regressions}/${name})
    set_tests_properties(fuzz.${name} PROPERTIES LABELS unit TIMEOUT 60)
  endif()
  target_include_directories(${_target} PRIVATE ${OBSCURA_FUZZ_DIR})
  target_link_libraries(${_target} PRIVATE ${library})
  target_compile_definitions(${_target} PRIVATE ${ARGN})
  set(_fuzzers ${_fuzzers} ${_target} PARENT_SCOPE)
endfunction()

obscura_fuzz_target(nifti obscuraFuzzVolume.cxx ObscuraIO OBSCURA_FUZZ_FILE_NAME="input.nii")
obscura_fuzz_target(nrrd obscuraFuzzVolume.cxx ObscuraIO OBSCURA_FUZZ_FILE_NAME="input.nrrd")
obscura_fuzz_target(metaimage obscuraFuzzVolume.cxx ObscuraIO OBSCURA_FUZZ_FILE_NAME="input.mha")
obscura_fuzz_target(dicom obscuraFuzzVolume.cxx ObscuraIO OBSCURA_FUZZ_FILE_NAME="input.dcm")
obscura_fuzz_target(segmentation obscuraFuzzSegmentation.cxx ObscuraIO)
obscura_fuzz_target(label-table obscuraFuzzLabelTable.cxx ObscuraIO)
obscura_fuzz_target(volume-property obscuraFuzzVolumeProperty.cxx ObscuraTransferFunctions)
# The scene and session readers live in ObscuraLogic, which links every chapter: a fuzz build of them compiles
# most of the toolkit under ASan, so they are built only when OBSCURA_FUZZ_LOGIC is on (the normal build replays
# their files always).
if(NOT OBSCURA_FUZZ OR OBSCURA_FUZZ_LOGIC)
  obscura_fuzz_target(scene obscuraFuzzScene.cxx ObscuraLogic)
  obscura_fuzz_target(session obscuraFuzzScene.cxx ObscuraLogic OBSCURA_FUZZ_SESSION)
endif()
add_custom_target(obscura_fuzzers DEPENDS ${_fuzzers})
if(NOT OBSCURA_FUZZ) # the sanitizer builds replay the files too (their label is unit)
  add_dependencies(obscura_unit_tests ${_fuzzers})
endif()
