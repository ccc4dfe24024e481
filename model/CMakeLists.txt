# model/: anatomy and instrument; no pixels, no needles' protocol.
file(GLOB model_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(endoguide_model STATIC ${model_sources})
target_include_directories(endoguide_model PUBLIC ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/generated)
# GDCM (Debian libgdcm-dev): DICOM CT series, read and written (model/ct_dicom.cc).
find_package(GDCM REQUIRED)
target_link_libraries(endoguide_model PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE assimp::assimp ${VTK_LIBRARIES} gdcmMSFF)
target_include_directories(endoguide_model PRIVATE ${GDCM_INCLUDE_DIRS})
target_compile_definitions(endoguide_model PUBLIC ENDOGUIDE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
