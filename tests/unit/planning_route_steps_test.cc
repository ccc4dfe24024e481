// Turn by turn on the real tree: the branches to take in order, each roll
// brings its opening to 12 o'clock, and the steps do not depend on how the
// tree is turned about its trachea when the start camera turns with it.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "model/anatomy/branch_table.h"
#include "model/anatomy/phantoms.h"
#include "planning/route_steps.h"

namespace endoguide {
namespace {

const CenterlineGraph& realTree() {
  static const CenterlineGraph g = readBranchTable(builtinTreePath());
  return g;
}

// A camera on the trachea's centerline 30 mm above the carina, looking down it.
Camera startCamera(const CenterlineGraph& g) {
  const Branch& t = g.branches[0];
  std::size_t i = t.points.size() - 1;
  while (i > 0 && (t.points[i] - t.points.back()).norm() < 30) --i;
  const Eigen::Vector3d down = (t.points[i + 1] - t.points[i]).normalized();
  return lookAt(t.points[i], t.points[i] + down, defaultUp(down), 90);
}

double clockOf(const Camera& c, const Eigen::Vector3d& p) {
  const Eigen::Vector3d v = c.worldFromCamera.inverse() * p;
  double deg = std::atan2(v.y(), v.x()) * 180 / M_PI;
  return deg < 0 ? deg + 360 : deg;
}

TEST(RouteSteps, TheBranchesToTakeInOrderEachRolledToTwelve) {
  const CenterlineGraph& g = realTree();
  const AirwayLabels l = labelAirway(g);
  const int rb6 = l.find("RB6");
  ASSERT_GE(rb6, 0);
  const Route route = routeToBranch(g, rb6);
  const std::vector<RouteStep> steps = routeSteps(g, l, route, startCamera(g));
  ASSERT_EQ(steps.size(), route.branches.size() - 1);
  EXPECT_EQ(steps.front().take, "RMB");
  EXPECT_EQ(steps.front().other, "LMB");
  EXPECT_EQ(steps.back().take, "RB6");
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const RouteStep& s = steps[i];
    if (i) EXPECT_GT(s.pastCarinaMm, steps[i - 1].pastCarinaMm);
    EXPECT_GT(s.rollDeg, -180);
    EXPECT_LE(s.rollDeg, 180);
    EXPECT_GE(s.flexDeg, 0);
    EXPECT_LT(s.flexDeg, 120);
    // After the roll the opening is at the top of the image.
    const Branch& b = g.branches[route.branches[i + 1]];
    const Eigen::Vector3d opening = b.points.front() + std::min(10.0, 0.5 * b.length()) *
                                                           (b.points[1] - b.points[0]).normalized();
    const double top = clockOf(s.rolled, opening);
    EXPECT_LT(std::min(top, 360 - top), 25) << s.take;
  }
  EXPECT_NEAR(steps.front().pastCarinaMm, 0, 1e-6);
}

TEST(RouteSteps, TheSameWhenTreeAndStartTurnTogether) {
  const CenterlineGraph& g = realTree();
  const AirwayLabels l = labelAirway(g);
  const Route route = routeToBranch(g, l.find("LB6"));
  const std::vector<RouteStep> a = routeSteps(g, l, route, startCamera(g));
  const Eigen::Vector3d axis =
      (g.branches[0].points.back() - g.branches[0].points.front()).normalized();
  const Eigen::Isometry3d turn(Eigen::AngleAxisd(1.1, axis));
  CenterlineGraph h = g;
  for (Branch& b : h.branches)
    for (auto& p : b.points) p = turn * p;
  Route r2 = route;
  for (auto& p : r2.points) p = turn * p;
  Camera c2 = startCamera(g);
  c2.worldFromCamera = turn * c2.worldFromCamera;
  const std::vector<RouteStep> b = routeSteps(h, labelAirway(h), r2, c2);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].take, b[i].take);
    EXPECT_NEAR(a[i].rollDeg, b[i].rollDeg, 1e-6);
    EXPECT_NEAR(a[i].flexDeg, b[i].flexDeg, 1e-6);
  }
}

}  // namespace
}  // namespace endoguide
