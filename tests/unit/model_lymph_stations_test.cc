// IASLC stations of points placed by hand at known stations around the
// real tree (Schmidt), the same after turning, scaling and moving the tree,
// and the same when the names come from the atlas instead of the source.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <map>

#include "model/anatomy/branch_direction.h"
#include "model/anatomy/branch_table.h"
#include "model/anatomy/lymph_stations.h"
#include "model/anatomy/phantoms.h"

namespace endoguide {
namespace {

const CenterlineGraph& realTree() {
  static const CenterlineGraph g = readBranchTable(builtinTreePath());
  return g;
}

// The landmarks the rules read, from the graph alone: the carina at the
// trachea's end, the trachea axis over its last 30 mm.
Landmarks landmarksOf(const CenterlineGraph& g) {
  Landmarks lm;
  const Branch& t = g.branches[0];
  lm.carina = t.points.back();
  Eigen::Vector3d from = t.points.front();
  for (auto it = t.points.rbegin(); it != t.points.rend(); ++it)
    if ((*it - lm.carina).norm() >= 30) {
      from = *it;
      break;
    }
  lm.tracheaAxis = (lm.carina - from).normalized();
  lm.hasCarina = true;
  return lm;
}

Eigen::Vector3d along(const Branch& b, double fraction) {
  const double goal = fraction * b.length();
  double s = 0;
  for (std::size_t i = 1; i < b.points.size(); ++i) {
    const double seg = (b.points[i] - b.points[i - 1]).norm();
    if (s + seg >= goal)
      return b.points[i - 1] + (goal - s) / seg * (b.points[i] - b.points[i - 1]);
    s += seg;
  }
  return b.points.back();
}

double radiusAt(const Branch& b, double fraction) {
  return b.radii[std::min(b.radii.size() - 1, std::size_t(fraction * (b.radii.size() - 1)))];
}

// A point beside branch `name` at `fraction` of its length, `gap` mm outside
// its wall, on the side of `away` (any vector; made perpendicular).
Eigen::Vector3d beside(const CenterlineGraph& g, const AirwayLabels& l, const char* name,
                       double fraction, const Eigen::Vector3d& away, double gap) {
  const Branch& b = g.branches[l.find(name)];
  const Eigen::Vector3d d = b.direction();
  const Eigen::Vector3d side = (away - away.dot(d) * d).normalized();
  return along(b, fraction) + (radiusAt(b, fraction) + gap) * side;
}

// In the angle between the two children of `name`, `reach` mm from its end.
Eigen::Vector3d inAngle(const CenterlineGraph& g, const AirwayLabels& l, const char* name,
                        const char* a, const char* b, double reach) {
  const Eigen::Vector3d bisector =
      (leavingDirection(g.branches[l.find(a)]) + leavingDirection(g.branches[l.find(b)]))
          .normalized();
  return g.branches[l.find(name)].points.back() + reach * bisector;
}

// Points at known stations, built from the tree's own geometry.
std::map<std::string, Eigen::Vector3d> knownStations(const CenterlineGraph& g,
                                                     const AirwayLabels& l) {
  const Landmarks lm = landmarksOf(g);
  const Eigen::Vector3d up = -lm.tracheaAxis;
  Eigen::Vector3d left = leavingDirection(g.branches[l.leftMainBronchus]) -
                         leavingDirection(g.branches[l.rightMainBronchus]);
  left = (left - left.dot(up) * up).normalized();
  const Eigen::Vector3d posterior = up.cross(left);
  const Branch& trachea = g.branches[0];
  const double rt = trachea.radii.back();
  auto paratracheal = [&](double height, const Eigen::Vector3d& dir) {
    return lm.carina + height * up + (rt + 8) * dir;
  };
  const Branch &rmb = g.branches[l.rightMainBronchus], &lmb = g.branches[l.leftMainBronchus];
  std::map<std::string, Eigen::Vector3d> s;
  s["7"] = 0.5 * (along(rmb, 0.6) + along(lmb, 0.3));
  s["4R"] = paratracheal(15, -left);
  s["4L"] = paratracheal(15, left);
  s["2R"] = paratracheal(50, -left);
  s["2L"] = paratracheal(50, left);
  s["3p"] = paratracheal(20, posterior);
  s["10R"] = beside(g, l, "RMB", 0.75, -left, 5);
  s["10L"] = beside(g, l, "LMB", 0.6, left + posterior, 5);
  s["11Rs"] = inAngle(g, l, "RMB", "RUL", "BI", 8);
  s["11Ri"] = inAngle(g, l, "BI", "RML", "RLL", 8);
  s["11L"] = inAngle(g, l, "LMB", "LUL", "LLL", 8);
  // Beside the long lobar bronchi (RML 31 mm, lingula 22 mm), away from the spurs.
  s["12R"] = beside(g, l, "RML", 0.6, -left, 1.5);
  s["12L"] = beside(g, l, "lingula", 0.6, left, 1.5);
  s["13R"] = beside(g, l, "RB1", 0.5, up, 3);
  return s;
}

void expectStations(const CenterlineGraph& g, const AirwayLabels& l,
                    const std::map<std::string, Eigen::Vector3d>& points) {
  const Landmarks lm = landmarksOf(g);
  for (const auto& [want, p] : points) {
    const LymphStation st = lymphStation(g, lm, l, p);
    EXPECT_EQ(st.station, want) << "rule: " << st.rule << " (height " << st.heightMm << " mm)";
    EXPECT_FALSE(st.name.empty()) << want;
  }
}

TEST(LymphStations, PointsPlacedAtKnownStationsGetTheirStation) {
  const AirwayLabels l = labelAirway(realTree());
  expectStations(realTree(), l, knownStations(realTree(), l));
}

TEST(LymphStations, TheSameAfterTurningScalingAndMovingTheTree) {
  const AirwayLabels l = labelAirway(realTree());
  const auto points = knownStations(realTree(), l);
  const Eigen::Vector3d axis = landmarksOf(realTree()).tracheaAxis;
  for (double deg : {35.0, 90.0, 180.0}) {
    const Eigen::Affine3d move = Eigen::Translation3d(40, -12, 300) * Eigen::Scaling(1.3) *
                                 Eigen::AngleAxisd(deg * M_PI / 180, axis);
    CenterlineGraph g = realTree();
    for (Branch& b : g.branches) {
      for (auto& p : b.points) p = move * p;
      for (double& r : b.radii) r *= 1.3;
    }
    std::map<std::string, Eigen::Vector3d> moved;
    for (const auto& [s, p] : points) moved[s] = move * p;
    SCOPED_TRACE(deg);
    expectStations(g, labelAirway(g), moved);
  }
}

TEST(LymphStations, TheSameWithNamesFromTheAtlas) {
  CenterlineGraph g = realTree();
  for (Branch& b : g.branches) b.lobe = b.segment = -1;
  const AirwayLabels source = labelAirway(realTree());
  const AirwayLabels atlas = labelAirway(g);
  ASSERT_EQ(atlas.method, "atlas");
  auto points = knownStations(realTree(), source);
  expectStations(g, atlas, points);
}

TEST(LymphStations, NoCarinaNoStation) {
  const AirwayLabels none;
  CenterlineGraph g = realTree();
  Landmarks lm = landmarksOf(g);
  lm.hasCarina = false;
  const LymphStation st = lymphStation(g, lm, none, lm.carina);
  EXPECT_TRUE(st.station.empty());
  EXPECT_FALSE(st.rule.empty());
}

}  // namespace
}  // namespace endoguide
