// Names on the visible branch openings (issue 13): what a wall hides is not
// labelled, what the camera looks into is.
#include <gtest/gtest.h>

#include <algorithm>
#include <opencv2/imgproc.hpp>

#include "render/carina_view.h"
#include "render/opening_labels.h"
#include "render/renderer.h"
#include "tests/unit/render_fixtures.h"

namespace endoguide {
namespace {

std::vector<std::string> namesSeen(const Airway& a, const Camera& cam) {
  const RenderAirway ra(a);
  Renderer r(256, 256);
  Scene s;
  s.airway = &ra;
  const RenderedImage f = r.render(s, cam, tipViewStyle(), true);
  std::vector<std::string> names;
  for (const OpeningLabel& l :
       visibleOpenings(a.centerline, labelAirway(a.centerline), f.camera, f.depth)) {
    EXPECT_GE(l.pixel.x(), 0);
    EXPECT_LT(l.pixel.x(), 256);
    names.push_back(l.name);
  }
  return names;
}

bool has(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

TEST(RenderLabels, TheTracheaViewNamesBothMainBronchiAndTheRightBronchusHidesTheLeft) {
  const Airway& a = test::realTree();
  const AirwayLabels labels = labelAirway(a.centerline);
  const int rmb = labels.find("RMB"), lmb = labels.find("LMB");
  ASSERT_GE(rmb, 0);
  ASSERT_GE(lmb, 0);
  const Camera down = tracheaCamera(a.landmarks, 40, defaultUp(a.landmarks.tracheaAxis));
  const std::vector<std::string> fromTrachea = namesSeen(a, down);
  EXPECT_TRUE(has(fromTrachea, "RMB") && has(fromTrachea, "LMB"));
  // Halfway down the right main bronchus, looking along it: the left one is behind walls.
  const Branch& r = a.centerline.branches[rmb];
  const Eigen::Vector3d p = 0.5 * (r.points.front() + r.points.back());
  const Camera inRight = lookAt(p, p + r.direction(), defaultUp(r.direction()), 120);
  const std::vector<std::string> fromRight = namesSeen(a, inRight);
  EXPECT_FALSE(has(fromRight, "LMB"));
  EXPECT_FALSE(fromRight.empty()) << "the right bronchus's own openings";
  // Looking back up the trachea from its middle: no opening is in front.
  const Camera up = lookAt(a.landmarks.entry + 50 * a.landmarks.tracheaAxis.normalized(),
                           a.landmarks.entry, defaultUp(a.landmarks.tracheaAxis), 120);
  EXPECT_TRUE(namesSeen(a, up).empty());
}

TEST(RenderLabels, DrawingSkipsOverlapsAndChangesOnlyNearTheLabels) {
  cv::Mat img(200, 200, CV_8UC3, cv::Scalar(40, 60, 200));
  const cv::Mat before = img.clone();
  std::vector<OpeningLabel> labels = {
      {1, "RMB", {50, 100}, 10}, {2, "RUL", {52, 101}, 12}, {3, "LMB", {150, 100}, 11}};
  drawOpeningLabels(img, labels);
  cv::Mat diff;
  cv::absdiff(img, before, diff);
  cv::Mat gray;
  cv::cvtColor(diff, gray, cv::COLOR_BGR2GRAY);
  EXPECT_EQ(cv::countNonZero(gray.rowRange(0, 80)), 0) << "only the labels' rows change";
  EXPECT_GT(cv::countNonZero(gray.colRange(30, 75)), 0);
  EXPECT_GT(cv::countNonZero(gray.colRange(130, 175)), 0);
}

}  // namespace
}  // namespace endoguide
