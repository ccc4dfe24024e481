#include "render/fxaa.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <opencv2/imgproc.hpp>
#include <system_error>
#include <thread>
#include <vector>

#include "model/base/check.h"
#include "model/base/parallel_tasks.h"

namespace endoguide {

namespace {

// Luma of a BGR(A) tap (0..255 a channel; RGB(A) if kBlue is 2) in 0..1.
template <int kBlue>
float luma(const float* bgr) {
  return (0.114f * bgr[kBlue] + 0.587f * bgr[1] + 0.299f * bgr[2 - kBlue]) / 255;
}

// Adds the bilinear tap at pixel position (x, y) (pixel centres at integers; x, y within 16 of
// the picture), edges clamped, to `sum`: the 4 channels in 1/65536 of a level (8-bit weights, as
// llvmpipe's filtering of 8-bit textures).
void addTap(const cv::Mat& bgra, float x, float y, int* sum) {
  const int w = bgra.cols, h = bgra.rows;
  const int fx = int((x + 16) * 256), fy = int((y + 16) * 256);  // floor: positive
  const int ix = (fx >> 8) - 16, iy = (fy >> 8) - 16, wx = fx & 255, wy = fy & 255;
  const int x0 = std::clamp(ix, 0, w - 1), x1 = std::clamp(ix + 1, 0, w - 1);
  const int y0 = std::clamp(iy, 0, h - 1), y1 = std::clamp(iy + 1, 0, h - 1);
  const std::uint8_t *r0 = bgra.ptr<std::uint8_t>(y0), *r1 = bgra.ptr<std::uint8_t>(y1);
  const std::uint8_t *p00 = r0 + 4 * x0, *p01 = r0 + 4 * x1, *p10 = r1 + 4 * x0, *p11 = r1 + 4 * x1;
  for (int c = 0; c < 4; ++c) {
    const int top = 256 * p00[c] + wx * (p01[c] - p00[c]),
              bottom = 256 * p10[c] + wx * (p11[c] - p10[c]);
    sum[c] += 256 * top + wy * (bottom - top);
  }
}

// Rows [y0, y1) of `bgr` (a copy of `bgra`'s colour; `bgra` RGBA if kBlue is 2) filtered,
// `padded` the luma with its border, `edge` room for a row's flags. Allocates nothing (cannot
// throw on the second thread).
template <int kBlue>
void filterRows(const cv::Mat& bgra, const cv::Mat& padded, cv::Mat& bgr, int y0, int y1,
                std::uint8_t* edge) {
  const int w = bgra.cols;
  for (int y = y0; y < y1; ++y) {
    // Row y + 1 is "north" (OpenGL's y up); the padded rows are one further down.
    const std::uint8_t *n = padded.ptr<std::uint8_t>(y + 2) + 1,
                       *m = padded.ptr<std::uint8_t>(y + 1) + 1,
                       *s = padded.ptr<std::uint8_t>(y) + 1;
    // Not flat: the range of the pixel's and its diagonal neighbours' luma at least
    // max(0.05, 0.125 hi); in levels, 8 range >= max(102, hi). Branch free (vectorized).
    unsigned any = 0;
    for (int x = 0; x < w; ++x) {
      const std::uint8_t lo =
          std::min(m[x], std::min(std::min(n[x - 1], n[x + 1]), std::min(s[x - 1], s[x + 1])));
      const std::uint8_t hi =
          std::max(m[x], std::max(std::max(n[x - 1], n[x + 1]), std::max(s[x - 1], s[x + 1])));
      const int range8 = 8 * (hi - lo);
      edge[x] = std::uint8_t(range8 >= 102 && range8 >= hi);
      any |= edge[x];
    }
    if (!any) continue;
    std::uint8_t* out = bgr.ptr<std::uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      if (x % 8 == 0 && x + 8 <= w) {  // eight flat pixels at once
        std::uint64_t eight = 0;
        std::memcpy(&eight, &edge[x], 8);
        if (eight == 0) {
          x += 7;
          continue;
        }
      }
      if (!edge[x]) continue;
      const float nw = n[x - 1] / 255.f, ne = n[x + 1] / 255.f, sw = s[x - 1] / 255.f,
                  se = s[x + 1] / 255.f, lm = m[x] / 255.f;
      const float lo = std::min(lm, std::min(std::min(nw, ne), std::min(sw, se)));
      const float hi = std::max(lm, std::max(std::max(nw, ne), std::max(sw, se)));
      float dx = (sw + se) - (nw + ne), dy = (nw + sw) - (ne + se);
      const float reduce = std::max(0.03125f * (nw + ne + sw + se), 1.0f / 128);
      const float scale = 1 / (std::min(std::abs(dx), std::abs(dy)) + reduce);
      dx = std::clamp(dx * scale, -8.0f, 8.0f), dy = std::clamp(dy * scale, -8.0f, 8.0f);
      int inner[4] = {0, 0, 0, 0}, outer[4] = {0, 0, 0, 0};
      addTap(bgra, x + dx * (1.0f / 3 - 0.5f), y + dy * (1.0f / 3 - 0.5f), inner);
      addTap(bgra, x + dx * (2.0f / 3 - 0.5f), y + dy * (2.0f / 3 - 0.5f), inner);
      addTap(bgra, x - 0.5f * dx, y - 0.5f * dy, outer);
      addTap(bgra, x + 0.5f * dx, y + 0.5f * dy, outer);
      float a[4], b[4];  // the two inner taps' mean, the four's (levels)
      for (int c = 0; c < 4; ++c) {
        a[c] = float(inner[c]) * (0.5f / 65536);
        b[c] = float(inner[c] + outer[c]) * (0.25f / 65536);
      }
      const float lb = luma<kBlue>(b);
      const float* pick = lb < lo || lb > hi ? a : b;
      for (int c = 0; c < 3; ++c)  // BGR out
        out[3 * x + c] =
            std::uint8_t(std::clamp(pick[c == 1 ? 1 : c ^ kBlue], 0.0f, 255.0f) + 0.5f);
    }
  }
}

}  // namespace

namespace {

template <int kBlue>
void fxaaToBgr(const cv::Mat& bgra, cv::Mat& bgr) {
  CHECK(bgra.type() == CV_8UC4);
  cv::cvtColor(bgra, bgr, kBlue ? cv::COLOR_RGBA2BGR : cv::COLOR_BGRA2BGR);
  const int w = bgra.cols, h = bgra.rows;
  if (w == 0 || h == 0) return;
  // 8-bit luma (0.299 R + 0.587 G + 0.114 B), one pixel of clamped border round it.
  cv::Mat gray, padded;
  cv::cvtColor(bgra, gray, kBlue ? cv::COLOR_RGBA2GRAY : cv::COLOR_BGRA2GRAY);
  cv::copyMakeBorder(gray, padded, 1, 1, 1, 1, cv::BORDER_REPLICATE);
  // The top half on a second thread where the process may use two (--threads), for pictures
  // of 256 x 256 and more (the thread costs ~0.05 ms). The filter runs while llvmpipe's threads
  // idle: half its time off the frame. Each output pixel depends on the input only: the same
  // bytes either way.
  const int half = h / 2;
  // Declared before `top`: the thread reads it until `top` joins it.
  std::vector<std::uint8_t> edges(2 * std::size_t(w));
  struct Joined {  // joined however this function is left
    std::thread thread;
    ~Joined() {
      if (thread.joinable()) thread.join();
    }
  } top;
  if (workerCount(0) >= 2 && std::int64_t(w) * h >= 256 * 256) {
    try {
      top.thread = std::thread([&] { filterRows<kBlue>(bgra, padded, bgr, half, h, &edges[w]); });
    } catch (const std::system_error&) {  // no thread to be had: all rows here
    }
  }
  filterRows<kBlue>(bgra, padded, bgr, 0, top.thread.joinable() ? half : h, edges.data());
}

}  // namespace

void fxaaBgraToBgr(const cv::Mat& bgra, cv::Mat& bgr) {
  fxaaToBgr<0>(bgra, bgr);
}

void fxaaRgbaToBgr(const cv::Mat& rgba, cv::Mat& bgr) {
  fxaaToBgr<2>(rgba, bgr);
}

}  // namespace endoguide
