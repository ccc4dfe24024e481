// Breathing deformation (model/anatomy/breathing.h): lengths and radii scale as documented,
// the trachea is held, topology and ids kept, directions (branching angles) kept, the inverse
// state undoes it, routes and points near the wall move with their branch.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "model/anatomy/airway.h"
#include "model/anatomy/branch_table.h"
#include "model/anatomy/breathing.h"
#include "model/anatomy/phantoms.h"

namespace endoguide {
namespace {

const CenterlineGraph& tree() {
  static const CenterlineGraph g = readBranchTable(builtinTreePath());
  return g;
}

TEST(Breathing, LengthFactorsAreRelativeToFullExpiration) {
  EXPECT_DOUBLE_EQ(breathingLength(0.1, 0), 1.0);
  EXPECT_DOUBLE_EQ(breathingLength(0.1, 1), 1.1);
  EXPECT_DOUBLE_EQ(breathingScale(0.1, 0, 1), 1.1);
  EXPECT_DOUBLE_EQ(breathingScale(0.1, 1, 0), 1 / 1.1);
  for (double a : {0.0, 0.03, 0.2})
    for (double b : {0.0, 0.25, 1.0}) EXPECT_DOUBLE_EQ(breathingScale(a, b, b), 1.0);
}

TEST(Breathing, BranchesBelowTheTracheaScaleTheirLengthsAndRadii) {
  const CenterlineGraph& g = tree();
  for (double s : {0.8, 0.95, 1.07, 1.3}) {
    const CenterlineGraph d = deformCenterline(g, breathingDeformation(g, s));
    ASSERT_EQ(d.branches.size(), g.branches.size());
    for (std::size_t i = 0; i < g.branches.size(); ++i) {
      const Branch &a = g.branches[i], &b = d.branches[i];
      // Topology, ids, labels and sampling kept.
      EXPECT_EQ(a.id, b.id);
      EXPECT_EQ(a.parent, b.parent);
      EXPECT_EQ(a.children, b.children);
      EXPECT_EQ(a.generation, b.generation);
      EXPECT_EQ(a.lobe, b.lobe);
      EXPECT_EQ(a.segment, b.segment);
      ASSERT_EQ(a.points.size(), b.points.size());
      const double f = a.parent < 0 ? 1.0 : s;
      EXPECT_NEAR(b.length(), f * a.length(), 1e-9 * a.length()) << "branch " << a.id;
      for (std::size_t k = 0; k < a.radii.size(); ++k)
        EXPECT_NEAR(b.radii[k], f * a.radii[k], 1e-12);
      // Directions (so branching angles) kept.
      EXPECT_GT(a.direction().dot(b.direction()), 1 - 1e-12);
      // Connected: a child starts where its deformed parent ends (as in the source).
      if (a.parent >= 0) {
        const Eigen::Vector3d gapBefore = a.points.front() - g.branches[a.parent].points.back();
        const Eigen::Vector3d gapAfter = b.points.front() - d.branches[b.parent].points.back();
        EXPECT_LT((gapAfter - s * gapBefore).norm(), 1e-9);
      }
    }
    // The trachea and the main carina (its end) are held exactly.
    EXPECT_EQ(d.branches[0].points, g.branches[0].points);
    EXPECT_EQ(d.branches[0].radii, g.branches[0].radii);
  }
}

TEST(Breathing, TheInverseStateUndoesIt) {
  const CenterlineGraph& g = tree();
  const double a = 0.12;
  const CenterlineGraph in = deformCenterline(g, breathingDeformation(g, breathingScale(a, 0, 1)));
  const CenterlineGraph back =
      deformCenterline(in, breathingDeformation(in, breathingScale(a, 1, 0)));
  for (std::size_t i = 0; i < g.branches.size(); ++i)
    for (std::size_t k = 0; k < g.branches[i].points.size(); ++k) {
      EXPECT_LT((back.branches[i].points[k] - g.branches[i].points[k]).norm(), 1e-9);
      EXPECT_NEAR(back.branches[i].radii[k], g.branches[i].radii[k], 1e-12);
    }
  // Scale 1 is the identity, bit for bit.
  const CenterlineGraph same = deformCenterline(g, breathingDeformation(g, 1.0));
  for (std::size_t i = 0; i < g.branches.size(); ++i)
    EXPECT_EQ(same.branches[i].points, g.branches[i].points);
}

TEST(Breathing, PointsMoveWithTheirNearestBranch) {
  const CenterlineGraph& g = tree();
  const double s = 1.1;
  const CenterlineDeformation d = breathingDeformation(g, s);
  const CenterlineGraph moved = deformCenterline(g, d);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  for (int n = 0; n < 200; ++n) {
    const std::size_t i = 1 + rng() % (g.branches.size() - 1);
    const Branch& b = g.branches[i];
    const std::size_t k = rng() % (b.points.size() - 1);
    const double t = u(rng);
    const Eigen::Vector3d c = b.points[k] + t * (b.points[k + 1] - b.points[k]);
    const Eigen::Vector3d cMoved =
        moved.branches[i].points[k] +
        t * (moved.branches[i].points[k + 1] - moved.branches[i].points[k]);
    // A centerline point goes where the deformed centerline has it (if this branch is its
    // nearest: a point near a branch point may belong to the neighbour).
    std::size_t seg = 0;
    if (g.nearestBranch(c, nullptr, &seg) == int(i))
      EXPECT_LT((c + breathingDisplacement(g, d, c) - cMoved).norm(), 1e-9);
  }
  // The trachea's points stay; a point beside a bronchus keeps its distance from the wall
  // (moves out with the wall by (s - 1) r).
  const Branch& trachea = g.branches[0];
  const Eigen::Vector3d mid = 0.5 * (trachea.points.front() + trachea.points.back());
  EXPECT_EQ(breathingDisplacement(g, d, mid + Eigen::Vector3d(trachea.radii[0] + 4, 0, 0)),
            Eigen::Vector3d::Zero());
  // Beside the middle of branch 1 (a straight segment in this table), on a side whose
  // nearest branch it still is.
  const Branch& lmb = g.branches[1];
  const Eigen::Vector3d axis = (lmb.points.back() - lmb.points.front()).normalized();
  const Eigen::Vector3d mid1 = 0.5 * (lmb.points.front() + lmb.points.back());
  const double r1 = 0.5 * (lmb.radii.front() + lmb.radii.back());
  Eigen::Vector3d p = Eigen::Vector3d::Constant(std::nan(""));
  for (int a = 0; a < 12 && !p.allFinite(); ++a) {
    const Eigen::Vector3d side = Eigen::AngleAxisd(a * M_PI / 6, axis) * axis.unitOrthogonal();
    std::size_t seg = 0;
    if (g.nearestBranch(mid1 + (r1 + 3) * side, nullptr, &seg) == 1) p = mid1 + (r1 + 3) * side;
  }
  ASSERT_TRUE(p.allFinite());
  const Eigen::Vector3d q = p + breathingDisplacement(g, d, p);
  const Eigen::Vector3d cq =
      0.5 * (moved.branches[1].points.front() + moved.branches[1].points.back());
  EXPECT_NEAR((q - cq).norm(), s * r1 + 3, 1e-9);  // 3 mm behind the moved wall
}

TEST(Breathing, RoutesMoveOntoTheDeformedGraph) {
  const CenterlineGraph& g = tree();
  const CenterlineDeformation d = breathingDeformation(g, 1.15);
  const CenterlineGraph moved = deformCenterline(g, d);
  for (int b : {1, 5, int(g.branches.size()) - 1}) {
    const Route r = deformRoute(g, routeToBranch(g, b), d);
    const Route expect = routeToBranch(moved, b);
    ASSERT_EQ(r.points.size(), expect.points.size());
    for (std::size_t k = 0; k < r.points.size(); ++k) {
      EXPECT_EQ(r.points[k], expect.points[k]);  // exactly: the junction tube compares points
      EXPECT_DOUBLE_EQ(r.radii[k], expect.radii[k]);
    }
  }
  // A route ending inside a branch: its end moves with that branch.
  const Branch& lmb = g.branches[1];
  const Eigen::Vector3d inside = 0.6 * lmb.points.front() + 0.4 * lmb.points.back();
  const Route r = deformRoute(g, routeToPoint(g, inside), d);
  EXPECT_LT((r.points.back() - (inside + breathingDisplacement(g, d, inside))).norm(), 1e-9);
}

// A small tree: trachea, two main bronchi, four lobar bronchi (straight, mm).
CenterlineGraph smallTree() {
  CenterlineGraph g;
  auto add = [&](int id, int parent, int gen, Eigen::Vector3d a, Eigen::Vector3d e, double r) {
    Branch b;
    b.id = id, b.parent = parent, b.generation = gen;
    for (int k = 0; k <= 4; ++k) b.points.push_back(a + (e - a) * (k / 4.0)), b.radii.push_back(r);
    g.branches.push_back(b);
  };
  const Eigen::Vector3d c(0, 0, 0);
  add(0, -1, 0, {0, 0, 90}, c, 8);
  const Eigen::Vector3d r1(30, 0, -25), l1(-28, 4, -30);
  add(1, 0, 1, c, r1, 6);
  add(2, 0, 1, c, l1, 5.5);
  add(3, 1, 2, r1, r1 + Eigen::Vector3d(18, 6, -12), 4);
  add(4, 1, 2, r1, r1 + Eigen::Vector3d(6, -5, -22), 4);
  add(5, 2, 2, l1, l1 + Eigen::Vector3d(-16, 8, -14), 3.5);
  add(6, 2, 2, l1, l1 + Eigen::Vector3d(-4, -6, -24), 3.5);
  g.linkChildren();
  return g;
}

// The warp of a lumen's SDF (meshes, CT) against the exact capsule union of the deformed tree.
TEST(Breathing, WarpedSdfMatchesTheDeformedTreesLumen) {
  AirwayOptions o;
  o.buildSurface = false;
  o.sdfSpacing = 0.75;
  o.referenceAboveCarinaMm = 0;
  const CenterlineGraph g = smallTree();
  const Airway before = airwayFromCenterline(g, "small", o);
  for (double s : {0.92, 1.1}) {
    const Airway exact =
        airwayFromCenterline(deformCenterline(g, breathingDeformation(g, s)), "small", o);
    const SdfGrid warped = deformSdf(before.sdf, g, s);
    EXPECT_EQ(warped.spacing, before.sdf.spacing);
    EXPECT_EQ(warped.band, before.sdf.band);
    // Near the deformed wall (within 2 mm of it), away from the branch points.
    double worst = 0, sum = 0;
    int n = 0, inside = 0, insideBoth = 0;
    std::mt19937_64 rng(9);
    std::uniform_real_distribution<double> u(0, 1);
    const SdfGrid& e = exact.sdf;
    while (n < 4000) {
      const Eigen::Vector3d x =
          e.origin +
          (e.maxCorner() - e.origin).cwiseProduct(Eigen::Vector3d(u(rng), u(rng), u(rng)));
      const double want = e.value(x);
      if (want < -e.band + 0.5) continue;
      if (want < 0) {
        ++inside;
        insideBoth += warped.value(x) < 0;
      }
      if (std::abs(want) > 2) continue;
      const CenterlineGraph& m = exact.centerline;
      bool nearJoint = false;
      for (const Branch& b : m.branches)
        nearJoint = nearJoint || (b.parent >= 0 && (x - b.points.front()).norm() < 14);
      if (nearJoint) continue;
      const double err = std::abs(warped.value(x) - want);
      worst = std::max(worst, err), sum += err, ++n;
    }
    EXPECT_LT(sum / n, 0.05) << "scale " << s;  // measured 0.006 (0.92), 0.014 (1.1)
    EXPECT_LT(worst, 0.4) << "scale " << s;     // measured 0.09, 0.15
    EXPECT_GT(double(insideBoth) / inside, 0.98) << "scale " << s;  // measured 0.992, 0.993
  }
}

TEST(Breathing, WarpDoesNotDependOnTheThreadCount) {
  AirwayOptions o;
  o.buildSurface = false;
  o.sdfSpacing = 1.0;
  o.referenceAboveCarinaMm = 0;
  const CenterlineGraph g = smallTree();
  const Airway before = airwayFromCenterline(g, "small", o);
  const SdfGrid one = deformSdf(before.sdf, g, 1.08, 2.0, 1);
  const SdfGrid three = deformSdf(before.sdf, g, 1.08, 2.0, 3);
  EXPECT_EQ(one.origin, three.origin);
  EXPECT_EQ(one.dims, three.dims);
  EXPECT_TRUE(sameValues(one, three));
  // Inspiration grows the grid to hold the longer tree, its lumen inside.
  const CenterlineGraph moved = deformCenterline(g, breathingDeformation(g, 1.08));
  bool outside = false;
  for (const Branch& b : moved.branches)
    for (const Eigen::Vector3d& x : b.points) {
      if (!one.contains(x)) outside = true;
      EXPECT_LT(one.value(x), 0);
    }
  EXPECT_FALSE(outside);
  bool beyond = false;  // some of it beyond the old grid
  for (const Branch& b : moved.branches)
    for (const Eigen::Vector3d& x : b.points)
      beyond = beyond || before.sdf.value(x) > -b.radii.front() * 0.5;
  EXPECT_TRUE(beyond);
}

}  // namespace
}  // namespace endoguide
