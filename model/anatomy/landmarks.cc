#include "model/anatomy/landmarks.h"

#include <algorithm>

#include "model/anatomy/branch_direction.h"
#include "model/base/error.h"

namespace endoguide {

namespace {

// First point along the ray from `from` in direction `dir` where the SDF
// turns positive (the wall), or `from` if there is none within maxDistance.
Eigen::Vector3d firstWallHit(const SdfGrid& sdf, const Eigen::Vector3d& from,
                             const Eigen::Vector3d& dir, double maxDistance) {
  const double step = sdf.spacing / 4;
  double prev = sdf.value(from);
  for (double t = step; t <= maxDistance; t += step) {
    const double v = sdf.value(from + t * dir);
    if (prev <= 0 && v > 0) return from + (t - step + step * (-prev) / (v - prev)) * dir;
    prev = v;
  }
  return from;
}

}  // namespace

Landmarks computeLandmarks(const CenterlineGraph& graph, const SdfGrid& sdf,
                           const std::optional<Eigen::Vector3d>& entry, const std::string& source) {
  if (graph.branches.empty()) throw inputError(source, 0, "anatomy has no branches");
  Landmarks lm;
  const Branch& trachea = graph.branches[graph.root()];
  lm.trachea = graph.root();
  lm.entry = entry ? *entry : trachea.points.front();
  lm.carina = trachea.points.back();
  if (sdf.value(lm.entry) >= 0)
    throw inputError(source, 0,
                     std::string(entry ? "field 'entry_mm'" : "entry point") +
                         ": not inside the lumen (no lumen at the entry)");
  lm.tracheaAxis = (lm.carina - lm.entry).normalized();

  // Main bronchi: the two widest children of the trachea.
  std::vector<int> children = trachea.children;
  lm.carinaRidge = lm.carina;
  if (children.size() < 2) return lm;
  lm.hasCarina = true;
  std::stable_sort(children.begin(), children.end(), [&](int a, int b) {
    return graph.branches[a].radii.front() > graph.branches[b].radii.front();
  });
  std::array<int, 2> main{children[0], children[1]};
  std::sort(main.begin(), main.end());  // keep the source's order
  for (int i = 0; i < 2; ++i) {
    lm.mainBronchi[i] = main[i];
    lm.mainBronchusDirection[i] = leavingDirection(graph.branches[main[i]]);
  }
  // The ridge lies distal of the carina node, between the two bronchi.
  const Eigen::Vector3d between =
      (lm.mainBronchusDirection[0] + lm.mainBronchusDirection[1]).normalized();
  lm.carinaRidge = firstWallHit(sdf, lm.carina, between, 4 * trachea.radii.back() + 10);
  return lm;
}

}  // namespace endoguide
