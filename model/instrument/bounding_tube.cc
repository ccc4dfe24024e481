#include "model/instrument/bounding_tube.h"

#include <algorithm>
#include <stdexcept>

namespace endoguide {

BoundingTube::BoundingTube(const Route& route, double margin, double ringStep)
    : route_(route), margin_(margin) {
  if (route.points.size() < 2) throw std::logic_error("bounding tube: route needs two points");
  lo_ = hi_ = route.points[0];
  for (std::size_t i = 0; i < route.points.size(); ++i) {
    const double r = route.radii[i] + margin;
    lo_ = lo_.cwiseMin(route.points[i] - Eigen::Vector3d::Constant(r));
    hi_ = hi_.cwiseMax(route.points[i] + Eigen::Vector3d::Constant(r));
  }
  double next = 0, s0 = 0;  // arc length of the next ring, of the segment's start
  for (std::size_t i = 0; i + 1 < route.points.size(); ++i) {
    const Eigen::Vector3d a = route.points[i], b = route.points[i + 1];
    const double len = (b - a).norm();
    for (; len > 0 && next <= s0 + len; next += ringStep) {
      const double t = (next - s0) / len;
      rings_.push_back({a + t * (b - a), (b - a) / len,
                        route.radii[i] + t * (route.radii[i + 1] - route.radii[i]) + margin});
    }
    s0 += len;
  }
}

bool BoundingTube::contains(const Eigen::Vector3d& p) const {
  if ((p.array() < lo_.array()).any() || (p.array() > hi_.array()).any()) return false;
  for (std::size_t i = 0; i + 1 < route_.points.size(); ++i) {
    const Eigen::Vector3d a = route_.points[i], ab = route_.points[i + 1] - a;
    const double len2 = ab.squaredNorm();
    const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    const double r = route_.radii[i] + t * (route_.radii[i + 1] - route_.radii[i]) + margin_;
    if ((a + t * ab - p).squaredNorm() <= r * r) return true;
  }
  return false;
}

}  // namespace endoguide
