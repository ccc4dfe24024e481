#include "planning/experiment_tentacles.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "model/base/atomic_file.h"
#include "model/base/error.h"
#include "model/instrument/instrument_model.h"
#include "model/scenario/instrument_scenario.h"
#include "model/scenario/scenario.h"
#include "render/instrument_view.h"
#include "render/render_settings.h"
#include "render/renderer.h"
#include "render/video.h"

namespace endoguide {

namespace fs = std::filesystem;

namespace {

struct TentacleScene {
  std::string label;     // what the figure shows
  std::string scenario;  // path
  std::string stem;      // output file stem
  double depthMm = 0;    // 0 = the scenario's insertion.depth_mm
};

// Largest distance between a tentacle's first k link origins and the
// shape's links there (0 when the shape was pieced from these tentacles).
double prefixDeviation(const InstrumentShape& shape, const InstrumentShape& tentacle, int first,
                       int k) {
  double worst = 0;
  for (int j = 0; j < k && j < tentacle.links() && first + j < shape.links(); ++j)
    worst = std::max(worst, (tentacle.worldFromLink[j].translation() -
                             shape.worldFromLink[first + j].translation())
                                .norm());
  return worst;
}

// The direction of least spread of the shapes' link origins (a planar scene's normal).
Eigen::Vector3d thinnestDirection(const std::vector<InstrumentShape>& shapes) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  int n = 0;
  for (const InstrumentShape& s : shapes)
    for (const Eigen::Isometry3d& f : s.worldFromLink) mean += f.translation(), ++n;
  mean /= std::max(1, n);
  Eigen::Matrix3d c = Eigen::Matrix3d::Zero();
  for (const InstrumentShape& s : shapes)
    for (const Eigen::Isometry3d& f : s.worldFromLink)
      c += (f.translation() - mean) * (f.translation() - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> e(c);
  return -e.eigenvectors().col(0);  // smallest eigenvalue first
}

nlohmann::json point(const Eigen::Vector3d& p) {
  return {p.x(), p.y(), p.z()};
}

}  // namespace

std::vector<fs::path> tentaclesExperiment(const ExperimentOptions& o, const fs::path& dir,
                                          std::string& summary) {
  std::vector<TentacleScene> scenes;
  if (!o.scenario.empty()) {
    scenes.push_back({"the scenario's ~FST run", o.scenario, "tentacles", 0});
  } else {
    const std::string s = o.sourceDir + "/assets/scenarios/";
    scenes.push_back({"Figure 1.24: GIF-100 in the M-path (n = 44, n' = 20, k = 4)",
                      s + "m-path.json", "tentacles-m-path", 0});
    scenes.push_back({"Figure 1.27: GIF-100 in the lung phantom at 300 mm (n' = 6, k = 2)",
                      s + "gif100-lung-phantom.json", "tentacles-lung", 300});
  }
  std::vector<fs::path> paths;
  nlohmann::json rows = nlohmann::json::array();
  summary = "tentacles (Figures 1.24/1.27):\n";
  makeOutputDirectories(dir);
  for (const TentacleScene& t : scenes) {
    const Scenario scenario = readScenario(t.scenario);
    RenderSettings settings = readRenderSettings(scenario);
    settings.width = settings.height = 900;
    const Airway airway = loadScenarioAnatomy(scenario);
    InstrumentScenario in = readInstrumentScenario(scenario, airway);
    if (in.params.method != ModelMethod::Approx)
      scenario.fields().fail("model", "tentacles need the ~FST (\"method\": \"approx\")");
    in.params.keepTentacles = true;
    if (o.threads > 0) in.params.threads = o.threads;
    const double depth = t.depthMm > 0 ? t.depthMm : in.depthMm.value_or(-1);
    if (depth <= 0) scenario.fields().fail("insertion", "needs depth_mm (the depth drawn)");
    const SimulationResult r = shapesAtDepth(airway, in, depth);
    const InstrumentShape& shape = r.shapes.front();
    Renderer renderer(settings.width, settings.height);
    const RenderAirway renderAirway(airway);
    std::vector<InstrumentShape> all = r.tentacles;
    all.push_back(shape);
    // Without a main carina (the M-path) look along the scene's thinnest direction.
    std::optional<Eigen::Vector3d> direction = settings.externalDirection;
    if (!direction && !airway.landmarks.hasCarina) direction = thinnestDirection(all);
    const Camera camera = externalCamera(airway.landmarks, sceneBox(all, std::nullopt, 15),
                                         settings.width, settings.height, direction);
    const ViewStyle style = externalStyle(settings);
    // The shape translucent (as the workspace overlay), so the tentacles show through it.
    Scene scene;
    scene.airway = &renderAirway;
    scene.workspace = {shape};
    const RenderedImage plain = renderer.render(scene, camera, style);
    scene.tentacles = r.tentacles;
    const RenderedImage drawn = renderer.render(scene, camera, style);
    scene.tentacles.clear(), scene.workspace.clear();
    scene.instrument = {shape};  // the shape pieced from their first k links (Figure 1.24 bottom)
    const RenderedImage pieced = renderer.render(scene, camera, style);
    // Pixels the tentacles changed: where they are drawn beyond the shape.
    cv::Mat diff;
    cv::absdiff(plain.color, drawn.color, diff);
    cv::Mat changed;
    cv::transform(diff, changed, cv::Matx13f(1, 1, 1));
    const int tentaclePixels = cv::countNonZero(changed > 24);
    const fs::path full = dir / (t.stem + ".png"), only = dir / (t.stem + "-shape.png");
    writePng(full, drawn.color);
    writePng(only, pieced.color);
    paths.push_back(full), paths.push_back(only);

    const int k = in.params.k;
    nlohmann::json tentacles = nlohmann::json::array();
    double worst = 0;
    for (std::size_t h = 0; h < r.tentacles.size(); ++h) {
      const InstrumentShape& e = r.tentacles[h];
      const int first = int(h) * k;  // every segment starts k links after the last
      const bool closure = h + 1 == r.tentacles.size();
      const double dev = prefixDeviation(shape, e, first, closure ? e.links() : k);
      worst = std::max(worst, dev);
      tentacles.push_back({{"segment", h + 1},
                           {"first_link", first + 1},
                           {"links", e.links()},
                           {"closure", closure},
                           {"base_mm", point(e.worldFromLink.front().translation())},
                           {"tip_mm", point(e.worldFromTip().translation())},
                           {"prefix_deviation_mm", dev}});
    }
    rows.push_back({{"label", t.label},
                    {"scenario", t.scenario},
                    {"endoscope", in.spec.name},
                    {"depth_mm", depth},
                    {"links", r.links},
                    {"n_prime", in.params.nPrime},
                    {"k", k},
                    {"segments", r.segments},
                    {"recursive_calls", r.recursiveCalls},
                    {"shapes", r.shapes.size()},
                    {"tip_mm", point(shape.worldFromTip().translation())},
                    {"tentacle_pixels", tentaclePixels},
                    {"prefix_deviation_max_mm", worst},
                    {"images", {full.filename().string(), only.filename().string()}},
                    {"tentacles", tentacles}});
    char line[400];
    std::snprintf(line, sizeof line,
                  "  %s: %d links, %d segments, %zu tentacles drawn (%d pixels), first k links "
                  "of each within %.2g mm of the shape\n",
                  t.label.c_str(), r.links, r.segments, r.tentacles.size(), tentaclePixels, worst);
    summary += line;
  }
  const nlohmann::json json = {{"experiment", "tentacles"}, {"scenes", rows}};
  paths.push_back(dir / "tentacles.json");
  writeTextAtomically(paths.back(), json.dump(1) + "\n");
  return paths;
}

}  // namespace endoguide
