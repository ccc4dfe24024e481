#include "render/video.h"

#include <png.h>
#include <unistd.h>
#include <zlib.h>

#include <cstdio>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <string_view>
#include <system_error>
#include <vector>

#include "model/base/atomic_file.h"
#include "model/base/check.h"
#include "model/base/error.h"
#include "model/base/resource_limits.h"

namespace endoguide {

namespace fs = std::filesystem;

namespace {

// An 8-bit grey, BGR or BGRA image as PNG bytes, through libpng: OpenCV's
// imgcodecs linked 139 more shared libraries (GDAL, libheif, ...) into every
// run, ~0.1 s of dynamic loading before main (issue 17). Deterministic: no
// time chunk, fixed filter and zlib level.
std::string encodePng(const cv::Mat& image, const fs::path& path) {
  CHECK(image.depth() == CV_8U &&
        (image.channels() == 1 || image.channels() == 3 || image.channels() == 4));
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  std::string bytes;
  if (!info || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw inputError(path.string(), 0, "cannot encode PNG");
  }
  png_set_write_fn(
      png, &bytes,
      [](png_structp p, png_bytep data, png_size_t n) {
        static_cast<std::string*>(png_get_io_ptr(p))->append(reinterpret_cast<char*>(data), n);
      },
      nullptr);
  const int type = image.channels() == 1   ? PNG_COLOR_TYPE_GRAY
                   : image.channels() == 3 ? PNG_COLOR_TYPE_RGB
                                           : PNG_COLOR_TYPE_RGB_ALPHA;
  png_set_IHDR(png, info, png_uint_32(image.cols), png_uint_32(image.rows), 8, type,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_SUB);  // cheap, good on renders
  // zlib level 1, run-length matches only: half the CPU of level 3 for +4-9 % bytes
  // (bench_render BM_WritePngRealTree: 512 x 512 14-18 -> 7 ms, 1280 x 720 41-52 -> 19-22 ms a
  // frame, more than drawing one): image sequences are written as fast as they are drawn.
  png_set_compression_level(png, 1);
  png_set_compression_strategy(png, Z_RLE);
  png_write_info(png, info);
  if (image.channels() > 1) png_set_bgr(png);  // OpenCV's channel order
  for (int r = 0; r < image.rows; ++r) png_write_row(png, image.ptr<png_byte>(r));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return bytes;
}

}  // namespace

void writePng(const fs::path& path, const cv::Mat& image) {
  writeBytesAtomically(path, encodePng(image, path));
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
  const std::string bytes = encodePng(bgr, tmp_ / name);
  std::ofstream out(tmp_ / name, std::ios::binary);
  if (!out.write(bytes.data(), std::streamsize(bytes.size())) || !out.flush())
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
