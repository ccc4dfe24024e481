#pragma once
// The insertion depth of `render` and `simulate`: --depth, or the scenario's
// insertion.depth_mm; InputError unless 0 < depth <= the working length.
#include <CLI/CLI.hpp>
#include <string>

#include "model/instrument/instrument_model.h"

namespace endoguide::app {

double resolveDepth(const CLI::Option* depthOption, double depthMm,
                    const InstrumentScenario& instrument, const std::string& scenarioPath);

}  // namespace endoguide::app
