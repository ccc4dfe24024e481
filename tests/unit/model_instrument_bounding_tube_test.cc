// The junction bounding tube (issue 11): at a branch point the parent's
// tube ends at the plane through the branch point and the child starts with
// its own radius, so a sibling branch is outside beyond the child's radius +
// margin, while the route stays inside. Checked against a brute-force
// evaluation of the definition (dense balls along each route branch) on
// small random trees, against the round tube (a subset of it, equal away
// from branch points) and on the lung phantom's branch point where the
// GIF-100 went into the wrong child.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "model/anatomy/branch_table.h"
#include "model/anatomy/phantoms.h"
#include "model/instrument/bounding_tube.h"

namespace endoguide {
namespace {

Branch branch(int parent, std::vector<Eigen::Vector3d> points, double radius) {
  Branch b;
  b.parent = parent;
  b.points = std::move(points);
  b.radii.assign(b.points.size(), radius);
  return b;
}

// Unit vector at `deg` from `axis`, turned by `roll` about it.
Eigen::Vector3d turned(const Eigen::Vector3d& axis, double deg, double roll) {
  const Eigen::Vector3d side = axis.unitOrthogonal();
  const Eigen::Vector3d d = Eigen::AngleAxisd(deg * M_PI / 180, side) * axis;
  return (Eigen::AngleAxisd(roll, axis) * d).normalized();
}

// The lung phantom's left main bronchus end in miniature: a parent of radius
// 11.6 mm along -z, the route's child turning 76 deg (radius 7.85), the
// sibling going straight on (radius 6.5).
CenterlineGraph yJunction() {
  CenterlineGraph g;
  const Eigen::Vector3d j(0, 0, -60);
  g.branches.push_back(branch(-1, {{0, 0, 0}, {0, 0, -30}, j}, 11.6));
  g.branches.push_back(branch(0, {j, j + 40 * turned({0, 0, -1}, 76, 0)}, 7.85));
  g.branches.push_back(branch(0, {j, j + 40 * turned({0, 0, -1}, 5, 2.0)}, 6.5));
  g.linkChildren();
  return g;
}

TEST(BoundingTube, JunctionTubeExcludesTheSiblingBeyondTheChildsRadius) {
  const CenterlineGraph g = yJunction();
  const Route route = routeToBranch(g, 1);
  const double margin = 3;
  const BoundingTube round(route, margin), junction(g, route, margin);
  EXPECT_FALSE(round.junctions());
  EXPECT_TRUE(junction.junctions());
  const Eigen::Vector3d j = g.branches[0].points.back();
  const Eigen::Vector3d sibling = g.branches[2].direction();
  // 14 mm into the sibling (where the GIF-100's tip stopped): in the round
  // tube's ball (11.6 + 3 mm), outside the junction tube; within the child's
  // radius + margin of the branch point still inside.
  EXPECT_TRUE(round.contains(j + 14 * sibling));
  EXPECT_FALSE(junction.contains(j + 14 * sibling));
  EXPECT_TRUE(junction.contains(j + 10.5 * sibling));
  for (double s = 12; s <= 40; s += 0.5) EXPECT_FALSE(junction.contains(j + s * sibling)) << s;
  // The route and the child's lumen (radius + margin) stay inside.
  const Eigen::Vector3d child = g.branches[1].direction();
  const Eigen::Vector3d across = child.unitOrthogonal();
  for (double s = 0; s <= 40; s += 0.25) {
    EXPECT_TRUE(junction.contains(j + s * child)) << s;
    for (double roll = 0; roll < 2 * M_PI; roll += 0.3)
      EXPECT_TRUE(
          junction.contains(j + s * child + 10.8 * (Eigen::AngleAxisd(roll, child) * across)))
          << s << " " << roll;
  }
  // The parent's tube farther than its radius + margin from the branch point
  // is as before.
  for (double z = 0; z >= -45; z -= 0.5)
    for (double x = -14.5; x <= 14.5; x += 0.5) {
      const Eigen::Vector3d p(x, 0.3 * x, z);
      EXPECT_EQ(junction.contains(p), round.contains(p)) << p.transpose();
    }
}

// A random small tree: a root and two more generations, 2-4 points per
// branch, children narrower than their parent, each parent's points all
// behind its end plane (so no capsule is kept whole).
CenterlineGraph randomTree(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  CenterlineGraph g;
  auto polyline = [&](const Eigen::Vector3d& from, Eigen::Vector3d dir, double length) {
    std::vector<Eigen::Vector3d> pts{from};
    const int n = 1 + int(u(rng) * 3);
    for (int i = 0; i < n; ++i) {
      dir = turned(dir, 20 * u(rng), 2 * M_PI * u(rng));
      pts.push_back(pts.back() + (length / n) * dir);
    }
    return pts;
  };
  const double r0 = 6 + 6 * u(rng);
  g.branches.push_back(branch(-1, polyline({0, 0, 0}, {0, 0, -1}, 40 + 30 * u(rng)), r0));
  for (int parent = 0; parent < 3; ++parent) {
    if (parent >= int(g.branches.size())) break;
    const Branch& p = g.branches[parent];
    const Eigen::Vector3d j = p.points.back();
    const Eigen::Vector3d d = (j - p.points[p.points.size() - 2]).normalized();
    const double r = p.radii[0];
    const double roll = 2 * M_PI * u(rng);
    for (int c = 0; c < 2; ++c) {
      const Eigen::Vector3d dir = turned(d, 10 + 75 * u(rng), roll + M_PI * c);
      g.branches.push_back(
          branch(parent, polyline(j, dir, 20 + 30 * u(rng)), r * (0.5 + 0.5 * u(rng))));
    }
  }
  g.linkChildren();
  return g;
}

bool behindEndPlanes(const CenterlineGraph& g) {
  for (const Branch& b : g.branches) {
    if (b.children.empty()) continue;
    const Eigen::Vector3d j = b.points.back(), d = (j - b.points[b.points.size() - 2]).normalized();
    for (const Eigen::Vector3d& p : b.points)
      if ((p - j).dot(d) > 1e-9) return false;
  }
  return true;
}

// The definition, evaluated by brute force: how far p lies outside the
// union, over the route's branches, of balls of the branch's radius +
// margin centred every 0.05 mm along its part of the route, a branch that
// the route leaves at its end counting only behind that end's plane
// (negative: inside). Radii are constant per branch and children narrower
// than parents, so the child's first radius is its own.
double bruteForce(const CenterlineGraph& g, const Route& route, double margin,
                  const Eigen::Vector3d& p, double* planeDistance) {
  double best = INFINITY;
  *planeDistance = INFINITY;
  std::size_t index = 0;  // first route point of branch k
  for (std::size_t k = 0; k < route.branches.size(); ++k) {
    const Branch& b = g.branches[route.branches[k]];
    const bool last = k + 1 == route.branches.size();
    std::size_t n = b.points.size() - (k == 0 ? 0 : 1);  // route points it contributes
    if (last) n = route.points.size() - index;
    std::vector<Eigen::Vector3d> pts;
    if (k > 0) pts.push_back(route.points[index - 1]);
    for (std::size_t i = 0; i < n; ++i) pts.push_back(route.points[index + i]);
    index += n;
    if (!last && index < route.points.size()) {
      const Eigen::Vector3d j = pts.back(), d = (j - pts[pts.size() - 2]).normalized();
      const double s = (p - j).dot(d);
      *planeDistance = std::min(*planeDistance, std::abs(s));
      if (s > 0) continue;
    }
    for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
      const double len = (pts[i + 1] - pts[i]).norm();
      const int steps = std::max(1, int(std::ceil(len / 0.05)));
      for (int s = 0; s <= steps; ++s) {
        const Eigen::Vector3d q = pts[i] + (double(s) / steps) * (pts[i + 1] - pts[i]);
        best = std::min(best, (p - q).norm() - b.radii[0] - margin);
      }
    }
  }
  return best;
}

TEST(BoundingTube, JunctionTubeMatchesItsDefinitionOnRandomTrees) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  int trees = 0, checked = 0, differFromRound = 0;
  while (trees < 12) {
    const CenterlineGraph g = randomTree(rng);
    if (!behindEndPlanes(g)) continue;
    ++trees;
    const int leaf = 3 + int(u(rng) * (double(g.branches.size()) - 3.0 - 1e-9));
    Route route = routeToBranch(g, leaf);
    if (trees % 2 == 0) {  // a route ending inside the last branch
      const Branch& b = g.branches[leaf];
      route = routeToPoint(g, b.points[0] + 0.6 * (b.points[1] - b.points[0]));
    }
    const double margin = 1 + 3 * u(rng);
    const BoundingTube tube(g, route, margin), round(route, margin);
    Eigen::AlignedBox3d box;
    for (const Eigen::Vector3d& p : route.points) box.extend(p);
    const Eigen::Vector3d lo = box.min().array() - 20, size = box.sizes().array() + 40;
    for (int i = 0; i < 1500; ++i) {
      const Eigen::Vector3d p = lo + size.cwiseProduct(Eigen::Vector3d(u(rng), u(rng), u(rng)));
      double plane = 0;
      const double d = bruteForce(g, route, margin, p, &plane);
      if (std::abs(d) < 0.05 || plane < 1e-6) continue;  // within the sampling's reach
      ++checked;
      ASSERT_EQ(tube.contains(p), d < 0) << "tree " << trees << " p " << p.transpose();
      if (tube.contains(p)) EXPECT_TRUE(round.contains(p));  // a subset of the round tube
      differFromRound += tube.contains(p) != round.contains(p);
    }
    // The route's polyline stays inside.
    for (std::size_t i = 0; i + 1 < route.points.size(); ++i)
      for (double t = 0; t <= 1; t += 0.05)
        EXPECT_TRUE(tube.contains(route.points[i] + t * (route.points[i + 1] - route.points[i])));
  }
  EXPECT_GT(checked, 12 * 1000);
  EXPECT_GT(differFromRound, 50);  // the junction tube is not the round one
}

TEST(BoundingTube, JunctionTubeKeepsAHairpinParentsPolyline) {
  // A parent that turns back by more than 90 deg before its branch point:
  // its capsules ahead of the end plane are kept whole.
  CenterlineGraph g;
  const Eigen::Vector3d j(10, 0, -30);
  g.branches.push_back(branch(-1, {{0, 0, 0}, {0, 0, -40}, {10, 0, -40}, j}, 4));
  g.branches.push_back(branch(0, {j, j + Eigen::Vector3d(0, 20, 10)}, 3));
  g.branches.push_back(branch(0, {j, j + Eigen::Vector3d(0, -20, 10)}, 3));
  g.linkChildren();
  const Route route = routeToBranch(g, 1);
  const BoundingTube tube(g, route, 2);
  for (std::size_t i = 0; i + 1 < route.points.size(); ++i)
    for (double t = 0; t <= 1; t += 0.02)
      EXPECT_TRUE(tube.contains(route.points[i] + t * (route.points[i + 1] - route.points[i])));
  EXPECT_FALSE(tube.contains(j + 8 * g.branches[2].direction()));
}

TEST(BoundingTube, JunctionTubeRefusesARouteOfAnotherGraph) {
  const CenterlineGraph g = yJunction();
  CenterlineGraph other = g;
  other.branches[0].points.back().x() += 1;
  other.branches[1].points.front().x() += 1;
  EXPECT_THROW(BoundingTube(g, routeToBranch(other, 1), 3), std::logic_error);
}

TEST(BoundingTube, LungPhantomSiblingOfBranch735IsOutside) {
  // The route of gif100-lung-phantom.json (branch 736, margin 3 mm): 14 mm
  // into branch 2, where the tip stopped with the round tube.
  const CenterlineGraph g = readBranchTable(builtinTreePath(), lungPhantomScale());
  const int target = g.indexOfId(736), lmb = g.indexOfId(1), sibling = g.indexOfId(2);
  ASSERT_GE(target, 0);
  ASSERT_GE(sibling, 0);
  ASSERT_EQ(g.branches[sibling].parent, lmb);
  const Route route = routeToBranch(g, target);
  const BoundingTube round(route, 3), junction(g, route, 3);
  const Branch& s = g.branches[sibling];
  const Eigen::Vector3d dir = (s.points[1] - s.points[0]).normalized();
  const Eigen::Vector3d stop = s.points[0] + 14 * dir;
  EXPECT_TRUE(round.contains(stop));
  EXPECT_FALSE(junction.contains(stop));
  for (std::size_t i = 0; i + 1 < route.points.size(); ++i)
    for (double t = 0; t <= 1; t += 0.05)
      EXPECT_TRUE(junction.contains(route.points[i] + t * (route.points[i + 1] - route.points[i])));
}

}  // namespace
}  // namespace endoguide
