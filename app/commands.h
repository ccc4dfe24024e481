#pragma once
// Each command registers itself on the CLI11 app and runs when selected.
// Commands throw endoguide::InputError / InfeasibleError; main() maps them
// to exit codes 2 / 3.
#include <CLI/CLI.hpp>
#include <functional>

namespace endoguide::app {

using Action = std::function<void()>;

// Adds the subcommand to `cli`; the returned action runs it after parsing.
Action addInspectCommand(CLI::App& cli);
Action addDemoCommand(CLI::App& cli);
Action addPlanCommand(CLI::App& cli);
Action addSimulateCommand(CLI::App& cli);
Action addInsertCommand(CLI::App& cli);
Action addSegmentCommand(CLI::App& cli);
Action addSyntheticCtCommand(CLI::App& cli);
Action addRenderCommand(CLI::App& cli);
Action addCarinaCommand(CLI::App& cli);
Action addFlythroughCommand(CLI::App& cli);
Action addValidateCommand(CLI::App& cli);
Action addReachCommand(CLI::App& cli);
Action addExperimentCommand(CLI::App& cli);

}  // namespace endoguide::app
