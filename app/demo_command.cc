// endoguide demo: the built-in default case. Until planning lands it builds
// the built-in anatomy (the lung phantom from the real tree) and summarizes it.
#include <filesystem>
#include <iostream>

#include "app/anatomy_summary.h"
#include "app/commands.h"
#include "model/atomic_file.h"
#include "model/phantoms.h"

namespace endoguide::app {

Action addDemoCommand(CLI::App& cli) {
  auto out = std::make_shared<std::string>("demo-out");
  CLI::App* sub = cli.add_subcommand("demo", "Run the built-in default case (lung phantom from the real tree)");
  sub->add_option("--out", *out, "output directory")->capture_default_str();
  return [out] {
    const Airway airway = lungPhantom({});
    std::cout << anatomySummaryText(airway);
    std::filesystem::create_directories(*out);
    const std::string path = (std::filesystem::path(*out) / "anatomy.json").string();
    writeTextAtomically(path, anatomySummary(airway).dump(2) + "\n");
    std::cout << "wrote " << path << "\n";
  };
}

}  // namespace endoguide::app
