# app/: the command line; may include planning/, render/ and model/.
file(GLOB app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_executable(endoguide ${app_sources})
target_link_libraries(endoguide PRIVATE endoguide_planning CLI11::CLI11)
set_target_properties(endoguide PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
install(TARGETS endoguide RUNTIME DESTINATION bin)
