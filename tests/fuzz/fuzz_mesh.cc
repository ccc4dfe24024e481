// Surface meshes through the project's own checks (model/anatomy/mesh_airway.h):
// the first byte picks the format (STL, OBJ, PLY, OFF, VTP), the rest is the
// file. A small mesh that reads is also closed (welded, oriented, capped).
#include "model/anatomy/mesh_airway.h"
#include "model/geometry/mesh_repair.h"
#include "model/geometry/mesh_sdf.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace endoguide;
  if (size < 1) return 0;
  static const char* const kExtensions[] = {".stl", ".obj", ".ply", ".off", ".vtp"};
  const std::string path =
      fuzz::writeInput(std::string("mesh") + kExtensions[data[0] % 5], data + 1, size - 1);
  fuzz::acceptInputErrors([&] {
    const TriangleMesh mesh = readSurfaceMesh(path);
    if (mesh.triangles.size() <= 4096) closeLumenMesh(mesh);
  });
  return 0;
}
