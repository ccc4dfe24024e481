#include "model/ct/ct_segmentation.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>

#include "model/base/error.h"
#include "model/base/text_format.h"

namespace endoguide {

namespace {

// A dark round region of one axial slice.
struct Disc {
  Eigen::Vector2d center;  // slice voxel coordinates (u, v)
  double radius = 0;       // mm, of the disc of equal area
  int slice = 0;
};

// Dark (< -900 HU after a 3x3 mean), round, trachea-sized regions of slice s
// along `axis`, not touching the slice's border.
std::vector<Disc> darkDiscs(const CtVolume& ct, int axis, int s) {
  const int ua = axis == 0 ? 1 : 0, va = axis == 2 ? 1 : 2;
  const int nu = ct.dims[ua], nv = ct.dims[va];
  const double du = ct.spacing[ua], dv = ct.spacing[va];
  // The 3x3 sum (border clamped) as two 3-sums: rows, then columns.
  std::vector<int> rows(std::size_t(nu) * nv);
  Eigen::Vector3i p;
  p[axis] = s;
  for (int v = 0; v < nv; ++v) {
    p[va] = v;
    auto hu = [&](int u) {
      p[ua] = u;
      return int(ct.hu[std::size_t(ct.index(p.x(), p.y(), p.z()))]);
    };
    int* row = rows.data() + std::size_t(v) * nu;
    int left = hu(0), mid = left;
    for (int u = 0; u < nu; ++u) {
      const int right = u + 1 < nu ? hu(u + 1) : mid;
      row[u] = left + mid + right;
      left = mid, mid = right;
    }
  }
  std::vector<std::uint8_t> dark(std::size_t(nu) * nv);
  for (int v = 0; v < nv; ++v) {
    const int* up = rows.data() + std::size_t(std::max(v - 1, 0)) * nu;
    const int* row = rows.data() + std::size_t(v) * nu;
    const int* down = rows.data() + std::size_t(std::min(v + 1, nv - 1)) * nu;
    for (int u = 0; u < nu; ++u)
      dark[std::size_t(v) * nu + u] = up[u] + row[u] + down[u] < -900 * 9;
  }
  std::vector<Disc> out;
  std::vector<int> stack;
  for (int start = 0; start < nu * nv; ++start) {
    if (dark[std::size_t(start)] != 1) continue;
    dark[std::size_t(start)] = 2;
    stack.assign(1, start);
    double n = 0, su = 0, sv = 0, suu = 0, svv = 0, suv = 0;
    bool border = false;
    while (!stack.empty()) {
      const int p = stack.back();
      stack.pop_back();
      const int u = p % nu, v = p / nu;
      const double x = u * du, y = v * dv;
      n += 1, su += x, sv += y, suu += x * x, svv += y * y, suv += x * y;
      border |= u == 0 || v == 0 || u == nu - 1 || v == nv - 1;
      const int nb[4][2] = {{u - 1, v}, {u + 1, v}, {u, v - 1}, {u, v + 1}};
      for (const auto& q : nb)
        if (q[0] >= 0 && q[1] >= 0 && q[0] < nu && q[1] < nv &&
            dark[std::size_t(q[1]) * nu + q[0]] == 1) {
          dark[std::size_t(q[1]) * nu + q[0]] = 2;
          stack.push_back(q[1] * nu + q[0]);
        }
    }
    const double area = n * du * dv;
    const double radius = std::sqrt(area / M_PI);
    if (border || radius < 4 || radius > 18) continue;
    Eigen::Matrix2d cov;
    const double mu = su / n, mv = sv / n;
    cov << suu / n - mu * mu, suv / n - mu * mv, suv / n - mu * mv, svv / n - mv * mv;
    const Eigen::Vector2d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(cov).eigenvalues();
    if (!(ev[0] > 0)) continue;
    const double fill = area / (4 * M_PI * std::sqrt(ev[0] * ev[1]));  // 1 for an ellipse
    if (std::sqrt(ev[0] / ev[1]) < 0.5 || fill < 0.8 || fill > 1.2) continue;
    out.push_back({Eigen::Vector2d(mu / du, mv / dv), radius, s});
  }
  return out;
}

}  // namespace

Eigen::Vector3d findTracheaSeed(const CtVolume& ct) {
  int sign = 1;
  const int axis = ct.superiorAxis(&sign);
  const int ua = axis == 0 ? 1 : 0, va = axis == 2 ? 1 : 2;
  const int n = ct.dims[axis];
  const int depth =
      std::min(n, int(std::ceil(std::min(150.0, 0.5 * n * ct.spacing[axis]) / ct.spacing[axis])));
  // Chains of discs in consecutive slices from the top: the trachea is the
  // longest one (up to 40 mm), then the widest (not the esophagus), then the
  // nearest to the image's centre.
  struct Chain {
    Disc first, last;
    int length = 0;
    bool open = true;
  };
  std::vector<Chain> chains;
  const int step = std::max(1, int(std::round(1.0 / ct.spacing[axis])));  // about 1 mm
  for (int t = 0; t < depth; t += step) {
    const int s = sign > 0 ? n - 1 - t : t;
    std::vector<Disc> discs = darkDiscs(ct, axis, s);
    std::vector<bool> used(discs.size(), false);
    for (Chain& c : chains) {
      if (!c.open) continue;
      c.open = false;
      for (std::size_t d = 0; d < discs.size(); ++d)
        if (!used[d] &&
            (discs[d].center - c.last.center).norm() * ct.spacing[ua] < 0.5 * c.last.radius + 2) {
          c.last = discs[d], c.length += 1, c.open = true, used[d] = true;
          break;
        }
    }
    for (std::size_t d = 0; d < discs.size(); ++d)
      if (!used[d]) chains.push_back({discs[d], discs[d], 1, true});
  }
  const Chain* best = nullptr;
  const Eigen::Vector2d mid(0.5 * (ct.dims[ua] - 1), 0.5 * (ct.dims[va] - 1));
  auto score = [&](const Chain& c) {
    const double lengthMm = std::min(40.0, c.length * step * ct.spacing[axis]);
    return lengthMm + 0.5 * c.first.radius -
           0.05 * (c.first.center - mid)
                      .cwiseProduct(Eigen::Vector2d(ct.spacing[ua], ct.spacing[va]))
                      .norm();
  };
  for (const Chain& c : chains)
    if (c.length * step * ct.spacing[axis] >= 10 && (!best || score(c) > score(*best))) best = &c;
  if (!best)
    throw inputError(
        ct.source, 0,
        "no trachea found (no dark round tube in the top slices); give the seed (--seed X,Y,Z)");
  // The seed: the chain's disc a few mm below its top, on its axis.
  Eigen::Vector3d ijk;
  ijk[axis] = best->first.slice - sign * std::min(best->length - 1, 5) * step;
  ijk[ua] = best->first.center.x(), ijk[va] = best->first.center.y();
  return ct.world(ijk);
}

std::int64_t fillCavities(std::vector<std::uint8_t>& mask, const Eigen::Vector3i& dims,
                          const Eigen::Vector3i& lo0, const Eigen::Vector3i& hi0) {
  const Eigen::Vector3i lo = (lo0.array() - 1).max(0), hi = (hi0.array() + 1).min(dims.array() - 1);
  // The box with a one-voxel frame around it, so that no step needs a bounds
  // check: 0 background not (yet) reached, 1 mask, 2 reached, 3 frame.
  const Eigen::Vector3i n = hi - lo + Eigen::Vector3i::Constant(3);
  const std::int64_t sy = n.x(), sz = std::int64_t(n.x()) * n.y();
  std::vector<std::uint8_t> cell(std::size_t(sz * n.z()), 3);
  auto global = [&](int i, int j, int k) {
    return i + std::int64_t(dims.x()) * (j + std::int64_t(dims.y()) * k);
  };
  auto local = [&](int i, int j, int k) {
    return (i - lo.x() + 1) + sy * (j - lo.y() + 1) + sz * (k - lo.z() + 1);
  };
  for (int k = lo.z(); k <= hi.z(); ++k)
    for (int j = lo.y(); j <= hi.y(); ++j) {
      const std::uint8_t* m = mask.data() + global(lo.x(), j, k);
      std::uint8_t* c = cell.data() + local(lo.x(), j, k);
      for (int i = 0; i <= hi.x() - lo.x(); ++i) c[i] = m[i] ? 1 : 0;
    }
  // A background voxel with no mask voxel before or after it along x, y or z
  // has a straight free path to the box's face: outside (2). Only the voxels
  // enclosed along all three axes can lie in a cavity; the flood from the
  // outside runs among them alone.
  const int nx = n.x() - 2, ny = n.y() - 2, nz = n.z() - 2;
  constexpr int kNone = std::numeric_limits<int>::max();
  std::vector<int> x0(std::size_t(ny) * nz, kNone), x1(std::size_t(ny) * nz, -1);
  std::vector<int> y0(std::size_t(nx) * nz, kNone), y1(std::size_t(nx) * nz, -1);
  std::vector<int> z0(std::size_t(nx) * ny, kNone), z1(std::size_t(nx) * ny, -1);
  auto at = [&](int i, int j, int k) { return (i + 1) + sy * (j + 1) + sz * (k + 1); };
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        if (cell[std::size_t(at(i, j, k))] != 1) continue;
        const std::size_t r = std::size_t(j) + std::size_t(ny) * k,
                          c = std::size_t(i) + std::size_t(nx) * k,
                          l = std::size_t(i) + std::size_t(nx) * j;
        x0[r] = std::min(x0[r], i), x1[r] = std::max(x1[r], i);
        y0[c] = std::min(y0[c], j), y1[c] = std::max(y1[c], j);
        z0[l] = std::min(z0[l], k), z1[l] = std::max(z1[l], k);
      }
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        std::uint8_t& v = cell[std::size_t(at(i, j, k))];
        if (v != 0) continue;
        const std::size_t r = std::size_t(j) + std::size_t(ny) * k,
                          c = std::size_t(i) + std::size_t(nx) * k,
                          l = std::size_t(i) + std::size_t(nx) * j;
        const bool enclosed =
            x0[r] < i && i < x1[r] && y0[c] < j && j < y1[c] && z0[l] < k && k < z1[l];
        if (!enclosed) v = 2;
      }
  std::vector<std::int64_t> stack;
  auto visit = [&](std::int64_t q) {
    if (cell[std::size_t(q)] == 0) cell[std::size_t(q)] = 2, stack.push_back(q);
  };
  const std::int64_t steps[6] = {-1, 1, -sy, sy, -sz, sz};
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const std::int64_t q = at(i, j, k);
        if (cell[std::size_t(q)] != 0) continue;
        for (std::int64_t d : steps)
          if (cell[std::size_t(q + d)] == 2) {
            visit(q);
            break;
          }
      }
  while (!stack.empty()) {
    const std::int64_t q = stack.back();
    stack.pop_back();
    for (std::int64_t d : steps) visit(q + d);
  }
  std::int64_t filled = 0;
  for (int k = lo.z(); k <= hi.z(); ++k)
    for (int j = lo.y(); j <= hi.y(); ++j) {
      std::uint8_t* m = mask.data() + global(lo.x(), j, k);
      const std::uint8_t* c = cell.data() + local(lo.x(), j, k);
      for (int i = 0; i <= hi.x() - lo.x(); ++i)
        if (c[i] == 0) m[i] = 1, ++filled;
    }
  return filled;
}

namespace {

// The seed voxel: the darkest within one voxel of the given point.
Eigen::Vector3i seedVoxel(const CtVolume& ct, const Eigen::Vector3d& seedMm) {
  Eigen::Vector3i v;
  if (!ct.nearestVoxel(seedMm, &v))
    throw inputError(ct.source, 0, "seed " + formatPoint(seedMm) + " mm is outside the volume");
  Eigen::Vector3i best = v;
  for (int c = -1; c <= 1; ++c)
    for (int b = -1; b <= 1; ++b)
      for (int a = -1; a <= 1; ++a) {
        const Eigen::Vector3i q = v + Eigen::Vector3i(a, b, c);
        if ((q.array() < 0).any() || (q.array() >= ct.dims.array()).any()) continue;
        if (ct.hu[std::size_t(ct.index(q.x(), q.y(), q.z()))] <
            ct.hu[std::size_t(ct.index(best.x(), best.y(), best.z()))])
          best = q;
      }
  const int hu = ct.hu[std::size_t(ct.index(best.x(), best.y(), best.z()))];
  if (hu > -800)
    throw inputError(
        ct.source, 0,
        "seed " + formatPoint(seedMm) + " mm is not in air (" + std::to_string(hu) + " HU)");
  return best;
}

// Moves the mask's boundary to the surface level by one voxel layer: joins
// background voxels <= surfaceHu next to the mask when the kept threshold is
// below it, drops boundary voxels > surfaceHu when it is above.
std::int64_t settleBoundary(std::vector<std::uint8_t>& mask, const CtVolume& ct,
                            const Eigen::Vector3i& lo, const Eigen::Vector3i& hi,
                            double thresholdHu, double surfaceHu) {
  std::vector<std::int64_t> flip;
  const bool grow = thresholdHu < surfaceHu;
  const std::int64_t sx = 1, sy = ct.dims.x(), sz = std::int64_t(ct.dims.x()) * ct.dims.y();
  for (int k = std::max(1, lo.z() - 1); k <= std::min(ct.dims.z() - 2, hi.z() + 1); ++k)
    for (int j = std::max(1, lo.y() - 1); j <= std::min(ct.dims.y() - 2, hi.y() + 1); ++j)
      for (int i = std::max(1, lo.x() - 1); i <= std::min(ct.dims.x() - 2, hi.x() + 1); ++i) {
        const std::int64_t p = ct.index(i, j, k);
        if (bool(mask[std::size_t(p)]) == grow) continue;
        const int hu = ct.hu[std::size_t(p)];
        if (grow ? hu > surfaceHu : hu <= surfaceHu) continue;
        const int n = mask[std::size_t(p - sx)] + mask[std::size_t(p + sx)] +
                      mask[std::size_t(p - sy)] + mask[std::size_t(p + sy)] +
                      mask[std::size_t(p - sz)] + mask[std::size_t(p + sz)];
        if (grow ? n > 0 : n < 6) flip.push_back(p);
      }
  for (std::int64_t p : flip) mask[std::size_t(p)] = grow;
  return std::int64_t(flip.size());
}

// Joins background voxels with >= 4 of 6 face neighbours in the mask.
std::int64_t smoothMask(std::vector<std::uint8_t>& mask, const CtVolume& ct,
                        const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) {
  std::vector<std::int64_t> add;
  const std::int64_t sx = 1, sy = ct.dims.x(), sz = std::int64_t(ct.dims.x()) * ct.dims.y();
  for (int k = std::max(1, lo.z()); k <= std::min(ct.dims.z() - 2, hi.z()); ++k)
    for (int j = std::max(1, lo.y()); j <= std::min(ct.dims.y() - 2, hi.y()); ++j)
      for (int i = std::max(1, lo.x()); i <= std::min(ct.dims.x() - 2, hi.x()); ++i) {
        const std::int64_t p = ct.index(i, j, k);
        if (mask[std::size_t(p)]) continue;
        const int n = mask[std::size_t(p - sx)] + mask[std::size_t(p + sx)] +
                      mask[std::size_t(p - sy)] + mask[std::size_t(p + sy)] +
                      mask[std::size_t(p - sz)] + mask[std::size_t(p + sz)];
        if (n >= 4) add.push_back(p);
      }
  for (std::int64_t p : add) mask[std::size_t(p)] = 1;
  return std::int64_t(add.size());
}

}  // namespace

namespace {

// The explosion-controlled flood: voxels in the order they joined, the
// region size and threshold of the last accepted step, the volume curve.
struct Flood {
  std::vector<std::uint32_t> order;
  std::int64_t keptVoxels = 0;
  double thresholdHu = 0;
  bool exploded = false;
  std::vector<std::pair<double, std::int64_t>> curve;
};

// One priority flood (a bucket queue over HU) from the seed; the region at
// threshold T is the prefix of `order` joined at a level <= T. Stops inside
// the first step that multiplies the volume by more than explosionRatio.
Flood flood(const CtVolume& ct, const Eigen::Vector3i& seed, const SegmentationOptions& o) {
  Flood f;
  const double voxelMm3 = ct.spacing.prod();
  const int minHu = -1024, top = int(std::floor(o.maxHu));
  auto bucketOf = [&](int hu) { return std::max(hu, minHu) - minHu; };
  std::vector<std::vector<std::uint32_t>> buckets(std::size_t(top - minHu + 1));
  std::vector<std::uint8_t> state(std::size_t(ct.voxels()), 0);  // 1 = queued
  const std::int64_t s0 = ct.index(seed.x(), seed.y(), seed.z());
  state[std::size_t(s0)] = 1;
  buckets[std::size_t(bucketOf(ct.hu[std::size_t(s0)]))].push_back(std::uint32_t(s0));
  double nextThreshold = o.startHu;
  f.thresholdHu = o.startHu;
  const std::int64_t minVoxels = std::int64_t(o.minVolumeMm3 / voxelMm3);
  auto closeStep = [&](int level) {  // all levels <= `level` are done
    while (nextThreshold <= o.maxHu + 1e-9 && nextThreshold < level) {
      const std::int64_t v = std::int64_t(f.order.size());
      if (nextThreshold <= o.startHu + 1e-9 && double(v) * voxelMm3 > o.maxStartVolumeMm3)
        throw inputError(ct.source, 0,
                         "seed " + formatPoint(ct.world(seed.cast<double>())) +
                             " mm is not in an airway (its air region is larger than " +
                             std::to_string(int(o.maxStartVolumeMm3 / 1000)) + " mL)");
      f.curve.emplace_back(nextThreshold, v);
      f.keptVoxels = v;
      f.thresholdHu = nextThreshold;
      nextThreshold += o.stepHu;
    }
  };
  const int nx = ct.dims.x(), ny = ct.dims.y(), nz = ct.dims.z();
  const std::int64_t sy = nx, sz = std::int64_t(nx) * ny;
  for (int level = 0; level < int(buckets.size()) && !f.exploded; ++level) {
    closeStep(level + minHu);
    std::vector<std::uint32_t>& bucket = buckets[std::size_t(level)];
    while (!bucket.empty()) {
      const std::int64_t p = bucket.back();
      bucket.pop_back();
      f.order.push_back(std::uint32_t(p));
      if (f.keptVoxels >= minVoxels &&
          double(f.order.size()) > o.explosionRatio * double(f.keptVoxels) &&
          level + minHu > o.startHu) {
        f.exploded = true;
        break;
      }
      const int i = int(p % nx), j = int((p / nx) % ny), k = int(p / sz);
      const std::int64_t nb[6] = {i > 0 ? p - 1 : -1,  i + 1 < nx ? p + 1 : -1,
                                  j > 0 ? p - sy : -1, j + 1 < ny ? p + sy : -1,
                                  k > 0 ? p - sz : -1, k + 1 < nz ? p + sz : -1};
      for (std::int64_t q : nb) {
        if (q < 0 || state[std::size_t(q)]) continue;
        const int hu = ct.hu[std::size_t(q)];
        if (hu > top) continue;
        state[std::size_t(q)] = 1;
        buckets[std::size_t(std::max(level, bucketOf(hu)))].push_back(std::uint32_t(q));
      }
    }
  }
  if (!f.exploded) closeStep(top + 1 + int(o.stepHu));
  return f;
}

// The region at the kept threshold as a mask, and its voxel box.
void regionMask(const CtVolume& ct, const Flood& f, AirwaySegmentation& seg) {
  seg.mask.assign(std::size_t(ct.voxels()), 0);
  seg.lo = ct.dims, seg.hi = Eigen::Vector3i::Constant(-1);
  for (std::int64_t n = 0; n < f.keptVoxels; ++n) {
    seg.mask[f.order[std::size_t(n)]] = 1;
    const Eigen::Vector3i v = ct.ijk(f.order[std::size_t(n)]);
    seg.lo = seg.lo.cwiseMin(v), seg.hi = seg.hi.cwiseMax(v);
  }
}

void growBox(const CtVolume& ct, AirwaySegmentation& seg) {
  seg.lo = (seg.lo.array() - 1).max(0), seg.hi = (seg.hi.array() + 1).min(ct.dims.array() - 1);
}

}  // namespace

AirwaySegmentation segmentAirway(const CtVolume& ct, const Eigen::Vector3d& seedMm,
                                 const SegmentationOptions& o) {
  AirwaySegmentation seg;
  seg.seed = seedVoxel(ct, seedMm);
  const Flood f = flood(ct, seg.seed, o);
  seg.thresholdHu = f.thresholdHu;
  seg.leakStopped = f.exploded;
  seg.curve = f.curve;
  if (f.keptVoxels == 0) throw inputError(ct.source, 0, "no airway region grows from the seed");
  regionMask(ct, f, seg);
  if (std::isfinite(o.surfaceHu)) {
    settleBoundary(seg.mask, ct, seg.lo, seg.hi, seg.thresholdHu, o.surfaceHu);
    growBox(ct, seg);
  }
  fillCavities(seg.mask, ct.dims, seg.lo, seg.hi);
  smoothMask(seg.mask, ct, seg.lo, seg.hi);
  growBox(ct, seg);
  seg.voxels = std::count(seg.mask.begin(), seg.mask.end(), 1);
  return seg;
}

}  // namespace endoguide
