# render/: headless OpenGL (OSMesa) views and movies; may include model/ only.
# GL comes from libOSMesa alone (never libGL: both export every gl* symbol).
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
find_package(PkgConfig REQUIRED)
pkg_check_modules(PNG REQUIRED IMPORTED_TARGET libpng)  # PNGs (render/video.cc), not OpenCV's imgcodecs
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
# MP4 movies through FFmpeg's libraries directly (render/movie_writer.h), in
# the module libendoguide_movie.so (render/movie/), loaded on first use.
pkg_check_modules(LIBAV REQUIRED IMPORTED_TARGET libavformat libavcodec libswscale libavutil)
endoguide_module(endoguide_movie SOURCES movie/movie_encoder.cc LIBRARIES PkgConfig::LIBAV)
file(GLOB render_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
if(render_sources)
  add_library(endoguide_render STATIC ${render_sources})
  target_link_libraries(endoguide_render PUBLIC endoguide_model ${OpenCV_LIBS} PRIVATE PkgConfig::OSMESA PkgConfig::PNG)
  add_dependencies(endoguide_render endoguide_movie)  # every binary with render/ can load it
  target_include_directories(endoguide_render PUBLIC ${OpenCV_INCLUDE_DIRS})
else()
  add_library(endoguide_render INTERFACE)
  target_link_libraries(endoguide_render INTERFACE endoguide_model)
endif()
