#pragma once
// Airways from lumen surface meshes (read by mesh_file.h, included here for
// the callers that read the file and build the airway).
#include <string>

#include "model/anatomy/airway.h"
#include "model/anatomy/mesh_file.h"
#include "model/geometry/triangle_mesh.h"

namespace endoguide {

// The Airway of a lumen mesh: SDF with a robust inside/outside decision, the
// centerline graph extracted from the lumen, the landmarks.
Airway airwayFromMesh(const TriangleMesh& mesh, const std::string& source,
                      const AirwayOptions& options);

}  // namespace endoguide
