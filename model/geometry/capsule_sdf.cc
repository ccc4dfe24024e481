#include "model/geometry/capsule_sdf.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "model/base/parallel_tasks.h"

namespace endoguide {

double segmentDistance(const Capsule& x, const Capsule& y) {
  // Closest points of two segments (clamped parameters, a few alternations suffice here
  // only as an overlap test: exactness is not needed, a lower bound is).
  const Eigen::Vector3d d1 = x.b - x.a, d2 = y.b - y.a, r = x.a - y.a;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0, t = 0;
  if (a <= 1e-12 && e <= 1e-12) return r.norm();
  if (a <= 1e-12) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= 1e-12) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), den = a * e - b * b;
      s = den > 1e-12 ? std::clamp((b * f - c * e) / den, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0, s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1, s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return ((x.a + s * d1) - (y.a + t * d2)).norm();
}

double capsuleDistance(const Capsule& c, const Eigen::Vector3d& p) {
  const Eigen::Vector3d ab = c.b - c.a, ap = p - c.a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp(ap.dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (ap - t * ab).norm() - c.radius;
}

namespace {

// The interval of s where |w0 + s ex|^2 < R^2 (a ball of radius R around the
// origin of w0), widened by `slack`; false if empty.
bool ballInterval(const Eigen::Vector3d& w0, double R2, double slack, double& lo, double& hi) {
  const double disc = R2 - (w0.y() * w0.y() + w0.z() * w0.z());
  if (disc <= 0) return false;
  const double root = std::sqrt(disc);
  lo = -w0.x() - root - slack, hi = -w0.x() + root + slack;
  return true;
}

// The interval of s (mm along +x from the row's first voxel) where the row
// may come within R of the segment a + t (b - a): the union of the two end
// balls and the slab-clipped infinite cylinder (a convex set: one interval).
// Widened by `slack` so rounding cannot drop a voxel; false if empty.
bool rowInterval(const Eigen::Vector3d& q, const Capsule& c, double R, double slack, double& lo,
                 double& hi) {
  lo = INFINITY, hi = -INFINITY;
  const double R2 = R * R;
  double l, h;
  if (ballInterval(q - c.a, R2, slack, l, h)) lo = std::min(lo, l), hi = std::max(hi, h);
  if (ballInterval(q - c.b, R2, slack, l, h)) lo = std::min(lo, l), hi = std::max(hi, h);
  const Eigen::Vector3d ab = c.b - c.a;
  const double len = ab.norm();
  if (len > 1e-12) {
    const Eigen::Vector3d e = ab / len, w0 = q - c.a;
    // Slab 0 <= (w0 + s ex) . e <= len.
    const double we = w0.dot(e);
    double sLo = -INFINITY, sHi = INFINITY;
    if (std::abs(e.x()) > 1e-12) {
      const double s0 = -we / e.x(), s1 = (len - we) / e.x();
      sLo = std::min(s0, s1), sHi = std::max(s0, s1);
    } else if (we < 0 || we > len) {
      sLo = INFINITY;
    }
    // Infinite cylinder: A s^2 + 2 B s + C < 0.
    const double A = 1 - e.x() * e.x(), B = w0.x() - we * e.x(),
                 C = w0.squaredNorm() - we * we - R2;
    double cLo = -INFINITY, cHi = INFINITY;
    if (A > 1e-12) {
      const double disc = B * B - A * C;
      if (disc > 0) {
        const double root = std::sqrt(disc);
        cLo = (-B - root) / A, cHi = (-B + root) / A;
      } else {
        cLo = INFINITY;
      }
    } else if (C >= 0) {
      cLo = INFINITY;
    }
    const double iLo = std::max(sLo, cLo), iHi = std::min(sHi, cHi);
    if (iLo <= iHi) lo = std::min(lo, iLo - slack), hi = std::max(hi, iHi + slack);
  }
  return lo <= hi;
}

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
    const double far = c.radius + grid.band, far2 = far * far;
    for (int k = std::max(ilo.z(), k0); k <= std::min(ihi.z(), k1 - 1); ++k)
      for (int j = ilo.y(); j <= ihi.y(); ++j) {
        // Only the voxels of the row that can lie within the band (the
        // test below decides each one, so this changes no value).
        const Eigen::Vector3d q = grid.voxelCenter(0, j, k);
        double sLo, sHi;
        if (!rowInterval(q, c, far, 2 * h, sLo, sHi)) continue;
        // Clamped as doubles: the interval can be unbounded (+-inf), and an
        // infinite double converted to int is undefined (UBSan found it).
        const int i0 = int(std::clamp(std::floor(sLo / h), double(ilo.x()), ihi.x() + 1.0));
        const int i1 = int(std::clamp(std::ceil(sHi / h), ilo.x() - 1.0, double(ihi.x())));
        if (i0 > i1) continue;
        // Along the row, |ap|^2 and ap . ab change by fixed steps: no division per voxel.
        const Eigen::Vector3d ap = grid.voxelCenter(ilo.x(), j, k) - c.a;
        double dot = ap.dot(ab), n2 = ap.squaredNorm(), x = ap.x();
        for (int i = ilo.x(); i < i0; ++i) {  // the same steps as from the box's edge: same bits
          dot += h * ab.x();
          n2 += h * (2 * x + h);
          x += h;
        }
        // Brick by brick along the row: one lookup per brick, its values
        // made its own on the first write (this task's bricks: no other
        // task writes this brick layer).
        constexpr int kBits = SdfGrid::kBrickBits, kMask = SdfGrid::kBrickMask;
        const int rowOffset = ((j & kMask) << kBits) | ((k & kMask) << (2 * kBits));
        for (int i = i0; i <= i1;) {
          const int end = std::min(i1, i | kMask);
          const std::size_t brick = grid.brickNumber(i >> kBits, j >> kBits, k >> kBits);
          const float* row = grid.brickValues(brick) + rowOffset;
          float* own = nullptr;
          for (; i <= end; ++i) {
            const double t = std::clamp(dot * inv, 0.0, 1.0);
            const double d2 = n2 - t * (2 * dot - t * len2);
            if (d2 < far2) {  // beyond the band: stays clamped
              const float d = std::max(float(std::sqrt(std::max(d2, 0.0)) - c.radius), -grid.band);
              if (d < row[i & kMask]) {  // std::min: the lower one
                if (!own) row = own = grid.brickForWrite(brick) + rowOffset;
                own[i & kMask] = d;
              }
            }
            dot += h * ab.x();
            n2 += h * (2 * x + h);
            x += h;
          }
        }
      }
  }
}

}  // namespace

void rasterizeCapsules(const std::vector<Capsule>& capsules, SdfGrid& grid, int threads) {
  // z-slabs of one brick layer: tasks write disjoint voxels (and bricks).
  constexpr int kLayer = SdfGrid::kBrick;
  const int slabs = (grid.dims.z() + kLayer - 1) / kLayer;
  parallelTasks(slabs, threads, [&](int s, int) {
    rasterizeSlab(capsules, grid, kLayer * s, std::min(grid.dims.z(), kLayer * s + kLayer));
    grid.prune(s, s + 1);  // bricks now all -band (deep inside) become tiles
  });
}

std::vector<std::uint8_t> capsuleBandBricks(const std::vector<Capsule>& capsules,
                                            const SdfGrid& grid) {
  const Eigen::Vector3i n = grid.brickDims();
  const double edge = SdfGrid::kBrick * grid.spacing;
  // A brick's voxel centres span 7 voxels an axis around its centre.
  const double halfDiagonal = std::sqrt(3.0) * 0.5 * (SdfGrid::kBrick - 1) * grid.spacing;
  const double slack = halfDiagonal + 0.01 * grid.spacing;  // and the rounding of distances
  const Eigen::Vector3d first =
      grid.origin + Eigen::Vector3d::Constant(0.5 * (SdfGrid::kBrick - 1) * grid.spacing);
  std::vector<std::uint8_t> near(std::size_t(n.cast<std::int64_t>().prod()), 0);
  for (const Capsule& c : capsules) {
    const double reach = c.radius + grid.band + slack;
    const Eigen::Vector3d lo = c.a.cwiseMin(c.b).array() - reach;
    const Eigen::Vector3d hi = c.a.cwiseMax(c.b).array() + reach;
    const Eigen::Vector3i blo = ((lo - first) / edge).array().ceil().cast<int>().max(0);
    const Eigen::Vector3i bhi =
        ((hi - first) / edge).array().floor().cast<int>().min(n.array() - 1);
    for (int bk = blo.z(); bk <= bhi.z(); ++bk)
      for (int bj = blo.y(); bj <= bhi.y(); ++bj)
        for (int bi = blo.x(); bi <= bhi.x(); ++bi) {
          std::uint8_t& mark = near[grid.brickNumber(bi, bj, bk)];
          if (mark) continue;
          const Eigen::Vector3d centre = first + edge * Eigen::Vector3d(bi, bj, bk);
          if (capsuleDistance(c, centre) < grid.band + slack) mark = 1;
        }
  }
  return near;
}

}  // namespace endoguide
