# planning/: needle domain, k-coverage, protocol, exports; may include render/ and model/.
# The protocol sheet is drawn with cairo (PDF surface) and pango (text).
find_package(PkgConfig REQUIRED)
pkg_check_modules(PANGOCAIRO REQUIRED IMPORTED_TARGET pangocairo cairo-pdf)
file(GLOB planning_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
if(planning_sources)
  add_library(endoguide_planning STATIC ${planning_sources})
  target_link_libraries(endoguide_planning PUBLIC endoguide_render PRIVATE PkgConfig::PANGOCAIRO)
else()
  add_library(endoguide_planning INTERFACE)
  target_link_libraries(endoguide_planning INTERFACE endoguide_render)
endif()
