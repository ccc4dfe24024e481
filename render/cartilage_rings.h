#pragma once
// Where the tissue shader draws cartilage rings (issue 13): C-shaped ridges
// in the trachea and the main bronchi, open posteriorly (the membranous
// wall), at a fixed period along each branch's centerline. Per vertex, the
// branch axis and the arc length along it; absent (zero) in smaller bronchi.
#include <Eigen/Core>
#include <vector>

#include "model/anatomy/centerline.h"
#include "model/geometry/triangle_mesh.h"
#include "render/airway_cells.h"

namespace endoguide {

// (mesh.vertices.size()) per vertex: xyz = the unit branch axis times the
// ring weight in [0, 1] (1 on the cartilage, 0 on the posterior membranous
// wall and beyond generation 1), w = arc length along the branch from its
// start, mm. `posterior` is the patient's back (LPS +y). Vertices take the
// cell (branch) of the triangles that use them.
std::vector<Eigen::Vector4f> cartilageRingCoordinates(
    const TriangleMesh& mesh, const AirwayCells& cells, const CenterlineGraph& graph,
    const Eigen::Vector3d& posterior = Eigen::Vector3d::UnitY());

}  // namespace endoguide
