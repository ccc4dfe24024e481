#pragma once
// Level of detail for far airway walls (issue 13, speed): a coarser surface
// of the same SDF (every second voxel: 1/8 of the voxels, ~1/4 of the
// triangles), cut into chunks that line up with the fine ones, so a tip view
// draws the chunks near the camera fine and the rest coarse. Where a drawn
// fine chunk touches a coarse one, it is drawn coarse as well: each surface
// runs on past the seam under the other, so no crack can show (the coverage
// tests: no background pixel).
#include <vector>

#include "render/airway_cells.h"

namespace endoguide {

// `coarse` cut like `fine`: result.chunks[k] holds the coarse triangles in
// fine chunk k's slot (same cell, same arc bin; may be empty); coarse
// triangles in a slot without a fine chunk go to the nearest chunk of their
// branch (else of its nearest ancestor with chunks).
AirwayCells partitionLike(const AirwayCells& fine, const TriangleMesh& fineMesh,
                          const TriangleMesh& coarse, const CenterlineGraph& graph,
                          double chunkLength = 15);

// For every chunk, the other chunks whose bounds, widened by `slackMm`, overlap its own.
std::vector<std::vector<int>> touchingChunks(const AirwayCells& cells, float slackMm);

// Of the chunks to draw, the ones drawn fine (of branches thinner than
// `coarseRadiusMm`, within `fineMm` of `eye`) and the ones drawn coarse (the
// others, and the fine ones touching one of those).
void splitByDetail(const AirwayCells& cells, const std::vector<std::vector<int>>& touching,
                   const std::vector<int>& chunks, const Eigen::Vector3f& eye, float fineMm,
                   float coarseRadiusMm, std::vector<int>& fine, std::vector<int>& coarse);

}  // namespace endoguide
