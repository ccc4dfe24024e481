#include "model/geometry/sdf_grid.h"

#include <sys/mman.h>

#include <cstdint>

namespace endoguide {

Eigen::Vector3d SdfGrid::gradient(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d g = (p - origin) / spacing;
  const int i = int(std::floor(g.x())), j = int(std::floor(g.y())), k = int(std::floor(g.z()));
  if (i < 0 || j < 0 || k < 0 || i + 1 >= dims.x() || j + 1 >= dims.y() || k + 1 >= dims.z())
    return Eigen::Vector3d::Zero();
  const double fx = g.x() - i, fy = g.y() - j, fz = g.z() - k;
  auto v = [&](int a, int b, int c) { return double(at(i + a, j + b, k + c)); };
  // Partial derivatives of the trilinear interpolant, per voxel edge.
  const double dx = (1 - fy) * (1 - fz) * (v(1, 0, 0) - v(0, 0, 0)) +
                    fy * (1 - fz) * (v(1, 1, 0) - v(0, 1, 0)) +
                    (1 - fy) * fz * (v(1, 0, 1) - v(0, 0, 1)) + fy * fz * (v(1, 1, 1) - v(0, 1, 1));
  const double dy = (1 - fx) * (1 - fz) * (v(0, 1, 0) - v(0, 0, 0)) +
                    fx * (1 - fz) * (v(1, 1, 0) - v(1, 0, 0)) +
                    (1 - fx) * fz * (v(0, 1, 1) - v(0, 0, 1)) + fx * fz * (v(1, 1, 1) - v(1, 0, 1));
  const double dz = (1 - fx) * (1 - fy) * (v(0, 0, 1) - v(0, 0, 0)) +
                    fx * (1 - fy) * (v(1, 0, 1) - v(1, 0, 0)) +
                    (1 - fx) * fy * (v(0, 1, 1) - v(0, 1, 0)) + fx * fy * (v(1, 1, 1) - v(1, 1, 0));
  return Eigen::Vector3d(dx, dy, dz) / spacing;
}

SdfGrid makeGrid(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double spacing, float band) {
  SdfGrid grid;
  const double margin = band + 2 * spacing;
  grid.spacing = spacing;
  grid.band = band;
  grid.origin = lo.array() - margin;
  const Eigen::Vector3d extent = (hi - lo).array() + 2 * margin;
  grid.dims = (extent / spacing).array().ceil().cast<int>() + 1;
  const std::size_t n = std::size_t(grid.dims.cast<std::int64_t>().prod());
  // Large grids: ask for transparent huge pages before the first touch;
  // page faults dominate the fill otherwise (about 2x on this machine).
  grid.values.reserve(n);
  const std::uintptr_t page = 1 << 21,
                       begin = (std::uintptr_t(grid.values.data()) + page - 1) & ~(page - 1);
  const std::uintptr_t end = (std::uintptr_t(grid.values.data() + n)) & ~(page - 1);
  if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
  grid.values.assign(n, band);
  return grid;
}

}  // namespace endoguide
