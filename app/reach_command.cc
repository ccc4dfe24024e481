// endoguide reach: which branches the scope's tip reaches (Figure 1.30), where and why it stops.
#include <cstdio>
#include <iostream>

#include "app/commands.h"
#include "model/base/error.h"
#include "model/instrument/endoscope_spec.h"
#include "model/scenario/instrument_scenario.h"
#include "model/scenario/scenario.h"
#include "planning/reach_map.h"

namespace endoguide::app {

Action addReachCommand(CLI::App& cli) {
  struct Options {
    std::string scenario, out, endoscope;
    ReachOptions reach;
    bool quiet = false, activeBending = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* sub = cli.add_subcommand(
      "reach",
      "Reachability map: for every branch, can the scope's tip get there, how deep, and "
      "where and why it stops");
  sub->add_option("scenario", o->scenario, "SCENARIO.json (anatomy, endoscope, start, model)")
      ->required();
  sub->add_option("--out", o->out,
                  "output directory: reach.json, branches.csv, summary.csv, "
                  "reach-front/side.png/.svg")
      ->required();
  CLI::Option* gen =
      sub->add_option("--generations", o->reach.generations, "branches down to this generation");
  sub->add_option("--endoscope", o->endoscope, "use this endoscope spec instead of the scenario's");
  CLI::Option* step = sub->add_option("--step", o->reach.stepMm,
                                      "insertion step, mm (default: insertion.step_mm or 2)");
  CLI::Option* margin =
      sub->add_option("--margin", o->reach.tubeMarginMm,
                      "bounding tube margin around each route, mm (default: route.margin_mm or 2)");
  sub->add_option("--threads", o->reach.threads,
                  "branches in parallel (0 = all cores; results do not depend on it)");
  sub->add_flag("--active-bending", o->activeBending,
                "steer the bending section actively (model.active_bending: its joints get the "
                "spec's active range, as the bronchoscopist turns the wheel)");
  sub->add_flag("--quiet", o->quiet, "no progress on stderr");
  return [o, gen, step, margin] {
    if (gen->count() && o->reach.generations < 0)
      throw inputError(o->scenario, 0, "option '--generations': must be >= 0");
    if (step->count() && !(o->reach.stepMm > 0))
      throw inputError(o->scenario, 0, "option '--step': must be > 0");
    if (margin->count() && !(o->reach.tubeMarginMm >= 0))
      throw inputError(o->scenario, 0, "option '--margin': must be >= 0");
    const Scenario scenario = readScenario(o->scenario);
    AirwayOptions options;
    options.buildSurface = false;
    const Airway airway = loadScenarioAnatomy(scenario, options);
    InstrumentScenario instrument = readInstrumentScenario(scenario, airway);
    if (!o->endoscope.empty()) instrument.spec = readEndoscopeSpec(o->endoscope);
    if (o->activeBending) instrument.params.activeBending = true;
    if (!step->count() && instrument.stepMm) o->reach.stepMm = *instrument.stepMm;
    if (!margin->count() && instrument.tube) o->reach.tubeMarginMm = instrument.tube->margin();
    const ReachMap map =
        reachability(airway, instrument.spec, instrument.params, instrument.start, o->reach,
                     [o](int done, int total) {
                       if (!o->quiet)
                         std::fprintf(stderr, "\rreach: %d / %d branches", done, total);
                     });
    if (!o->quiet) std::fprintf(stderr, "\n");
    nlohmann::json json = reachJson(map, airway, instrument.spec.name, o->reach);
    json["active_bending"] = instrument.params.activeBending;
    writeReachOutputs(map, airway, json,
                      instrument.spec.name + ": reachability to generation " +
                          std::to_string(o->reach.generations),
                      o->out);
    std::printf(
        "%s: %zu branches to generation %d: %d reached, %d partial, %d never; "
        "%d insertions, %.1f s\n",
        instrument.spec.name.c_str(), map.branches.size(), o->reach.generations, map.reached,
        map.partial, map.never, map.simulatedBranches, map.totalMs / 1000);
  };
}

}  // namespace endoguide::app
