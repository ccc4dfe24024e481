#pragma once
// The exact signed distance to the boundary of a union of capsules, on a
// grid. Outside the union the minimum of the capsules' distances is exact;
// inside it is too shallow wherever capsules overlap (every branch point),
// because the nearest point of the deepest capsule's wall can lie inside a
// neighbour. There the distance is taken to the union's real wall: the
// nearest wall point of every capsule that is not covered by another one,
// and the crease curves where two walls meet (the carina ridge is one),
// sampled on each capsule's surface at `creaseStep` and refined by bisection.
#include <Eigen/Core>
#include <vector>

#include "model/geometry/capsule_sdf.h"
#include "model/geometry/sdf_grid.h"

namespace endoguide {

struct CapsuleUnionStats {
  long insideNodes = 0;        // grid nodes inside the union within the band
  long coveredNodes = 0;       // of those, nodes the capsule minimum got wrong (corrected)
  long creasePoints = 0;       // uncovered points on the crease curves
  double maxCorrectionMm = 0;  // largest deepening of a node, mm
};

// Writes the exact signed distance (clamped to +-grid.band) into `grid`,
// whose values must be +band on entry. `creaseStep` (mm, 0 = 0.12 spacing)
// is the sampling of the crease curves: the error inside is below about
// creaseStep. Deterministic for any thread count.
CapsuleUnionStats rasterizeCapsuleUnion(const std::vector<Capsule>& capsules, SdfGrid& grid,
                                        int threads = 0, double creaseStep = 0);

}  // namespace endoguide
