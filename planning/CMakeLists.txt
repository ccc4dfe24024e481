# planning/: needle domain, k-coverage, protocol, exports; may include render/ and model/.
file(GLOB planning_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
if(planning_sources)
  add_library(endoguide_planning STATIC ${planning_sources})
  target_link_libraries(endoguide_planning PUBLIC endoguide_render)
else()
  add_library(endoguide_planning INTERFACE)
  target_link_libraries(endoguide_planning INTERFACE endoguide_render)
endif()
