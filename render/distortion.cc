#include "render/distortion.h"

#include <cmath>
#include <opencv2/imgproc.hpp>

namespace endoguide {

cv::Mat applyDistortion(const cv::Mat& pinhole, const Camera& camera, bool nearest) {
  const int w = pinhole.cols, h = pinhole.rows;
  const double k = std::clamp(camera.distortion, 0.0, 1.0);
  const double thetaMax = 0.5 * camera.fovDeg * M_PI / 180, t = std::tan(thetaMax);
  const double cx = 0.5 * w, cy = 0.5 * h, halfDiag = 0.5 * std::hypot(w, h);
  cv::Mat mapX(h, w, CV_32F), mapY(h, w, CV_32F);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double dx = x + 0.5 - cx, dy = y + 0.5 - cy, rho = std::hypot(dx, dy) / halfDiag;
      double s = (1 - k) + k * thetaMax / t;  // the ratio's limit at the centre
      if (rho > 1e-9) {
        const double theta = (1 - k) * std::atan(rho * t) + k * rho * thetaMax;
        s = std::tan(std::min(theta, 0.499 * M_PI)) / t / rho;
      }
      mapX.at<float>(y, x) = float(cx + dx * s - 0.5);
      mapY.at<float>(y, x) = float(cy + dy * s - 0.5);
    }
  cv::Mat out;
  cv::remap(pinhole, out, mapX, mapY, nearest ? cv::INTER_NEAREST : cv::INTER_LINEAR,
            cv::BORDER_CONSTANT, cv::Scalar::all(0));
  return out;
}

}  // namespace endoguide
