#include "render/airway_normals.h"

#include <algorithm>
#include <cmath>

#include "model/base/check.h"
#include "model/base/parallel_tasks.h"

namespace endoguide {

std::vector<Eigen::Vector3f> sdfVertexNormals(const TriangleMesh& mesh, const SdfGrid& sdf,
                                              const std::vector<Eigen::Vector3f>& fallback,
                                              double reachVoxels) {
  CHECK(fallback.size() == mesh.vertices.size());
  std::vector<Eigen::Vector3f> out = fallback;
  if (sdf.empty()) return out;
  CHECK(reachVoxels > 0);
  const double h = reachVoxels * sdf.spacing;
  const float cos60 = 0.5f;
  // Blocks of vertices on the model's worker pool: each normal depends on its vertex only, so
  // the result does not depend on the thread count.
  constexpr int kBlock = 8192;
  const int n = int(mesh.vertices.size()), blocks = (n + kBlock - 1) / kBlock;
  parallelTasks(blocks, 0, [&](int block, int) {
    for (int i = block * kBlock; i < std::min(n, (block + 1) * kBlock); ++i) {
      const Eigen::Vector3d p = mesh.vertices[i].cast<double>();
      if (!sdf.contains(p - Eigen::Vector3d::Constant(h)) ||
          !sdf.contains(p + Eigen::Vector3d::Constant(h)))
        continue;
      Eigen::Vector3f g;
      for (int a = 0; a < 3; ++a) {
        const Eigen::Vector3d e = h * Eigen::Vector3d::Unit(a);
        g[a] = sdf.value(p + e) - sdf.value(p - e);
      }
      const float len = g.norm();
      if (!(len > 1e-3f * float(h))) continue;  // flat: outside the band, or no wall here
      g /= len;
      if (g.dot(fallback[i]) >= cos60 * fallback[i].norm()) out[i] = g;
    }
  });
  return out;
}

}  // namespace endoguide
