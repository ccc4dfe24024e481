#pragma once
// The bounding tube of Algorithm 1.7: a region of interest along a route,
// rings whose radius is the local lumen radius plus a margin. The
// instrument model drops links whose origin lies outside it, which cuts
// off the side branches.
//
// At a branch point the round tube (capsules along the route's polyline)
// keeps a ball of the parent's radius + margin around the parent's end, and
// that ball reaches into the sibling branches: in the lung phantom the ball
// at the left main bronchus's end (11.6 + 3 mm) holds the first ~14 mm of
// the sibling, branch 2, and the GIF-100's tip went there instead of into
// the route's branch 735 (a 76 deg turn). The junction tube, built with the
// centerline graph, ends each parent at its branch point and starts each
// child with the child's own radius:
//   - the parent's capsules hold only points behind the plane through the
//     branch point perpendicular to the parent's last segment (a capsule
//     whose ends are not both behind that plane, where the parent curves by
//     more than 90 deg, is kept whole, so the polyline itself stays inside);
//   - the child's first segment starts with min(parent's radius at the
//     branch point, child's first radius) instead of the parent's.
// So the junction tube lies inside the round one, differs from it only
// beyond a branch point's plane and around a child's first segment, and
// holds the route's whole polyline; beyond a branch point a sibling is
// inside only within the child's radius + margin of the branch point (or of
// the route further on).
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
  // The round tube: `margin` mm is added to the route's lumen radius; rings
  // every `ringStep` mm.
  BoundingTube(const Route& route, double margin, double ringStep = 5.0);
  // The junction tube (above): `route` must come from `graph`
  // (routeToBranch, routeToPoint); std::logic_error otherwise.
  BoundingTube(const CenterlineGraph& graph, const Route& route, double margin,
               double ringStep = 5.0);

  // True if p lies within the tube: within radius + margin of one of its
  // segments (radius interpolated along it at p's nearest point; round caps
  // where segments meet and at both ends), clipped at branch points for the
  // junction tube.
  bool contains(const Eigen::Vector3d& p) const;

  const std::vector<TubeRing>& rings() const { return rings_; }  // for drawing (Figure 1.29)
  const Route& route() const { return route_; }
  double margin() const { return margin_; }
  bool junctions() const { return !planes_.empty(); }  // some capsule clipped at a branch point

 private:
  struct Piece {
    Eigen::Vector3d a, b;  // segment ends, mm
    double ra, rb;         // lumen radius at a and b (without the margin), mm
    int plane;             // index into planes_ of the half-space it is clipped to, -1: none
  };
  struct Plane {
    Eigen::Vector3d point;   // the branch point, mm
    Eigen::Vector3d normal;  // unit, the parent's last segment direction (the kept side is behind)
  };
  void finish(double ringStep);

  Route route_;
  double margin_;
  std::vector<Piece> pieces_;
  std::vector<Plane> planes_;
  std::vector<TubeRing> rings_;
  Eigen::Vector3d lo_, hi_;  // bounding box of the tube, mm: a quick reject
};

}  // namespace endoguide
