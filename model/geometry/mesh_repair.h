#pragma once
// Mesh repair: lumen meshes from segmentations are open where the lumen was
// cut (at the trachea and at every cut branch), and their winding is not
// trusted. closeLumenMesh makes them watertight and oriented:
//  1. welds vertices at identical positions (files repeat them per face);
//  2. orients every connected component consistently (normals are not
//     trusted: a breadth-first walk over edges shared by two triangles);
//  3. caps every boundary loop (edges used by one triangle) with a fan of
//     triangles from the loop's centroid, so each cut end becomes a flat-ish lid;
//  4. flips any component whose enclosed (signed) volume is negative, so
//     normals point out of the lumen.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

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

// Each triangle's edge `slot` runs from t[slot] to t[(slot + 1) % 3].
struct EdgeUse {
  std::uint64_t key;  // (min vertex << 32) | max vertex
  int tri, slot;
};

// Every edge use, sorted by (key, triangle, slot): the uses of one edge are
// adjacent (the mesh's edge adjacency; the SDF's edge pseudo-normals too).
std::vector<EdgeUse> edgeUses(const std::vector<Eigen::Vector3i>& triangles);

}  // namespace endoguide
