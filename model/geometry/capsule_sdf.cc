#include "model/geometry/capsule_sdf.h"

#include <algorithm>

#include "model/base/parallel_tasks.h"

namespace endoguide {

double capsuleDistance(const Capsule& c, const Eigen::Vector3d& p) {
  const Eigen::Vector3d ab = c.b - c.a, ap = p - c.a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp(ap.dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (ap - t * ab).norm() - c.radius;
}

namespace {

void rasterizeSlab(const std::vector<Capsule>& capsules, SdfGrid& grid, int k0, int k1) {
  const double reach = grid.band + grid.spacing, h = grid.spacing;
  for (const Capsule& c : capsules) {
    const Eigen::Vector3d lo = c.a.cwiseMin(c.b) - Eigen::Vector3d::Constant(c.radius + reach);
    const Eigen::Vector3d hi = c.a.cwiseMax(c.b) + Eigen::Vector3d::Constant(c.radius + reach);
    const Eigen::Vector3i ilo =
        ((lo - grid.origin) / grid.spacing).array().floor().cast<int>().max(0);
    const Eigen::Vector3i ihi =
        ((hi - grid.origin) / grid.spacing).array().ceil().cast<int>().min(grid.dims.array() - 1);
    const Eigen::Vector3d ab = c.b - c.a;
    const double len2 = std::max(ab.squaredNorm(), 1e-300), inv = 1 / len2;
    const double far2 = (c.radius + grid.band) * (c.radius + grid.band);
    for (int k = std::max(ilo.z(), k0); k <= std::min(ihi.z(), k1 - 1); ++k)
      for (int j = ilo.y(); j <= ihi.y(); ++j) {
        float* row = grid.values.data() + grid.index(0, j, k);
        // Along the row, |ap|^2 and ap . ab change by fixed steps: no division per voxel.
        const Eigen::Vector3d ap = grid.voxelCenter(ilo.x(), j, k) - c.a;
        double dot = ap.dot(ab), n2 = ap.squaredNorm(), x = ap.x();
        for (int i = ilo.x(); i <= ihi.x(); ++i) {
          const double t = std::clamp(dot * inv, 0.0, 1.0);
          const double d2 = n2 - t * (2 * dot - t * len2);
          if (d2 < far2) {  // beyond the band: stays clamped
            const float d = float(std::sqrt(std::max(d2, 0.0)) - c.radius);
            row[i] = std::min(row[i], std::max(d, -grid.band));
          }
          dot += h * ab.x();
          n2 += h * (2 * x + h);
          x += h;
        }
      }
  }
}

}  // namespace

void rasterizeCapsules(const std::vector<Capsule>& capsules, SdfGrid& grid, int threads) {
  // z-slabs of 8 planes: tasks write disjoint voxels.
  const int slabs = (grid.dims.z() + 7) / 8;
  parallelTasks(slabs, threads, [&](int s, int) {
    rasterizeSlab(capsules, grid, 8 * s, std::min(grid.dims.z(), 8 * s + 8));
  });
}

}  // namespace endoguide
