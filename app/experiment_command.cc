// endoguide experiment: the dissertation's experiments as data and plots.
#include <iostream>

#include "app/commands.h"
#include "model/base/asset_dir.h"
#include "planning/experiment_figures.h"

namespace endoguide::app {

Action addExperimentCommand(CLI::App& cli) {
  struct Options {
    std::string name, out;
    ExperimentOptions experiment;
  };
  auto o = std::make_shared<Options>();
  // The folder that holds assets/ (installed or build tree; hygiene: no source-tree path).
  try {
    o->experiment.sourceDir = assetDir().parent_path().string();
  } catch (const std::exception&) {  // no assets: the command says so when it runs
  }
  std::string names;
  for (const std::string& n : experimentNames()) names += (names.empty() ? "" : ", ") + n;
  CLI::App* sub = cli.add_subcommand(
      "experiment", "The dissertation's experiments: data (CSV, JSON) and a plot (PNG, SVG)");
  sub->add_option("name", o->name, "experiment: " + names)
      ->required()
      ->check(CLI::IsMember(experimentNames()));
  sub->add_option("--out", o->out, "output directory")->required();
  sub->add_option("--threads", o->experiment.threads,
                  "worker threads (0 = all cores; results other than timings do not depend on it)");
  sub->add_option("--max-links", o->experiment.maxLinks, "complexity: n = 1..N (default 31)")
      ->check(CLI::Range(1, 60));
  sub->add_option("--scenario", o->experiment.scenario,
                  "kcp: scenario file (default: assets/scenarios/demo-lung-gif100.json); "
                  "tentacles: a ~FST scenario drawn at insertion.depth_mm (default: the M-path "
                  "and the lung phantom, Figures 1.24/1.27)");
  sub->add_option("--p", o->experiment.workspaceSize,
                  "kcp: candidate shapes |P| (default 283, the text's; 0 = the scenario's)")
      ->check(CLI::Range(0, 100000));
  sub->add_option("--workspace", o->experiment.workspaceMode,
                  "kcp: workspace mode, beam (default) or last_segment; '' = the scenario's")
      ->check(CLI::IsMember({"", "beam", "last_segment"}));
  sub->add_option("--cover", o->experiment.coverGoal,
                  "kcp: greedy steps until this share of P is covered (default 0.999)")
      ->check(CLI::Range(0.01, 1.0));
  sub->add_option("--source-dir", o->experiment.sourceDir,
                  "source tree with assets/scenarios (default: the build's)");
  return [o] {
    std::string summary;
    runExperiment(o->name, o->experiment, o->out, summary);
    std::cout << summary;
  };
}

}  // namespace endoguide::app
