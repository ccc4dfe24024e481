#include "app/depth_option.h"

#include <cmath>

#include "model/base/error.h"

namespace endoguide::app {

double resolveDepth(const CLI::Option* depthOption, double depthMm,
                    const InstrumentScenario& instrument, const std::string& scenarioPath) {
  if (!depthOption->count() && !instrument.depthMm)
    throw inputError(scenarioPath, 0,
                     "option '--depth': required (or insertion.depth_mm in the scenario)");
  const double d = depthOption->count() ? depthMm : *instrument.depthMm;
  if (!(d > 0 && std::isfinite(d)))
    throw inputError(scenarioPath, 0, "option '--depth': must be > 0");
  if (d > instrument.spec.shaftLength)
    throw inputError(scenarioPath, 0,
                     "option '--depth': " + std::to_string(d) +
                         " mm is beyond the instrument's working length of " +
                         std::to_string(instrument.spec.shaftLength) + " mm");
  return d;
}

}  // namespace endoguide::app
