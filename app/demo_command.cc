// endoguide demo: the built-in default case. The lung phantom from the real
// tree, the OLYMPUS GIF-100 and a lymph-node-sized target beside the right
// main bronchus (assets/scenarios/demo-lung-gif100.json), planned like `plan`.
#include <filesystem>
#include <iostream>

#include "app/commands.h"
#include "model/base/asset_dir.h"
#include "planning/protocol.h"

namespace endoguide::app {

std::vector<std::filesystem::path> runPlan(const std::string& scenario, const std::string& out,
                                           const PlanOptions& options);

Action addDemoCommand(CLI::App& cli) {
  auto out = std::make_shared<std::string>("demo-out");
  CLI::App* sub = cli.add_subcommand(
      "demo",
      "Run the built-in default case: a TBNA protocol in the lung phantom with the GIF-100");
  sub->add_option("--out", *out, "output directory")->capture_default_str();
  return [out] {
    const std::string scenario = assetPath("scenarios/demo-lung-gif100.json");
    std::cout << "demo: " << scenario << "\n";
    for (const auto& path : runPlan(scenario, *out, {}))
      std::cout << "wrote " << path.string() << "\n";
  };
}

}  // namespace endoguide::app
