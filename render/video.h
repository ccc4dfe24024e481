#pragma once
// Picture outputs, all written atomically: PNG files, numbered image
// sequences (DIR/frames/00001.png ...) and MP4 movies (H.264 through
// OpenCV's FFmpeg backend, yuv420p, playable in ordinary players).
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>
#include <string>

namespace endoguide {

// Frames of one movie or frame sequence: 10000 is 7 minutes at 24 fps, as many
// as an insertion has depths (app/insert_command.cc). Options are checked
// against it before rendering; write() beyond it is an InputError too.
constexpr int kMaxMovieFrames = 10000;

// Writes a PNG atomically; InputError if it cannot be written.
void writePng(const std::filesystem::path& path, const cv::Mat& image);

// An MP4 (H.264) movie, written to a temporary file beside `path` and
// renamed over it by finish(); destroyed unfinished, it leaves nothing.
class MovieWriter {
 public:
  // Frames must all have `size`; odd sides are padded by one pixel (H.264
  // 4:2:0 needs even sides). RenderUnavailable-like runtime_error if no
  // H.264 encoder can be opened.
  MovieWriter(const std::filesystem::path& path, cv::Size size, double fps);
  ~MovieWriter();
  MovieWriter(const MovieWriter&) = delete;
  MovieWriter& operator=(const MovieWriter&) = delete;

  void write(const cv::Mat& bgr);
  void finish();
  const std::string& fourcc() const { return fourcc_; }  // the tag that opened ("avc1", "H264")
  int frames() const { return frames_; }

 private:
  std::filesystem::path path_, tmp_;
  cv::Size size_, padded_;
  cv::VideoWriter writer_;
  std::string fourcc_;
  int frames_ = 0;
  bool finished_ = false;
};

// DIR/frames/00001.png, ...: written into a temporary directory, which
// finish() renames to DIR/frames (replacing an old one).
class FrameSequence {
 public:
  explicit FrameSequence(const std::filesystem::path& dir);
  ~FrameSequence();
  FrameSequence(const FrameSequence&) = delete;
  FrameSequence& operator=(const FrameSequence&) = delete;

  void write(const cv::Mat& bgr);
  void finish();
  int frames() const { return frames_; }

 private:
  std::filesystem::path final_, tmp_;
  int frames_ = 0;
  bool finished_ = false;
};

// Two pictures side by side (left | right), the right one scaled to the left's height.
cv::Mat sideBySide(const cv::Mat& left, const cv::Mat& right);

}  // namespace endoguide
