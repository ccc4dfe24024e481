#pragma once
// Airways from lumen surface meshes: STL, OBJ, PLY, OFF, glTF (assimp), VTP (VTK).
#include <string>

#include "model/anatomy/airway.h"
#include "model/geometry/triangle_mesh.h"

namespace endoguide {

// Reads a surface mesh, every coordinate times `scale`. InputError for an
// unreadable, empty or malformed file.
TriangleMesh readSurfaceMesh(const std::string& path, double scale = 1.0);

// Writes a mesh as STL (binary), PLY (binary), OBJ or VTP (by extension), atomically.
void writeSurfaceMesh(const TriangleMesh& mesh, const std::string& path);

// The Airway of a lumen mesh: SDF with a robust inside/outside decision, the
// centerline graph extracted from the lumen, the landmarks.
Airway airwayFromMesh(const TriangleMesh& mesh, const std::string& source,
                      const AirwayOptions& options);

}  // namespace endoguide
