#pragma once
// The lumen SDF of a closed triangle surface mesh (mesh_repair.h closes one).
// rasterizeMesh computes, on the SDF grid:
//  - the exact distance to the mesh for voxels within about one voxel of a
//    triangle (bounding box of each triangle grown by one voxel), with the
//    sign from angle-weighted pseudo-normals (Baerentzen & Aanaes 2005) of
//    the closest feature (face, edge or vertex);
//  - out to the band, the exact distance to the closest triangle carried over
//    from neighbouring voxels (closest-triangle propagation in distance
//    order, as in Batty's SDFGen), signed by the same pseudo-normal test;
//  - beyond the band, the sign of the band's edge along each x-row
//    (scanline): -band deep inside, +band far outside.
#include "model/geometry/sdf_grid.h"
#include "model/geometry/triangle_mesh.h"

namespace endoguide {

// Fills the grid with the signed distance to the closed mesh (negative
// inside, clamped to +-grid.band) on up to `threads` threads (0 = all;
// parallelTasks over brick layers along z): the result does not depend on
// the thread count.
void rasterizeMesh(const TriangleMesh& closed, SdfGrid& grid, int threads = 0);

}  // namespace endoguide
