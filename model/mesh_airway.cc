#include "model/mesh_airway.h"

#include "model/error.h"

// Placeholder until the mesh importer lands (issue 2, in progress).
namespace endoguide {
TriangleMesh readSurfaceMesh(const std::string& path, double) {
  throw inputError(path, 0, "surface meshes are not supported yet");
}
void writeSurfaceMesh(const TriangleMesh&, const std::string& path) {
  throw inputError(path, 0, "mesh output is not supported yet");
}
Airway airwayFromMesh(const TriangleMesh&, const std::string& source, const AirwayOptions&) {
  throw inputError(source, 0, "surface meshes are not supported yet");
}
}  // namespace endoguide
