#include "model/anatomy/mesh_airway.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "model/anatomy/lumen_centerline.h"
#include "model/base/error.h"
#include "model/base/text_format.h"
#include "model/geometry/mesh_repair.h"
#include "model/geometry/mesh_sdf.h"

namespace endoguide {

namespace {

// Where the bronchoscope enters a closed lumen: descending from the lumen's
// highest voxel (+z is superior), the deepest point of each z-slice near the
// axis, down to where the depth stops growing with the height (the centre of
// the top's largest inscribed ball, i.e. where a rounded trachea's axis starts).
Eigen::Vector3d topEntry(const SdfGrid& sdf) {
  const Eigen::Vector3i& n = sdf.dims;
  int top = -1;
  for (int k = n.z() - 1; k >= 0 && top < 0; --k)
    for (int j = 0; j < n.y() && top < 0; ++j)
      for (int i = 0; i < n.x(); ++i)
        if (sdf.at(i, j, k) < 0) {
          top = k;
          break;
        }
  if (top < 0) return sdf.origin;
  Eigen::Vector2d axis = Eigen::Vector2d::Zero();
  double reach = 1e30, previousDepth = 0;
  Eigen::Vector3d best = sdf.origin;
  for (int k = top; k >= 0; --k) {
    float deepest = 0;
    for (int j = 0; j < n.y(); ++j)
      for (int i = 0; i < n.x(); ++i) {
        const Eigen::Vector3d p = sdf.voxelCenter(i, j, k);
        if ((p.head<2>() - axis).norm() <= reach) deepest = std::min(deepest, sdf.at(i, j, k));
      }
    if (deepest >= 0) break;
    // The axis point: centroid of the voxels within half a voxel of the slice's deepest value.
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int count = 0;
    for (int j = 0; j < n.y(); ++j)
      for (int i = 0; i < n.x(); ++i) {
        const Eigen::Vector3d p = sdf.voxelCenter(i, j, k);
        if ((p.head<2>() - axis).norm() <= reach && sdf.at(i, j, k) <= deepest + 0.5 * sdf.spacing)
          sum += p, ++count;
      }
    const Eigen::Vector3d point = sum / count;
    const double depth = -deepest;
    if (k < top && depth - previousDepth < 0.5 * sdf.spacing) break;
    best = point, axis = point.head<2>(), reach = depth + 2 * sdf.spacing, previousDepth = depth;
    if (depth >= sdf.band - sdf.spacing) break;
  }
  // Snap to the deepest voxel near the axis point, so the entry is surely inside.
  const Eigen::Vector3i v = ((best - sdf.origin) / sdf.spacing).array().round().cast<int>();
  Eigen::Vector3i deepestVoxel = v;
  for (int dk = -1; dk <= 1; ++dk)
    for (int dj = -1; dj <= 1; ++dj)
      for (int di = -1; di <= 1; ++di) {
        const Eigen::Vector3i u = v + Eigen::Vector3i(di, dj, dk);
        if ((u.array() < 0).any() || (u.array() >= n.array()).any()) continue;
        if (sdf.at(u.x(), u.y(), u.z()) <
            sdf.at(deepestVoxel.x(), deepestVoxel.y(), deepestVoxel.z()))
          deepestVoxel = u;
      }
  return sdf.voxelCenter(deepestVoxel.x(), deepestVoxel.y(), deepestVoxel.z());
}

// The entry: the centroid of the largest hole at the top of the mesh (the cut
// trachea), moved inside; without one, the top of the closed lumen.
Eigen::Vector3d meshEntry(const ClosedMesh& closed, const SdfGrid& sdf) {
  const float topZ = closed.mesh.bounds().max().z();
  for (const BoundaryLoop& loop : closed.loops) {
    if (loop.centroid.z() < topZ - 2 * loop.meanRadius) continue;
    for (double inset : {2.0, 4.0, 8.0}) {
      const Eigen::Vector3d p =
          loop.centroid - std::min(inset * sdf.spacing, loop.meanRadius) * loop.normal;
      if (sdf.value(p) < 0) return p;
    }
  }
  return topEntry(sdf);
}

}  // namespace

Airway airwayFromMesh(const TriangleMesh& mesh, const std::string& source,
                      const AirwayOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  checkSurfaceMesh(mesh, source);
  const ClosedMesh closed = closeLumenMesh(mesh);
  const Eigen::AlignedBox3d box = closed.mesh.bounds().cast<double>();
  if (!(closed.volume > 1e-6 * box.sizes().prod()))
    throw inputError(source, 0, "mesh encloses no volume (no lumen)");
  // About 16 voxels across the radius of a tube as long as the mesh that holds
  // its volume: roughly the trachea's radius for a tree (0.5-0.6 mm for an adult's).
  const double tubeRadius = std::sqrt(closed.volume / (M_PI * box.sizes().maxCoeff()));
  const double preferred = std::clamp(tubeRadius / 15.5, 0.1, 2.0);
  double budgetBytes = 0;  // every brick (the mesh SDF's interior runs are bricks until pruned)
  const double spacing = chooseSpacing(box.sizes(), options.sdfSpacing, preferred,
                                       options.maxVoxels, source, {}, &budgetBytes);
  SdfGrid sdf = makeGrid(box.min(), box.max(), spacing, options.band);
  rasterizeMesh(closed.mesh, sdf);

  const Eigen::Vector3d entry = options.entry ? *options.entry : meshEntry(closed, sdf);
  if (!(sdf.value(entry) < 0))
    throw inputError(source, 0,
                     std::string(options.entry ? "field 'entry_mm': " : "entry point ") +
                         formatPoint(entry) +
                         " mm is not inside the lumen (no lumen at the entry)");
  CenterlineGraph graph = extractCenterline(sdf, entry);
  Airway airway =
      finishAirway(std::move(sdf), std::move(graph),
                   options.buildSurface ? surfaceOf(closed) : TriangleMesh{}, source, options);
  airway.sdfBudgetBytes = budgetBytes;  // what a cache hit checks too
  airway.buildMs =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return airway;
}

}  // namespace endoguide
