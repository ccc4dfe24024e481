#pragma once
// The bounding tube of Algorithm 1.7: a region of interest along a route,
// rings whose radius is the local lumen radius plus a margin. The
// instrument model drops links whose origin lies outside it, which cuts
// off the side branches.
#include <Eigen/Core>
#include <vector>

#include "model/anatomy/centerline.h"

namespace endoguide {

struct TubeRing {
  Eigen::Vector3d center;  // mm
  Eigen::Vector3d normal;  // unit, along the route
  double radius;           // mm
};

class BoundingTube {
 public:
  // `margin` mm is added to the route's lumen radius; rings every `ringStep` mm.
  BoundingTube(const Route& route, double margin, double ringStep = 5.0);

  // True if p lies within the tube: within radius + margin of the route's
  // polyline (radius interpolated along it; round caps at both ends).
  bool contains(const Eigen::Vector3d& p) const;

  const std::vector<TubeRing>& rings() const { return rings_; }  // for drawing (Figure 1.29)
  const Route& route() const { return route_; }
  double margin() const { return margin_; }

 private:
  Route route_;
  double margin_;
  std::vector<TubeRing> rings_;
  Eigen::Vector3d lo_, hi_;  // bounding box of the tube, mm: a quick reject
};

}  // namespace endoguide
