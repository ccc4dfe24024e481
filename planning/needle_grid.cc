#include "planning/needle_grid.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <unordered_map>

namespace endoguide {

namespace {

// floor() for values well inside int's range, without the libm call the
// x86-64 baseline makes of std::floor (binning calls it 3 times per row).
inline int floorToInt(double v) {
  const int i = int(v);
  return i - (v < i);
}

}  // namespace

Eigen::Vector3i NeedleGrid::nearest(const Eigen::Vector3d& n) const {
  Eigen::Vector3i i;
  for (int a = 0; a < 3; ++a) i[a] = floorToInt((n[a] - origin[a]) / cell[a] + 0.5);
  return i;
}

namespace {

// Min and max in a form the compiler vectorizes (minpd / maxpd).
std::pair<double, double> range(const std::vector<double>& v) {
  double lo = v[0], hi = v[0];
  for (double x : v) lo = x < lo ? x : lo, hi = x > hi ? x : hi;
  return {lo, hi};
}

}  // namespace

NeedleGrid needleGridFor(const Scans& scans, const NeedleCellSize& cellSize) {
  if (scans.rows() == 0) throw std::logic_error("needleGridFor: no scans");
  const Eigen::Vector3d cell = cellSize.vector();
  if (!(cell.minCoeff() > 0)) throw std::logic_error("needleGridFor: cell sizes must be > 0");
  const std::vector<double>* axes[3] = {&scans.alphaDeg, &scans.betaDeg, &scans.dMm};
  NeedleGrid g;
  g.cell = cell;
  for (int a = 0; a < 3; ++a) {
    const auto [lo, hi] = range(*axes[a]);
    g.origin[a] = std::floor(lo);
    // Grid floor(min) : cell : ceil(max) + cell (Appendix A.3); the nearest
    // point of max is at most one past ceil(max).
    g.dims[a] = int(std::floor((std::ceil(hi) - g.origin[a]) / cell[a])) + 2;
  }
  return g;
}

namespace {

// Grid cell -> dense cell number; a flat table when the grid is small, a hash map otherwise.
class CellNumbers {
 public:
  explicit CellNumbers(std::int64_t gridCells) : dense_(gridCells <= (std::int64_t(1) << 22)) {
    if (dense_) table_.assign(std::size_t(gridCells), -1);
  }
  int& operator[](std::int64_t linear) {
    if (dense_) return table_[std::size_t(linear)];
    return map_.try_emplace(linear, -1).first->second;
  }

 private:
  bool dense_;
  std::vector<int> table_;
  std::unordered_map<std::int64_t, int> map_;
};

}  // namespace

CoverageProblem buildCoverage(const Scans& scans, const NeedleCellSize& cellSize) {
  CoverageProblem pr;
  pr.viewpoints = scans.viewpoints;
  pr.words = (scans.viewpoints + 63) / 64;
  if (scans.rows() == 0) return pr;
  pr.grid = needleGridFor(scans, cellSize);
  const NeedleGrid& g = pr.grid;
  CellNumbers numbers(std::int64_t(g.dims.x()) * g.dims.y() * g.dims.z());
  std::vector<std::int64_t> linear;
  std::vector<std::uint64_t> bits;
  const double* alpha = scans.alphaDeg.data();
  const double* beta = scans.betaDeg.data();
  const double* d = scans.dMm.data();
  const std::int64_t nx = g.dims.x(), nxy = nx * g.dims.y();
  for (std::size_t r = 0; r < scans.rows(); ++r) {
    const int p = scans.viewpoint[r];
    if (p < 0 || p >= scans.viewpoints)
      throw std::logic_error("buildCoverage: viewpoint out of range");
    const std::int64_t lin = floorToInt((alpha[r] - g.origin.x()) / g.cell.x() + 0.5) +
                             nx * floorToInt((beta[r] - g.origin.y()) / g.cell.y() + 0.5) +
                             nxy * floorToInt((d[r] - g.origin.z()) / g.cell.z() + 0.5);
    int& c = numbers[lin];
    if (c < 0) {
      c = int(linear.size());
      linear.push_back(lin);
      bits.resize(bits.size() + pr.words, 0);
    }
    bits[std::size_t(c) * pr.words + p / 64] |= std::uint64_t(1) << (p % 64);
  }
  // Renumber the cells in grid (column-major) order.
  std::vector<int> order(linear.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return linear[a] < linear[b]; });
  pr.bits.resize(bits.size());
  pr.index.resize(order.size());
  pr.count.resize(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) {
    const std::int64_t lin = linear[order[k]];
    const std::int64_t nx = g.dims.x(), ny = g.dims.y();
    pr.index[k] = Eigen::Vector3i(int(lin % nx), int((lin / nx) % ny), int(lin / (nx * ny)));
    const std::uint64_t* src = bits.data() + std::size_t(order[k]) * pr.words;
    std::copy(src, src + pr.words, pr.bits.begin() + std::size_t(k) * pr.words);
    int n = 0;
    for (int w = 0; w < pr.words; ++w) n += std::popcount(src[w]);
    pr.count[k] = n;
  }
  return pr;
}

}  // namespace endoguide
