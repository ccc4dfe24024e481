#include "render/carina_view.h"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

namespace endoguide {

double wrapRoll(double deg) {
  double r = std::fmod(deg, 180.0);
  if (r <= -90) r += 180;
  if (r > 90) r -= 180;
  return r;
}

double rollToHorizontal(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  // Rolling the camera by r turns the picture by r counter-clockwise; a line
  // at angle phi (counter-clockwise from the image's right, rows down) becomes horizontal at r =
  // -phi.
  const Eigen::Vector2d d = b - a;
  const double phi = std::atan2(-d.y(), d.x()) * 180 / M_PI;
  return wrapRoll(-phi);
}

std::optional<CarinaOpenings> geometricCarinaRoll(const Airway& airway, const Camera& camera,
                                                  int width, int height) {
  const Landmarks& lm = airway.landmarks;
  if (!lm.hasCarina) return std::nullopt;
  CarinaOpenings out;
  for (int i = 0; i < 2; ++i) {
    const Branch& b = airway.centerline.branches[lm.mainBronchi[i]];
    const double skip = b.radii.front(), len = b.length();
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    int n = 0;
    // Walk the polyline by arc length, sampling every 1 mm past the first radius.
    double s0 = 0;
    for (std::size_t k = 1; k < b.points.size(); ++k) {
      const Eigen::Vector3d a = b.points[k - 1], c = b.points[k];
      const double seg = (c - a).norm();
      for (double s = std::ceil(std::max(s0, skip)); s <= std::min(s0 + seg, len); s += 1.0) {
        const auto px = projectToPixel(camera, width, height, a + (c - a) * ((s - s0) / seg));
        if (px) sum += *px, ++n;
      }
      s0 += seg;
    }
    if (n == 0) return std::nullopt;
    out.centers[i] = sum / n;
  }
  out.rollDeg = rollToHorizontal(out.centers[0], out.centers[1]);
  return out;
}

std::optional<CarinaOpenings> imageCarinaRoll(const cv::Mat& depth) {
  CV_Assert(depth.type() == CV_32F);
  std::vector<float> finite;
  finite.reserve(depth.total());
  for (int y = 0; y < depth.rows; ++y)
    for (int x = 0; x < depth.cols; ++x)
      if (std::isfinite(depth.at<float>(y, x))) finite.push_back(depth.at<float>(y, x));
  if (finite.empty()) return std::nullopt;
  std::sort(finite.begin(), finite.end());
  const double minArea = 0.002 * double(depth.total());
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_ELLIPSE, {3, 3});
  // Thresholds from the median depth outward, in 1% quantile steps.
  for (int q = 50; q < 100; ++q) {
    const float t = finite[std::min(finite.size() - 1, finite.size() * q / 100)];
    cv::Mat mask = depth > t;  // +inf compares greater: nothing hit counts as far
    cv::morphologyEx(mask, mask, cv::MORPH_OPEN, kernel);
    cv::Mat labels, stats, centroids;
    const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
    std::vector<int> big;
    for (int i = 1; i < n; ++i)
      if (stats.at<int>(i, cv::CC_STAT_AREA) >= minArea) big.push_back(i);
    if (big.size() != 2) continue;
    CarinaOpenings out;
    for (int k = 0; k < 2; ++k)
      out.centers[k] = {centroids.at<double>(big[k], 0) + 0.5,
                        centroids.at<double>(big[k], 1) + 0.5};
    out.rollDeg = rollToHorizontal(out.centers[0], out.centers[1]);
    return out;
  }
  return std::nullopt;
}

Camera tracheaCamera(const Landmarks& landmarks, double backMm, const Eigen::Vector3d& up,
                     double fovDeg) {
  const Eigen::Vector3d eye = landmarks.carinaRidge - backMm * landmarks.tracheaAxis;
  return lookAt(eye, eye + landmarks.tracheaAxis, up, fovDeg);
}

int rightMainBronchus(const Landmarks& landmarks) {
  return landmarks.mainBronchusDirection[0].x() <= landmarks.mainBronchusDirection[1].x() ? 0 : 1;
}

void drawCarinaOverlay(cv::Mat& bgr, const std::optional<CarinaOpenings>& openings,
                       const std::string& caption, double lineColumn,
                       const std::array<std::string, 2>& labels) {
  const int w = bgr.cols, h = bgr.rows;
  const int thick = std::max(1, w / 256);
  const int x = lineColumn >= 0 && lineColumn < w ? int(std::lround(lineColumn)) : w / 2;
  cv::line(bgr, {x, 0}, {x, h - 1}, {0, 255, 255}, thick, cv::LINE_AA);
  const double scale = std::max(0.4, w / 900.0);
  if (openings)
    for (int i = 0; i < 2; ++i) {
      const cv::Point c(int(std::lround(openings->centers[i].x())),
                        int(std::lround(openings->centers[i].y())));
      cv::circle(bgr, c, 3 * thick, {255, 255, 0}, thick, cv::LINE_AA);
      if (labels[i].empty()) continue;
      const double big = 2 * scale;
      const cv::Size size =
          cv::getTextSize(labels[i], cv::FONT_HERSHEY_SIMPLEX, big, 2 * thick, nullptr);
      const cv::Point at(c.x - size.width / 2, c.y - 4 * thick);
      cv::putText(bgr, labels[i], at, cv::FONT_HERSHEY_SIMPLEX, big, {0, 0, 0}, 4 * thick,
                  cv::LINE_AA);
      cv::putText(bgr, labels[i], at, cv::FONT_HERSHEY_SIMPLEX, big, {255, 255, 0}, 2 * thick,
                  cv::LINE_AA);
    }
  int base = 0;
  const cv::Size size = cv::getTextSize(caption, cv::FONT_HERSHEY_SIMPLEX, scale, thick, &base);
  cv::rectangle(bgr, {8, 8}, {16 + size.width, 16 + size.height + base}, {0, 0, 0}, cv::FILLED);
  cv::putText(bgr, caption, {12, 12 + size.height}, cv::FONT_HERSHEY_SIMPLEX, scale,
              {255, 255, 255}, thick, cv::LINE_AA);
}

}  // namespace endoguide
