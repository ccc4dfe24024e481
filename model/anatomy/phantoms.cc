#include "model/anatomy/phantoms.h"

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <filesystem>

#include "model/anatomy/branch_table.h"
#include "model/base/asset_dir.h"

namespace endoguide {

namespace {

CenterlineGraph singleBranch(const std::vector<Eigen::Vector3d>& points, double radius) {
  CenterlineGraph graph;
  Branch b;
  b.points = points;
  b.radii.assign(points.size(), radius);
  graph.branches.push_back(b);
  graph.linkChildren();
  return graph;
}

double distanceToPolyline2d(const std::vector<Eigen::Vector3d>& pts, const Eigen::Vector2d& p) {
  double best = INFINITY;
  for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
    const Eigen::Vector2d a = pts[i].head<2>(), ab = pts[i + 1].head<2>() - a;
    const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    best = std::min(best, (a + t * ab - p).norm());
  }
  return best;
}

}  // namespace

Airway straightTube(const TubeParameters& p, const AirwayOptions& options) {
  return airwayFromCenterline(singleBranch({{0, 0, 0}, {0, 0, -p.length}}, p.radius),
                              "phantom:straight", options);
}

Airway bentTube(const TubeParameters& p, const AirwayOptions& options) {
  std::vector<Eigen::Vector3d> pts{{0, 0, 0}, {0, 0, -p.length}};
  const double angle = p.angleDeg * M_PI / 180;
  const int steps = std::max(2, int(std::ceil(angle * p.bendRadius / 2.0)));  // ~2 mm chords
  for (int i = 1; i <= steps; ++i) {
    const double a = angle * i / steps;
    pts.emplace_back(p.bendRadius * (1 - std::cos(a)), 0, -p.length - p.bendRadius * std::sin(a));
  }
  const Eigen::Vector3d dir(std::sin(angle), 0, -std::cos(angle));
  pts.push_back(pts.back() + p.length * dir);
  return airwayFromCenterline(singleBranch(pts, p.radius), "phantom:bent", options);
}

std::vector<Eigen::Vector3d> mPathCorners() {
  // Symmetric M, 300 mm wide: two legs of height h joined by 45-degree
  // shoulders, a V with a 40 mm flat bottom. h makes the length 1050 mm.
  const double rest = 2 * std::hypot(60, 60) + 2 * std::hypot(70, 120) + 40;
  const double h = (1050 - rest) / 2;
  return {{0, 0, 0},        {0, h, 0},        {60, h + 60, 0}, {130, h - 60, 0},
          {170, h - 60, 0}, {240, h + 60, 0}, {300, h, 0},     {300, 0, 0}};
}

Airway mPath(const AirwayOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const std::vector<Eigen::Vector3d> corners = mPathCorners();
  const double half = 25;  // half of the 50 mm box
  Eigen::AlignedBox3d box;
  for (const auto& c : corners)
    box.extend(c - Eigen::Vector3d::Constant(half)).extend(c + Eigen::Vector3d::Constant(half));
  const double spacing =
      chooseSpacing(box.sizes(), options.sdfSpacing, 1.0, options.maxVoxels, "phantom:m-path");
  SdfGrid sdf = makeGrid(box.min(), box.max(), spacing, options.band);
  for (int k = 0; k < sdf.dims.z(); ++k)
    for (int j = 0; j < sdf.dims.y(); ++j)
      for (int i = 0; i < sdf.dims.x(); ++i) {
        const Eigen::Vector3d p = sdf.voxelCenter(i, j, k);
        // Box SDF of (in-plane distance to the centerline, height above the plane).
        const Eigen::Vector2d q(distanceToPolyline2d(corners, p.head<2>()) - half,
                                std::abs(p.z()) - half);
        const double d = q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
        sdf.set(i, j, k, float(std::clamp(d, -double(sdf.band), double(sdf.band))));
      }
  sdf.prune();
  // Entry just inside the open end, so the first link starts in the lumen.
  AirwayOptions o = options;
  if (!o.entry) o.entry = Eigen::Vector3d(0, 1, 0);
  Airway airway =
      finishAirway(std::move(sdf), singleBranch(corners, half), {}, "phantom:m-path", o);
  airway.buildMs =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return airway;
}

std::string builtinTreePath() {
  return assetPath("anatomies/schmidt2004-human-bronchial-tree.csv");
}

double lungPhantomScale() {
  const CenterlineGraph tree = readBranchTable(builtinTreePath());
  return 15.0 / tree.branches[tree.root()].radii.front();
}

Airway lungPhantom(const AirwayOptions& options) {
  const double scale = lungPhantomScale();
  return airwayFromCenterline(readBranchTable(builtinTreePath(), scale), "phantom:lung", options);
}

}  // namespace endoguide
