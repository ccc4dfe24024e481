// endoguide insert: an insertion simulation over a depth range (Table 1.3).
// Extension point: the renderer adds its outputs (e.g. --video) in
// writeOutputs(), which gets every step's shapes.
#include <cmath>
#include <filesystem>
#include <iostream>

#include "app/commands.h"
#include "model/base/atomic_file.h"
#include "model/base/error.h"
#include "model/base/resource_limits.h"
#include "model/instrument/instrument_json.h"
#include "model/scenario/instrument_scenario.h"
#include "model/scenario/scenario.h"
#include "render/insertion_movie.h"
#include "render/instrument_view.h"

namespace endoguide::app {

namespace {

// Depths of one insertion: 1 m in 0.1 mm steps (a 5 million step request ran for minutes).
constexpr double kMaxInsertionSteps = 10000;

struct InsertOptions {
  std::string scenario, out;
  double from = 0, to = 0, step = 0;
  int threads = -1;
  bool video = false, frames = false;  // the renderer's movie outputs
  std::string view = "both", size;
};

double pick(const CLI::Option* option, double value, const std::optional<double>& fallback,
            const std::string& scenario, const char* name) {
  if (option->count()) {
    if (!(value > 0 && std::isfinite(value)))
      throw inputError(scenario, 0, std::string("option '") + name + "': must be > 0");
    return value;
  }
  if (fallback) return *fallback;
  throw inputError(scenario, 0,
                   std::string("option '") + name + "': required (or insertion." + (name + 2) +
                       "_mm in the scenario)");
}

// Everything computed; only now the files are written.
void writeOutputs(const InsertOptions& o, const InsertionResult& r,
                  const InstrumentScenario& instrument, const Airway& airway,
                  const Scenario& scenario) {
  makeOutputDirectories(o.out);
  if (o.video || o.frames) {
    MovieOptions m;
    m.view = parseMovieView(o.view, "--view");
    m.video = o.video;
    m.frames = o.frames;
    m.settings = readRenderSettings(scenario);
    if (!o.size.empty())
      std::tie(m.settings.width, m.settings.height) = parseImageSize(o.size, "--size");
    m.fovDeg = tipFovDeg(m.settings, instrument.spec);
    const MovieStats st = writeInsertionMovie(airway, r, m, o.out);
    std::cout << "movie: " << st.frames << " frames in " << st.totalMs << " ms (rendering "
              << st.renderMs << " ms, encoding " << st.encodeMs << " ms)\n";
  }
  const std::filesystem::path path = std::filesystem::path(o.out) / "insertion.json";
  writeTextAtomically(path, insertionToJson(r, instrument.params, instrument.spec).dump(1) + "\n");
  std::cout << "wrote " << path.string() << "\n";
}

}  // namespace

Action addInsertCommand(CLI::App& cli) {
  auto o = std::make_shared<InsertOptions>();
  CLI::App* sub = cli.add_subcommand(
      "insert", "Simulate an insertion over a depth range; report where the scope gets stuck");
  sub->add_option("scenario", o->scenario, "SCENARIO.json")->required();
  CLI::Option* from =
      sub->add_option("--from", o->from, "first depth, mm (default: insertion.from_mm)");
  CLI::Option* to = sub->add_option("--to", o->to, "last depth, mm (default: insertion.to_mm)");
  CLI::Option* step = sub->add_option("--step", o->step, "step, mm (default: insertion.step_mm)");
  sub->add_option("--threads", o->threads, "worker threads (0 = all cores)");
  sub->add_option("--out", o->out, "output directory (insertion.json)")->required();
  sub->add_flag("--video", o->video,
                "also write DIR/insertion.mp4 (H.264, one frame per depth step)");
  sub->add_flag("--frames", o->frames, "also write DIR/frames/00001.png ...");
  sub->add_option("--view", o->view, "movie view: tip | external | both (side by side)")
      ->capture_default_str();
  sub->add_option("--size", o->size, "movie view size WxH (default: render.size, else 512x512)");
  return [o, from, to, step] {
    const Scenario scenario = readScenario(o->scenario);
    AirwayOptions options;
    options.buildSurface = o->video || o->frames;  // the movie needs the wall
    if (o->video || o->frames) parseMovieView(o->view, "--view");
    const Airway airway = loadScenarioAnatomy(scenario, options);
    InstrumentScenario instrument = readInstrumentScenario(scenario, airway);
    if (o->threads >= 0) instrument.params.threads = o->threads;
    const double a = pick(from, o->from, instrument.fromMm, o->scenario, "--from");
    const double b = pick(to, o->to, instrument.toMm, o->scenario, "--to");
    const double s = pick(step, o->step, instrument.stepMm, o->scenario, "--step");
    if (b < a) throw inputError(o->scenario, 0, "option '--to': must be >= --from");
    // Bounded before any work: (to - from) / step + 1 depths.
    checkLimit(o->scenario,
               "option '--step': (to - from) / step + 1 depths =", std::floor((b - a) / s) + 1,
               kMaxInsertionSteps);
    if (b > instrument.spec.shaftLength)
      throw inputError(o->scenario, 0,
                       "option '--to': beyond the instrument's working length of " +
                           std::to_string(instrument.spec.shaftLength) + " mm");
    const InsertionResult r =
        simulateInsertion(airway, instrument.spec, instrument.params, a, b, s, instrument.start,
                          instrument.tube ? &*instrument.tube : nullptr);
    std::cout << instrument.spec.name << ": " << r.steps.size() << " steps " << a << " -> " << b
              << " mm in " << r.totalMs << " ms, " << r.recursiveCalls
              << " recursive calls; last reachable " << r.lastReachableMm << " mm"
              << (r.stuck ? ", stuck at " + std::to_string(r.stuckAtMm) + " mm" : "") << "\n";
    writeOutputs(*o, r, instrument, airway, scenario);
  };
}

}  // namespace endoguide::app
