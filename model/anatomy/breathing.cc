#include "model/anatomy/breathing.h"

#include <algorithm>
#include <stdexcept>

namespace endoguide {

double breathingLength(double amplitude, double state) {
  return 1 + amplitude * state;
}

double breathingScale(double amplitude, double from, double to) {
  return breathingLength(amplitude, to) / breathingLength(amplitude, from);
}

CenterlineDeformation breathingDeformation(const CenterlineGraph& graph, double scale) {
  if (!(scale > 0)) throw std::invalid_argument("breathingDeformation: scale must be > 0");
  CenterlineDeformation d;
  const std::size_t n = graph.branches.size();
  d.from.resize(n), d.to.resize(n), d.scale.assign(n, 1.0);
  for (std::size_t i = 0; i < n; ++i) {
    const Branch& b = graph.branches[i];
    d.from[i] = b.points.front();
    if (b.parent < 0) {  // the trachea is held
      d.to[i] = d.from[i];
      continue;
    }
    d.scale[i] = scale;
    // Parents come before children: the branch's start (its parent's end) under the
    // parent's map.
    const std::size_t p = std::size_t(b.parent);
    d.to[i] = d.to[p] + d.scale[p] * (d.from[i] - d.from[p]);
  }
  return d;
}

CenterlineGraph deformCenterline(const CenterlineGraph& graph, const CenterlineDeformation& d) {
  if (d.scale.size() != graph.branches.size())
    throw std::invalid_argument("deformCenterline: deformation of another graph");
  CenterlineGraph out = graph;
  for (std::size_t i = 0; i < out.branches.size(); ++i) {
    Branch& b = out.branches[i];
    if (d.scale[i] == 1.0 && d.to[i] == d.from[i]) continue;  // exactly as it was
    for (Eigen::Vector3d& x : b.points) x = d.to[i] + d.scale[i] * (x - d.from[i]);
    for (double& r : b.radii) r *= d.scale[i];
  }
  return out;
}

Eigen::Vector3d breathingDisplacement(const CenterlineGraph& graph, const CenterlineDeformation& d,
                                      const Eigen::Vector3d& p) {
  std::size_t segment = 0;
  const int i = graph.nearestBranch(p, nullptr, &segment);
  if (i < 0) return Eigen::Vector3d::Zero();
  const Branch& b = graph.branches[std::size_t(i)];
  const double s = d.scale[std::size_t(i)];
  if (s == 1.0 && d.to[std::size_t(i)] == d.from[std::size_t(i)]) return Eigen::Vector3d::Zero();
  const Eigen::Vector3d a = b.points[segment], e = b.points[segment + 1];
  const double len2 = (e - a).squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(e - a) / len2, 0.0, 1.0) : 0.0;
  const Eigen::Vector3d c = a + t * (e - a);
  const double r = b.radii[segment] + t * (b.radii[segment + 1] - b.radii[segment]);
  const Eigen::Vector3d moved = d.to[std::size_t(i)] + s * (c - d.from[std::size_t(i)]);
  Eigen::Vector3d out = moved - c;
  const double off = (p - c).norm();
  if (off > 1e-12) out += (s - 1) * r * (p - c) / off;
  return out;
}

Route deformRoute(const CenterlineGraph& graph, const Route& route,
                  const CenterlineDeformation& d) {
  Route out = route;
  // The layout of routeToBranch / routeToPoint: the root's points, then each further branch's
  // after its first (its parent's last); the last branch may end early.
  std::size_t next = 0;
  for (std::size_t k = 0; k < route.branches.size() && next < route.points.size(); ++k) {
    const std::size_t i = std::size_t(route.branches[k]);
    const Branch& b = graph.branches.at(i);
    const std::size_t own = k == 0 ? b.points.size() : b.points.size() - 1;
    const bool last = k + 1 == route.branches.size();
    const std::size_t end = last ? route.points.size() : std::min(route.points.size(), next + own);
    for (std::size_t q = next; q < end; ++q) {
      if (d.scale[i] == 1.0 && d.to[i] == d.from[i]) continue;
      out.points[q] = d.to[i] + d.scale[i] * (route.points[q] - d.from[i]);
      out.radii[q] = route.radii[q] * d.scale[i];
    }
    next = end;
  }
  return out;
}

}  // namespace endoguide
