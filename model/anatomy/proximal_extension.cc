#include "model/anatomy/proximal_extension.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "model/base/parallel_tasks.h"

namespace endoguide {

namespace {

constexpr double kFitMm = 25;                      // axis fitted over the root's top, mm
constexpr double kRadiusFrom = 5, kRadiusTo = 30;  // radius measured this far below the cut, mm
constexpr double kStepMm = 5;                      // centerline point spacing of the tube, mm

// Principal direction of points (unit), the first minus the last's sense.
Eigen::Vector3d fitAxis(const std::vector<Eigen::Vector3d>& pts) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : pts) mean += p;
  mean /= double(pts.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) cov += (p - mean) * (p - mean).transpose();
  Eigen::Vector3d axis = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvectors().col(2);
  if (axis.dot(pts.front() - pts.back()) < 0) axis = -axis;
  return axis.normalized();
}

// Where the tube's flat end lies beyond r, mm: at least kCapBeyondReferenceMm,
// and far enough that r is as deep in the lumen as the tube is wide (a
// scope's first link starts at r; a link is inside when the SDF <= -d/2).
double capBeyond(const ProximalExtension& e) {
  return std::max(kCapBeyondReferenceMm, e.radius + 2);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

}  // namespace

ProximalExtension planProximalExtension(const CenterlineGraph& graph,
                                        double referenceAboveCarinaMm) {
  ProximalExtension e;
  if (graph.branches.empty()) return e;
  const Branch& root = graph.branches[std::size_t(graph.root())];
  e.cut = root.points.front();
  e.sourceTracheaMm = root.length();
  if (root.children.size() < 2 || root.points.size() < 2) return e;  // no carina: a tube phantom
  const double need = referenceAboveCarinaMm - e.sourceTracheaMm;
  if (!(need >= 1)) return e;
  std::vector<Eigen::Vector3d> fit{root.points[0]};
  std::vector<double> radii, topRadii{root.radii[0]};
  double s = 0;
  for (std::size_t i = 1; i < root.points.size(); ++i) {
    s += (root.points[i] - root.points[i - 1]).norm();
    if (s <= kFitMm || fit.size() < 2) fit.push_back(root.points[i]);
    if (s <= kRadiusTo) topRadii.push_back(root.radii[i]);
    if (s >= kRadiusFrom && s <= kRadiusTo) radii.push_back(root.radii[i]);
  }
  e.axis = fitAxis(fit);
  e.radius = median(radii.empty() ? topRadii : radii);
  e.lengthMm = need;
  e.reference = e.cut + need * e.axis;
  return e;
}

void extendCenterline(const ProximalExtension& e, CenterlineGraph& graph) {
  if (e.lengthMm <= 0) return;
  Branch& root = graph.branches[std::size_t(graph.root())];
  const int steps = std::max(1, int(std::ceil(e.lengthMm / kStepMm)));
  std::vector<Eigen::Vector3d> points;
  std::vector<double> radii;
  for (int i = 0; i < steps; ++i) {
    points.push_back(e.reference - (e.lengthMm * i / steps) * e.axis);
    radii.push_back(e.radius);
  }
  root.points.insert(root.points.begin(), points.begin(), points.end());
  root.radii.insert(root.radii.begin(), radii.begin(), radii.end());
}

double extensionDistance(const ProximalExtension& e, const Eigen::Vector3d& p) {
  const double lo = -kOverlapMm, hi = e.lengthMm + capBeyond(e);
  const double s = (p - e.cut).dot(e.axis);
  const double radial = (p - e.cut - s * e.axis).norm() - e.radius;
  const double axial = std::max(lo - s, s - hi);
  if (radial <= 0 && axial <= 0) return std::max(radial, axial);
  return std::hypot(std::max(radial, 0.0), std::max(axial, 0.0));
}

Eigen::AlignedBox3d extensionBox(const ProximalExtension& e, double spacing, float band) {
  if (e.lengthMm <= 0) return {};
  const double reach = e.radius + band + 2 * spacing;
  const Eigen::Vector3d a = e.cut - kOverlapMm * e.axis;
  const Eigen::Vector3d b = e.reference + capBeyond(e) * e.axis;
  return {Eigen::Vector3d(a.cwiseMin(b).array() - reach),
          Eigen::Vector3d(a.cwiseMax(b).array() + reach)};
}

void extendSdf(const ProximalExtension& e, SdfGrid& sdf) {
  if (e.lengthMm <= 0) return;
  const double h = sdf.spacing;
  const Eigen::AlignedBox3d box = extensionBox(e, h, sdf.band);
  const Eigen::Vector3d boxLo = box.min(), boxHi = box.max();
  // Grow on the grid's own lattice: old values are copied, not resampled
  // (nothing is copied when the grid was made to cover the box).
  growGrid(sdf, boxLo, boxHi);
  SdfGrid& grown = sdf;
  const Eigen::Vector3i lo = ((boxLo - grown.origin) / h).array().floor().cast<int>().max(0);
  const Eigen::Vector3i hi =
      ((boxHi - grown.origin) / h).array().ceil().cast<int>().min(grown.dims.array() - 1);
  parallelTasks(hi.z() - lo.z() + 1, 0, [&](int task, int) {
    const int k = lo.z() + task;
    for (int j = lo.y(); j <= hi.y(); ++j)
      for (int i = lo.x(); i <= hi.x(); ++i) {
        const double d = extensionDistance(e, grown.voxelCenter(i, j, k));
        const float v = grown.at(i, j, k);
        grown.set(i, j, k, std::min(v, float(std::clamp(d, -double(sdf.band), double(sdf.band)))));
      }
  });
  grown.prune();
}

void extendSurface(const ProximalExtension& e, TriangleMesh& surface) {
  if (e.lengthMm <= 0) return;
  // The source's cap over its cut lies inside the tube.
  std::vector<Eigen::Vector3i> kept;
  for (const Eigen::Vector3i& t : surface.triangles) {
    const Eigen::Vector3d c =
        (surface.vertices[t[0]] + surface.vertices[t[1]] + surface.vertices[t[2]]).cast<double>() /
        3;
    const double s = (c - e.cut).dot(e.axis);
    const double radial = (c - e.cut - s * e.axis).norm();
    if (!(s >= -kOverlapMm && radial < e.radius - 0.25)) kept.push_back(t);
  }
  surface.triangles = std::move(kept);
  // The tube's wall: rings from the cut to the flat end, then the end's disc.
  const int around = 48;
  const double end = e.lengthMm + capBeyond(e);
  const int rings = std::max(2, int(std::ceil(end / 2.0)) + 1);
  const Eigen::Vector3d u1 = e.axis.unitOrthogonal(), u2 = e.axis.cross(u1);
  const int base = int(surface.vertices.size());
  for (int r = 0; r < rings; ++r)
    for (int j = 0; j < around; ++j) {
      const double t = 2 * M_PI * j / around;
      const Eigen::Vector3d p = e.cut + (end * r / (rings - 1)) * e.axis +
                                e.radius * (std::cos(t) * u1 + std::sin(t) * u2);
      surface.vertices.push_back(p.cast<float>());
    }
  auto at = [&](int r, int j) { return base + r * around + (j % around); };
  for (int r = 0; r + 1 < rings; ++r)
    for (int j = 0; j < around; ++j) {
      surface.triangles.emplace_back(at(r, j), at(r, j + 1), at(r + 1, j));
      surface.triangles.emplace_back(at(r, j + 1), at(r + 1, j + 1), at(r + 1, j));
    }
  const int centre = int(surface.vertices.size());
  surface.vertices.push_back((e.cut + end * e.axis).cast<float>());
  for (int j = 0; j < around; ++j)
    surface.triangles.emplace_back(centre, at(rings - 1, j), at(rings - 1, j + 1));
  computeVertexNormals(surface);
}

std::string proximalExtensionNote(const ProximalExtension& e, const std::string& kind) {
  if (e.lengthMm <= 0) return "";
  char b[160];
  std::snprintf(b, sizeof b,
                "trachea extended %.0f mm above the %s to the reference point (model assumption)",
                e.lengthMm, kind.c_str());
  return b;
}

}  // namespace endoguide
