#pragma once
// The dissertation's experiments from the command line (`endoguide
// experiment NAME --out DIR`): the data as CSV and JSON and a plot as PNG
// and SVG. Fields: planning/README.md.
//
// complexity: Experiments 1.1/1.2 (Figure 1.7), recursive calls of FST
//   (u = 8, v = 1) and ~FST (n' = 10, k = 5, u = 8, v = 20, theta = 2 deg)
//   for a catheter of n = 1..31 links, with the least-squares fits (degree 4
//   and linear) beside the text's. No brain-artery model ships with
//   endoguide: the vessel is a bent tube of 4 mm diameter (two 30 mm straight
//   parts and a 90 degree arc of 15 mm radius), the catheter 1.5 mm with 2.4
//   mm links and a 5 mm minimal loop radius.
// insertion-table: Table 1.3, the three insertions of the shipped scenarios
//   (lung phantom GIF-100 active and passive, catheter in the bent vessel):
//   a self-contained ~FST per step (total, per ~FST, last only) and the
//   continuous insertion (Section 1.6) with its frame rate.
// kcp: Experiment 2.5 and Figures 2.5-2.7 (planning/experiment_kcp.h).
// tentacles: Figures 1.24/1.27 (planning/experiment_tentacles.h).
#include <filesystem>
#include <string>
#include <vector>

namespace endoguide {

struct ExperimentOptions {
  std::string sourceDir;  // the source tree (assets/scenarios for insertion-table)
  int threads = 0;        // worker threads of the instrument model; 0 = hardware
  int maxLinks = 31;      // complexity: n = 1..maxLinks
  // kcp, tentacles: the scenario ("" = the experiment's default under sourceDir).
  std::string scenario;
  int workspaceSize = 283;             // kcp: |P| (model.p); 0 = the scenario's
  std::string workspaceMode = "beam";  // kcp: model.workspace; "" = the scenario's
  double coverGoal = 0.999;            // kcp: greedy steps until this share of P is covered
};

// The experiment names `runExperiment` knows, in the order --help lists them.
std::vector<std::string> experimentNames();

// Runs one experiment and writes its files into `dir` (created), each atomically.
// Returns the paths; prints a short summary to `summary`.
std::vector<std::filesystem::path> runExperiment(const std::string& name,
                                                 const ExperimentOptions& options,
                                                 const std::filesystem::path& dir,
                                                 std::string& summary);

}  // namespace endoguide
