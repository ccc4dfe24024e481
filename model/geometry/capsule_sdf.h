#pragma once
// Lumen as a union of capsules (cylinders with rounded joints): the SDF of
// the union is the minimum of the capsules' SDFs, exact outside the lumen
// and a conservative (never too deep) distance inside (the exact one:
// capsule_union_sdf.h).
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "model/geometry/sdf_grid.h"

namespace endoguide {

struct Capsule {
  Eigen::Vector3d a, b;  // segment end points, mm
  double radius;         // mm
};

// Distance between the axis segments of two capsules, mm (they overlap where
// it is below x.radius + y.radius).
double segmentDistance(const Capsule& x, const Capsule& y);

// Distance from p to the capsule's surface, mm, negative inside.
double capsuleDistance(const Capsule& c, const Eigen::Vector3d& p);

// Lowers every grid value within the narrow band of each capsule to the
// capsule's distance (clamped to +-grid.band). Threads split the grid into
// z-slabs, so the result does not depend on the thread count.
void rasterizeCapsules(const std::vector<Capsule>& capsules, SdfGrid& grid, int threads = 0);

// Per brick of `grid`'s lattice (SdfGrid's brick order), 1 if a voxel
// within the band of the capsules' union can lie in it (its centre is
// within band + half its diagonal of a capsule), else 0: every value brick
// the union's SDF gives the grid (rasterizeCapsules, rasterizeCapsuleUnion)
// is marked, for the memory estimate before anything is rasterized. Reads
// only the lattice.
std::vector<std::uint8_t> capsuleBandBricks(const std::vector<Capsule>& capsules,
                                            const SdfGrid& grid);

}  // namespace endoguide
