#pragma once
// A triangle surface mesh, mm, the lumen's wall for rendering; triangles
// wind counter-clockwise seen from outside the lumen (normals point out of the lumen).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace endoguide {

struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;   // (n) positions, mm
  std::vector<Eigen::Vector3f> normals;    // (n) unit vertex normals, or empty
  std::vector<Eigen::Vector3i> triangles;  // (m) vertex indices

  bool empty() const { return triangles.empty(); }
  Eigen::AlignedBox3f bounds() const;
};

// Area-weighted vertex normals from the triangles.
void computeVertexNormals(TriangleMesh& mesh);

}  // namespace endoguide
