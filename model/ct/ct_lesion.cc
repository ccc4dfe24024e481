#include "model/ct/ct_lesion.h"

#include <cstdio>

#include "model/base/error.h"
#include "model/ct/ct_distance.h"
#include "model/ct/ct_segmentation.h"
#include "model/geometry/surface_from_sdf.h"

namespace endoguide {

SegmentedLesion segmentLesion(const CtVolume& ct, const Eigen::Vector3d& seedMm,
                              const LesionOptions& o) {
  char where[96];
  std::snprintf(where, sizeof where, "lesion seed (%.1f, %.1f, %.1f) mm", seedMm.x(), seedMm.y(),
                seedMm.z());
  Eigen::Vector3i s;
  if (!ct.nearestVoxel(seedMm, &s))
    throw inputError(ct.source, 0, std::string(where) + " is outside the volume");
  auto inWindow = [&](std::int64_t i) {
    return ct.hu[std::size_t(i)] >= o.loHu && ct.hu[std::size_t(i)] <= o.hiHu;
  };
  const std::int64_t s0 = ct.index(s.x(), s.y(), s.z());
  if (!inWindow(s0))
    throw inputError(ct.source, 0,
                     std::string(where) + " is not in the HU window [" +
                         std::to_string(int(o.loHu)) + ", " + std::to_string(int(o.hiHu)) + "] (" +
                         std::to_string(ct.hu[std::size_t(s0)]) + " HU)");
  std::vector<std::uint8_t> mask(std::size_t(ct.voxels()), 0);
  std::vector<std::int64_t> stack{s0};
  mask[std::size_t(s0)] = 1;
  Eigen::Vector3i lo = s, hi = s;
  const double r2 = o.maxRadius * o.maxRadius;
  while (!stack.empty()) {
    const std::int64_t p = stack.back();
    stack.pop_back();
    const Eigen::Vector3i v = ct.ijk(p);
    if ((ct.world(v.cast<double>()) - seedMm).squaredNorm() > r2)
      throw inputError(ct.source, 0,
                       std::string(where) + ": the region leaks beyond " +
                           std::to_string(int(o.maxRadius)) + " mm (narrow the HU window)");
    lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
    for (int a = 0; a < 3; ++a)
      for (int d = -1; d <= 1; d += 2) {
        Eigen::Vector3i q = v;
        q[a] += d;
        if (q[a] < 0 || q[a] >= ct.dims[a]) continue;
        const std::int64_t qi = ct.index(q.x(), q.y(), q.z());
        if (!mask[std::size_t(qi)] && inWindow(qi)) mask[std::size_t(qi)] = 1, stack.push_back(qi);
      }
  }
  fillCavities(mask, ct.dims, lo, hi);
  SegmentedLesion lesion;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int k = lo.z(); k <= hi.z(); ++k)
    for (int j = lo.y(); j <= hi.y(); ++j)
      for (int i = lo.x(); i <= hi.x(); ++i) {
        const std::int64_t p = ct.index(i, j, k);
        if (!mask[std::size_t(p)]) continue;
        lesion.voxels.push_back(p);
        lesion.points.push_back(ct.world(Eigen::Vector3d(i, j, k)));
        sum += lesion.points.back();
      }
  lesion.center = sum / double(lesion.points.size());
  lesion.volumeMm3 = double(lesion.voxels.size()) * ct.spacing.prod();
  const VoxelSdf sdf = maskDistance(mask, ct, lo, hi, float(2 * ct.spacing.maxCoeff()), true);
  lesion.mesh = surfaceFromSdf(resampleToWorld(sdf, ct, ct.spacing.minCoeff()));
  return lesion;
}

}  // namespace endoguide
