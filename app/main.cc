// endoguide: model-based planning of transbronchial needle aspiration.
#include <CLI/CLI.hpp>
#include <iostream>
#include <vector>

#include "app/commands.h"
#include "endoguide/version.h"
#include "model/base/error.h"

int main(int argc, char** argv) {
  using namespace endoguide;
  CLI::App cli{
      "endoguide: plans bronchoscopic needle biopsies (TBNA) from airways, a bronchoscope and a "
      "target"};
  cli.set_version_flag("--version", std::string("endoguide ") + kVersion);
  cli.require_subcommand(1);
  std::vector<std::pair<CLI::App*, app::Action>> commands;
  auto add = [&](app::Action (*make)(CLI::App&)) {
    app::Action action = make(cli);
    commands.emplace_back(cli.get_subcommands({}).back(), std::move(action));
  };
  add(app::addInspectCommand);
  add(app::addDemoCommand);
  add(app::addPlanCommand);
  add(app::addSimulateCommand);
  add(app::addInsertCommand);
  add(app::addSegmentCommand);
  add(app::addSyntheticCtCommand);
  add(app::addRenderCommand);
  add(app::addCarinaCommand);
  add(app::addFlythroughCommand);
  try {
    cli.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return cli.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return cli.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return cli.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "endoguide: " << e.what() << " (see endoguide --help)\n";
    return 2;
  }
  try {
    for (auto& [sub, action] : commands)
      if (sub->parsed()) action();
    return 0;
  } catch (const InputError& e) {
    std::cerr << "endoguide: " << e.what() << "\n";
    return 2;
  } catch (const InfeasibleError& e) {
    std::cerr << "endoguide: infeasible: " << e.what() << "\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "endoguide: internal error: " << e.what() << "\n";
    return 1;
  }
}
