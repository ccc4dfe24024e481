#include "render/instrument_view.h"

#include <sstream>

#include "model/base/error.h"

namespace endoguide {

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
