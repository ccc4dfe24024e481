// The convex hulls experiment kcp draws each scan as (Figures 2.5-2.7):
// checked against the definition by brute force on random point sets.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "planning/experiment_kcp.h"

namespace endoguide {
namespace {

double cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

// p lies inside or on a counter-clockwise convex polygon.
bool insideOrOn(const std::vector<Eigen::Vector2d>& hull, const Eigen::Vector2d& p) {
  for (std::size_t i = 0; i < hull.size(); ++i)
    if (cross(hull[i], hull[(i + 1) % hull.size()], p) < -1e-9) return false;
  return true;
}

TEST(ConvexHull, ContainsEveryPointIsConvexCounterClockwiseAndUsesInputPoints) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    std::uniform_int_distribution<int> count(3, 300);
    std::normal_distribution<double> g(0, 10);
    std::vector<Eigen::Vector2d> pts(count(rng));
    for (auto& p : pts) p = {std::round(g(rng)), g(rng)};  // ties in x on purpose
    const std::vector<Eigen::Vector2d> hull = convexHull(pts);
    ASSERT_GE(hull.size(), 3u);
    for (std::size_t i = 0; i < hull.size(); ++i) {
      EXPECT_GT(cross(hull[i], hull[(i + 1) % hull.size()], hull[(i + 2) % hull.size()]), 0)
          << "not strictly convex and counter-clockwise at " << i;
      EXPECT_NE(std::find(pts.begin(), pts.end(), hull[i]), pts.end());
    }
    for (const auto& p : pts) EXPECT_TRUE(insideOrOn(hull, p));
    // Every extreme point in 64 directions is a hull vertex.
    for (int d = 0; d < 64; ++d) {
      const Eigen::Vector2d u(std::cos(d * 0.098), std::sin(d * 0.098));
      const auto far = std::max_element(pts.begin(), pts.end(), [&](const auto& a, const auto& b) {
        return a.dot(u) < b.dot(u);
      });
      const double best = far->dot(u);
      bool found = false;
      for (const auto& h : hull) found = found || std::abs(h.dot(u) - best) < 1e-9;
      EXPECT_TRUE(found);
    }
  }
}

TEST(ConvexHull, SameHullForAnyOrderAndDegenerateInputs) {
  std::mt19937 rng(3);
  std::vector<Eigen::Vector2d> pts;
  std::uniform_real_distribution<double> u(-5, 5);
  for (int i = 0; i < 100; ++i) pts.emplace_back(u(rng), u(rng));
  const auto a = convexHull(pts);
  std::shuffle(pts.begin(), pts.end(), rng);
  EXPECT_EQ(convexHull(pts), a);
  // Collinear points: the two ends only; one point (repeated): itself.
  EXPECT_EQ(convexHull({{0, 0}, {1, 1}, {2, 2}, {3, 3}}).size(), 2u);
  EXPECT_EQ(convexHull({{1, 2}, {1, 2}, {1, 2}}).size(), 1u);
  EXPECT_TRUE(convexHull({}).empty());
  // A square with points on its edges and inside: its 4 corners.
  EXPECT_EQ(convexHull({{0, 0}, {2, 0}, {2, 2}, {0, 2}, {1, 0}, {2, 1}, {1, 1}, {0, 1}}).size(),
            4u);
}

}  // namespace
}  // namespace endoguide
