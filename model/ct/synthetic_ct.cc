#include "model/ct/synthetic_ct.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "model/base/error.h"
#include "model/base/parallel_tasks.h"
#include "model/geometry/capsule_sdf.h"

namespace endoguide {

CenterlineGraph pruneGenerations(const CenterlineGraph& tree, int maxGeneration) {
  CenterlineGraph out;
  std::vector<int> newIndex(tree.branches.size(), -1);
  for (std::size_t i = 0; i < tree.branches.size(); ++i) {
    const Branch& b = tree.branches[i];
    if (b.generation > maxGeneration || (b.parent >= 0 && newIndex[std::size_t(b.parent)] < 0))
      continue;
    Branch c = b;
    c.parent = b.parent < 0 ? -1 : newIndex[std::size_t(b.parent)];
    c.children.clear();
    newIndex[i] = int(out.branches.size());
    out.branches.push_back(std::move(c));
  }
  out.linkChildren();
  return out;
}

double syntheticWallThickness(double radius, const SyntheticCtOptions& o) {
  return o.wallFraction * radius + o.wallMin;
}

namespace {

// f(begin, end) over [0, n) in up to 64 slabs on the shared pool; every
// element is computed alone, so the thread count changes nothing.
template <typename F>
void parallelSlabs(int n, int threads, F&& f) {
  const int slabs = std::clamp(n, 1, 64);
  parallelTasks(slabs, threads, [&](int t, int) {
    f(int(std::int64_t(n) * t / slabs), int(std::int64_t(n) * (t + 1) / slabs));
  });
}

// Capsules of every segment, radius max of its ends plus `grow(r)`.
template <typename G>
std::vector<Capsule> capsules(const CenterlineGraph& tree, G grow, int maxGeneration = 1 << 30) {
  std::vector<Capsule> out;
  for (const Branch& b : tree.branches) {
    if (b.generation > maxGeneration) continue;
    for (std::size_t i = 0; i + 1 < b.points.size(); ++i) {
      const double r = std::max(b.radii[i], b.radii[i + 1]);
      out.push_back({b.points[i], b.points[i + 1], r + grow(r)});
    }
  }
  return out;
}

double unionDistance(const std::vector<Capsule>& caps, const Eigen::Vector3d& p) {
  double d = 1e30;
  for (const Capsule& c : caps) d = std::min(d, capsuleDistance(c, p));
  return d;
}

// Contrast-enhanced vessels beside the airways, placed from the carina in
// the LPS frame (+x left, +y posterior, +z superior) with adult sizes: the
// ascending aorta, its arch over the left main bronchus, the descending
// aorta; the pulmonary trunk and the right and left pulmonary arteries.
std::vector<Capsule> mediastinalVessels(const Eigen::Vector3d& c) {
  auto at = [&](double x, double y, double z) {
    return Eigen::Vector3d(c + Eigen::Vector3d(x, y, z));
  };
  return {
      {at(-8, -32, -40), at(-6, -30, 20), 14},    // ascending aorta
      {at(-6, -30, 20), at(4, -10, 38), 13},      // arch
      {at(4, -10, 38), at(22, 22, 32), 12},       //
      {at(22, 22, 32), at(24, 30, -110), 11},     // descending aorta
      {at(10, -42, -45), at(10, -30, -12), 13},   // pulmonary trunk
      {at(10, -30, -12), at(-45, -16, -16), 10},  // right pulmonary artery
      {at(10, -30, -12), at(40, -4, -4), 10},     // left pulmonary artery
  };
}

// A subcarinal (IASLC station 7) node centre: below the carina along the
// trachea's axis, shifted posteriorly (LPS +y, off the axis) by 0-12 mm, the
// first point (1 mm steps from 8 mm) with 2 mm of tissue between the node
// and every airway wall: as close under the carina as the bronchi allow.
Eigen::Vector3d station7Center(const CenterlineGraph& tree, const std::vector<Capsule>& outer,
                               double radius) {
  const Branch& trachea = tree.branches[0];
  const Eigen::Vector3d c = trachea.points.back(), down = trachea.direction();
  const Eigen::Vector3d back =
      (Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitY().dot(down) * down).normalized();
  for (double s = 8; s < 60; s += 1)
    for (double b : {0.0, 4.0, 8.0, 12.0})
      if (unionDistance(outer, c + s * down + b * back) - radius >= 2)
        return c + s * down + b * back;
  return c + 60 * down;
}

// A lesion centre in the lung beside a segmental bronchus (generation 3, else
// the deepest there is): the first one, in branch order, with 3 mm of lung
// between the lesion and every airway wall and the mediastinum.
Eigen::Vector3d placeLesion(const CenterlineGraph& tree, const std::vector<Capsule>& outer,
                            const std::vector<Capsule>& tissue, double radius) {
  const int generation = std::min(3, tree.generations());
  Eigen::Vector3d bestCenter = tree.branches.back().points.back();
  double bestClearance = -1e30;
  for (const Branch& b : tree.branches) {
    if (b.generation != generation) continue;
    const Eigen::Vector3d mid = 0.5 * (b.points.front() + b.points.back());
    const Eigen::Vector3d axis = b.direction();
    const Eigen::Vector3d u = axis.unitOrthogonal(), v = axis.cross(u);
    for (int k = 0; k < 24; ++k) {
      const double a = 2 * M_PI * k / 24;
      // Just clear of this bronchus' wall: 3 mm of lung between them.
      const double offset = b.radii.front() * 1.3 + 0.3 + 3 + radius;
      const Eigen::Vector3d c = mid + offset * (std::cos(a) * u + std::sin(a) * v);
      const double clearance = std::min(unionDistance(outer, c), unionDistance(tissue, c)) - radius;
      if (clearance >= 2.9) return c;
      if (clearance > bestClearance) bestClearance = clearance, bestCenter = c;
    }
  }
  return bestCenter;
}

double coverage(double d, double h) {
  return std::clamp(0.5 - d / h, 0.0, 1.0);
}

std::uint64_t splitmix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// Standard normal from a hash of (seed, index): Box-Muller.
double hashNormal(unsigned seed, std::int64_t index) {
  const std::uint64_t h = splitmix((std::uint64_t(seed) << 40) ^ std::uint64_t(index));
  const double u1 = (double(h >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  const double u2 = double(splitmix(h) >> 11) * (1.0 / 9007199254740992.0);
  return std::sqrt(-2 * std::log(u1)) * std::cos(2 * M_PI * u2);
}

// In-place separable Gaussian blur of a dims-shaped float field.
void gaussianBlur(std::vector<float>& f, const Eigen::Vector3i& dims, double sigmaVoxels,
                  int threads) {
  if (sigmaVoxels <= 0) return;
  const int r = std::max(1, int(std::ceil(3 * sigmaVoxels)));
  std::vector<float> w(std::size_t(2 * r + 1));
  double sum = 0;
  for (int i = -r; i <= r; ++i)
    sum += w[std::size_t(i + r)] = float(std::exp(-0.5 * i * i / (sigmaVoxels * sigmaVoxels)));
  for (float& x : w) x = float(x / sum);
  const std::int64_t stride[3] = {1, dims.x(), std::int64_t(dims.x()) * dims.y()};
  for (int axis = 0; axis < 3; ++axis) {
    const int n = dims[axis];
    const int a1 = axis == 0 ? 1 : 0, a2 = axis == 2 ? 1 : 2;
    const int lines = dims[a1] * dims[a2];
    parallelSlabs(lines, threads, [&](int l0, int l1) {
      std::vector<float> line(static_cast<std::size_t>(n));
      for (int l = l0; l < l1; ++l) {
        const std::int64_t base =
            (l % dims[a1]) * stride[a1] + std::int64_t(l / dims[a1]) * stride[a2];
        for (int i = 0; i < n; ++i) line[std::size_t(i)] = f[std::size_t(base + i * stride[axis])];
        for (int i = 0; i < n; ++i) {
          float acc = 0;
          for (int t = -r; t <= r; ++t)
            acc += w[std::size_t(t + r)] * line[std::size_t(std::clamp(i + t, 0, n - 1))];
          f[std::size_t(base + i * stride[axis])] = acc;
        }
      }
    });
  }
}

// Slices sliceFactor times thicker: the mean of each run of slices (the
// scanner's slice profile), the slice centre at the run's centre.
void thickSlices(std::vector<float>& hu, CtVolume& ct, int factor) {
  const int nz = ct.dims.z() / factor;
  const std::size_t plane = std::size_t(ct.dims.x()) * ct.dims.y();
  for (int k = 0; k < nz; ++k)
    for (std::size_t p = 0; p < plane; ++p) {
      float sum = 0;
      for (int t = 0; t < factor; ++t) sum += hu[(std::size_t(k) * factor + t) * plane + p];
      hu[std::size_t(k) * plane + p] = sum / float(factor);
    }
  hu.resize(plane * std::size_t(nz));
  ct.origin.z() += 0.5 * (factor - 1) * ct.spacing.z();
  ct.spacing.z() *= factor;
  ct.dims.z() = nz;
}

}  // namespace

SyntheticCt makeSyntheticCt(const CenterlineGraph& fullTree, const SyntheticCtOptions& o) {
  SyntheticCt out;
  out.tree = pruneGenerations(fullTree, o.maxGeneration);
  const CenterlineGraph& tree = out.tree;
  if (tree.branches.empty()) throw inputError("synthetic CT", 0, "empty tree");
  const double h = o.spacing;
  const auto inner = capsules(tree, [](double) { return 0.0; });
  const auto outer = capsules(tree, [&](double r) { return syntheticWallThickness(r, o); });
  auto tissue = capsules(
      tree, [&](double r) { return syntheticWallThickness(r, o) + o.tissueRadius; }, 1);
  const Branch& trachea = tree.branches[0];
  const Eigen::Vector3d carina = trachea.points.back();
  if (o.station7)  // the subcarinal space: mediastinal tissue between the main bronchi
    tissue.push_back({carina, carina + 45 * trachea.direction(), 22});
  const std::vector<Capsule> vessels =
      o.vessels ? mediastinalVessels(carina) : std::vector<Capsule>{};

  // The grid: the tree's box plus the margin, cut 3 mm below the trachea's
  // start (or cropAboveCarina above the carina) so the trachea leaves the
  // volume at the top, as in a chest CT; fovWidth cuts it laterally.
  Eigen::AlignedBox3d box;
  for (const Capsule& c : outer)
    for (const Eigen::Vector3d& p : {c.a, c.b})
      box.extend(p - Eigen::Vector3d::Constant(c.radius))
          .extend(p + Eigen::Vector3d::Constant(c.radius));
  double top = trachea.points.front().z() - 3;
  if (o.cropAboveCarina) top = std::min(top, carina.z() + *o.cropAboveCarina);
  Eigen::Vector3d lo = box.min().array() - o.margin, hi = box.max().array() + o.margin;
  hi.z() = top;
  if (o.fovWidth > 0) {
    lo.x() = std::max(lo.x(), carina.x() - 0.5 * o.fovWidth);
    hi.x() = std::min(hi.x(), carina.x() + 0.5 * o.fovWidth);
  }
  CtVolume& ct = out.ct;
  ct.source = "synthetic CT";
  ct.spacing = Eigen::Vector3d::Constant(h);
  if (o.dims) {
    ct.dims = *o.dims;
    const Eigen::Vector3d extent = h * (ct.dims.cast<double>().array() - 1).matrix();
    lo = 0.5 * (lo + hi) - 0.5 * extent;
    lo.z() = top - extent.z();
  } else {
    ct.dims = ((hi - lo) / h).array().ceil().cast<int>() + 1;
  }
  ct.origin = lo;
  if (ct.voxels() > 2'000'000'000LL) throw inputError("synthetic CT", 0, "volume too large");

  // Distances to the lumen and to the outer wall surface (narrow band).
  const float band = float(std::max(3.0, 3 * h + 3 * o.blurSigma));
  SdfGrid din = makeGridAt(ct.origin, h, ct.dims, band);
  SdfGrid dout = din;
  rasterizeCapsules(inner, din, o.threads);
  rasterizeCapsules(outer, dout, o.threads);

  out.lesionRadius = o.lesionRadius;
  out.lesionCenter = o.lesionRadius > 0
                         ? (o.lesionCenter ? *o.lesionCenter
                            : o.station7   ? station7Center(tree, outer, o.lesionRadius)
                                           : placeLesion(tree, outer, tissue, o.lesionRadius))
                         : Eigen::Vector3d::Zero();
  Eigen::AlignedBox3d tissueBox;
  for (const Capsule& c : tissue)
    for (const Eigen::Vector3d& p : {c.a, c.b})
      tissueBox.extend(p - Eigen::Vector3d::Constant(c.radius))
          .extend(p + Eigen::Vector3d::Constant(c.radius));

  std::vector<float> hu(std::size_t(ct.voxels()));
  parallelSlabs(ct.dims.z(), o.threads, [&](int k0, int k1) {
    for (int k = k0; k < k1; ++k)
      for (int j = 0; j < ct.dims.y(); ++j)
        for (int i = 0; i < ct.dims.x(); ++i) {
          const std::int64_t idx = ct.index(i, j, k);
          const Eigen::Vector3d p = ct.world(Eigen::Vector3d(i, j, k));
          double background = o.lungHu;
          if (tissueBox.contains(p))
            background += (o.tissueHu - o.lungHu) * coverage(unionDistance(tissue, p), h);
          if (!vessels.empty())
            background += (o.vesselHu - background) * coverage(unionDistance(vessels, p), h);
          if (o.lesionRadius > 0)
            background += (o.lesionHu - background) *
                          coverage((p - out.lesionCenter).norm() - o.lesionRadius, h);
          const double lumen = coverage(din.at(i, j, k), h);
          const double solid = std::max(lumen, coverage(dout.at(i, j, k), h));
          hu[std::size_t(idx)] =
              float(lumen * o.airHu + (solid - lumen) * o.wallHu + (1 - solid) * background);
        }
  });
  din = SdfGrid();
  dout = SdfGrid();
  gaussianBlur(hu, ct.dims, o.blurSigma / h, o.threads);
  if (o.sliceFactor > 1) thickSlices(hu, ct, o.sliceFactor);
  ct.hu.resize(hu.size());
  parallelSlabs(ct.dims.z(), o.threads, [&](int k0, int k1) {
    for (std::int64_t idx = ct.index(0, 0, k0); idx < ct.index(0, 0, k1); ++idx) {
      const double v = hu[std::size_t(idx)] + o.noiseSigma * hashNormal(o.seed, idx);
      ct.hu[std::size_t(idx)] = std::int16_t(std::clamp(std::round(v), -1024.0, 3071.0));
    }
  });
  // On the trachea's axis, 10 mm below its start or the volume's top.
  const Eigen::Vector3d d = trachea.direction();
  const double drop =
      trachea.points.front().z() - ct.world(Eigen::Vector3d(0, 0, ct.dims.z() - 1)).z();
  const double along = o.cropAboveCarina ? (drop + 10) / std::max(0.1, -d.z()) : 10;
  out.tracheaPoint = trachea.points.front() + along * d;
  return out;
}

}  // namespace endoguide
