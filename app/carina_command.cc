// endoguide carina: the registration of Section 3.2.3. The depth at which the
// tip touches the main carina, the rotation site 30 mm back, and there the
// shaft rotation at which the carina appears vertical ("rotation zero"),
// found geometrically and from the rendered view.
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "app/commands.h"
#include "model/base/atomic_file.h"
#include "model/base/error.h"
#include "model/instrument/instrument_model.h"
#include "model/scenario/instrument_scenario.h"
#include "model/scenario/scenario.h"
#include "render/carina_view.h"
#include "render/instrument_view.h"
#include "render/renderer.h"
#include "render/video.h"

namespace endoguide::app {

namespace {

constexpr double kWithdrawMm = 30;  // Protocol line 3: withdraw 30 mm from the carina

const char* kSignConvention =
    "roll_zero_deg is the shaft rotation, from the simulated instrument's orientation at the "
    "rotation "
    "site, that shows the main carina vertical (the two main-bronchus openings side by side). "
    "Positive "
    "= turning the shaft clockwise as seen by the operator looking down the scope toward the "
    "carina "
    "(right-handed about the viewing direction); the picture then turns counter-clockwise. Values "
    "in "
    "(-90, 90]: the smaller turn.";

nlohmann::json openingsJson(const std::optional<CarinaOpenings>& o) {
  if (!o) return nullptr;
  return {{"roll_deg", o->rollDeg},
          {"openings_px",
           {{o->centers[0].x(), o->centers[0].y()}, {o->centers[1].x(), o->centers[1].y()}}}};
}

}  // namespace

Action addCarinaCommand(CLI::App& cli) {
  struct Options {
    std::string scenario, out, size;
  };
  auto o = std::make_shared<Options>();
  CLI::App* sub = cli.add_subcommand(
      "carina", "Carina registration (Section 3.2.3): touch depth, rotation site, rotation zero");
  sub->add_option("scenario", o->scenario, "SCENARIO.json")->required();
  sub->add_option("--out", o->out, "output directory (carina.png, carina.json)")->required();
  sub->add_option("--size", o->size, "WxH pixels (default: render.size, else 512x512)");
  return [o] {
    const Scenario scenario = readScenario(o->scenario);
    RenderSettings settings = readRenderSettings(scenario);
    if (!o->size.empty())
      std::tie(settings.width, settings.height) = parseImageSize(o->size, "--size");
    const Airway airway = loadScenarioAnatomy(scenario);
    if (!airway.landmarks.hasCarina)
      throw inputError(
          o->scenario, 0,
          "field 'anatomy': has no main carina (fewer than two branches leave the trachea)");
    const InstrumentScenario instrument = readInstrumentScenario(scenario, airway);
    Renderer renderer(settings.width, settings.height);
    const CarinaTouch touch =
        carinaTouchDepth(airway, instrument.spec, instrument.params, instrument.start);
    const double site = touch.depthMm - kWithdrawMm;
    if (site < instrument.spec.minimumDepth())
      throw InfeasibleError("the rotation site (" + std::to_string(site) +
                            " mm) is shorter than the " + instrument.spec.name +
                            "'s bending section");
    const SimulationResult r =
        simulate(airway, instrument.spec, instrument.params, site, instrument.start, nullptr);
    if (r.shapes.empty())
      throw InfeasibleError("no shape of the " + instrument.spec.name +
                            " fits at the rotation site, " + std::to_string(site) + " mm");
    const InstrumentShape& shape = r.shapes.front();
    const RenderAirway renderAirway(airway);
    Scene scene;
    scene.airway = &renderAirway;
    const Camera cam = tipCamera(shape, tipFovDeg(settings, instrument.spec), 0);
    const RenderedImage frame = renderer.render(scene, cam, tipStyle(settings), true);
    const auto geo = geometricCarinaRoll(airway, cam, settings.width, settings.height);
    const auto img = imageCarinaRoll(frame.depth);
    if (!geo && !img)
      throw InfeasibleError("the main carina is not in view from the rotation site");
    const double zero = geo ? geo->rollDeg : img->rollDeg;

    // The view turned to rotation zero, with the reference line through the ridge.
    Camera rolled = cam.rolled(zero);
    rolled.distortion = settings.distortion;
    const RenderedImage rolledFrame = renderer.render(scene, rolled, tipStyle(settings), true);
    cv::Mat picture = rolledFrame.color;
    const auto ridge = projectToPixel(rolled.rolled(0), settings.width, settings.height,
                                      airway.landmarks.carinaRidge);
    std::ostringstream caption;
    caption << std::fixed << std::setprecision(1) << "rotation zero " << zero << " deg";
    if (geo && img) caption << " (image " << img->rollDeg << ")";
    const double column = ridge && settings.distortion == 0 ? ridge->x() : -1;
    // Mark the openings as the picture shows them (the image measurement in the turned view).
    drawCarinaOverlay(picture, imageCarinaRoll(rolledFrame.depth), caption.str(), column);

    nlohmann::json j;
    j["carina_touch_depth_mm"] = touch.depthMm;
    j["carina_touch_by_stuck"] = touch.stuck;
    j["tip_to_ridge_mm"] = touch.tipToRidgeMm;
    j["rotation_site_depth_mm"] = site;
    j["roll_zero_deg"] = zero;
    j["roll_geometric_deg"] = geo ? nlohmann::json(geo->rollDeg) : nlohmann::json(nullptr);
    j["roll_image_deg"] = img ? nlohmann::json(img->rollDeg) : nlohmann::json(nullptr);
    j["agreement_deg"] = geo && img
                             ? nlohmann::json(std::abs(wrapRoll(geo->rollDeg - img->rollDeg)))
                             : nlohmann::json(nullptr);
    j["roll_zero_from"] = geo ? "geometric" : "image";
    j["sign_convention"] = kSignConvention;
    j["geometric"] = openingsJson(geo);
    j["image"] = openingsJson(img);
    const Eigen::Vector3d tip = shape.worldFromTip().translation(),
                          axis = shape.worldFromTip().linear().col(2);
    j["rotation_site_tip"] = {{"position_mm", {tip.x(), tip.y(), tip.z()}},
                              {"direction", {axis.x(), axis.y(), axis.z()}}};
    j["image_size"] = {settings.width, settings.height};
    j["fov_deg"] = cam.fovDeg;
    j["endoscope"] = instrument.spec.name;

    std::filesystem::create_directories(o->out);
    const std::filesystem::path dir(o->out);
    writePng(dir / "carina.png", picture);
    writeTextAtomically(dir / "carina.json", j.dump(1) + "\n");
    std::cout << instrument.spec.name << ": touches the carina at " << touch.depthMm
              << " mm; rotation site " << site << " mm; rotation zero " << zero
              << " deg (geometric " << (geo ? std::to_string(geo->rollDeg) : "-") << ", image "
              << (img ? std::to_string(img->rollDeg) : "-") << "): wrote "
              << (dir / "carina.json").string() << ", carina.png\n";
  };
}

}  // namespace endoguide::app
