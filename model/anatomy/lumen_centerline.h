#pragma once
// Centerline graph extracted from a lumen given only as an SDF (meshes, CT):
// a geodesic wave from the entry through the lumen voxels, its bands
// clustered into nodes, a branch point where a band splits; radii from the SDF.
#include <Eigen/Core>

#include "model/anatomy/centerline.h"
#include "model/geometry/sdf_grid.h"

namespace endoguide {

struct CenterlineOptions {
  double bandWidth = 0;        // mm between wave fronts; 0 = from the grid spacing
  double minBranchLength = 0;  // mm; shorter side branches (noise) are pruned; 0 = from the radius
};

// The root branch starts at `entry` (which must be inside the lumen).
CenterlineGraph extractCenterline(const SdfGrid& sdf, const Eigen::Vector3d& entry,
                                  const CenterlineOptions& options = {});

}  // namespace endoguide
