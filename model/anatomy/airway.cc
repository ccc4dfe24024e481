#include "model/anatomy/airway.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cstdio>

#include "model/base/resource_limits.h"
#include "model/geometry/capsule_union_sdf.h"
#include "model/geometry/surface_from_sdf.h"

namespace endoguide {

double sdfBrickBytes(double valueBricks, double bricks) {
  return valueBricks * double(SdfGrid::kBrickVoxels * sizeof(float)) +
         bricks * double(sizeof(float*));
}

double sdfBytesBound(const Eigen::Vector3d& dims) {
  const double bricks = (dims / SdfGrid::kBrick).array().ceil().prod();
  return sdfBrickBytes(bricks, bricks);
}

double chooseSpacing(const Eigen::Vector3d& extent, double requested, double preferred,
                     long maxVoxels, const std::string& source,
                     const std::function<double(double)>& sdfBytes, double* checkedBytes) {
  const auto voxels = [&](double h) { return ((extent / h).array() + 1).prod(); };
  double h = requested > 0 ? requested : preferred;
  while (requested <= 0 && voxels(h) > double(maxVoxels)) h *= 1.25;
  char spacing[32];
  std::snprintf(spacing, sizeof spacing, "%g mm", h);
  checkLimit(source, std::string("sdf_spacing_mm ") + spacing + ": distance grid voxels", voxels(h),
             kMaxSdfVoxels);
  const double bytes = sdfBytes ? sdfBytes(h) : sdfBytesBound((extent / h).array().ceil() + 1);
  checkMemory(source, "distance grid at sdf_spacing_mm", spacing, bytes);
  if (checkedBytes) *checkedBytes = bytes;
  return h;
}

Airway finishAirway(SdfGrid sdf, CenterlineGraph graph, TriangleMesh surface,
                    const std::string& source, const AirwayOptions& options) {
  Airway airway;
  airway.source = source;
  if (!options.entry && options.referenceAboveCarinaMm > 0) {
    airway.proximal = planProximalExtension(graph, options.referenceAboveCarinaMm);
    extendSdf(airway.proximal, sdf);
    extendCenterline(airway.proximal, graph);
    if (!surface.empty()) extendSurface(airway.proximal, surface);
  }
  airway.proximalNote = proximalExtensionNote(airway.proximal, options.sourceKind);
  airway.landmarks = computeLandmarks(graph, sdf, options.entry, source);
  if (surface.empty() && options.buildSurface) surface = surfaceFromSdf(sdf);
  airway.sdf = std::move(sdf);
  airway.centerline = std::move(graph);
  airway.surface = std::move(surface);
  return airway;
}

Airway airwayFromCenterline(CenterlineGraph graph, const std::string& source,
                            const AirwayOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<Capsule> capsules;
  Eigen::AlignedBox3d box;
  double rootRadius = 0;
  for (const Branch& b : graph.branches) {
    for (std::size_t i = 0; i + 1 < b.points.size(); ++i) {
      const double r = std::max(b.radii[i], b.radii[i + 1]);
      capsules.push_back({b.points[i], b.points[i + 1], r});
      box.extend(b.points[i] - Eigen::Vector3d::Constant(r))
          .extend(b.points[i] + Eigen::Vector3d::Constant(r));
      box.extend(b.points[i + 1] - Eigen::Vector3d::Constant(r))
          .extend(b.points[i + 1] + Eigen::Vector3d::Constant(r));
    }
    if (b.parent < 0) rootRadius = b.radii.front();
  }
  // About 16 voxels across the trachea's radius: 0.5 mm for the real tree.
  const double preferred = std::clamp(rootRadius / 15.5, 0.1, 2.0);
  // Sized up front for the proximal extension finishAirway adds: no grown copy.
  const ProximalExtension planned =
      !options.entry && options.referenceAboveCarinaMm > 0
          ? planProximalExtension(graph, options.referenceAboveCarinaMm)
          : ProximalExtension{};
  const auto lattice = [&](double h) {
    return makeGrid(box.min(), box.max(), h, options.band, extensionBox(planned, h, options.band));
  };
  // The memory: the bricks within the band of a capsule or of the added
  // tube (inside a capsule from the cut to r), and the brick table.
  const auto sdfBytes = [&](double h) {
    std::vector<Capsule> all = capsules;
    if (planned.lengthMm > 0) all.push_back({planned.cut, planned.reference, planned.radius});
    const SdfGrid grid = lattice(h);
    const std::vector<std::uint8_t> near = capsuleBandBricks(all, grid);
    return sdfBrickBytes(double(std::count(near.begin(), near.end(), 1)), double(grid.bricks()));
  };
  double budgetBytes = 0;
  const double spacing = chooseSpacing(box.sizes(), options.sdfSpacing, preferred,
                                       options.maxVoxels, source, sdfBytes, &budgetBytes);
  SdfGrid sdf = lattice(spacing);
  rasterizeCapsuleUnion(capsules, sdf);  // exact at branch points too
  Airway airway = finishAirway(std::move(sdf), std::move(graph), {}, source, options);
  airway.sdfBudgetBytes = budgetBytes;
  airway.buildMs =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return airway;
}

}  // namespace endoguide
