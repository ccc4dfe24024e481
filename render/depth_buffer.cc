#include "render/depth_buffer.h"

#include <limits>

#include "model/base/check.h"

namespace endoguide {

float linearDepthMm(float d, double n, double f, bool orthographic) {
  if (d >= 1.0f) return std::numeric_limits<float>::infinity();
  const double w = d;
  return float(orthographic ? n + w * (f - n) : 2 * n * f / (f + n - (2 * w - 1) * (f - n)));
}

void linearizeDepth(cv::Mat& depth, double nearMm, double farMm, bool orthographic) {
  CHECK(depth.type() == CV_32F);
  for (int y = 0; y < depth.rows; ++y) {
    float* row = depth.ptr<float>(y);
    for (int x = 0; x < depth.cols; ++x)
      row[x] = linearDepthMm(row[x], nearMm, farMm, orthographic);
  }
}

}  // namespace endoguide
