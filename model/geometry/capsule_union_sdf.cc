#include "model/geometry/capsule_union_sdf.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <unordered_map>

#include "model/base/parallel_tasks.h"

namespace endoguide {

namespace {

constexpr double kCovered = 1e-7;  // mm: a point this deep inside another capsule is covered

// Capsule ids on a uniform grid of cells (CSR): a capsule is listed in
// every cell its bounding box touches.
class CapsuleIndex {
 public:
  CapsuleIndex(const std::vector<Capsule>& capsules, double cell) : capsules_(capsules) {
    lo_ = Eigen::Vector3d::Constant(INFINITY);
    Eigen::Vector3d hi = -lo_;
    for (const Capsule& c : capsules) {
      lo_ = lo_.cwiseMin(c.a.cwiseMin(c.b) - Eigen::Vector3d::Constant(c.radius));
      hi = hi.cwiseMax(c.a.cwiseMax(c.b) + Eigen::Vector3d::Constant(c.radius));
    }
    cell_ = cell;
    dims_ = (((hi - lo_) / cell).array().floor().cast<int>() + 1).matrix();
    start_.assign(std::size_t(dims_.prod()) + 1, 0);
    forEach([&](std::int64_t k, int) { ++start_[k + 1]; });
    std::partial_sum(start_.begin(), start_.end(), start_.begin());
    ids_.resize(start_.back());
    std::vector<std::int64_t> fill(start_.begin(), start_.end() - 1);
    forEach([&](std::int64_t k, int id) { ids_[fill[k]++] = id; });
  }

  // Is q inside a capsule other than skipA and skipB (by more than kCovered)?
  bool covered(const Eigen::Vector3d& q, int skipA, int skipB = -1) const {
    const std::int64_t k = cellOf(q);
    if (k < 0) return false;
    for (std::int64_t i = start_[k]; i < start_[k + 1]; ++i) {
      const int id = ids_[i];
      if (id != skipA && id != skipB && capsuleDistance(capsules_[id], q) < -kCovered) return true;
    }
    return false;
  }

  // Ids of capsules whose box meets the cube of half-size r around p (sorted, unique).
  void near(const Eigen::Vector3d& p, double r, std::vector<int>& out) const {
    out.clear();
    const Eigen::Vector3i a = clampCell(p - Eigen::Vector3d::Constant(r));
    const Eigen::Vector3i b = clampCell(p + Eigen::Vector3d::Constant(r));
    for (int z = a.z(); z <= b.z(); ++z)
      for (int y = a.y(); y <= b.y(); ++y)
        for (int x = a.x(); x <= b.x(); ++x) {
          const std::int64_t k = x + std::int64_t(dims_.x()) * (y + std::int64_t(dims_.y()) * z);
          out.insert(out.end(), ids_.begin() + start_[k], ids_.begin() + start_[k + 1]);
        }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
  }

 private:
  template <class F>
  void forEach(F f) const {
    for (int id = 0; id < int(capsules_.size()); ++id) {
      const Capsule& c = capsules_[id];
      const Eigen::Vector3i a = clampCell(c.a.cwiseMin(c.b) - Eigen::Vector3d::Constant(c.radius));
      const Eigen::Vector3i b = clampCell(c.a.cwiseMax(c.b) + Eigen::Vector3d::Constant(c.radius));
      for (int z = a.z(); z <= b.z(); ++z)
        for (int y = a.y(); y <= b.y(); ++y)
          for (int x = a.x(); x <= b.x(); ++x)
            f(x + std::int64_t(dims_.x()) * (y + std::int64_t(dims_.y()) * z), id);
    }
  }
  Eigen::Vector3i clampCell(const Eigen::Vector3d& p) const {
    const Eigen::Vector3i c = ((p - lo_) / cell_).array().floor().cast<int>();
    return c.cwiseMax(0).cwiseMin(dims_ - Eigen::Vector3i::Ones());
  }
  std::int64_t cellOf(const Eigen::Vector3d& p) const {
    const Eigen::Vector3i c = ((p - lo_) / cell_).array().floor().cast<int>();
    if ((c.array() < 0).any() || (c.array() >= dims_.array()).any()) return -1;
    return c.x() + std::int64_t(dims_.x()) * (c.y() + std::int64_t(dims_.y()) * c.z());
  }

  const std::vector<Capsule>& capsules_;
  Eigen::Vector3d lo_;
  double cell_ = 1;
  Eigen::Vector3i dims_;
  std::vector<std::int64_t> start_;
  std::vector<int> ids_;
};

// Points on a uniform grid of cells with a nearest-point query. Only the
// cells holding points are stored (a hash of cell -> its run of points):
// 1 mm cells over the real tree's box would be 17 M offsets, 139 MB.
class PointIndex {
 public:
  PointIndex(std::vector<Eigen::Vector3d> points, double cell) : cell_(cell) {
    if (points.empty()) return;
    lo_ = Eigen::Vector3d::Constant(INFINITY);
    Eigen::Vector3d hi = -lo_;
    for (const auto& p : points) lo_ = lo_.cwiseMin(p), hi = hi.cwiseMax(p);
    dims_ = (((hi - lo_) / cell).array().floor().cast<int>() + 1).matrix();
    std::vector<std::pair<std::int64_t, std::uint32_t>> keyed(points.size());
    for (std::size_t i = 0; i < points.size(); ++i)
      keyed[i] = {cellOf(points[i]), std::uint32_t(i)};
    std::sort(keyed.begin(), keyed.end());
    points_.resize(points.size());
    for (std::size_t i = 0; i < keyed.size(); ++i) {
      points_[i] = points[keyed[i].second];
      auto [it, added] = cells_.try_emplace(keyed[i].first, std::uint32_t(i), std::uint32_t(i));
      it->second.second = std::uint32_t(i + 1);
    }
  }

  // Distance from p to the nearest point, if below `limit`; else `limit`.
  double nearest(const Eigen::Vector3d& p, double limit) const {
    if (points_.empty()) return limit;
    double best2 = limit * limit;
    const Eigen::Vector3d g = (p - lo_) / cell_;
    const Eigen::Vector3i c = g.array().floor().cast<int>();
    const int reach = int(std::ceil(limit / cell_)) + 1;
    // Shells of growing Chebyshev radius; stop once a shell cannot be nearer.
    for (int s = 0; s <= reach; ++s) {
      const double shellMin = std::max(0, s - 1) * cell_;
      if (shellMin * shellMin >= best2) break;
      for (int z = c.z() - s; z <= c.z() + s; ++z) {
        if (z < 0 || z >= dims_.z()) continue;
        for (int y = c.y() - s; y <= c.y() + s; ++y) {
          if (y < 0 || y >= dims_.y()) continue;
          const bool face = std::abs(z - c.z()) == s || std::abs(y - c.y()) == s;
          for (int x = c.x() - s; x <= c.x() + s; x += (face || s == 0) ? 1 : 2 * s) {
            if (x >= 0 && x < dims_.x()) {
              const std::int64_t k =
                  x + std::int64_t(dims_.x()) * (y + std::int64_t(dims_.y()) * z);
              const auto it = cells_.find(k);
              if (it != cells_.end())
                for (std::uint32_t i = it->second.first; i < it->second.second; ++i)
                  best2 = std::min(best2, (points_[i] - p).squaredNorm());
            }
            if (s == 0) break;
          }
        }
      }
    }
    return std::sqrt(best2);
  }

 private:
  std::int64_t cellOf(const Eigen::Vector3d& p) const {
    const Eigen::Vector3i c =
        ((p - lo_) / cell_).array().floor().cast<int>().max(0).min(dims_.array() - 1);
    return c.x() + std::int64_t(dims_.x()) * (c.y() + std::int64_t(dims_.y()) * c.z());
  }
  double cell_;
  Eigen::Vector3d lo_ = Eigen::Vector3d::Zero();
  Eigen::Vector3i dims_ = Eigen::Vector3i::Zero();
  std::unordered_map<std::int64_t, std::pair<std::uint32_t, std::uint32_t>> cells_;  // [begin, end)
  std::vector<Eigen::Vector3d> points_;
};

// Where crease points are needed: 1 mm cells near the covered nodes.
class Region {
 public:
  explicit Region(const SdfGrid& grid) : lo_(grid.origin) {
    dims_ = (((grid.maxCorner() - lo_) / kCell).array().floor().cast<int>() + 1).matrix();
    bits_.assign(std::size_t(dims_.prod()), 0);
  }
  // Marks the cells within r (a cube) of p, plus a margin of 2 mm.
  void mark(const Eigen::Vector3d& p, double r) {
    const Eigen::Vector3i a = clampCell(p - Eigen::Vector3d::Constant(r + 2));
    const Eigen::Vector3i b = clampCell(p + Eigen::Vector3d::Constant(r + 2));
    for (int z = a.z(); z <= b.z(); ++z)
      for (int y = a.y(); y <= b.y(); ++y)
        std::fill_n(bits_.begin() + index(a.x(), y, z), b.x() - a.x() + 1, 1);
  }
  bool has(const Eigen::Vector3d& p) const {
    const Eigen::Vector3i c = ((p - lo_) / kCell).array().floor().cast<int>();
    if ((c.array() < 0).any() || (c.array() >= dims_.array()).any()) return false;
    return bits_[index(c.x(), c.y(), c.z())];
  }
  // Any marked cell in the box [lo, hi]?
  bool any(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) const {
    const Eigen::Vector3i a = clampCell(lo), b = clampCell(hi);
    for (int z = a.z(); z <= b.z(); ++z)
      for (int y = a.y(); y <= b.y(); ++y)
        for (int x = a.x(); x <= b.x(); ++x)
          if (bits_[index(x, y, z)]) return true;
    return false;
  }

 private:
  static constexpr double kCell = 1.0;  // mm
  std::int64_t index(int x, int y, int z) const {
    return x + std::int64_t(dims_.x()) * (y + std::int64_t(dims_.y()) * z);
  }
  Eigen::Vector3i clampCell(const Eigen::Vector3d& p) const {
    const Eigen::Vector3i c = ((p - lo_) / kCell).array().floor().cast<int>();
    return c.cwiseMax(0).cwiseMin(dims_ - Eigen::Vector3i::Ones());
  }
  Eigen::Vector3d lo_;
  Eigen::Vector3i dims_;
  std::vector<std::uint8_t> bits_;
};

// The nearest point on a capsule's wall to p (any one if p lies on the axis).
Eigen::Vector3d nearestWallPoint(const Capsule& c, const Eigen::Vector3d& p) {
  const Eigen::Vector3d ab = c.b - c.a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - c.a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  const Eigen::Vector3d axis = c.a + t * ab;
  Eigen::Vector3d d = p - axis;
  if (d.norm() < 1e-12) d = len2 > 0 ? ab.unitOrthogonal() : Eigen::Vector3d::UnitX();
  return axis + c.radius * d.normalized();
}

// A capsule's wall by arc length s along a meridian (s in [-pi r / 2, L +
// pi r / 2]: cap at a, side, cap at b) and the angle phi about its axis.
struct Wall {
  explicit Wall(const Capsule& c) : c(c) {
    const Eigen::Vector3d ab = c.b - c.a;
    length = ab.norm();
    e = length > 1e-12 ? Eigen::Vector3d(ab / length) : Eigen::Vector3d::UnitZ();
    u = e.unitOrthogonal();
    w = e.cross(u);
  }
  double sMin() const { return -M_PI_2 * c.radius; }
  double sMax() const { return length + M_PI_2 * c.radius; }
  Eigen::Vector3d at(double s, const Eigen::Vector2d& dir) const { return at(s, dir.x(), dir.y()); }
  Eigen::Vector3d at(double s, double cosPhi, double sinPhi) const {
    const Eigen::Vector3d n = cosPhi * u + sinPhi * w;
    if (s < 0) {
      const double psi = -s / c.radius;
      return c.a + c.radius * (std::cos(psi) * n - std::sin(psi) * e);
    }
    if (s > length) {
      const double psi = (s - length) / c.radius;
      return c.b + c.radius * (std::cos(psi) * n + std::sin(psi) * e);
    }
    return c.a + s * e + c.radius * n;
  }
  const Capsule& c;
  double length;
  Eigen::Vector3d e, u, w;
};

// Points of the curve where A's wall meets B's, on A's wall: zero crossings
// of B's distance along the edges of an (s, r phi) grid of step `fine`,
// searched only in coarse cells where a crossing is possible (the distance
// is 1-Lipschitz in arc length). The angle is carried as the unit vector
// (cos phi, sin phi): a cell's middle angle is the normalized sum of its
// corners' (no sine or cosine in the refinement).
template <class Wanted>
void creaseOnWall(const Capsule& A, const Capsule& B, double fine, const Wanted& wanted,
                  std::vector<Eigen::Vector3d>& out) {
  using Dir = Eigen::Vector2d;
  const Wall wall(A);
  const double r = A.radius, coarse = std::max(4 * fine, std::min(1.0, r / 4));
  // Only the part of A's wall within reach of B: its axial range.
  const double rho = B.radius + 2 * coarse;
  const double t0 = std::min((B.a - A.a).dot(wall.e), (B.b - A.a).dot(wall.e)) - rho;
  const double t1 = std::max((B.a - A.a).dot(wall.e), (B.b - A.a).dot(wall.e)) + rho;
  auto sOf = [&](double t) {
    if (t <= -r) return wall.sMin();
    if (t >= wall.length + r) return wall.sMax();
    if (t < 0) return -r * std::asin(-t / r);
    if (t > wall.length) return wall.length + r * std::asin((t - wall.length) / r);
    return t;
  };
  const double sLo = sOf(t0), sHi = sOf(t1);
  if (!(sHi > sLo)) return;
  const int ns = std::max(1, int(std::ceil((sHi - sLo) / coarse)));
  const int nphi = std::max(8, int(std::ceil(2 * M_PI * r / coarse)));
  const double ds = (sHi - sLo) / ns, dphi = 2 * M_PI / nphi;
  std::vector<Dir> dirs(nphi);
  for (int j = 0; j < nphi; ++j) dirs[j] = Dir(std::cos(j * dphi), std::sin(j * dphi));
  auto g = [&](double s, const Dir& d) { return capsuleDistance(B, wall.at(s, d)); };
  std::vector<double> grid(std::size_t(ns + 1) * nphi);
  for (int i = 0; i <= ns; ++i)
    for (int j = 0; j < nphi; ++j) grid[i * nphi + j] = g(sLo + i * ds, dirs[j]);
  // Quadtree refinement of the cells that may hold a crossing, down to `fine`;
  // crossings on the leaves' edges by regula falsi (g is smooth at this scale).
  auto root = [&](double sa, Dir pa, double ga, double sb, Dir pb, double gb) {
    for (int it = 0; it < 3; ++it) {
      const double w = ga / (ga - gb), sm = sa + w * (sb - sa);
      const Dir pm = (pa + w * (pb - pa)).normalized();
      const double gm = g(sm, pm);
      if ((gm < 0) == (ga < 0))
        sa = sm, pa = pm, ga = gm;
      else
        sb = sm, pb = pm, gb = gm;
    }
    const double w = ga / (ga - gb);
    out.push_back(wall.at(sa + w * (sb - sa), (pa + w * (pb - pa)).normalized()));
  };
  // A cell: s in [s0, s0 + hs], angles from p0 to p1 (hp radians apart).
  auto refine = [&](auto& self, double s0, const Dir& p0, const Dir& p1, double hs, double hp,
                    double g00, double g10, double g01, double g11) -> void {
    const double size2 = hs * hs + r * r * hp * hp;
    const double least = std::min({std::abs(g00), std::abs(g10), std::abs(g01), std::abs(g11)});
    if (least * least > size2) return;
    if (std::max(hs, r * hp) <= fine) {
      if ((g00 < 0) != (g10 < 0)) root(s0, p0, g00, s0 + hs, p0, g10);
      if ((g00 < 0) != (g01 < 0)) root(s0, p0, g00, s0, p1, g01);
      if ((g10 < 0) != (g11 < 0)) root(s0 + hs, p0, g10, s0 + hs, p1, g11);
      if ((g01 < 0) != (g11 < 0)) root(s0, p1, g01, s0 + hs, p1, g11);
      return;
    }
    const double ms = 0.5 * hs, mp = 0.5 * hp;
    const Dir pm = (p0 + p1).normalized();
    const double gm0 = g(s0 + ms, p0), g0m = g(s0, pm), gmm = g(s0 + ms, pm), g1m = g(s0 + hs, pm),
                 gm1 = g(s0 + ms, p1);
    self(self, s0, p0, pm, ms, mp, g00, gm0, g0m, gmm);
    self(self, s0 + ms, p0, pm, ms, mp, gm0, g10, gmm, g1m);
    self(self, s0, pm, p1, ms, mp, g0m, gmm, g01, gm1);
    self(self, s0 + ms, pm, p1, ms, mp, gmm, g1m, gm1, g11);
  };
  for (int i = 0; i < ns; ++i)
    for (int j = 0; j < nphi; ++j) {
      const int j1 = (j + 1) % nphi;
      const double s0 = sLo + i * ds;
      if (!wanted(wall.at(s0, dirs[j]))) continue;
      refine(refine, s0, dirs[j], dirs[j1], ds, dphi, grid[i * nphi + j], grid[(i + 1) * nphi + j],
             grid[i * nphi + j1], grid[(i + 1) * nphi + j1]);
    }
}

}  // namespace

CapsuleUnionStats rasterizeCapsuleUnion(const std::vector<Capsule>& capsules, SdfGrid& grid,
                                        int threads, double creaseStep) {
  CapsuleUnionStats stats;
  if (capsules.empty()) return stats;
  const double fine = creaseStep > 0 ? creaseStep : 0.12 * grid.spacing;
  double widest = 0;
  for (const Capsule& c : capsules) widest = std::max(widest, c.radius);
  const CapsuleIndex index(capsules, std::max(2.0, widest));
  rasterizeCapsules(capsules, grid, threads);

  // Nodes inside whose deepest capsule's nearest wall point is covered.
  const int nz = grid.dims.z();
  std::vector<std::vector<std::int64_t>> coveredBySlab(nz);
  std::vector<long> insideBySlab(nz, 0);
  // Per 8 x 8 square of a value brick's layer, the capsules that can own a
  // node there first (those within 1 mm of its centre's square, plus
  // half its diagonal): a node inside owned by one of them has the same
  // owner as among its index cell's capsules (every capsule it is inside
  // is among both, in the same order; the rest are farther), so only a
  // node none of them holds is looked up as before.
  constexpr int kBits = SdfGrid::kBrickBits, kMask = SdfGrid::kBrickMask;
  const double halfSquare = std::sqrt(2.0) * 0.5 * kMask * grid.spacing;
  parallelTasks(nz, threads, [&](int k, int) {
    std::vector<int> ids, mine;
    const Eigen::Vector3i nb = grid.brickDims();
    for (int bj = 0; bj < nb.y(); ++bj)
      for (int bi = 0; bi < nb.x(); ++bi) {
        // A tile (+-band everywhere) has no node strictly inside the band.
        const std::size_t b = grid.brickNumber(bi, bj, k >> kBits);
        if (grid.brickKind(b) != SdfGrid::Brick::kValues) continue;
        const float* layer = grid.brickValues(b) + ((k & kMask) << (2 * kBits));
        const int i0 = bi << kBits, j0 = bj << kBits;
        const int ni = std::min(SdfGrid::kBrick, grid.dims.x() - i0),
                  nj = std::min(SdfGrid::kBrick, grid.dims.y() - j0);
        bool any = false;
        for (int lj = 0; lj < nj; ++lj)
          for (int li = 0; li < ni; ++li) {
            const float v = layer[(lj << kBits) | li];
            any |= v < 0 && v > -grid.band;
          }
        if (!any) continue;
        const Eigen::Vector3d centre =
            grid.voxelCenter(i0, j0, k) + 0.5 * kMask * grid.spacing * Eigen::Vector3d(1, 1, 0);
        index.near(centre, halfSquare + 1, ids);
        mine.clear();
        for (int id : ids)
          if (capsuleDistance(capsules[id], centre) < halfSquare + 1) mine.push_back(id);
        for (int lj = 0; lj < nj; ++lj)
          for (int li = 0; li < ni; ++li) {
            const float v = layer[(lj << kBits) | li];
            if (!(v < 0 && v > -grid.band)) continue;
            ++insideBySlab[k];
            const int i = i0 + li, j = j0 + lj;
            const Eigen::Vector3d p = grid.voxelCenter(i, j, k);
            int owner = -1;
            double deepest = INFINITY;
            for (int id : mine) {
              const double d = capsuleDistance(capsules[id], p);
              if (d < deepest) deepest = d, owner = id;
            }
            if (!(deepest < 0)) {  // as before: among the index cell's capsules
              index.near(p, 0, ids);
              owner = -1, deepest = INFINITY;
              for (int id : ids) {
                const double d = capsuleDistance(capsules[id], p);
                if (d < deepest) deepest = d, owner = id;
              }
            }
            if (owner >= 0 && index.covered(nearestWallPoint(capsules[owner], p), owner))
              coveredBySlab[k].push_back(grid.index(i, j, k));
          }
      }
    // In node order (as a pass over the layer's rows would find them).
    std::sort(coveredBySlab[k].begin(), coveredBySlab[k].end());
  });
  std::vector<std::int64_t> covered;
  for (int k = 0; k < nz; ++k) {
    stats.insideNodes += insideBySlab[k];
    covered.insert(covered.end(), coveredBySlab[k].begin(), coveredBySlab[k].end());
  }
  stats.coveredNodes = long(covered.size());
  if (covered.empty()) return stats;

  // Covered nodes: first the nearest uncovered wall point of any capsule.
  std::vector<double> bound(covered.size());
  const int tasks = int(std::min<std::size_t>(covered.size(), 4096));
  auto nodeVoxel = [&](std::int64_t node) {
    const std::int64_t nx = grid.dims.x(), nxy = nx * grid.dims.y();
    return Eigen::Vector3i(int(node % nx), int(node / nx % grid.dims.y()), int(node / nxy));
  };
  auto nodePoint = [&](std::int64_t node) {
    const Eigen::Vector3i v = nodeVoxel(node);
    return grid.voxelCenter(v.x(), v.y(), v.z());
  };
  parallelTasks(tasks, threads, [&](int t, int) {
    std::vector<int> ids;
    for (std::size_t c = covered.size() * t / tasks; c < covered.size() * (t + 1) / tasks; ++c) {
      const Eigen::Vector3d p = nodePoint(covered[c]);
      double best = grid.band;
      index.near(p, best, ids);
      for (int id : ids) {
        const Eigen::Vector3d q = nearestWallPoint(capsules[id], p);
        const double d = (q - p).norm();
        if (d < best && !index.covered(q, id)) best = d;
      }
      bound[c] = best;
    }
  });

  // Then the crease curves of the overlapping pairs, where they may be nearer.
  Region region(grid);
  for (std::size_t c = 0; c < covered.size(); ++c) region.mark(nodePoint(covered[c]), bound[c]);
  const int n = int(capsules.size());
  std::vector<std::vector<Eigen::Vector3d>> creaseOf(n);
  auto wanted = [&](const Eigen::Vector3d& x) { return region.has(x); };
  parallelTasks(n, threads, [&](int a, int) {
    std::vector<int> ids;
    const Capsule& A = capsules[a];
    index.near(0.5 * (A.a + A.b), 0.5 * (A.b - A.a).norm() + A.radius, ids);
    std::vector<Eigen::Vector3d> raw;
    const Eigen::Vector3d ra = Eigen::Vector3d::Constant(A.radius);
    const Eigen::Vector3d aLo = A.a.cwiseMin(A.b) - ra, aHi = A.a.cwiseMax(A.b) + ra;
    for (int b : ids) {
      const Capsule& B = capsules[b];
      // Each pair once, on the narrower wall (less surface to search).
      const bool mine = A.radius < B.radius || (A.radius == B.radius && a < b);
      if (!mine || segmentDistance(A, B) >= A.radius + B.radius) continue;
      const Eigen::Vector3d r = Eigen::Vector3d::Constant(B.radius);
      const Eigen::Vector3d lo = aLo.cwiseMax(B.a.cwiseMin(B.b) - r),
                            hi = aHi.cwiseMin(B.a.cwiseMax(B.b) + r);
      if ((lo.array() > hi.array()).any() || !region.any(lo, hi)) continue;
      raw.clear();
      creaseOnWall(A, B, fine, wanted, raw);
      for (const Eigen::Vector3d& q : raw)
        if (!index.covered(q, a, b)) creaseOf[a].push_back(q);
    }
  });
  std::vector<Eigen::Vector3d> crease;
  for (const auto& c : creaseOf) crease.insert(crease.end(), c.begin(), c.end());
  stats.creasePoints = long(crease.size());
  const PointIndex creaseIndex(std::move(crease), std::max(0.5, 2 * grid.spacing));

  std::vector<double> correction(tasks, 0);
  parallelTasks(tasks, threads, [&](int t, int) {
    for (std::size_t c = covered.size() * t / tasks; c < covered.size() * (t + 1) / tasks; ++c) {
      const std::int64_t node = covered[c];
      const double best = creaseIndex.nearest(nodePoint(node), bound[c]);
      const Eigen::Vector3i v = nodeVoxel(node);
      const float before = grid.at(v.x(), v.y(), v.z());
      const float after = -float(std::min(best, double(grid.band)));
      grid.set(v.x(), v.y(), v.z(), after);
      correction[t] = std::max(correction[t], double(before - after));
    }
  });
  stats.maxCorrectionMm = *std::max_element(correction.begin(), correction.end());
  grid.prune();  // a corrected brick may be -band everywhere now
  return stats;
}

}  // namespace endoguide
