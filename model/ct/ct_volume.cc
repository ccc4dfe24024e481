#include "model/ct/ct_volume.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "model/base/error.h"

namespace endoguide {

int CtVolume::superiorAxis(int* sign) const {
  int axis = 0;
  for (int a = 1; a < 3; ++a)
    if (std::abs(direction(2, a)) > std::abs(direction(2, axis))) axis = a;
  if (sign) *sign = direction(2, axis) >= 0 ? 1 : -1;
  return axis;
}

void checkCtVolume(const CtVolume& ct) {
  const std::string& src = ct.source;
  const Eigen::Vector3i& d = ct.dims;
  if (d.minCoeff() < 8)
    throw inputError(src, 0,
                     "not a CT volume: dims " + std::to_string(d.x()) + "x" +
                         std::to_string(d.y()) + "x" + std::to_string(d.z()) +
                         " (a 2D image? need >= 8 voxels per axis)");
  for (int a = 0; a < 3; ++a)
    if (!(ct.spacing[a] > 0 && std::isfinite(ct.spacing[a])))
      throw inputError(src, 0, "missing or invalid voxel spacing");
  if (!ct.origin.allFinite() || !ct.direction.allFinite() ||
      (ct.direction.transpose() * ct.direction - Eigen::Matrix3d::Identity())
              .cwiseAbs()
              .maxCoeff() > 1e-3)
    throw inputError(src, 0, "invalid image orientation (direction not orthonormal)");
  if (std::int64_t(ct.hu.size()) != ct.voxels()) throw inputError(src, 0, "truncated voxel data");
  // Air: the airways need voxels near -1000 HU.
  std::int64_t air = 0;
  for (std::int16_t v : ct.hu) air += v < -900;
  if (air < std::max<std::int64_t>(100, ct.voxels() / 100000))
    throw inputError(src, 0,
                     "not a CT in Hounsfield units: no air (< -900 HU) in the volume (min " +
                         std::to_string(*std::min_element(ct.hu.begin(), ct.hu.end())) + " HU)");
}

}  // namespace endoguide
