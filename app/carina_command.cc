// endoguide carina: the registration of Section 3.2.3 (planning/registration.h,
// the same one `plan` runs). The depth at which the tip touches the main
// carina, the rotation site 30 mm back, and there the shaft rotation at which
// the carina appears vertical ("rotation zero"), found geometrically and
// from the rendered view.
#include <filesystem>
#include <iostream>

#include "app/commands.h"
#include "model/base/atomic_file.h"
#include "model/scenario/instrument_scenario.h"
#include "model/scenario/scenario.h"
#include "planning/registration.h"
#include "render/video.h"

namespace endoguide::app {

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
    const InstrumentScenario instrument = readInstrumentScenario(scenario, airway);
    Renderer renderer(settings.width, settings.height);
    const RenderAirway renderAirway(airway);
    const CarinaRegistration r =
        registerCarina(airway, renderAirway, instrument, settings, renderer, o->scenario);
    nlohmann::json j = registrationToJson(r);
    j["image_size"] = {settings.width, settings.height};
    j["endoscope"] = instrument.spec.name;
    makeOutputDirectories(o->out);
    const std::filesystem::path dir(o->out);
    writePng(dir / "carina.png", r.view);
    writeTextAtomically(dir / "carina.json", j.dump(1) + "\n");
    std::cout << instrument.spec.name << ": touches the carina at " << r.touch.depthMm
              << " mm; rotation site " << r.rotationSiteDepthMm << " mm; rotation zero "
              << r.rollZeroDeg << " deg (geometric "
              << (r.geometric ? std::to_string(r.geometric->rollDeg) : "-") << ", image "
              << (r.image ? std::to_string(r.image->rollDeg) : "-") << "): wrote "
              << (dir / "carina.json").string() << ", carina.png\n";
  };
}

}  // namespace endoguide::app
