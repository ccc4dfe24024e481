// endoguide inspect: build an anatomy, print its summary, export its parts.
#include <filesystem>
#include <iostream>

#include "app/anatomy_summary.h"
#include "app/commands.h"
#include "model/anatomy/centerline_io.h"
#include "model/anatomy/mesh_airway.h"
#include "model/base/atomic_file.h"
#include "model/base/error.h"
#include "model/scenario/scenario.h"

namespace endoguide::app {

Action addInspectCommand(CLI::App& cli) {
  struct Options {
    std::string input, json, mesh, centerline;
    double scale = 0;
  };
  auto o = std::make_shared<Options>();
  CLI::App* sub = cli.add_subcommand(
      "inspect", "Build an anatomy (branch table, mesh or scenario) and summarize it");
  sub->add_option("input", o->input, "ANATOMY-FILE (.csv tree, mesh) or SCENARIO.json")->required();
  sub->add_option("--json", o->json, "write the summary as JSON");
  sub->add_option("--mesh", o->mesh, "write the lumen surface (.stl, .ply, .vtp)");
  sub->add_option("--centerline", o->centerline, "write the centerline graph (.csv, .vtp)");
  CLI::Option* scale = sub->add_option("--scale", o->scale, "uniform scale of the anatomy (> 0)");
  return [o, scale] {
    if (scale->count() && !(o->scale > 0 && std::isfinite(o->scale)))
      throw inputError(o->input, 0, "option '--scale': must be > 0");
    AirwayOptions options;
    options.buildSurface = true;
    const Airway airway = loadAnatomyFile(o->input, options, o->scale);
    const nlohmann::json summary = anatomySummary(airway);
    std::cout << anatomySummaryText(airway);
    // Everything is computed; only now are the outputs written.
    if (!o->mesh.empty()) writeSurfaceMesh(airway.surface, o->mesh);
    if (!o->centerline.empty()) writeCenterline(airway.centerline, o->centerline);
    if (!o->json.empty()) writeTextAtomically(o->json, summary.dump(2) + "\n");
  };
}

}  // namespace endoguide::app
