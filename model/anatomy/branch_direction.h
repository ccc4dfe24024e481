#pragma once
// The direction a branch leaves its start point with: over its first
// max(10 mm, 2 r), since long bronchi curve. Used for the main bronchi at
// the carina (landmarks, CT plausibility).
#include <algorithm>

#include "model/anatomy/centerline.h"

namespace endoguide {

inline Eigen::Vector3d leavingDirection(const Branch& b) {
  const double reach = std::max(10.0, 2 * b.radii.front());
  double s = 0;
  for (std::size_t i = 1; i < b.points.size(); ++i) {
    s += (b.points[i] - b.points[i - 1]).norm();
    if (s >= reach) return (b.points[i] - b.points[0]).normalized();
  }
  return b.direction();
}

}  // namespace endoguide
