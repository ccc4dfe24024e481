#pragma once
// Shared anatomies for the render tests: the built-in real tree on a coarse
// SDF (1 mm; fast to build, the same branches), built once per test binary,
// and at the production spacing (0.5 mm).
#include <Eigen/Geometry>

#include "model/anatomy/airway.h"
#include "model/anatomy/branch_table.h"
#include "model/anatomy/phantoms.h"

namespace endoguide::test {

// The real tree with every point turned by `deg` about the trachea axis
// (through the entry), SDF spacing `spacing` mm.
inline Airway rotatedRealTree(double deg, double spacing = 1.0) {
  CenterlineGraph g = readBranchTable(builtinTreePath());
  const Eigen::Vector3d e = g.branches[0].points.front();
  const Eigen::Vector3d axis = (g.branches[0].points.back() - e).normalized();
  const Eigen::AngleAxisd turn(deg * M_PI / 180, axis);
  for (Branch& b : g.branches)
    for (Eigen::Vector3d& p : b.points) p = e + turn * (p - e);
  AirwayOptions o;
  o.sdfSpacing = spacing;
  return airwayFromCenterline(g, "real tree turned " + std::to_string(deg), o);
}

inline const Airway& realTree() {
  static const Airway a = rotatedRealTree(0);
  return a;
}

// The real tree at the production SDF spacing (0.5 mm, 1M triangles), built once.
inline const Airway& fullSizeRealTree() {
  static const Airway a = rotatedRealTree(0, 0.5);
  return a;
}

}  // namespace endoguide::test
