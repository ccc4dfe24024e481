// endoguide render: one picture of the instrument at an insertion depth,
// from its tip (virtual bronchoscopy) or from outside.
#include <cmath>
#include <iostream>

#include "app/commands.h"
#include "app/depth_option.h"
#include "model/anatomy/airway_labels.h"
#include "model/base/error.h"
#include "model/instrument/instrument_model.h"
#include "model/scenario/instrument_scenario.h"
#include "model/scenario/scenario.h"
#include "render/instrument_view.h"
#include "render/opening_labels.h"
#include "render/renderer.h"
#include "render/video.h"

namespace endoguide::app {

Action addRenderCommand(CLI::App& cli) {
  struct Options {
    std::string scenario, view = "tip", out, size;
    double depth = 0;
    bool xray = false, workspace = false, rings = false, labels = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* sub = cli.add_subcommand(
      "render", "Render the instrument at an insertion depth: tip view or external view (PNG)");
  sub->add_option("scenario", o->scenario, "SCENARIO.json")->required();
  CLI::Option* depth =
      sub->add_option("--depth", o->depth, "insertion depth, mm (default: insertion.depth_mm)");
  sub->add_option("--view", o->view, "tip | external")
      ->check(CLI::IsMember({"tip", "external"}))
      ->capture_default_str();
  sub->add_option("--out", o->out, "output PNG")->required();
  sub->add_option("--size", o->size, "WxH pixels (default: render.size, else 512x512)");
  sub->add_flag("--xray", o->xray, "tip view: show the target through the wall");
  sub->add_flag("--workspace", o->workspace,
                "draw every shape of the workspace (model.p), translucent");
  sub->add_flag("--rings", o->rings, "external view: draw the bounding tube's rings");
  sub->add_flag("--labels", o->labels,
                "name the visible branch openings (trachea, RMB, ..., segments where known)");
  return [o, depth] {
    const Scenario scenario = readScenario(o->scenario);
    RenderSettings settings = readRenderSettings(scenario);
    if (!o->size.empty())
      std::tie(settings.width, settings.height) = parseImageSize(o->size, "--size");
    if (o->xray) settings.xray = true;
    const Airway airway = loadScenarioAnatomy(scenario);
    const InstrumentScenario instrument = readInstrumentScenario(scenario, airway);
    const double d = resolveDepth(depth, o->depth, instrument, o->scenario);
    Renderer renderer(settings.width, settings.height);  // checks the size, opens OSMesa
    const SimulationResult r = shapesAtDepth(airway, instrument, d);
    const RenderAirway renderAirway(airway);
    Scene scene;
    scene.airway = &renderAirway;
    scene.instrument = {r.shapes.front()};
    if (o->workspace) scene.workspace.assign(r.shapes.begin() + 1, r.shapes.end());
    scene.lesion = scenarioLesion(scenario);
    RenderedImage frame;
    if (o->view == "tip") {
      const Camera cam =
          tipCamera(r.shapes.front(), tipFovDeg(settings, instrument.spec), settings.distortion);
      frame = renderer.render(scene, cam, tipStyle(settings), o->labels);
    } else {
      if (o->rings && instrument.tube) scene.rings = instrument.tube->rings();
      const Camera cam =
          externalCamera(airway.landmarks, sceneBox(r.shapes, scene.lesion), settings.width,
                         settings.height, settings.externalDirection);
      frame = renderer.render(scene, cam, externalStyle(settings), o->labels);
    }
    if (o->labels) {
      // Overviews see through the translucent wall: lobes and main bronchi only.
      const int deepest = o->view == "tip" ? 1000 : 2;
      drawOpeningLabels(frame.color,
                        visibleOpenings(airway.centerline, labelAirway(airway.centerline),
                                        frame.camera, frame.depth, 4, deepest));
    }
    writePng(o->out, frame.color);
    std::cout << instrument.spec.name << " at " << d << " mm, " << o->view << " view "
              << settings.width << "x" << settings.height << ", " << frame.triangles
              << " airway triangles drawn: wrote " << o->out << "\n";
  };
}

}  // namespace endoguide::app
