#include "model/anatomy/centerline.h"

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace endoguide {

namespace {

double polylineLength(const std::vector<Eigen::Vector3d>& points) {
  double s = 0;
  for (std::size_t i = 1; i < points.size(); ++i) s += (points[i] - points[i - 1]).norm();
  return s;
}

// Closest point on segment ab to p, as the parameter t in [0, 1].
double segmentParameter(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                        const Eigen::Vector3d& p) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  return len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
}

void appendBranch(const Branch& b, std::size_t upTo, double t, Route& route) {
  // Skip the first point of a child: it repeats its parent's last point.
  const std::size_t first = route.points.empty() ? 0 : 1;
  for (std::size_t i = first; i <= upTo && i < b.points.size(); ++i) {
    route.points.push_back(b.points[i]);
    route.radii.push_back(b.radii[i]);
  }
  if (t > 0 && upTo + 1 < b.points.size()) {
    route.points.push_back(b.points[upTo] + t * (b.points[upTo + 1] - b.points[upTo]));
    route.radii.push_back(b.radii[upTo] + t * (b.radii[upTo + 1] - b.radii[upTo]));
  }
}

}  // namespace

double Branch::length() const {
  return polylineLength(points);
}

Eigen::Vector3d Branch::direction() const {
  return (points.back() - points.front()).normalized();
}

int CenterlineGraph::indexOfId(int id) const {
  for (std::size_t i = 0; i < branches.size(); ++i)
    if (branches[i].id == id) return int(i);
  return -1;
}

int CenterlineGraph::generations() const {
  int g = -1;
  for (const Branch& b : branches) g = std::max(g, b.generation);
  return g;
}

std::vector<int> CenterlineGraph::pathTo(int branch) const {
  std::vector<int> path;
  for (int b = branch; b >= 0; b = branches[b].parent) path.push_back(b);
  std::reverse(path.begin(), path.end());
  return path;
}

int CenterlineGraph::nearestBranch(const Eigen::Vector3d& p, double* distance,
                                   std::size_t* segment) const {
  int best = -1;
  std::size_t bestSegment = 0;
  double bestDistance = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < branches.size(); ++i) {
    const auto& pts = branches[i].points;
    for (std::size_t s = 0; s + 1 < pts.size(); ++s) {
      const double t = segmentParameter(pts[s], pts[s + 1], p);
      const double d = (pts[s] + t * (pts[s + 1] - pts[s]) - p).norm();
      if (d < bestDistance) bestDistance = d, best = int(i), bestSegment = s;
    }
  }
  if (distance) *distance = bestDistance;
  if (segment) *segment = bestSegment;
  return best;
}

void CenterlineGraph::linkChildren() {
  for (Branch& b : branches) b.children.clear();
  for (std::size_t i = 0; i < branches.size(); ++i) {
    const int p = branches[i].parent;
    if ((i == 0) != (p < 0)) throw std::logic_error("centerline: only branch 0 may be the root");
    if (p >= int(i)) throw std::logic_error("centerline: parents must come before children");
    if (p >= 0) branches[p].children.push_back(int(i));
  }
}

double Route::length() const {
  return polylineLength(points);
}

Route routeToBranch(const CenterlineGraph& graph, int branch) {
  Route route;
  route.branches = graph.pathTo(branch);
  for (int b : route.branches)
    appendBranch(graph.branches[b], graph.branches[b].points.size(), 0, route);
  return route;
}

Route routeToPoint(const CenterlineGraph& graph, const Eigen::Vector3d& target) {
  std::size_t segment = 0;
  const int nearest = graph.nearestBranch(target, nullptr, &segment);
  Route route;
  route.branches = graph.pathTo(nearest);
  for (int b : route.branches) {
    const Branch& branch = graph.branches[b];
    if (b != nearest) {
      appendBranch(branch, branch.points.size(), 0, route);
    } else {
      const double t = segmentParameter(branch.points[segment], branch.points[segment + 1], target);
      appendBranch(branch, segment, t, route);
    }
  }
  return route;
}

}  // namespace endoguide
