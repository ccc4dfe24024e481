#pragma once
// `endoguide experiment kcp`: Experiment 2.5 (a TBNA biopsy strategy) with
// the planner's own pipeline (planning/protocol: the insertion to the biopsy
// site, the workspace P there, the scans S^T(p), Algorithm 2.1's binning)
// and Algorithm 2.1 kCP_Greedy run until 99.9 % of P is covered, as Figure
// 2.7 does. Writes the table beside the text's numbers, the needle domain
// after every greedy step (Figure 2.7 (a)-(l), one PNG per step and a PDF of
// all), ten scans per tip model (Figures 2.5/2.6) and the probabilities as a
// plot. Fields: planning/research_outputs.md.
#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "planning/experiment_figures.h"

namespace endoguide {

// Andrew's monotone chain: the convex hull of `points`, counter-clockwise,
// without repeated points (fewer than 3 distinct points: those points).
std::vector<Eigen::Vector2d> convexHull(std::vector<Eigen::Vector2d> points);

std::vector<std::filesystem::path> kcpExperiment(const ExperimentOptions& options,
                                                 const std::filesystem::path& dir,
                                                 std::string& summary);

}  // namespace endoguide
