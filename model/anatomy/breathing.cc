#include "model/anatomy/breathing.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <utility>

#include "model/base/parallel_tasks.h"

namespace endoguide {

double breathingLength(double amplitude, double state) {
  return 1 + amplitude * state;
}

double breathingScale(double amplitude, double from, double to) {
  return breathingLength(amplitude, to) / breathingLength(amplitude, from);
}

CenterlineDeformation breathingDeformation(const CenterlineGraph& graph, double scale) {
  if (!(scale > 0)) throw std::invalid_argument("breathingDeformation: scale must be > 0");
  CenterlineDeformation d;
  const std::size_t n = graph.branches.size();
  d.from.resize(n), d.to.resize(n), d.scale.assign(n, 1.0);
  for (std::size_t i = 0; i < n; ++i) {
    const Branch& b = graph.branches[i];
    d.from[i] = b.points.front();
    if (b.parent < 0) {  // the trachea is held
      d.to[i] = d.from[i];
      continue;
    }
    d.scale[i] = scale;
    // Parents come before children: the branch's start (its parent's end) under the
    // parent's map.
    const std::size_t p = std::size_t(b.parent);
    d.to[i] = d.to[p] + d.scale[p] * (d.from[i] - d.from[p]);
  }
  return d;
}

CenterlineGraph deformCenterline(const CenterlineGraph& graph, const CenterlineDeformation& d) {
  if (d.scale.size() != graph.branches.size())
    throw std::invalid_argument("deformCenterline: deformation of another graph");
  CenterlineGraph out = graph;
  for (std::size_t i = 0; i < out.branches.size(); ++i) {
    Branch& b = out.branches[i];
    if (d.scale[i] == 1.0 && d.to[i] == d.from[i]) continue;  // exactly as it was
    for (Eigen::Vector3d& x : b.points) x = d.to[i] + d.scale[i] * (x - d.from[i]);
    for (double& r : b.radii) r *= d.scale[i];
  }
  return out;
}

namespace {

// p's displacement given its nearest segment (branch i, segment) of `graph`.
Eigen::Vector3d displacementFrom(const CenterlineGraph& graph, const CenterlineDeformation& d,
                                 const Eigen::Vector3d& p, std::size_t i, std::size_t segment) {
  const Branch& b = graph.branches[i];
  const double s = d.scale[i];
  if (s == 1.0 && d.to[i] == d.from[i]) return Eigen::Vector3d::Zero();
  const Eigen::Vector3d a = b.points[segment], e = b.points[segment + 1];
  const double len2 = (e - a).squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(e - a) / len2, 0.0, 1.0) : 0.0;
  const Eigen::Vector3d c = a + t * (e - a);
  const double r = b.radii[segment] + t * (b.radii[segment + 1] - b.radii[segment]);
  const Eigen::Vector3d moved = d.to[i] + s * (c - d.from[i]);
  Eigen::Vector3d out = moved - c;
  const double off = (p - c).norm();
  if (off > 1e-12) out += (s - 1) * r * (p - c) / off;
  return out;
}

// The graph's segments bucketed on a coarse lattice: a cell lists every segment within `reach`
// of it, in (branch, segment) order, so the nearest segment of a point within `reach` is found
// among its own cell's.
class SegmentIndex {
 public:
  SegmentIndex(const CenterlineGraph& g, double cell, double reach) : g_(g), cell_(cell) {
    Eigen::AlignedBox3d box;
    for (const Branch& b : g.branches)
      for (const Eigen::Vector3d& x : b.points) box.extend(x);
    const Eigen::Vector3d pad = Eigen::Vector3d::Constant(reach + cell);
    origin_ = box.min() - pad;
    for (int a = 0; a < 3; ++a)
      dims_[a] = int(std::ceil((box.max()[a] + pad[a] - origin_[a]) / cell)) + 1;
    cells_.resize(std::size_t(dims_.x()) * dims_.y() * dims_.z());
    for (std::size_t i = 0; i < g.branches.size(); ++i) {
      const Branch& b = g.branches[i];
      for (std::size_t s = 0; s + 1 < b.points.size(); ++s) {
        const Eigen::Vector3d lo = b.points[s].cwiseMin(b.points[s + 1]).array() - reach;
        const Eigen::Vector3d hi = b.points[s].cwiseMax(b.points[s + 1]).array() + reach;
        const Eigen::Vector3i l = cellOf(lo), h = cellOf(hi);
        for (int z = l.z(); z <= h.z(); ++z)
          for (int y = l.y(); y <= h.y(); ++y)
            for (int x = l.x(); x <= h.x(); ++x) cells_[linear({x, y, z})].push_back({i, s});
      }
    }
  }
  // The nearest segment among p's cell's (false: none there, p is beyond `reach` of all).
  bool nearest(const Eigen::Vector3d& p, std::size_t& branch, std::size_t& segment) const {
    const Eigen::Vector3i c = cellOf(p);
    if ((c.array() < 0).any() || (c.array() >= dims_.array()).any()) return false;
    double best = std::numeric_limits<double>::infinity();
    for (const auto& [i, s] : cells_[linear(c)]) {
      const Eigen::Vector3d a = g_.branches[i].points[s], e = g_.branches[i].points[s + 1];
      const double len2 = (e - a).squaredNorm();
      const double t = len2 > 0 ? std::clamp((p - a).dot(e - a) / len2, 0.0, 1.0) : 0.0;
      const double d = (a + t * (e - a) - p).squaredNorm();
      if (d < best) best = d, branch = i, segment = s;
    }
    return std::isfinite(best);
  }

 private:
  Eigen::Vector3i cellOf(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d g = (p - origin_) / cell_;
    return {int(std::floor(g.x())), int(std::floor(g.y())), int(std::floor(g.z()))};
  }
  std::size_t linear(const Eigen::Vector3i& c) const {
    return std::size_t(c.x()) +
           std::size_t(dims_.x()) * (std::size_t(c.y()) + std::size_t(dims_.y()) * c.z());
  }
  const CenterlineGraph& g_;
  double cell_;
  Eigen::Vector3d origin_;
  Eigen::Vector3i dims_;
  std::vector<std::vector<std::pair<std::size_t, std::size_t>>> cells_;
};

}  // namespace

Eigen::Vector3d breathingDisplacement(const CenterlineGraph& graph, const CenterlineDeformation& d,
                                      const Eigen::Vector3d& p) {
  std::size_t segment = 0;
  const int i = graph.nearestBranch(p, nullptr, &segment);
  if (i < 0) return Eigen::Vector3d::Zero();
  return displacementFrom(graph, d, p, std::size_t(i), segment);
}

SdfGrid deformSdf(const SdfGrid& sdf, const CenterlineGraph& graph, double scale, double nodeMm,
                  int threads) {
  if (!(nodeMm > 0)) throw std::invalid_argument("deformSdf: node spacing must be > 0");
  const CenterlineGraph moved = deformCenterline(graph, breathingDeformation(graph, scale));
  const CenterlineDeformation back = breathingDeformation(moved, 1 / scale);
  Eigen::AlignedBox3d box(sdf.origin, sdf.maxCorner());
  double widest = 0;
  for (const Branch& b : moved.branches)
    for (double r : b.radii) widest = std::max(widest, r);
  const Eigen::Vector3d pad = Eigen::Vector3d::Constant(widest + sdf.band + 2 * sdf.spacing);
  for (const Branch& b : moved.branches)
    for (const Eigen::Vector3d& x : b.points) box.extend(x - pad).extend(x + pad);
  SdfGrid out = makeGrid(box.min(), box.max(), sdf.spacing, sdf.band);
  // The backward displacement on a coarse lattice over the new grid.
  const Eigen::Vector3d o = out.origin;
  const Eigen::Vector3d extent = out.maxCorner() - o;
  Eigen::Vector3i n;
  for (int a = 0; a < 3; ++a) n[a] = int(std::ceil(extent[a] / nodeMm)) + 2;
  std::vector<Eigen::Vector3f> field(std::size_t(n.x()) * n.y() * n.z());
  const auto node = [&](int i, int j, int k) -> Eigen::Vector3f& {
    return field[std::size_t(i) + std::size_t(n.x()) * (std::size_t(j) + std::size_t(n.y()) * k)];
  };
  // Beyond `reach` of every centerline the lumen is farther than the band (the field is
  // +band there before and after): no displacement.
  const double reach = widest + sdf.band + 2 * nodeMm;
  const SegmentIndex index(moved, 8.0, reach);
  parallelTasks(n.z(), threads, [&](int k, int) {
    for (int j = 0; j < n.y(); ++j)
      for (int i = 0; i < n.x(); ++i) {
        const Eigen::Vector3d y = o + nodeMm * Eigen::Vector3d(i, j, k);
        std::size_t b = 0, seg = 0;
        node(i, j, k) =
            index.nearest(y, b, seg)
                ? Eigen::Vector3f(displacementFrom(moved, back, y, b, seg).cast<float>())
                : Eigen::Vector3f::Zero();
      }
  });
  // An output brick whose samples all land where the source is +band (its
  // +band tiles, or outside it) is +band exactly (the trilinear value of
  // eight equal corners is that value), as `out` already is: skipped. The
  // samples of a brick lie in its box moved by the range of the
  // displacement over the lattice cells it meets (trilinear: within its
  // corners' range), widened by a voxel for the interpolation's corners.
  constexpr int kB = SdfGrid::kBrick;
  const Eigen::Vector3i nb = out.brickDims();
  std::vector<std::uint8_t> plus(std::size_t(nb.cast<std::int64_t>().prod()), 0);
  parallelTasks(nb.z(), threads, [&](int bk, int) {
    for (int bj = 0; bj < nb.y(); ++bj)
      for (int bi = 0; bi < nb.x(); ++bi) {
        const Eigen::Vector3i v0 = kB * Eigen::Vector3i(bi, bj, bk);
        const Eigen::Vector3i v1 = (v0.array() + kB - 1).min(out.dims.array() - 1);
        const Eigen::Vector3d x0 = out.voxelCenter(v0.x(), v0.y(), v0.z());
        const Eigen::Vector3d x1 = out.voxelCenter(v1.x(), v1.y(), v1.z());
        Eigen::Vector3i c0, c1;
        for (int a = 0; a < 3; ++a) {
          c0[a] = std::clamp(int((x0[a] - o[a]) / nodeMm), 0, n[a] - 2);
          c1[a] = std::clamp(int((x1[a] - o[a]) / nodeMm), 0, n[a] - 2) + 1;
        }
        Eigen::Vector3f umin = Eigen::Vector3f::Constant(INFINITY), umax = -umin;
        for (int c = c0.z(); c <= c1.z(); ++c)
          for (int b = c0.y(); b <= c1.y(); ++b)
            for (int a = c0.x(); a <= c1.x(); ++a)
              umin = umin.cwiseMin(node(a, b, c)), umax = umax.cwiseMax(node(a, b, c));
        if (!umin.allFinite() || !umax.allFinite()) continue;
        const double slack = 1e-3 * sdf.spacing;  // >> the rounding of x + u
        const Eigen::Vector3d lo = x0 + umin.cast<double>() - Eigen::Vector3d::Constant(slack);
        const Eigen::Vector3d hi = x1 + umax.cast<double>() + Eigen::Vector3d::Constant(slack);
        // The source voxels those samples may read (value(): floor and floor + 1).
        Eigen::Vector3i s0, s1;
        bool outside = false;
        for (int a = 0; a < 3; ++a) {
          s0[a] = std::max(0, int(std::floor((lo[a] - sdf.origin[a]) / sdf.spacing)));
          s1[a] =
              std::min(sdf.dims[a] - 1, int(std::floor((hi[a] - sdf.origin[a]) / sdf.spacing)) + 1);
          outside = outside || s0[a] > s1[a];
        }
        bool allPlus = true;
        for (int sk = s0.z() / kB; !outside && allPlus && sk <= s1.z() / kB; ++sk)
          for (int sj = s0.y() / kB; allPlus && sj <= s1.y() / kB; ++sj)
            for (int si = s0.x() / kB; allPlus && si <= s1.x() / kB; ++si)
              allPlus = sdf.brickKind(sdf.brickNumber(si, sj, sk)) == SdfGrid::Brick::kPlus;
        plus[out.brickNumber(bi, bj, bk)] = allPlus;
      }
  });
  parallelTasks(out.dims.z(), threads, [&](int k, int) {
    for (int j = 0; j < out.dims.y(); ++j)
      for (int i = 0; i < out.dims.x(); ++i) {
        if (plus[out.brickNumber(i / kB, j / kB, k / kB)]) {
          i |= kB - 1;  // the rest of the brick's row
          continue;
        }
        const Eigen::Vector3d x = out.voxelCenter(i, j, k);
        const Eigen::Vector3d g = (x - o) / nodeMm;
        const int a = std::clamp(int(g.x()), 0, n.x() - 2),
                  b = std::clamp(int(g.y()), 0, n.y() - 2),
                  c = std::clamp(int(g.z()), 0, n.z() - 2);
        const float fx = float(g.x() - a), fy = float(g.y() - b), fz = float(g.z() - c);
        const auto lerp = [](const Eigen::Vector3f& p, const Eigen::Vector3f& q, float t) {
          return Eigen::Vector3f(p + t * (q - p));
        };
        const Eigen::Vector3f u =
            lerp(lerp(lerp(node(a, b, c), node(a + 1, b, c), fx),
                      lerp(node(a, b + 1, c), node(a + 1, b + 1, c), fx), fy),
                 lerp(lerp(node(a, b, c + 1), node(a + 1, b, c + 1), fx),
                      lerp(node(a, b + 1, c + 1), node(a + 1, b + 1, c + 1), fx), fy),
                 fz);
        out.set(i, j, k, sdf.value(x + u.cast<double>()));
      }
  });
  out.prune();
  return out;
}

Route deformRoute(const CenterlineGraph& graph, const Route& route,
                  const CenterlineDeformation& d) {
  Route out = route;
  // The layout of routeToBranch / routeToPoint: the root's points, then each further branch's
  // after its first (its parent's last); the last branch may end early.
  std::size_t next = 0;
  for (std::size_t k = 0; k < route.branches.size() && next < route.points.size(); ++k) {
    const std::size_t i = std::size_t(route.branches[k]);
    const Branch& b = graph.branches.at(i);
    const std::size_t own = k == 0 ? b.points.size() : b.points.size() - 1;
    const bool last = k + 1 == route.branches.size();
    const std::size_t end = last ? route.points.size() : std::min(route.points.size(), next + own);
    for (std::size_t q = next; q < end; ++q) {
      if (d.scale[i] == 1.0 && d.to[i] == d.from[i]) continue;
      out.points[q] = d.to[i] + d.scale[i] * (route.points[q] - d.from[i]);
      out.radii[q] = route.radii[q] * d.scale[i];
    }
    next = end;
  }
  return out;
}

}  // namespace endoguide
