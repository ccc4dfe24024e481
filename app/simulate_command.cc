// endoguide simulate: the instrument's shapes at one insertion depth (FST / ~FST).
#include <cmath>
#include <iostream>

#include "app/commands.h"
#include "app/depth_option.h"
#include "model/base/atomic_file.h"
#include "model/base/error.h"
#include "model/base/resource_limits.h"
#include "model/instrument/instrument_json.h"
#include "model/instrument/instrument_vtp.h"
#include "model/scenario/instrument_scenario.h"
#include "model/scenario/scenario.h"

namespace endoguide::app {

// Selectivity p: shapes kept per segment. The dissertation works with tens to
// hundreds; beyond this the search takes hours (p = 1e8 hung).
constexpr int kMaxSelectivity = 10000;

Action addSimulateCommand(CLI::App& cli) {
  struct Options {
    std::string scenario, out, vtp;
    double depth = 0;
    bool exact = false;
    int p = 0, threads = -1;
  };
  auto o = std::make_shared<Options>();
  CLI::App* sub = cli.add_subcommand(
      "simulate", "Simulate the endoscope at an insertion depth: its shapes of lowest energy");
  sub->add_option("scenario", o->scenario,
                  "SCENARIO.json (anatomy, endoscope, start, route, model)")
      ->required();
  CLI::Option* depth =
      sub->add_option("--depth", o->depth, "insertion depth, mm (default: insertion.depth_mm)");
  sub->add_flag("--exact", o->exact, "exact FST (Alg. 1.3) instead of ~FST");
  CLI::Option* p = sub->add_option("--p", o->p, "selectivity: number of shapes (the workspace)");
  sub->add_option("--threads", o->threads,
                  "worker threads (0 = all cores; results do not depend on it)");
  sub->add_option("--out", o->out, "write the shapes as JSON")->required();
  sub->add_option("--vtp", o->vtp, "also write the shapes as VTK PolyData (.vtp)");
  return [o, depth, p] {
    const Scenario scenario = readScenario(o->scenario);
    AirwayOptions options;
    options.buildSurface = false;
    const Airway airway = loadScenarioAnatomy(scenario, options);
    InstrumentScenario instrument = readInstrumentScenario(scenario, airway);
    if (o->exact) instrument.params.method = ModelMethod::Exact;
    if (p->count()) {
      if (o->p < 1) throw inputError(o->scenario, 0, "option '--p': must be >= 1");
      checkLimit(o->scenario, "option '--p'", o->p, kMaxSelectivity);
      instrument.params.p = o->p;
      instrument.params.pLastSegment = 0;
    }
    if (o->threads >= 0) instrument.params.threads = o->threads;
    const double d = resolveDepth(depth, o->depth, instrument, o->scenario);
    const SimulationResult r =
        simulate(airway, instrument.spec, instrument.params, d, instrument.start,
                 instrument.tube ? &*instrument.tube : nullptr);
    const nlohmann::json json = simulationToJson(r, instrument.params, instrument.spec);
    if (!o->vtp.empty()) writeShapesVtp(r.shapes, o->vtp);
    writeTextAtomically(o->out, json.dump(1) + "\n");
    std::cout << instrument.spec.name << " at " << d << " mm: " << r.links << " links, "
              << r.shapes.size() << " shapes, " << r.recursiveCalls << " recursive calls, "
              << r.elapsedMs << " ms" << (r.stuck ? ", STUCK (no shape fits)" : "") << "\n";
    if (!r.stuck)
      std::cout << "best energy " << r.shapes[0].energy << ", tip at "
                << r.shapes[0].worldFromTip().translation().transpose() << " mm\n";
  };
}

}  // namespace endoguide::app
