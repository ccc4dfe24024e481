#pragma once
// The lumen as a signed distance field on a dense regular grid: mm, negative
// inside the lumen. Values beyond the narrow band around the wall are clamped
// to +-band; queries outside the grid return +band (outside the lumen).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <vector>

#include "model/base/check.h"

namespace endoguide {

struct SdfGrid {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // world position of voxel (0,0,0), mm
  double spacing = 1.0;                              // voxel edge, mm
  Eigen::Vector3i dims = Eigen::Vector3i::Zero();    // voxels per axis
  float band = 0.0f;                                 // |values| <= band, mm
  std::vector<float> values;                         // (dims.prod()) x fastest, then y, z; mm

  std::int64_t index(int i, int j, int k) const {
    CHECK(i >= 0 && j >= 0 && k >= 0 && i < dims.x() && j < dims.y() && k < dims.z());
    return i + std::int64_t(dims.x()) * (j + std::int64_t(dims.y()) * k);
  }
  Eigen::Vector3d voxelCenter(int i, int j, int k) const {
    return origin + spacing * Eigen::Vector3d(i, j, k);
  }
  float at(int i, int j, int k) const { return values[index(i, j, k)]; }
  void set(int i, int j, int k, float v) { values[index(i, j, k)] = v; }
  bool empty() const { return values.empty(); }

  // Trilinear value at a world point, mm.
  float value(const Eigen::Vector3d& p) const {
    const double inv = 1.0 / spacing;
    const double gx = (p.x() - origin.x()) * inv, gy = (p.y() - origin.y()) * inv,
                 gz = (p.z() - origin.z()) * inv;
    const int i = int(std::floor(gx)), j = int(std::floor(gy)), k = int(std::floor(gz));
    if (i < 0 || j < 0 || k < 0 || i + 1 >= dims.x() || j + 1 >= dims.y() || k + 1 >= dims.z())
      return band;
    const float fx = float(gx - i), fy = float(gy - j), fz = float(gz - k);
    const std::int64_t sx = 1, sy = dims.x(), sz = std::int64_t(dims.x()) * dims.y();
    const float* c = values.data() + index(i, j, k);
    const float c00 = c[0] + fx * (c[sx] - c[0]);
    const float c10 = c[sy] + fx * (c[sy + sx] - c[sy]);
    const float c01 = c[sz] + fx * (c[sz + sx] - c[sz]);
    const float c11 = c[sz + sy] + fx * (c[sz + sy + sx] - c[sz + sy]);
    const float c0 = c00 + fy * (c10 - c00), c1 = c01 + fy * (c11 - c01);
    return c0 + fz * (c1 - c0);
  }

  // Gradient of the trilinear interpolant at a world point (1/1: mm per mm).
  Eigen::Vector3d gradient(const Eigen::Vector3d& p) const;

  bool contains(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d g = (p - origin) / spacing;
    return g.minCoeff() >= 0 && g.x() < dims.x() - 1 && g.y() < dims.y() - 1 &&
           g.z() < dims.z() - 1;
  }
  Eigen::Vector3d maxCorner() const {
    return origin + spacing * (dims.cast<double>().array() - 1).matrix();
  }
};

// An empty grid covering [lo, hi] (mm) plus a margin, every value = band.
SdfGrid makeGrid(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double spacing, float band);
// A grid on the given lattice (voxel (0,0,0) at `origin`, mm), every value = band.
SdfGrid makeGridAt(const Eigen::Vector3d& origin, double spacing, const Eigen::Vector3i& dims,
                   float band);
// The grid makeGrid(lo, hi, ...) then growGrid(also) would give (the same
// lattice, whole voxels added), allocated once: sized up front for what is
// written later (the proximal extension), so no grown copy is made. An empty
// `also` adds nothing.
SdfGrid makeGrid(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double spacing, float band,
                 const Eigen::AlignedBox3d& also);
// Grows `grid` on its own lattice by whole voxels until it covers [lo, hi]
// (mm): old values are kept (copied, not resampled), new ones are +band.
// Nothing is copied when the grid covers [lo, hi] already.
void growGrid(SdfGrid& grid, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi);

}  // namespace endoguide
