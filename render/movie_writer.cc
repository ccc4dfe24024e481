#include "render/movie_writer.h"

#include <new>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <system_error>

#include "model/base/atomic_file.h"
#include "model/base/check.h"
#include "model/base/error.h"
#include "model/base/resource_limits.h"
#include "render/movie/movie_encoder.h"

namespace endoguide {

namespace fs = std::filesystem;

namespace {

// A new encoder of libendoguide_movie.so, loaded with the first one.
std::unique_ptr<MovieEncoder> newEncoder() {
  using Factory = MovieEncoder* (*)();
  static const Factory factory =
      reinterpret_cast<Factory>(moduleSymbol(kMovieModule, kMovieFactory));
  std::unique_ptr<MovieEncoder> encoder(factory());
  if (!encoder) throw std::bad_alloc();
  return encoder;
}

}  // namespace

MovieWriter::MovieWriter(const fs::path& path, cv::Size size, double fps)
    : path_(path), size_(size) {
  CHECK(size.width > 0 && size.height > 0 && fps > 0 && fps <= 240);
  const fs::path parent = path.has_parent_path() ? path.parent_path() : fs::path(".");
  if (!fs::is_directory(parent))
    throw inputError(path.string(), 0, "output directory does not exist");
  av_ = newEncoder();
  removeStaleTemps(parent);
  tmp_ = atomicTempPath(path);
  padded_ = {size.width + size.width % 2, size.height + size.height % 2};
  const ModuleError error = av_->open(tmp_.string(), padded_.width, padded_.height, fps);
  encoder_ = av_->encoder();
  throwModuleError(error, path_.string());
}

MovieWriter::~MovieWriter() {
  if (finished_) return;
  av_.reset();
  std::error_code ignored;
  if (!tmp_.empty()) fs::remove(tmp_, ignored);
}

void MovieWriter::write(const cv::Mat& bgr) {
  checkLimit(path_.string(), "movie frames", frames_ + 1, kMaxMovieFrames);
  CHECK(!finished_ && bgr.size() == size_ && bgr.type() == CV_8UC3);
  cv::Mat padded = bgr;
  if (padded_ != size_)
    cv::copyMakeBorder(bgr, padded, 0, padded_.height - size_.height, 0,
                       padded_.width - size_.width, cv::BORDER_REPLICATE);
  if (!padded.isContinuous()) padded = padded.clone();
  throwModuleError(av_->write(padded.data, int(padded.step[0])), path_.string());
  ++frames_;
}

void MovieWriter::finish() {
  CHECK(!finished_);
  throwModuleError(av_->finish(), path_.string());
  av_.reset();
  fs::rename(tmp_, path_);
  noteRunOutput(path_);
  finished_ = true;
}

}  // namespace endoguide
