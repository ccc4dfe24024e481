#pragma once
// The lumen SDF of a triangle surface mesh.
//
// Meshes from segmentations are open where the lumen was cut: at the trachea
// and at every cut branch. closeLumenMesh makes them watertight first:
//  1. welds vertices at identical positions (files repeat them per face);
//  2. orients every connected component consistently (normals are not
//     trusted: a breadth-first walk over edges shared by two triangles);
//  3. caps every boundary loop (edges used by one triangle) with a fan of
//     triangles from the loop's centroid, so each cut end becomes a flat-ish lid;
//  4. flips any component whose enclosed (signed) volume is negative, so
//     normals point out of the lumen.
// rasterizeMesh then computes, on the SDF grid:
//  - the exact distance to the mesh for voxels within about one voxel of a
//    triangle (bounding box of each triangle grown by one voxel), with the
//    sign from angle-weighted pseudo-normals (Baerentzen & Aanaes 2005) of
//    the closest feature (face, edge or vertex);
//  - out to the band, the exact distance to the closest triangle carried over
//    from neighbouring voxels (closest-triangle propagation in distance
//    order, as in Batty's SDFGen), signed by the same pseudo-normal test;
//  - beyond the band, the sign of the band's edge along each x-row
//    (scanline): -band deep inside, +band far outside.
#include <Eigen/Core>
#include <vector>

#include "model/geometry/sdf_grid.h"
#include "model/geometry/triangle_mesh.h"

namespace endoguide {

struct BoundaryLoop {
  std::vector<int> vertices;  // loop vertex indices into the closed mesh, in order
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  // mean of the loop's vertices, mm
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();   // unit normal of the cap, out of the lumen
  double area = 0;                                     // cap area, mm^2
  double meanRadius = 0;  // mean distance of the loop's vertices from the centroid, mm
};

struct ClosedMesh {
  TriangleMesh mesh;         // welded, oriented, capped; normals point out of the lumen
  int surfaceVertices = 0;   // the first surfaceVertices vertices are the input's (welded)
  int surfaceTriangles = 0;  // the first surfaceTriangles triangles are the input's; caps follow
  std::vector<BoundaryLoop> loops;  // one per capped hole, largest area first
  double volume = 0;                // enclosed volume, mm^3
};

// Welds, orients, caps and orients outward (see above). Drops triangles
// that repeat a vertex.
ClosedMesh closeLumenMesh(const TriangleMesh& mesh);

// The input's triangles of a closed mesh, oriented, with vertex normals:
// the lumen wall for rendering.
TriangleMesh surfaceOf(const ClosedMesh& closed);

// Fills grid.values with the signed distance to the closed mesh (negative
// inside, clamped to +-grid.band) on up to `threads` threads (0 = all;
// parallelTasks over brick layers along z): the result does not depend on
// the thread count.
void rasterizeMesh(const TriangleMesh& closed, SdfGrid& grid, int threads = 0);

}  // namespace endoguide
