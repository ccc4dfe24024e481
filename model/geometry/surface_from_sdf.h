#pragma once
// The lumen's wall as the zero level set of its SDF (VTK flying edges).
#include "model/geometry/sdf_grid.h"
#include "model/geometry/triangle_mesh.h"

namespace endoguide {

// Extracts the iso-surface sdf = 0; the result's normals point out of the lumen.
TriangleMesh surfaceFromSdf(const SdfGrid& sdf);

}  // namespace endoguide
