#include "model/instrument/bounding_tube.h"

#include <algorithm>
#include <stdexcept>

namespace endoguide {

BoundingTube::BoundingTube(const Route& route, double margin, double ringStep)
    : route_(route), margin_(margin) {
  if (route.points.size() < 2) throw std::logic_error("bounding tube: route needs two points");
  for (std::size_t i = 0; i + 1 < route.points.size(); ++i)
    pieces_.push_back(
        {route.points[i], route.points[i + 1], route.radii[i], route.radii[i + 1], -1});
  finish(ringStep);
}

BoundingTube::BoundingTube(const CenterlineGraph& graph, const Route& route, double margin,
                           double ringStep)
    : BoundingTube(route, margin, ringStep) {
  // Where each route branch ends in the route's points: routeToBranch and
  // routeToPoint append a branch's points after the first (its parent's last).
  std::size_t end = 0;
  for (std::size_t k = 0; k + 1 < route.branches.size(); ++k) {
    const Branch& b = graph.branches.at(std::size_t(route.branches[k]));
    const std::size_t start = end;
    end += b.points.size() - 1;
    if (end >= route.points.size() || route.points[end] != b.points.back())
      throw std::logic_error("bounding tube: the route does not come from this centerline graph");
    if (end + 1 >= route.points.size()) break;  // the route ends at this branch point
    const Eigen::Vector3d j = route.points[end];
    // The parent's last segment of non-zero length gives the plane's normal.
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();
    for (std::size_t i = end; i > start && normal.isZero(); --i)
      if (route.points[i] != route.points[i - 1])
        normal = (route.points[i] - route.points[i - 1]).normalized();
    if (!normal.isZero()) {
      const int plane = int(planes_.size());
      planes_.push_back({j, normal});
      for (std::size_t i = start; i < end; ++i) {
        Piece& piece = pieces_[i];
        if ((piece.a - j).dot(normal) <= 0 && (piece.b - j).dot(normal) <= 0) piece.plane = plane;
      }
    }
    const Branch& child = graph.branches.at(std::size_t(route.branches[k + 1]));
    pieces_[end].ra = std::min(pieces_[end].ra, child.radii.front());
  }
  rings_.clear();
  finish(ringStep);
}

void BoundingTube::finish(double ringStep) {
  lo_ = hi_ = pieces_.front().a;
  for (const Piece& s : pieces_)
    for (const auto& [p, r] : {std::pair{s.a, s.ra}, std::pair{s.b, s.rb}}) {
      lo_ = lo_.cwiseMin(p - Eigen::Vector3d::Constant(r + margin_));
      hi_ = hi_.cwiseMax(p + Eigen::Vector3d::Constant(r + margin_));
    }
  double next = 0, s0 = 0;  // arc length of the next ring, of the segment's start
  for (const Piece& s : pieces_) {
    const double len = (s.b - s.a).norm();
    for (; len > 0 && next <= s0 + len; next += ringStep) {
      const double t = (next - s0) / len;
      rings_.push_back(
          {s.a + t * (s.b - s.a), (s.b - s.a) / len, s.ra + t * (s.rb - s.ra) + margin_});
    }
    s0 += len;
  }
}

bool BoundingTube::contains(const Eigen::Vector3d& p) const {
  if ((p.array() < lo_.array()).any() || (p.array() > hi_.array()).any()) return false;
  for (const Piece& s : pieces_) {
    if (s.plane >= 0 && (p - planes_[s.plane].point).dot(planes_[s.plane].normal) > 0) continue;
    const Eigen::Vector3d ab = s.b - s.a;
    const double len2 = ab.squaredNorm();
    const double t = len2 > 0 ? std::clamp((p - s.a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    const double r = s.ra + t * (s.rb - s.ra) + margin_;
    if ((s.a + t * ab - p).squaredNorm() <= r * r) return true;
  }
  return false;
}

}  // namespace endoguide
