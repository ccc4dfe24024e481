#pragma once
// The geometry filter (Alg. 1.8, Def. 1.4.7-1.4.8) answered from the lumen
// SDF: a link (base b, unit axis z, length l, radius r) is inside when
// sdf(b + t z) <= -r at the N + 1 axis samples t = i l / N, N = ceil(l / h):
// the sphere of radius r around every sample lies in the lumen, so does the
// cylinder between them (up to the sampling). inside() visits only some
// samples: a sample with margin m = -sdf - r >= 0 proves the next
// m / kLipschitz mm, since the trilinear SDF changes by at most
// kLipschitz mm per mm. The distal link ends in a flat face (Def. 1.4.7, a
// cylinder, not a capsule): insideFlatEnd() tests spheres only up to z = l
// - r and the end zone [l - r, l] as points on its side and its face disc.
// The bounding tube filter (Alg. 1.7) is BoundingTube::contains on the
// link's origin.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "model/geometry/sdf_grid.h"

namespace endoguide {

// cos and sin of phi = 2 pi a / n for a = 0 .. n - 1: the same doubles as
// computing them in place (the end zone's rims and rings ask for the same few
// n in every call), tabled once per n (thread-safe).
struct CosSin {
  double c, s;
};
const std::vector<CosSin>& unitCircle(int n);

// -sdf at points, for a smallest one: the corners of the cells met are kept
// (a table by the cell's low bits), and a point whose cell's largest corner
// keeps -sdf above the running minimum `best` is not interpolated. The
// trilinear value lies between the cell's smallest and largest corner (the
// float lerps a + f (b - a), f in [0, 1], overshoot them by < 18 u max|c|,
// u = 2^-24; the margin is 1e-5 max|c|). An interpolated point gives the
// same bits as SdfGrid::value: the same cell test, corners and arithmetic.
class SdfCellMin {
 public:
  explicit SdfCellMin(const SdfGrid& g)
      : g_(g),
        inv_(1.0 / g.spacing),
        nx_(g.dims.x()),
        ny_(g.dims.y()),
        hx_(g.dims.x() - 1),
        hy_(g.dims.y() - 1),
        hz_(g.dims.z() - 1) {
    std::fill(key_, key_ + 512, std::int64_t(-1));
  }
  // -sdf->value(p), or a number > best when -sdf(p) > best surely.
  double clearance(const Eigen::Vector3d& p, double best) {
    const double gx = (p.x() - g_.origin.x()) * inv_, gy = (p.y() - g_.origin.y()) * inv_,
                 gz = (p.z() - g_.origin.z()) * inv_;
    if (!(gx >= 0 && gy >= 0 && gz >= 0 && gx < hx_ && gy < hy_ && gz < hz_))
      return -double(g_.band);
    const int i = int(gx), j = int(gy), k = int(gz);
    const std::int64_t key = i + nx_ * (j + ny_ * k);
    const int n = (i & 7) | (j & 7) << 3 | (k & 7) << 6;
    Slot& s = slot_[n];
    if (key_[n] != key) load(s, i, j, k), key_[n] = key;
    if (s.low > best) return s.low;
    const float fx = float(gx - i), fy = float(gy - j), fz = float(gz - k);
    const float* c = s.c;
    const float c00 = c[0] + fx * (c[1] - c[0]);
    const float c10 = c[2] + fx * (c[3] - c[2]);
    const float c01 = c[4] + fx * (c[5] - c[4]);
    const float c11 = c[6] + fx * (c[7] - c[6]);
    const float c0 = c00 + fy * (c10 - c00), c1 = c01 + fy * (c11 - c01);
    return -double(c0 + fz * (c1 - c0));
  }

 private:
  struct Slot {
    double low;  // -(largest corner + margin): -sdf of the cell's points is above it
    float c[8];  // corner (a, b, c) at c[a + 2 b + 4 c], as SdfGrid::value has them
  };
  void load(Slot& s, int i, int j, int k) {
    constexpr int m = SdfGrid::kBrickMask, b = SdfGrid::kBrickBits;
    const int li = i & m, lj = j & m, lk = k & m;
    if (li != m && lj != m && lk != m) {  // one brick (x fastest, then y, z): one lookup
      const float* q =
          g_.brickValues(g_.brickNumber(i >> b, j >> b, k >> b)) + (li | lj << b | lk << (2 * b));
      constexpr int sy = SdfGrid::kBrick, sz = sy * sy;
      s.c[0] = q[0], s.c[1] = q[1], s.c[2] = q[sy], s.c[3] = q[sy + 1];
      s.c[4] = q[sz], s.c[5] = q[sz + 1], s.c[6] = q[sz + sy], s.c[7] = q[sz + sy + 1];
    } else {
      for (int n = 0; n < 8; ++n) s.c[n] = g_.at(i + (n & 1), j + (n >> 1 & 1), k + (n >> 2));
    }
    float hi = -INFINITY, mag = 0;
    for (int n = 0; n < 8; ++n) {
      hi = std::max(hi, s.c[n]);
      mag = std::max(mag, std::abs(s.c[n]));
    }
    s.low = -(double(hi) + 1e-5 * double(mag));
  }
  const SdfGrid& g_;
  const double inv_;
  const std::int64_t nx_, ny_;
  const double hx_, hy_, hz_;  // dims - 1: value()'s cell test
  std::int64_t key_[512];      // the slot's cell, its voxel number (-1: none)
  Slot slot_[512];
};

struct GeometryFilter {
  static constexpr double kLipschitz = 2.0;  // > sqrt(3), the trilinear bound for a 1-Lipschitz SDF
  static constexpr double kPointMm = 0.5;    // spacing of the end zone's points, mm
  const SdfGrid* sdf = nullptr;
  double spacing = 1.0;  // h: the longest gap between axis samples, mm

  static int samples(double length, double h) {
    return std::max(1, int(std::ceil(length / h - 1e-9)));
  }

  bool inside(const Eigen::Vector3d& base, const Eigen::Vector3d& z, double length,
              double radius) const {
    const int n = samples(length, spacing);
    const double dt = length / n, skip = 1.0 / (kLipschitz * dt);
    // The far end first: a link that leaves the lumen mostly leaves it there.
    if (-double(sdf->value(base + (n * dt) * z)) - radius < 0) return false;
    for (int i = 0; i < n;) {
      const double margin = -double(sdf->value(base + (i * dt) * z)) - radius;
      if (margin < 0) return false;
      i += 1 + int(margin * skip);
    }
    return true;
  }

  // The distal link (frame R, base b): a cylinder with a flat end face.
  bool insideFlatEnd(const Eigen::Vector3d& base, const Eigen::Matrix3d& R, double length,
                     double radius) const {
    const Eigen::Vector3d z = R.col(2);
    const double z0 = std::max(0.0, length - radius);
    if (z0 > 0 && !inside(base, z, z0, radius)) return false;
    // Quick accept: the end zone lies in the ball around its middle that reaches its rim.
    const double half = (length - z0) / 2;
    if (-double(sdf->value(base + (z0 + half) * z)) >= std::hypot(radius, half)) return true;
    return endZoneInside(base, R, z0, length, radius);
  }

  // endZoneClearance(..., nullptr, true) >= 0, i.e. no point of the end zone
  // lies outside, visiting the same points in another order: the face rim
  // first (a tip pushed against a wall leaves the lumen there first: the
  // farthest point of the cylinder along any direction not parallel to z
  // lies on its face rim or base rim, and inside() has tested the base),
  // coarse to fine around it (every 8th point, then the 4th, ...), then the
  // side rims from the face down, the face's centre and its inner rings. The
  // answer does not depend on the order; only how soon a failing point is found.
  bool endZoneInside(const Eigen::Vector3d& base, const Eigen::Matrix3d& R, double z0,
                     double length, double radius) const {
    const Eigen::Vector3d x = R.col(0), y = R.col(1), z = R.col(2);
    // A point that `cells` skips (best 0) has -sdf > 0: not outside.
    SdfCellMin cells(*sdf);
    auto out = [&](const Eigen::Vector3d& p) { return cells.clearance(p, 0) < 0; };
    const Eigen::Vector3d face = base + length * z;
    const int rings = std::max(1, int(std::ceil(radius / kPointMm)));
    // Ring k's points (k = rings: the face rim), a = 0 .. n - 1, in the given order of a.
    auto ringPoint = [&](int k, const std::vector<CosSin>& ring, int a) {
      const double rho = radius * k / rings;
      return Eigen::Vector3d(face + rho * (ring[a].c * x + ring[a].s * y));
    };
    {
      const double rho = radius * rings / rings;  // as the ring loop computes it
      const int n = std::max(6, int(std::ceil(2 * M_PI * rho / kPointMm)));
      const std::vector<CosSin>& ring = unitCircle(n);
      for (int s = 8; s >= 1; s /= 2)
        for (int a = 0; a < n; a += s)
          if ((s == 8 || a % (2 * s) != 0) && out(ringPoint(rings, ring, a))) return false;
    }
    const int rims = std::max(1, int(std::ceil((length - z0) / kPointMm)));
    const int around = std::max(8, int(std::ceil(2 * M_PI * radius / kPointMm)));
    const std::vector<CosSin>& side = unitCircle(around);
    for (int i = rims - 1; i >= 0; --i) {
      const Eigen::Vector3d c = base + (z0 + (length - z0) * i / rims) * z;
      for (int a = 0; a < around; ++a)
        if (out(c + radius * (side[a].c * x + side[a].s * y))) return false;
    }
    if (out(face)) return false;
    for (int k = rings - 1; k >= 1; --k) {
      const double rho = radius * k / rings;
      const int n = std::max(6, int(std::ceil(2 * M_PI * rho / kPointMm)));
      const std::vector<CosSin>& ring = unitCircle(n);
      for (int a = 0; a < n; ++a)
        if (out(ringPoint(k, ring, a))) return false;
    }
    return true;
  }

  // Smallest -sdf over points of the end zone [z0, l]: rims every <= kPointMm
  // along z, the face disc (z = l) in rings; with `faceOnly` just the face.
  // `at` (if given) receives the point of smallest clearance. With `early`
  // it returns at the first point outside (a negative value). `bound`: a
  // clearance known elsewhere (the rest of a shape): the result is
  // min(bound, the end zone's), and `at` is set only at a point below it, so
  // a point whose cell stays above it is not interpolated.
  double endZoneClearance(const Eigen::Vector3d& base, const Eigen::Matrix3d& R, double z0,
                          double length, double radius, Eigen::Vector3d* at, bool early,
                          bool faceOnly = false, double bound = INFINITY) const {
    double best = bound;
    // A point skipped by `cells` has -sdf > best: it would change neither
    // best nor `at`, and is not outside while best >= 0.
    SdfCellMin cells(*sdf);
    auto visit = [&](const Eigen::Vector3d& p) {
      const double m = cells.clearance(p, best);
      if (m < best) {
        best = m;
        if (at) *at = p;
      }
      return !(early && m < 0);
    };
    const Eigen::Vector3d x = R.col(0), y = R.col(1), z = R.col(2);
    const int rims = faceOnly ? 0 : std::max(1, int(std::ceil((length - z0) / kPointMm)));
    const int around = std::max(8, int(std::ceil(2 * M_PI * radius / kPointMm)));
    const std::vector<CosSin>& side = unitCircle(around);
    for (int i = 0; i < rims; ++i) {  // side rims, z0 .. l (exclusive; the face rim is below)
      const Eigen::Vector3d c = base + (z0 + (length - z0) * i / rims) * z;
      for (int a = 0; a < around; ++a)
        if (!visit(c + radius * (side[a].c * x + side[a].s * y))) return best;
    }
    const Eigen::Vector3d face = base + length * z;
    if (!visit(face)) return best;
    const int rings = std::max(1, int(std::ceil(radius / kPointMm)));
    for (int k = rings; k >= 1; --k) {  // the rim first: it meets the wall first
      const double rho = radius * k / rings;
      const int n = std::max(6, int(std::ceil(2 * M_PI * rho / kPointMm)));
      const std::vector<CosSin>& ring = unitCircle(n);
      for (int a = 0; a < n; ++a)
        if (!visit(face + rho * (ring[a].c * x + ring[a].s * y))) return best;
    }
    return best;
  }

  // Every sample, no skipping: the filter's definition (for tests).
  bool insideAllSamples(const Eigen::Vector3d& base, const Eigen::Vector3d& z, double length,
                        double radius) const {
    return clearance(base, z, length, radius) >= 0;
  }

  // Smallest margin -sdf - r over all samples, mm (negative: outside).
  double clearance(const Eigen::Vector3d& base, const Eigen::Vector3d& z, double length,
                   double radius) const {
    const int n = samples(length, spacing);
    double m = INFINITY;
    for (int i = 0; i <= n; ++i)
      m = std::min(m, -double(sdf->value(base + (i * length / n) * z)) - radius);
    return m;
  }
};

// The automatic sample spacing for the thinnest link radius, mm.
inline double defaultSampleSpacing(double minRadius, double sdfSpacing) {
  return std::clamp(std::min(minRadius / 2, sdfSpacing), 0.1, 2.0);
}

}  // namespace endoguide
