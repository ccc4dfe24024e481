#pragma once
// The H.264/MP4 encoder behind render/movie_writer.h, in its own module
// (libendoguide_movie.so, loaded on first use: model/base/lazy_module.h) so
// that only a process that writes a movie maps FFmpeg's ~134 libraries.
// std and primitive types only across the boundary; errors come back as data.
#include <cstdint>
#include <string>

#include "model/base/lazy_module.h"

namespace endoguide {

class MovieEncoder {
 public:
  virtual ~MovieEncoder() = default;
  // Sets up an MP4 (H.264, yuv420p) at `file` for frames of width x height
  // (even sides), fps in (0, 240]. kRuntime: no H.264 encoder; kInput: the
  // file cannot be set up or written (the message says why, not the path).
  virtual ModuleError open(const std::string& file, int width, int height, double fps) = 0;
  // The encoder's name ("libx264", or FFmpeg's other H.264 encoder) once open.
  virtual std::string encoder() const = 0;
  // One frame: width x height BGR pixels, rows `stride` bytes apart.
  virtual ModuleError write(const std::uint8_t* bgr, int stride) = 0;
  // The end of the stream, the trailer, the file closed.
  virtual ModuleError finish() = 0;
};

// The module's one export: a new encoder (deleted through its virtual destructor).
extern "C" MovieEncoder* endoguide_new_movie_encoder();
inline constexpr const char* kMovieModule = "libendoguide_movie.so";
inline constexpr const char* kMovieFactory = "endoguide_new_movie_encoder";

}  // namespace endoguide
