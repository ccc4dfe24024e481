# render/: headless OpenGL (OSMesa) views and movies; may include model/ only.
file(GLOB render_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
if(render_sources)
  add_library(endoguide_render STATIC ${render_sources})
  target_link_libraries(endoguide_render PUBLIC endoguide_model)
else()
  add_library(endoguide_render INTERFACE)
  target_link_libraries(endoguide_render INTERFACE endoguide_model)
endif()
