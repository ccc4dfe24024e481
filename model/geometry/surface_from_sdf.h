#pragma once
// The lumen's wall as the zero level set of its SDF (VTK flying edges).
#include "model/geometry/sdf_grid.h"
#include "model/geometry/triangle_mesh.h"

namespace endoguide {

// Extracts the iso-surface sdf = 0; the result's normals point out of the
// lumen. The grid is read in slabs of `slabCells` voxel layers along z (each
// a dense copy of its layers only, one plane shared with the next slab):
// every slab's flying edges run on the grid's own lattice (its extent, not a
// shifted origin), so the vertices of a shared plane come out bit for bit
// the same from both sides and are merged: the triangles (as vertex
// positions) are those of one pass over the whole grid.
TriangleMesh surfaceFromSdf(const SdfGrid& sdf, int slabCells = 32);

}  // namespace endoguide
