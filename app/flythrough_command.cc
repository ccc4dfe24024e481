// endoguide flythrough: a virtual bronchoscopy movie along the centerline
// route from the entry to a branch or a point.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "app/commands.h"
#include "model/base/atomic_file.h"
#include "model/base/error.h"
#include "model/base/resource_limits.h"
#include "model/instrument/instrument_model.h"
#include "model/scenario/scenario.h"
#include "render/progress.h"
#include "render/render_settings.h"
#include "render/renderer.h"
#include "render/video.h"

namespace endoguide::app {

namespace {

Route routeFor(const Airway& airway, const std::string& to) {
  const CenterlineGraph& g = airway.centerline;
  double x, y, z;
  char extra;
  if (to.find(',') != std::string::npos) {
    if (std::sscanf(to.c_str(), "%lf,%lf,%lf%c", &x, &y, &z, &extra) != 3)
      throw inputError("--to", 0, "'" + to + "': expected a branch id or X,Y,Z in mm");
    return routeToPoint(g, {x, y, z});
  }
  std::size_t used = 0;
  long id = 0;
  try {
    id = std::stol(to, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != to.size() || to.empty())
    throw inputError("--to", 0, "'" + to + "': expected a branch id or X,Y,Z in mm");
  const int index = id >= 0 && id <= INT32_MAX ? g.indexOfId(int(id)) : -1;
  if (index < 0) throw inputError("--to", 0, "no branch with id " + to + " in " + airway.source);
  return routeToBranch(g, index);
}

}  // namespace

Action addFlythroughCommand(CLI::App& cli) {
  struct Options {
    std::string scenario, to, out, size;
    int frames = 120;
    bool noVideo = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* sub = cli.add_subcommand(
      "flythrough", "Virtual bronchoscopy movie along the centerline route to a branch or point");
  sub->add_option("scenario", o->scenario, "SCENARIO.json (or only an anatomy)")->required();
  sub->add_option("--to", o->to, "BRANCH_ID | X,Y,Z (mm)")->required();
  sub->add_option("--out", o->out, "output directory (flythrough.mp4, flythrough.json)")
      ->required();
  sub->add_option("--frames", o->frames, "frames along the route")->capture_default_str();
  sub->add_option("--size", o->size, "WxH pixels (default: render.size, else 512x512)");
  sub->add_flag("--no-video", o->noVideo, "render and time only, write no movie");
  return [o] {
    using Clock = std::chrono::steady_clock;
    const auto t0 = Clock::now();
    const Scenario scenario = readScenario(o->scenario);
    RenderSettings settings = readRenderSettings(scenario);
    if (!o->size.empty())
      std::tie(settings.width, settings.height) = parseImageSize(o->size, "--size");
    if (o->frames < 2) throw inputError("--frames", 0, "must be >= 2");
    checkLimit("--frames", "option '--frames'", o->frames, kMaxMovieFrames);
    Renderer renderer(settings.width, settings.height);
    const Airway airway = loadScenarioAnatomy(scenario);
    const Route route = routeFor(airway, o->to);
    const RenderAirway renderAirway(airway);
    const Eigen::Vector3d up = defaultStartPose(airway).worldFromStart.linear().col(0);
    const double fov = settings.fovDeg > 0 ? settings.fovDeg : 120;
    std::vector<Camera> cams = routeCameras(route, o->frames, up, fov);
    for (Camera& c : cams) c.distortion = settings.distortion;
    makeOutputDirectories(o->out);
    const std::filesystem::path dir(o->out);
    std::unique_ptr<MovieWriter> movie;
    if (!o->noVideo)
      movie = std::make_unique<MovieWriter>(
          dir / "flythrough.mp4", cv::Size(settings.width, settings.height), settings.fps);
    Scene scene;
    scene.airway = &renderAirway;
    scene.lesion = scenarioLesion(scenario);
    const ViewStyle style = tipStyle(settings);
    double renderMs = 0;
    long drawn = 0;
    ProgressBar bar("flythrough", o->frames);
    for (int k = 0; k < o->frames; ++k) {
      const auto tr = Clock::now();
      const RenderedImage f = renderer.render(scene, cams[k], style);
      renderMs += std::chrono::duration<double, std::milli>(Clock::now() - tr).count();
      drawn += f.triangles;
      if (movie) movie->write(f.color);
      bar.update(k + 1);
    }
    bar.finish();
    if (movie) movie->finish();
    nlohmann::json j;
    j["frames"] = o->frames;
    j["triangles"] = renderAirway.triangles();
    j["triangles_drawn_mean"] = double(drawn) / o->frames;
    j["render_fps"] = renderMs > 0 ? 1000.0 * o->frames / renderMs : 0.0;
    j["route_length_mm"] = route.length();
    j["route_branches"] = [&] {
      nlohmann::json ids = nlohmann::json::array();
      for (int b : route.branches) ids.push_back(airway.centerline.branches[b].id);
      return ids;
    }();
    j["size"] = {settings.width, settings.height};
    j["fov_deg"] = fov;
    j["video"] = movie ? nlohmann::json("flythrough.mp4") : nlohmann::json(nullptr);
    j["codec_fourcc"] = movie ? nlohmann::json(movie->fourcc()) : nlohmann::json(nullptr);
    j["elapsed_ms"] = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    writeTextAtomically(dir / "flythrough.json", j.dump(1) + "\n");
    std::cout << "flythrough of " << o->frames << " frames along " << route.length()
              << " mm: " << j["render_fps"].get<double>() << " frames/s rendering, "
              << j["elapsed_ms"].get<double>() << " ms in all: wrote "
              << (dir / "flythrough.json").string() << "\n";
  };
}

}  // namespace endoguide::app
