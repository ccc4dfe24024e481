#include "model/ct/ct_vessels.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "model/ct/ct_distance.h"

namespace endoguide {

namespace {

// 6-connected regions of `in` (1 = in the window) in a box, labelled 1.. in
// scan order; returns the voxel lists.
std::vector<std::vector<std::int64_t>> regions(const std::vector<std::uint8_t>& in,
                                               const Eigen::Vector3i& dims) {
  std::vector<std::vector<std::int64_t>> out;
  std::vector<std::uint8_t> seen(in.size(), 0);
  const std::int64_t nx = dims.x(), nxy = nx * dims.y();
  std::vector<std::int64_t> stack;
  for (std::int64_t s = 0; s < std::int64_t(in.size()); ++s) {
    if (!in[s] || seen[s]) continue;
    std::vector<std::int64_t> r;
    stack.assign(1, s);
    seen[s] = 1;
    while (!stack.empty()) {
      const std::int64_t v = stack.back();
      stack.pop_back();
      r.push_back(v);
      const int i = int(v % nx), j = int((v / nx) % dims.y()), k = int(v / nxy);
      const std::int64_t nb[6] = {i > 0 ? v - 1 : -1,   i + 1 < dims.x() ? v + 1 : -1,
                                  j > 0 ? v - nx : -1,  j + 1 < dims.y() ? v + nx : -1,
                                  k > 0 ? v - nxy : -1, k + 1 < dims.z() ? v + nxy : -1};
      for (std::int64_t n : nb)
        if (n >= 0 && in[n] && !seen[n]) seen[n] = 1, stack.push_back(n);
    }
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace

double VesselMap::clearance(const CtVolume& ct, const Eigen::Vector3d& p) const {
  if (!contrast) return capMm;
  const Eigen::Vector3d c = ct.continuousIndex(p);
  Eigen::Vector3i v;
  for (int a = 0; a < 3; ++a) {
    v[a] = int(std::lround(c[a])) - lo[a];
    if (v[a] < 0 || v[a] >= dims[a]) return capMm;
  }
  const float d =
      distanceMm[v.x() + std::size_t(dims.x()) * (v.y() + std::size_t(dims.y()) * v.z())];
  return std::clamp(double(d) - halfVoxelMm, 0.0, capMm);
}

VesselMap mapVessels(const CtVolume& ct, const Eigen::Vector3d& target, const VesselOptions& o) {
  VesselMap m;
  m.capMm = o.capMm;
  m.halfVoxelMm = 0.5 * ct.spacing.maxCoeff();
  const Eigen::Vector3d c = ct.continuousIndex(target);
  Eigen::Vector3i hi;
  for (int a = 0; a < 3; ++a) {
    // The box's extent in voxels along axis a (the direction may permute axes: use the
    // radius over the spacing, which bounds it for any orthonormal direction).
    const int r = int(std::ceil(o.radiusMm / ct.spacing[a]));
    m.lo[a] = std::clamp(int(std::floor(c[a])) - r, 0, ct.dims[a] - 1);
    hi[a] = std::clamp(int(std::ceil(c[a])) + r, 0, ct.dims[a] - 1);
  }
  m.dims = hi - m.lo + Eigen::Vector3i::Ones();
  const std::int64_t n = std::int64_t(m.dims.x()) * m.dims.y() * m.dims.z();
  auto ctIndex = [&](std::int64_t b) {
    const int i = int(b % m.dims.x()), j = int((b / m.dims.x()) % m.dims.y()),
              k = int(b / (std::int64_t(m.dims.x()) * m.dims.y()));
    return ct.index(m.lo.x() + i, m.lo.y() + j, m.lo.z() + k);
  };
  std::vector<std::uint8_t> window(std::size_t(n), 0);
  for (std::int64_t b = 0; b < n; ++b) {
    const int hu = ct.hu[std::size_t(ctIndex(b))];
    window[std::size_t(b)] = hu >= o.loHu && hu <= o.hiHu;
  }
  const double voxelMm3 = ct.spacing.prod();
  m.mask.assign(std::size_t(n), 0);
  double largest = 0;
  const std::int64_t nx = m.dims.x(), nxy = nx * m.dims.y();
  for (const std::vector<std::int64_t>& r : regions(window, m.dims)) {
    const double volume = double(r.size()) * voxelMm3;
    if (volume < o.minVolumeMm3) {
      ++m.rejectedSmall;
      continue;
    }
    // The outer layer: face neighbours outside the window; bone if mostly above boneShellHu.
    std::int64_t layer = 0, bony = 0;
    for (std::int64_t v : r) {
      const int i = int(v % nx), j = int((v / nx) % m.dims.y()), k = int(v / nxy);
      const std::int64_t nb[6] = {i > 0 ? v - 1 : -1,   i + 1 < m.dims.x() ? v + 1 : -1,
                                  j > 0 ? v - nx : -1,  j + 1 < m.dims.y() ? v + nx : -1,
                                  k > 0 ? v - nxy : -1, k + 1 < m.dims.z() ? v + nxy : -1};
      for (std::int64_t q : nb) {
        if (q < 0 || window[std::size_t(q)]) continue;
        ++layer;
        bony += ct.hu[std::size_t(ctIndex(q))] > o.boneShellHu;
      }
    }
    if (layer > 0 && double(bony) / double(layer) >= o.boneShellShare) {
      ++m.rejectedBone;
      continue;
    }
    ++m.regions;
    m.volumeMm3 += volume;
    largest = std::max(largest, volume);
    for (std::int64_t v : r) m.mask[std::size_t(v)] = 1;
  }
  char b[400];
  if (largest < o.contrastVolumeMm3) {
    std::snprintf(b, sizeof b,
                  "no contrast-filled vessel: no connected region of %+.0f..%+.0f HU of at least "
                  "%.0f mm³ within %.0f mm of the target (a non-contrast CT?)",
                  o.loHu, o.hiHu, o.contrastVolumeMm3, o.radiusMm);
    m.note = b;
    m.mask.clear();
    m.regions = 0, m.volumeMm3 = 0;
    return m;
  }
  m.contrast = true;
  std::snprintf(b, sizeof b,
                "%d vessel region(s), %.1f cm³, of %+.0f..%+.0f HU within %.0f mm of the target "
                "(%d smaller than %.0f mm³ and %d enclosed by bone left out)",
                m.regions, m.volumeMm3 / 1000, o.loHu, o.hiHu, o.radiusMm, m.rejectedSmall,
                o.minVolumeMm3, m.rejectedBone);
  m.note = b;
  m.distanceMm.resize(std::size_t(n));
  const float inf = std::numeric_limits<float>::infinity();
  for (std::int64_t v = 0; v < n; ++v)
    m.distanceMm[std::size_t(v)] = m.mask[std::size_t(v)] ? 0 : inf;
  const float cap = float((o.capMm + m.halfVoxelMm) * (o.capMm + m.halfVoxelMm));
  squaredDistanceTransform(m.distanceMm, m.dims, ct.spacing, o.threads, cap);
  for (float& d : m.distanceMm) d = d >= cap ? float(o.capMm + m.halfVoxelMm) : std::sqrt(d);
  return m;
}

}  // namespace endoguide
