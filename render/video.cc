#include "render/video.h"

#include <unistd.h>

#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string_view>
#include <system_error>
#include <vector>

#include "model/base/atomic_file.h"
#include "model/base/error.h"
#include "model/base/resource_limits.h"

namespace endoguide {

namespace fs = std::filesystem;

void writePng(const fs::path& path, const cv::Mat& image) {
  std::vector<uchar> bytes;
  if (!cv::imencode(".png", image, bytes)) throw inputError(path.string(), 0, "cannot encode PNG");
  writeBytesAtomically(path,
                       std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

FrameSequence::FrameSequence(const fs::path& dir) : final_(dir / "frames") {
  if (!fs::is_directory(dir)) throw inputError(dir.string(), 0, "output directory does not exist");
  removeStaleTemps(dir);
  tmp_ = dir / (".frames.tmp" + std::to_string(getpid()));
  fs::remove_all(tmp_);
  fs::create_directories(tmp_);
}

FrameSequence::~FrameSequence() {
  if (finished_) return;
  std::error_code ignored;
  fs::remove_all(tmp_, ignored);
}

void FrameSequence::write(const cv::Mat& bgr) {
  checkLimit(final_.string(), "frames", frames_ + 1, kMaxMovieFrames);
  char name[32];
  std::snprintf(name, sizeof name, "%05d.png", ++frames_);
  if (!cv::imwrite((tmp_ / name).string(), bgr))
    throw inputError((tmp_ / name).string(), 0, "cannot write PNG");
}

void FrameSequence::finish() {
  fs::remove_all(final_);
  fs::rename(tmp_, final_);
  noteRunOutput(final_);
  finished_ = true;
}

cv::Mat sideBySide(const cv::Mat& left, const cv::Mat& right) {
  cv::Mat r = right;
  if (right.rows != left.rows) {
    const int w = std::max(1, int(std::lround(double(right.cols) * left.rows / right.rows)));
    cv::resize(right, r, {w, left.rows}, 0, 0, cv::INTER_AREA);
  }
  cv::Mat out;
  cv::hconcat(left, r, out);
  return out;
}

}  // namespace endoguide
