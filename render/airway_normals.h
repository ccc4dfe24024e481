#pragma once
// Vertex normals of the airway's wall for the wet look's highlight (issue 13).
// The surface extracted from the SDF has only ~2 voxels across the radius of a
// 1 mm bronchus at 0.5 mm spacing: its triangles' normals scatter ~13 deg
// around the true wall normal (area-weighted over a vertex's triangles, the
// real tree's small bronchi), and the sharp highlight (half width ~4.5 deg)
// turned each triangle into a flat bright patch. The SDF's central
// differences at the vertex (half a voxel each way, of the trilinear field)
// are within ~3 deg of the true normal there.
#include <Eigen/Core>
#include <vector>

#include "model/geometry/sdf_grid.h"
#include "model/geometry/triangle_mesh.h"

namespace endoguide {

// Unit normals out of the lumen, one per vertex of `mesh`: the SDF's central
// differences (at `reachVoxels` SDF voxels either side of the vertex) where the
// SDF has a gradient at the vertex and it is within 60 deg of `fallback`'s
// normal (`fallback`: the mesh's own, of the same size); `fallback`'s
// elsewhere (outside the grid, beyond the band, across a wall thinner than a
// voxel).
// The coarse level's vertices (render/airway_lod.h: every second voxel) take
// the fine SDF's differences over a coarse voxel either side (reachVoxels 2):
// at half a fine voxel, the normals of the wide branches' coarse walls near
// the camera erred by a few degrees in patches a few millimetres across, and
// the sharp highlight's edge ran in a zigzag along the coarse triangles.
std::vector<Eigen::Vector3f> sdfVertexNormals(const TriangleMesh& mesh, const SdfGrid& sdf,
                                              const std::vector<Eigen::Vector3f>& fallback,
                                              double reachVoxels = 0.5);

}  // namespace endoguide
