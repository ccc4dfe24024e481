#include "render/opening_labels.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace endoguide {

std::vector<OpeningLabel> visibleOpenings(const CenterlineGraph& graph, const AirwayLabels& labels,
                                          const Camera& camera, const cv::Mat& depth,
                                          double minRadiusPx, int maxGeneration) {
  std::vector<OpeningLabel> out;
  if (depth.empty()) return out;
  const int w = depth.cols, h = depth.rows;
  const Eigen::Isometry3d cameraFromWorld = camera.worldFromCamera.inverse();
  const double focal = 0.5 * h / tanHalfExtents(camera, w, h).y();  // perspective: pixels / tan
  for (int b = 0; b < int(graph.branches.size()) && b < int(labels.branches.size()); ++b) {
    const std::string& name = labels.branches[b].name;
    const Branch& br = graph.branches[b];
    // The root (trachea) opens to nothing the views show: no opening.
    if (name.empty() || br.parent < 0 || br.points.size() < 2 || br.generation > maxGeneration)
      continue;
    // The opening's centre: clear of the ridge it leaves the parent at (about
    // the parent's radius past the branch point; at most half the branch).
    const double parentRadius = graph.branches[br.parent].radii.back();
    const double into = std::min(std::max(2.0, 1.2 * parentRadius), br.length() / 2);
    const Eigen::Vector3d p = br.points.front() + into * br.direction();
    const Eigen::Vector3d c = cameraFromWorld * p;
    const bool ortho = camera.orthoHeight > 0;
    if (!ortho && c.z() <= camera.nearMm) continue;
    const auto px = projectToPixel(camera, w, h, p);
    if (!px || px->x() < 0 || px->y() < 0 || px->x() >= w || px->y() >= h) continue;
    const double radiusPx =
        ortho ? h * br.radii.front() / camera.orthoHeight : focal * br.radii.front() / c.z();
    if (radiusPx < minRadiusPx) continue;
    // Visible: the wall drawn at that pixel lies beyond the opening's centre.
    const float drawn = depth.at<float>(int(px->y()), int(px->x()));
    if (!(drawn > c.z() - 0.5)) continue;
    out.push_back({b, name, *px, c.z()});
  }
  std::sort(out.begin(), out.end(), [](const OpeningLabel& a, const OpeningLabel& b) {
    return a.depthMm < b.depthMm || (a.depthMm == b.depthMm && a.branch < b.branch);
  });
  return out;
}

void drawOpeningLabels(cv::Mat& bgr, const std::vector<OpeningLabel>& labels) {
  const double scale = std::max(0.35, bgr.rows / 900.0);
  const int thick = std::max(1, int(std::lround(bgr.rows / 400.0)));
  std::vector<cv::Rect> taken;
  for (const OpeningLabel& l : labels) {  // nearest first: it wins a place
    int base = 0;
    const cv::Size size = cv::getTextSize(l.name, cv::FONT_HERSHEY_SIMPLEX, scale, thick, &base);
    const cv::Point at(int(std::lround(l.pixel.x() - size.width / 2.0)),
                       int(std::lround(l.pixel.y() + size.height / 2.0)));
    const cv::Rect box(at.x - 2, at.y - size.height - 2, size.width + 4, size.height + base + 4);
    if (std::any_of(taken.begin(), taken.end(),
                    [&](const cv::Rect& r) { return (r & box).area() > 0; }))
      continue;
    taken.push_back(box);
    cv::putText(bgr, l.name, at, cv::FONT_HERSHEY_SIMPLEX, scale, {0, 0, 0}, thick + 2,
                cv::LINE_AA);
    cv::putText(bgr, l.name, at, cv::FONT_HERSHEY_SIMPLEX, scale, {255, 255, 255}, thick,
                cv::LINE_AA);
  }
}

}  // namespace endoguide
