#pragma once
// Lumen as a union of capsules (cylinders with rounded joints): the SDF of
// the union is the minimum of the capsules' SDFs, exact outside the lumen
// and a conservative (never too deep) distance inside (the exact one:
// capsule_union_sdf.h).
#include <Eigen/Core>
#include <vector>

#include "model/geometry/sdf_grid.h"

namespace endoguide {

struct Capsule {
  Eigen::Vector3d a, b;  // segment end points, mm
  double radius;         // mm
};

// Distance from p to the capsule's surface, mm, negative inside.
double capsuleDistance(const Capsule& c, const Eigen::Vector3d& p);

// Lowers every grid value within the narrow band of each capsule to the
// capsule's distance (clamped to +-grid.band). Threads split the grid into
// z-slabs, so the result does not depend on the thread count.
void rasterizeCapsules(const std::vector<Capsule>& capsules, SdfGrid& grid, int threads = 0);

}  // namespace endoguide
