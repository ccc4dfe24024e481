#include "render/instrument_view.h"

#include <sstream>

#include "model/error.h"

namespace endoguide {

SimulationResult shapesAtDepth(const Airway& airway, const InstrumentScenario& is, double depthMm) {
  const BoundingTube* tube = is.tube ? &*is.tube : nullptr;
  SimulationResult r = simulate(airway, is.spec, is.params, depthMm, is.start, tube);
  if (!r.shapes.empty()) return r;
  // Where did it get stuck? Insert up to the depth in 1 mm steps.
  const double from = std::min(depthMm, std::ceil(is.spec.minimumDepth()));
  const InsertionResult ins = simulateInsertion(airway, is.spec, is.params, from, depthMm, 1.0, is.start, tube);
  std::ostringstream why;
  why << "the " << is.spec.name << " cannot reach " << depthMm << " mm: ";
  const InstrumentShape* last = nullptr;
  for (const InsertionStep& s : ins.steps)
    if (!s.result.shapes.empty()) last = &s.result.shapes.front();
  if (last) {
    const Eigen::Vector3d tip = last->worldFromTip().translation();
    why << "stuck at " << ins.stuckAtMm << " mm; last reachable depth " << ins.lastReachableMm
        << " mm with the tip at (" << tip.x() << ", " << tip.y() << ", " << tip.z() << ") mm";
  } else {
    why << "no shape fits at any depth from " << from << " mm";
  }
  throw InfeasibleError(why.str());
}

double tipFovDeg(const RenderSettings& settings, const EndoscopeSpec& spec) {
  if (settings.fovDeg > 0) return settings.fovDeg;
  return spec.cameraFovDeg > 0 ? spec.cameraFovDeg : 120;
}

Eigen::AlignedBox3d sceneBox(const std::vector<InstrumentShape>& shapes,
                             const std::optional<Lesion>& lesion, double marginMm) {
  Eigen::AlignedBox3d box;
  for (const InstrumentShape& s : shapes) {
    for (int i = 0; i < s.links(); ++i) box.extend(s.worldFromLink[i].translation());
    if (s.links()) box.extend(s.worldFromTip().translation());
  }
  if (lesion) {
    box.extend(lesion->center - Eigen::Vector3d::Constant(lesion->radius));
    box.extend(lesion->center + Eigen::Vector3d::Constant(lesion->radius));
  }
  box.min().array() -= marginMm;
  box.max().array() += marginMm;
  return box;
}

}  // namespace endoguide
