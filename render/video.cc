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

MovieWriter::MovieWriter(const fs::path& path, cv::Size size, double fps)
    : path_(path), size_(size) {
  const fs::path parent = path.has_parent_path() ? path.parent_path() : fs::path(".");
  if (!fs::is_directory(parent))
    throw inputError(path.string(), 0, "output directory does not exist");
  removeStaleTemps(parent);
  tmp_ = parent / ("." + path.stem().string() + ".tmp" + std::to_string(getpid()) + ".mp4");
  padded_ = {size.width + size.width % 2, size.height + size.height % 2};
  for (const char* tag : {"avc1", "H264"}) {
    const int code = cv::VideoWriter::fourcc(tag[0], tag[1], tag[2], tag[3]);
    if (writer_.open(tmp_.string(), cv::CAP_FFMPEG, code, fps, padded_, true)) {
      fourcc_ = tag;
      return;
    }
  }
  std::error_code ignored;
  fs::remove(tmp_, ignored);
  throw std::runtime_error("no H.264 encoder: OpenCV's FFmpeg backend could not open " +
                           path.string());
}

MovieWriter::~MovieWriter() {
  if (finished_) return;
  writer_.release();
  std::error_code ignored;
  fs::remove(tmp_, ignored);
}

void MovieWriter::write(const cv::Mat& bgr) {
  checkLimit(path_.string(), "movie frames", frames_ + 1, kMaxMovieFrames);
  CV_Assert(bgr.size() == size_ && bgr.type() == CV_8UC3);
  if (padded_ == size_) {
    writer_.write(bgr);
  } else {
    cv::Mat p;
    cv::copyMakeBorder(bgr, p, 0, padded_.height - size_.height, 0, padded_.width - size_.width,
                       cv::BORDER_REPLICATE);
    writer_.write(p);
  }
  ++frames_;
}

void MovieWriter::finish() {
  writer_.release();
  if (!fs::exists(tmp_)) throw std::runtime_error(path_.string() + ": the encoder wrote no file");
  fs::rename(tmp_, path_);
  noteRunOutput(path_);
  finished_ = true;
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
