#include "render/cartilage_rings.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace endoguide {

namespace {

// Arc length, unit axis and axis point of p's projection onto the branch's polyline.
void projectOnBranch(const Branch& b, const Eigen::Vector3d& p, double* arc, Eigen::Vector3d* axis,
                     Eigen::Vector3d* foot) {
  double best = std::numeric_limits<double>::infinity(), s0 = 0;
  for (std::size_t i = 0; i + 1 < b.points.size(); ++i) {
    const Eigen::Vector3d ab = b.points[i + 1] - b.points[i];
    const double len = ab.norm();
    const double t = len > 0 ? std::clamp((p - b.points[i]).dot(ab) / (len * len), 0.0, 1.0) : 0;
    const Eigen::Vector3d q = b.points[i] + t * ab;
    const double d = (p - q).squaredNorm();
    if (d < best && len > 0) best = d, *arc = s0 + t * len, *axis = ab / len, *foot = q;
    s0 += len;
  }
}

// The branch's polyline smoothed by a local linear fit over arc length
// (Gaussian weights, sigma = the branch's mean radius, at least 1 mm): a wall
// point a radius r away from a polyline whose segments wobble by an angle
// theta projects r tan(theta) off along it, and jumps where the nearest
// segment changes (an extracted centerline wobbles ~0.2 mm every 1 mm step:
// +-1.2 mm in a trachea, jagged rings). A local line fit has no bias at the
// ends and keeps a straight branch as it is; bends far wider than the
// radius keep their shape.
std::vector<Eigen::Vector3d> smoothedPolyline(const Branch& b) {
  const std::size_t n = b.points.size();
  if (n <= 2) return b.points;
  std::vector<double> s(n, 0.0);
  for (std::size_t i = 1; i < n; ++i) s[i] = s[i - 1] + (b.points[i] - b.points[i - 1]).norm();
  double radius = 0;
  for (const double r : b.radii) radius += r;
  radius = b.radii.empty() ? 1.0 : radius / double(b.radii.size());
  const double sigma = std::max(radius, 1.0);
  std::vector<Eigen::Vector3d> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    double s0 = 0, s1 = 0, s2 = 0;
    Eigen::Vector3d p0 = Eigen::Vector3d::Zero(), p1 = Eigen::Vector3d::Zero();
    for (std::size_t j = 0; j < n; ++j) {
      const double u = s[j] - s[i];
      if (std::abs(u) > 3 * sigma) continue;
      const double w = std::exp(-0.5 * u * u / (sigma * sigma));
      s0 += w, s1 += w * u, s2 += w * u * u, p0 += w * b.points[j], p1 += w * u * b.points[j];
    }
    const double det = s0 * s2 - s1 * s1;
    out[i] = det > 1e-12 * s0 * s2 ? Eigen::Vector3d((s2 * p0 - s1 * p1) / det) : b.points[i];
  }
  return out;
}

double smoothstep(double a, double b, double x) {
  const double t = std::clamp((x - a) / (b - a), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

}  // namespace

std::vector<Eigen::Vector4f> cartilageRingCoordinates(const TriangleMesh& mesh,
                                                      const AirwayCells& cells,
                                                      const CenterlineGraph& graph,
                                                      const Eigen::Vector3d& posterior) {
  std::vector<Eigen::Vector4f> out(mesh.vertices.size(), Eigen::Vector4f::Zero());
  Branch smoothed;  // the chunks of a cell come one after another
  int smoothedCell = -1;
  for (const AirwayChunk& chunk : cells.chunks) {
    const Branch& source = graph.branches[chunk.cell];
    if (source.generation > 1 || source.points.size() < 2) continue;
    if (chunk.cell != smoothedCell) {
      smoothed = source;
      smoothed.points = smoothedPolyline(source);
      smoothedCell = chunk.cell;
    }
    const Branch& b = smoothed;
    for (std::uint32_t i = chunk.firstIndex; i < chunk.firstIndex + chunk.indexCount; ++i) {
      const std::uint32_t v = cells.indices[i];
      const Eigen::Vector3d p = mesh.vertices[v].cast<double>();
      double arc = 0;
      Eigen::Vector3d axis = b.direction(), foot = b.points.front();
      projectOnBranch(b, p, &arc, &axis, &foot);
      Eigen::Vector3d radial = p - foot, back = posterior - posterior.dot(axis) * axis;
      radial -= radial.dot(axis) * axis;
      double weight = 1;
      if (radial.norm() > 1e-9 && back.norm() > 1e-9) {
        // Membranous wall: within ~50 degrees of posterior no cartilage.
        const double c = radial.normalized().dot(back.normalized());
        weight = 1 - smoothstep(0.5, 0.75, c);
      }
      // Rings fade out over the last 15% of a main bronchus (the lobar bronchi's plates).
      if (b.generation == 1) weight *= 1 - smoothstep(0.85, 1.0, arc / std::max(b.length(), 1e-9));
      // None within a radius of the main carina: triangles there join vertices of the trachea
      // and of a main bronchus, whose arc lengths differ by the trachea's length (stripes).
      const double r = b.radii.front();
      weight *= b.generation == 0 ? 1 - smoothstep(b.length() - 1.5 * r, b.length() - 0.5 * r, arc)
                                  : smoothstep(0.5 * r, 1.5 * r, arc);
      out[v] << (weight * axis).cast<float>(), float(arc);
    }
  }
  return out;
}

}  // namespace endoguide
