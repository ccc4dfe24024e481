// endoguide plan: the TBNA protocol of a scenario (Section 3.2): protocol.json,
// scans.csv, protocol.pdf and views/*.png in --out.
#include <iostream>
#include <memory>
#include <optional>

#include "app/commands.h"
#include "planning/protocol.h"
#include "planning/protocol_output.h"
#include "render/progress.h"

namespace endoguide::app {

// Plans, writes and reports; shared with `demo`.
std::vector<std::filesystem::path> runPlan(const std::string& scenario, const std::string& out,
                                           const PlanOptions& options) {
  std::unique_ptr<ProgressBar> bar;
  std::string stageName;
  const Protocol p = planProtocol(scenario, options, [&](int i, int n, const std::string& what) {
    if (!bar) bar = std::make_unique<ProgressBar>("plan", n);
    bar->update(i);
    stageName = what;
  });
  if (bar) bar->finish();
  const auto written = writeProtocolOutputs(p, out);
  std::cout << protocolSummaryText(p);
  return written;
}

Action addPlanCommand(CLI::App& cli) {
  struct Options {
    std::string scenario, out;
    std::optional<int> k;
    std::optional<double> coverage;
  };
  auto o = std::make_shared<Options>();
  CLI::App* sub = cli.add_subcommand(
      "plan", "Plan a TBNA protocol: needles, probabilities, instructions, PDF sheet");
  sub->add_option("scenario", o->scenario,
                  "SCENARIO.json (anatomy, endoscope, target, biopsy_site, needles)")
      ->required();
  sub->add_option("--out", o->out,
                  "output directory: protocol.json, scans.csv, protocol.pdf, views/")
      ->required();
  sub->add_option("--k", o->k, "most needles on the protocol (overrides needles.k; default 5)");
  sub->add_option("--coverage", o->coverage,
                  "stop once the cumulative probability reaches this, in (0, 1] (default 0.99)");
  return [o] {
    PlanOptions options;
    options.k = o->k;
    options.coverage = o->coverage;
    for (const auto& path : runPlan(o->scenario, o->out, options))
      std::cout << "wrote " << path.string() << "\n";
  };
}

}  // namespace endoguide::app
