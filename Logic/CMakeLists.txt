# Layers, lowest first: Filters (ITK filters and ray engines) <- IO, TransferFunction <- Logic.
# Each folder is one static library; sources are picked up by glob so areas can grow independently.
function(obscura_library name dir)
  file(GLOB _src CONFIGURE_DEPENDS ${dir}/*.cxx)
  if(NOT _src) # a layer still being written: keep the target so dependants configure
    set(_src ${CMAKE_CURRENT_BINARY_DIR}/${name}Empty.cxx)
    file(WRITE ${_src} "")
  endif()
  add_library(${name} STATIC ${_src})
  target_include_directories(${name} PUBLIC ${dir})
endfunction()

obscura_library(ObscuraFilters ${CMAKE_CURRENT_SOURCE_DIR}/Filters)
target_link_libraries(ObscuraFilters PUBLIC ${ITK_LIBRARIES} ObscuraCuda)

obscura_library(ObscuraIO ${CMAKE_CURRENT_SOURCE_DIR}/IO)
target_link_libraries(ObscuraIO PUBLIC ObscuraFilters ${ITK_LIBRARIES} gdcmMSFF gdcmDSED gdcmCommon nlohmann_json::nlohmann_json)

obscura_library(ObscuraTransferFunctions ${CMAKE_CURRENT_SOURCE_DIR}/TransferFunction)
target_link_libraries(ObscuraTransferFunctions PUBLIC ObscuraFilters ObscuraIO
  VTK::CommonCore VTK::CommonDataModel VTK::RenderingCore nlohmann_json::nlohmann_json)
target_compile_definitions(ObscuraTransferFunctions PUBLIC OBSCURA_RESOURCES_DIR="${OBSCURA_RESOURCES_DIR}")

obscura_library(ObscuraLogic ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ObscuraLogic PUBLIC ObscuraFilters ObscuraIO ObscuraTransferFunctions
  VTK::CommonCore VTK::CommonDataModel VTK::CommonMath VTK::CommonTransforms VTK::FiltersSources VTK::RenderingCore VTK::IOXML
  ObscuraOIIO nlohmann_json::nlohmann_json)
