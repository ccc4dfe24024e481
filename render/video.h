#pragma once
// Picture outputs, all written atomically: PNG files, numbered image
// sequences (DIR/frames/00001.png ...) and MP4 movies (render/movie_writer.h).
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>

#include "render/movie_writer.h"

namespace endoguide {

// Writes a PNG atomically; InputError if it cannot be written.
void writePng(const std::filesystem::path& path, const cv::Mat& image);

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
