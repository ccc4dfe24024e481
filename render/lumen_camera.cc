#include "render/lumen_camera.h"

#include <algorithm>
#include <cmath>

namespace endoguide {

double nearPlaneReach(const Camera& camera, int width, int height) {
  const Eigen::Vector2d t = tanHalfExtents(camera, width, height);
  return camera.nearMm * std::sqrt(1 + t.squaredNorm());
}

LumenCamera cameraInLumen(const Camera& camera, const SdfGrid& sdf, int width, int height,
                          double maxPullBackMm) {
  LumenCamera out{camera, 0, true};
  if (camera.orthoHeight > 0 || sdf.empty()) return out;
  const double reach = nearPlaneReach(camera, width, height);  // per mm of nearMm: reach / nearMm
  // Wanted: the near plane 0.1 mm inside; enough: kLumenRoomMm (small bronchi are narrower).
  const double room = std::min(reach + 0.1, std::min(kLumenRoomMm, 0.9 * double(sdf.band)));
  const Eigen::Vector3d p = camera.position(), back = -camera.forward();
  constexpr double kStep = 0.1;  // mm, well below the SDF's spacing
  auto place = [&](double s, double d, double margin) {
    out.pulledBackMm = s;
    out.camera.worldFromCamera.translation() = p + s * back;
    if (reach + margin > d) out.camera.nearMm = camera.nearMm * (d - margin) / reach;
  };
  double bestD = 0, bestS = 0;  // the most room seen (lumens narrower than `room`)
  for (int i = 0; i * kStep <= maxPullBackMm; ++i) {
    const double s = i * kStep, d = -double(sdf.value(p + s * back));
    if (d >= room) {
      place(s, d, 0.1);
      return out;
    }
    if (d > bestD) bestD = d, bestS = s;
  }
  if (bestD > 0.05) {  // a lumen narrower than `room`: its middle, the near plane inside it
    place(bestS, bestD, 0.5 * bestD);
    return out;
  }
  out.clear = false;
  return out;
}

}  // namespace endoguide
