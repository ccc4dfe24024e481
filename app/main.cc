// endoguide: model-based planning of transbronchial needle aspiration.
#include <CLI/CLI.hpp>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <vector>

#include "app/commands.h"
#include "endoguide/version.h"
#include "model/base/atomic_file.h"
#include "model/base/error.h"
#include "model/base/parallel_tasks.h"
#include "model/base/resource_limits.h"
#include "model/scenario/anatomy_cache.h"

int main(int argc, char** argv) {
  using namespace endoguide;
  CLI::App cli{
      "endoguide: plans bronchoscopic needle biopsies (TBNA) from airways, a bronchoscope and a "
      "target"};
  cli.set_version_flag("--version", std::string("endoguide ") + kVersion);
  cli.require_subcommand(1);
  // Global options, before or after the command (fallthrough).
  int threads = 0;
  std::string maxMemory;
  cli.add_option("--threads", threads,
                 "worker threads (default: every core); outputs do not depend on it")
      ->check(CLI::Range(1, 64));
  cli.add_option("--max-memory", maxMemory,
                 "memory budget, e.g. 8G (default: the machine's memory); inputs that would "
                 "need more are refused (exit 2)");
  std::string cacheDir, cacheMax;
  bool noCache = false;
  cli.add_option("--cache", cacheDir,
                 "anatomy cache folder (default: $XDG_CACHE_HOME/endoguide, else "
                 "~/.cache/endoguide): an anatomy is built once, then loaded");
  cli.add_flag("--no-cache", noCache, "build every anatomy, read and write no cache");
  cli.add_option("--cache-max", cacheMax,
                 "the anatomy cache's size bound, e.g. 4G (default: $ENDOGUIDE_CACHE_MAX, "
                 "else 2G); least recently used files go first");
  cli.fallthrough();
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
  add(app::addValidateCommand);
  add(app::addReachCommand);
  add(app::addExperimentCommand);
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
    setDefaultThreads(threads);
    if (!maxMemory.empty()) setMemoryBudget(parseByteSize("--max-memory", maxMemory));
    AnatomyCacheSettings cache;
    cache.dir = cacheDir.empty() ? defaultAnatomyCacheDir() : std::filesystem::path(cacheDir);
    // A folder the user named must be one (an unusable default is only skipped).
    std::error_code ec;
    if (!cacheDir.empty() && !noCache && std::filesystem::exists(cacheDir, ec) &&
        !std::filesystem::is_directory(cacheDir, ec))
      throw InputError("--cache: '" + cacheDir + "' is a file, not a folder");
    cache.enabled = !noCache && !cache.dir.empty();
    if (!cacheMax.empty())
      cache.maxBytes = parseByteSize("--cache-max", cacheMax);
    else if (const char* env = std::getenv("ENDOGUIDE_CACHE_MAX"); env && *env)
      cache.maxBytes = parseByteSize("ENDOGUIDE_CACHE_MAX", env);
    setAnatomyCache(cache);
    for (auto& [sub, action] : commands)
      if (sub->parsed()) action();
    return 0;
  } catch (const InputError& e) {
    discardRunOutputs();  // no half of a result set stays behind
    std::cerr << "endoguide: " << e.what() << "\n";
    return 2;
  } catch (const InfeasibleError& e) {
    std::cerr << "endoguide: infeasible: " << e.what() << "\n";
    return 3;
  } catch (const std::filesystem::filesystem_error& e) {
    // A path the user gave that cannot be used (an output folder that is a
    // file, no permission, a full disk): bad input, naming the path.
    discardRunOutputs();
    std::cerr << "endoguide: " << e.path1().string() << ": " << e.code().message() << "\n";
    return 2;
  } catch (const std::exception& e) {
    discardRunOutputs();
    std::cerr << "endoguide: internal error: " << e.what() << "\n";
    return 1;
  }
}
