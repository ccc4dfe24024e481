# app/: the command line; may include planning/, render/ and model/.
file(GLOB app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_executable(endoguide ${app_sources})
target_link_libraries(endoguide PRIVATE endoguide_planning CLI11::CLI11)
# jemalloc on huge pages (app/allocator.cc), but not under the sanitizers: they bring their own.
if(NOT (ENDOGUIDE_SANITIZE OR ENDOGUIDE_TSAN OR ENDOGUIDE_FUZZ))
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(JEMALLOC REQUIRED IMPORTED_TARGET jemalloc)  # Debian libjemalloc-dev
  target_link_libraries(endoguide PRIVATE PkgConfig::JEMALLOC)
endif()
set_target_properties(endoguide PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
install(TARGETS endoguide RUNTIME DESTINATION bin)
