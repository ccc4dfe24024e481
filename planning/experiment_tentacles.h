#pragma once
// `endoguide experiment tentacles`: Figures 1.24/1.27, the sub-instruments
// ("tentacles") of a ~FST run drawn in the external view: every segment's
// best tentacle in full (thin grey chains) with the shape pieced together
// from their first k links (coloured by part). Two scenes: the M-path of
// Experiment 1.4 (n = 44, n' = 20, k = 4; Figure 1.24) and the GIF-100 in
// the lung phantom (Figure 1.27), or the scenario given. Fields:
// planning/research_outputs.md.
#include <filesystem>
#include <string>
#include <vector>

#include "planning/experiment_figures.h"

namespace endoguide {

std::vector<std::filesystem::path> tentaclesExperiment(const ExperimentOptions& options,
                                                       const std::filesystem::path& dir,
                                                       std::string& summary);

}  // namespace endoguide
