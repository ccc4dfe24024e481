#include "planning/route_steps.h"

#include <algorithm>
#include <cmath>

#include "model/anatomy/branch_direction.h"
#include "model/geometry/rotation_between.h"

namespace endoguide {

namespace {

constexpr double kDeg = 180.0 / M_PI;

std::string nameOf(const CenterlineGraph& g, const AirwayLabels& labels, int b) {
  const std::string& n = labels.branches[b].name;
  return n.empty() ? "branch " + std::to_string(g.branches[b].id) : n;
}

// The parent's direction over its last max(10 mm, 2 r) into the bifurcation.
Eigen::Vector3d arrivingDirection(const Branch& b) {
  const double reach = std::max(10.0, 2 * b.radii.back());
  double s = 0;
  for (std::size_t i = b.points.size() - 1; i > 0; --i) {
    s += (b.points[i] - b.points[i - 1]).norm();
    if (s >= reach) return (b.points.back() - b.points[i - 1]).normalized();
  }
  return b.direction();
}

// Index of the route vertex nearest to p at or after `from`.
std::size_t vertexNear(const Route& r, const Eigen::Vector3d& p, std::size_t from) {
  std::size_t best = from;
  for (std::size_t i = from; i < r.points.size(); ++i)
    if ((r.points[i] - p).squaredNorm() < (r.points[best] - p).squaredNorm()) best = i;
  return best;
}

Eigen::Vector3d segmentDirection(const Route& r, std::size_t i) {
  const std::size_t j = std::min(i, r.points.size() - 2);
  return (r.points[j + 1] - r.points[j]).normalized();
}

// The route with a vertex at least every `step` mm (centerlines may have
// few vertices: a phantom's trachea is one segment).
Route densified(const Route& r, double step) {
  Route d;
  d.branches = r.branches;
  for (std::size_t i = 0; i + 1 < r.points.size(); ++i) {
    const int n = std::max(1, int(std::ceil((r.points[i + 1] - r.points[i]).norm() / step)));
    for (int k = 0; k < n; ++k) {
      const double t = double(k) / n;
      d.points.push_back(r.points[i] + t * (r.points[i + 1] - r.points[i]));
      d.radii.push_back(r.radii[i] + t * (r.radii[i + 1] - r.radii[i]));
    }
  }
  d.points.push_back(r.points.back());
  d.radii.push_back(r.radii.back());
  return d;
}

}  // namespace

std::vector<RouteStep> routeSteps(const CenterlineGraph& g, const AirwayLabels& labels,
                                  const Route& sparse, const Camera& start) {
  std::vector<RouteStep> steps;
  if (sparse.points.size() < 2 || sparse.branches.size() < 2) return steps;
  const Route route = densified(sparse, 0.5);
  std::vector<double> arc(route.points.size(), 0.0);
  for (std::size_t i = 1; i < arc.size(); ++i)
    arc[i] = arc[i - 1] + (route.points[i] - route.points[i - 1]).norm();

  std::size_t at = vertexNear(route, start.position(), 0);
  Eigen::Vector3d dir = segmentDirection(route, at);
  Eigen::Vector3d up = start.up() - start.up().dot(dir) * dir;
  if (up.norm() < 1e-9) return steps;
  up.normalize();
  // The main carina: where the route leaves the trachea.
  const std::size_t carina = vertexNear(route, g.branches[route.branches[0]].points.back(), 0);

  for (std::size_t i = 1; i < route.branches.size(); ++i) {
    const int parent = route.branches[i - 1], child = route.branches[i];
    const Branch& pb = g.branches[parent];
    const std::size_t bif = vertexNear(route, pb.points.back(), at);
    const double back = std::max(6.0, 1.5 * pb.radii.back());
    std::size_t cam = bif;
    while (cam > at && arc[bif] - arc[cam] < back) --cam;
    if (bif <= at) continue;  // behind the start
    for (; at < cam; ++at) {  // parallel transport of the image's up to the camera
      const Eigen::Vector3d next = segmentDirection(route, at + 1);
      up = rotationBetween(dir, next) * up;
      dir = next;
    }
    RouteStep s;
    s.generation = g.branches[child].generation;
    s.take = nameOf(g, labels, child);
    s.branchId = g.branches[child].id;
    for (int c : pb.children)
      if (c != child) s.other += (s.other.empty() ? "" : ", ") + nameOf(g, labels, c);
    s.pastCarinaMm = arc[bif] - arc[carina];
    s.arriving = lookAt(route.points[cam], route.points[cam] + dir, up, start.fovDeg);
    s.arriving.nearMm = 0.3;
    const Branch& cb = g.branches[child];
    const Eigen::Vector3d opening =
        cb.points.front() + std::min(10.0, 0.5 * cb.length()) * leavingDirection(cb);
    const Eigen::Vector3d v = s.arriving.worldFromCamera.inverse() * opening;
    double deg = std::atan2(v.y(), v.x()) * kDeg;  // clockwise from the image top
    s.clockBefore = (deg < 0 ? deg + 360 : deg) / 30;
    if (s.clockBefore < 0.5) s.clockBefore += 12;
    s.rollDeg = deg > 180 ? deg - 360 : deg;
    s.rolled = s.arriving.rolled(s.rollDeg);
    s.flexDeg =
        std::acos(std::clamp(arrivingDirection(pb).dot(leavingDirection(cb)), -1.0, 1.0)) * kDeg;
    up = s.rolled.up();  // the operator keeps the roll
    steps.push_back(s);
  }
  return steps;
}

}  // namespace endoguide
