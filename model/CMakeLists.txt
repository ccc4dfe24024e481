# model/: the patient and the instrument as geometry, in sub-layers
# (model/README.md): base <- geometry <- anatomy <- {ct, instrument} <- scenario.
# One static library each; endoguide_model is all of them.
function(endoguide_model_layer layer)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/*.cc)
  add_library(endoguide_${layer} STATIC ${sources})
  target_include_directories(endoguide_${layer} PUBLIC ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/generated)
  target_link_libraries(endoguide_${layer} PUBLIC ${ARGN})
endfunction()

endoguide_model_layer(base Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads ${CMAKE_DL_LIBS})
endoguide_model_layer(geometry endoguide_base)
endoguide_model_layer(anatomy endoguide_geometry)
endoguide_model_layer(ct endoguide_anatomy)
endoguide_model_layer(instrument endoguide_anatomy)
endoguide_model_layer(scenario endoguide_ct endoguide_instrument)

# VTK, GDCM and assimp stay private to the layers that use them.
target_link_libraries(endoguide_geometry PRIVATE ${VTK_LIBRARIES})      # surface_from_sdf
target_link_libraries(endoguide_anatomy PRIVATE assimp::assimp ${VTK_LIBRARIES})  # mesh files, VTP
find_package(GDCM REQUIRED)  # Debian libgdcm-dev: DICOM CT series, read and written
find_package(ZLIB REQUIRED)  # ct_header_limits: the header of a .nii.gz
target_link_libraries(endoguide_ct PRIVATE ${VTK_LIBRARIES} ZLIB::ZLIB)
# GDCM only in the module libendoguide_dicom.so (ct/dicom/), loaded on the
# first DICOM read or write: its libraries and its dictionary's static
# initializers cost every other command ~50 ms at start.
endoguide_module(endoguide_dicom SOURCES ct/dicom/dicom_library.cc LIBRARIES gdcmMSFF)
target_include_directories(endoguide_dicom PRIVATE ${GDCM_INCLUDE_DIRS})
add_dependencies(endoguide_ct endoguide_dicom)  # every binary with model/ct can load it
target_link_libraries(endoguide_instrument PRIVATE ${VTK_LIBRARIES})    # instrument_vtp

add_library(endoguide_model INTERFACE)
target_link_libraries(endoguide_model INTERFACE endoguide_scenario)
