#pragma once
// MP4 movies (H.264, yuv420p, playable in ordinary players), encoded through
// FFmpeg's libavcodec/libavformat directly: one encoder thread and bit-exact
// flags, so the same frames give the same bytes on every run (OpenCV's FFmpeg
// writer runs x264 with several threads, whose output varies between runs).
// FFmpeg is loaded with the first MovieWriter (render/movie/movie_encoder.h:
// libendoguide_movie.so), so processes that write no movie do not map it.
#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

namespace endoguide {

class MovieEncoder;  // the libav side (render/movie/movie_encoder.h)

// Frames of one movie or frame sequence: 10000 is 7 minutes at 24 fps, as many
// as an insertion has depths (app/insert_command.cc). Options are checked
// against it before rendering; write() beyond it is an InputError too.
constexpr int kMaxMovieFrames = 10000;

// An MP4 (H.264) movie, written to a temporary file beside `path` and
// renamed over it by finish(); destroyed unfinished, it leaves nothing.
// Errors writing the file (disk full, no permission) are InputErrors naming
// `path`; a missing H.264 encoder is a runtime_error, as is a missing or
// broken libendoguide_movie.so (an installation without it).
class MovieWriter {
 public:
  // Frames must all have `size` (BGR, 8 bits); odd sides are padded by one
  // pixel (H.264 4:2:0 needs even sides). fps in (0, 240].
  MovieWriter(const std::filesystem::path& path, cv::Size size, double fps);
  ~MovieWriter();
  MovieWriter(const MovieWriter&) = delete;
  MovieWriter& operator=(const MovieWriter&) = delete;

  void write(const cv::Mat& bgr);
  void finish();
  const std::string& fourcc() const { return fourcc_; }  // the stream's codec tag: "avc1"
  const std::string& encoder() const {
    return encoder_;
  }  // "libx264", or FFmpeg's other H.264 encoder
  int frames() const { return frames_; }

 private:
  std::filesystem::path path_, tmp_;
  cv::Size size_, padded_;
  std::unique_ptr<MovieEncoder> av_;
  std::string fourcc_ = "avc1", encoder_;
  int frames_ = 0;
  bool finished_ = false;
};

}  // namespace endoguide
