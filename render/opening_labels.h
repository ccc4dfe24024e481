#pragma once
// Names on the branch openings a view shows (issue 13): each named branch
// (model/anatomy/airway_labels) whose opening's centre (on its centerline,
// past the ridge where it leaves its parent) is in the picture and not
// hidden behind a wall is labelled there. The trachea has no opening.
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "model/anatomy/airway_labels.h"
#include "model/anatomy/centerline.h"
#include "render/camera.h"

namespace endoguide {

struct OpeningLabel {
  int branch = -1;        // branch index
  std::string name;       // "RMB", "RB1", ...
  Eigen::Vector2d pixel;  // the opening's centre in the picture (column, row), pixels
  double depthMm = 0;     // along the view axis, mm
};

// The visible named openings, nearest first. `depth` (CV_32F, mm along the
// view axis, +inf where nothing was drawn: RenderedImage::depth) decides
// what a wall hides; openings smaller than `minRadiusPx` on screen are left
// out (a name per pixel helps no one), and so are branches deeper than
// `maxGeneration` (overviews through a translucent wall, which hides nothing).
// `camera` is the camera drawn with (RenderedImage::camera).
std::vector<OpeningLabel> visibleOpenings(const CenterlineGraph& graph, const AirwayLabels& labels,
                                          const Camera& camera, const cv::Mat& depth,
                                          double minRadiusPx = 4, int maxGeneration = 1000);

// Draws the names centred on their openings (white on a dark outline),
// nearest last so that it stays readable; a label overlapping one already
// drawn is skipped.
void drawOpeningLabels(cv::Mat& bgr, const std::vector<OpeningLabel>& labels);

}  // namespace endoguide
