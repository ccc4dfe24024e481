#pragma once
// Surface mesh files: STL, OBJ, PLY, OFF, glTF (assimp) and VTP (VTK). The
// readers' own gaps are closed here: empty and truncated files, face indices
// out of range and headers that promise more than the file holds are
// InputErrors before assimp sees the file.
#include <string>

#include "model/geometry/triangle_mesh.h"

namespace endoguide {

// Reads a surface mesh, every coordinate times `scale`. InputError for an
// unreadable, empty or malformed file.
TriangleMesh readSurfaceMesh(const std::string& path, double scale = 1.0);

// Writes a mesh as STL (binary), PLY (binary), OBJ or VTP (by extension), atomically.
void writeSurfaceMesh(const TriangleMesh& mesh, const std::string& path);

// InputError naming `source` for a mesh without triangles, with a
// non-finite vertex or with a vertex index out of range.
void checkSurfaceMesh(const TriangleMesh& mesh, const std::string& source);

}  // namespace endoguide
