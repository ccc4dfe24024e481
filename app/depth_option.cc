#include "app/depth_option.h"

#include <cmath>

#include "model/error.h"

namespace endoguide::app {

double resolveDepth(const CLI::Option* depthOption, double depthMm, const InstrumentScenario& is,
                    const std::string& scenarioPath) {
  if (!depthOption->count() && !is.depthMm)
    throw inputError(scenarioPath, 0, "option '--depth': required (or insertion.depth_mm in the scenario)");
  const double d = depthOption->count() ? depthMm : *is.depthMm;
  if (!(d > 0 && std::isfinite(d))) throw inputError(scenarioPath, 0, "option '--depth': must be > 0");
  if (d > is.spec.shaftLength)
    throw inputError(scenarioPath, 0, "option '--depth': " + std::to_string(d) +
                                          " mm is beyond the instrument's working length of " +
                                          std::to_string(is.spec.shaftLength) + " mm");
  return d;
}

}  // namespace endoguide::app
