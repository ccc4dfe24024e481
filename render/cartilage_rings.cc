#include "render/cartilage_rings.h"

#include <algorithm>
#include <cmath>
#include <limits>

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
  for (const AirwayChunk& chunk : cells.chunks) {
    const Branch& b = graph.branches[chunk.cell];
    if (b.generation > 1 || b.points.size() < 2) continue;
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
