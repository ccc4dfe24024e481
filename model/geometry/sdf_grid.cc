#include "model/geometry/sdf_grid.h"

#include <sys/mman.h>

#include <algorithm>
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

namespace {

// Voxels to add below and above so that `grid`'s lattice covers [lo, hi].
void coverage(const SdfGrid& grid, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
              Eigen::Vector3i& addLo, Eigen::Vector3i& addHi) {
  const double h = grid.spacing;
  addLo = ((grid.origin - lo) / h).array().ceil().cast<int>().max(0);
  addHi = ((hi - grid.maxCorner()) / h).array().ceil().cast<int>().max(0);
}

// The lattice of makeGrid: origin, spacing, dims; no values.
SdfGrid lattice(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double spacing, float band) {
  SdfGrid grid;
  const double margin = band + 2 * spacing;
  grid.spacing = spacing;
  grid.band = band;
  grid.origin = lo.array() - margin;
  const Eigen::Vector3d extent = (hi - lo).array() + 2 * margin;
  grid.dims = (extent / spacing).array().ceil().cast<int>() + 1;
  return grid;
}

// Every value = band.
void allocate(SdfGrid& grid) {
  const std::size_t n = std::size_t(grid.dims.cast<std::int64_t>().prod());
  // Large grids: ask for transparent huge pages before the first touch;
  // page faults dominate the fill otherwise (about 2x on this machine).
  grid.values.clear();
  grid.values.shrink_to_fit();
  grid.values.reserve(n);
  const std::uintptr_t page = 1 << 21,
                       begin = (std::uintptr_t(grid.values.data()) + page - 1) & ~(page - 1);
  const std::uintptr_t end = (std::uintptr_t(grid.values.data() + n)) & ~(page - 1);
  if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
  grid.values.assign(n, grid.band);
}

}  // namespace

SdfGrid makeGrid(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double spacing, float band) {
  SdfGrid grid = lattice(lo, hi, spacing, band);
  allocate(grid);
  return grid;
}

SdfGrid makeGridAt(const Eigen::Vector3d& origin, double spacing, const Eigen::Vector3i& dims,
                   float band) {
  CHECK(spacing > 0 && (dims.array() >= 0).all());
  SdfGrid grid;
  grid.origin = origin;
  grid.spacing = spacing;
  grid.dims = dims;
  grid.band = band;
  allocate(grid);
  return grid;
}

SdfGrid makeGrid(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double spacing, float band,
                 const Eigen::AlignedBox3d& also) {
  SdfGrid grid = lattice(lo, hi, spacing, band);
  if (!also.isEmpty()) {
    Eigen::Vector3i addLo, addHi;
    coverage(grid, also.min(), also.max(), addLo, addHi);
    grid.origin -= spacing * addLo.cast<double>();
    grid.dims += addLo + addHi;
  }
  allocate(grid);
  return grid;
}

void growGrid(SdfGrid& grid, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  Eigen::Vector3i addLo, addHi;
  coverage(grid, lo, hi, addLo, addHi);
  if (addLo.isZero() && addHi.isZero()) return;
  SdfGrid grown;
  grown.spacing = grid.spacing;
  grown.band = grid.band;
  grown.origin = grid.origin - grid.spacing * addLo.cast<double>();
  grown.dims = grid.dims + addLo + addHi;
  allocate(grown);
  for (int k = 0; k < grid.dims.z(); ++k)
    for (int j = 0; j < grid.dims.y(); ++j)
      std::copy_n(grid.values.begin() + grid.index(0, j, k), grid.dims.x(),
                  grown.values.begin() + grown.index(addLo.x(), j + addLo.y(), k + addLo.z()));
  grid = std::move(grown);
}

}  // namespace endoguide
