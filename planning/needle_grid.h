#pragma once
// The discretized needle parameter domain N^Delta (Def. 2.2.2) and its cells
// with their viewpoint sets V_i (Def. 2.2.3), as the dissertation's
// Appendix A.3 builds them: per axis, grid points at floor(min) + i * cell;
// each needle parameter goes to its nearest grid point (ties upward, as
// Matlab's interp1 'nearest'); the grid point is the cell's centre n_i^c.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "planning/scans.h"

namespace endoguide {

struct NeedleCellSize {
  double alphaDeg = 5;  // deg
  double betaDeg = 5;   // deg
  double dMm = 2;       // mm
  Eigen::Vector3d vector() const { return {alphaDeg, betaDeg, dMm}; }
};

struct NeedleGrid {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // floor(min) per axis: deg, deg, mm
  Eigen::Vector3d cell = Eigen::Vector3d::Ones();    // cell edge per axis: deg, deg, mm
  Eigen::Vector3i dims = Eigen::Vector3i::Zero();    // grid points per axis

  // Nearest grid point per axis of a needle parameter (alpha, beta, d).
  Eigen::Vector3i nearest(const Eigen::Vector3d& n) const;
  Eigen::Vector3d center(const Eigen::Vector3i& index) const {
    return origin + (index.cast<double>().array() * cell.array()).matrix();
  }
  // alpha fastest, then beta, then d: Matlab's column-major order.
  std::int64_t linear(const Eigen::Vector3i& i) const {
    return i.x() + std::int64_t(dims.x()) * (i.y() + std::int64_t(dims.y()) * i.z());
  }
};

// The grid spanning all rows of `scans` (Appendix A.3). Scans must not be empty.
NeedleGrid needleGridFor(const Scans& scans, const NeedleCellSize& cell);

// A coverage instance: the non-empty cells of N^Delta, each with V_i as a
// bitset over the viewpoints. Cells are in Matlab's column-major grid order,
// so "first maximum" means the same cell as max(Proj(:)) in Appendix A.3.
struct CoverageProblem {
  int viewpoints = 0;                  // |P|
  int words = 0;                       // 64-bit words per bitset: ceil(|P| / 64)
  NeedleGrid grid;                     // the grid the cells live on
  std::vector<Eigen::Vector3i> index;  // (cells) grid index per cell
  std::vector<std::uint64_t> bits;     // (cells * words) V_i, bit p = viewpoint p
  std::vector<int> count;              // (cells) |V_i|

  int cells() const { return int(index.size()); }
  const std::uint64_t* set(int c) const { return bits.data() + std::size_t(c) * words; }
  Eigen::Vector3d center(int c) const { return grid.center(index[c]); }  // n_i^c: deg, deg, mm
};

// Lines 1-8 of Algorithm 2.1: bins every row of `scans` into its cell.
CoverageProblem buildCoverage(const Scans& scans, const NeedleCellSize& cell);

}  // namespace endoguide
