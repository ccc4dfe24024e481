#include "model/geometry/capsule_sdf.h"

#include <algorithm>
#include <thread>

namespace endoguide {

double capsuleDistance(const Capsule& c, const Eigen::Vector3d& p) {
  const Eigen::Vector3d ab = c.b - c.a, ap = p - c.a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp(ap.dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (ap - t * ab).norm() - c.radius;
}

namespace {

void rasterizeSlab(const std::vector<Capsule>& capsules, SdfGrid& grid, int k0, int k1) {
  const double reach = grid.band + grid.spacing;
  for (const Capsule& c : capsules) {
    const Eigen::Vector3d lo = c.a.cwiseMin(c.b) - Eigen::Vector3d::Constant(c.radius + reach);
    const Eigen::Vector3d hi = c.a.cwiseMax(c.b) + Eigen::Vector3d::Constant(c.radius + reach);
    const Eigen::Vector3i ilo =
        ((lo - grid.origin) / grid.spacing).array().floor().cast<int>().max(0);
    const Eigen::Vector3i ihi =
        ((hi - grid.origin) / grid.spacing).array().ceil().cast<int>().min(grid.dims.array() - 1);
    const Eigen::Vector3d ab = c.b - c.a;
    const double len2 = std::max(ab.squaredNorm(), 1e-300);
    const double far2 = (c.radius + grid.band) * (c.radius + grid.band);
    for (int k = std::max(ilo.z(), k0); k <= std::min(ihi.z(), k1 - 1); ++k)
      for (int j = ilo.y(); j <= ihi.y(); ++j) {
        float* row = grid.values.data() + grid.index(0, j, k);
        Eigen::Vector3d ap = grid.voxelCenter(ilo.x(), j, k) - c.a;
        for (int i = ilo.x(); i <= ihi.x(); ++i, ap.x() += grid.spacing) {
          const double t = std::clamp(ap.dot(ab) / len2, 0.0, 1.0);
          const double d2 = (ap - t * ab).squaredNorm();
          if (d2 >= far2) continue;  // beyond the band: stays clamped
          const float d = float(std::sqrt(d2) - c.radius);
          row[i] = std::min(row[i], std::max(d, -grid.band));
        }
      }
  }
}

}  // namespace

void rasterizeCapsules(const std::vector<Capsule>& capsules, SdfGrid& grid, int threads) {
  if (threads <= 0) threads = int(std::max(1u, std::thread::hardware_concurrency()));
  threads = std::min(threads, grid.dims.z());
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) {
    const int k0 = int(std::int64_t(grid.dims.z()) * t / threads);
    const int k1 = int(std::int64_t(grid.dims.z()) * (t + 1) / threads);
    pool.emplace_back(rasterizeSlab, std::cref(capsules), std::ref(grid), k0, k1);
  }
  for (auto& th : pool) th.join();
}

}  // namespace endoguide
