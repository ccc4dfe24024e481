#include "render/insertion_movie.h"

#include <chrono>
#include <memory>

#include "model/base/error.h"
#include "render/progress.h"
#include "render/renderer.h"
#include "render/video.h"

namespace endoguide {

namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

// The region every step's best shape sweeps, plus a margin: a fixed external camera.
Eigen::AlignedBox3d sweptBox(const InsertionResult& result) {
  Eigen::AlignedBox3d box;
  for (const InsertionStep& s : result.steps)
    if (!s.result.shapes.empty()) {
      const InstrumentShape& shape = s.result.shapes.front();
      for (int i = 0; i < shape.links(); ++i) box.extend(shape.worldFromLink[i].translation());
      box.extend(shape.worldFromTip().translation());
    }
  if (!box.isEmpty()) {
    const double margin = std::max(15.0, 0.1 * box.diagonal().norm());
    box.min().array() -= margin;
    box.max().array() += margin;
  }
  return box;
}

}  // namespace

MovieView parseMovieView(const std::string& text, const std::string& option) {
  if (text == "tip") return MovieView::Tip;
  if (text == "external") return MovieView::External;
  if (text == "both") return MovieView::Both;
  throw inputError(option, 0, "'" + text + "': expected tip, external or both");
}

MovieStats writeInsertionMovie(const Airway& airway, const InsertionResult& result,
                               const MovieOptions& options, const std::filesystem::path& dir) {
  const auto t0 = Clock::now();
  MovieStats stats;
  const RenderSettings& s = options.settings;
  const RenderAirway renderAirway(airway);
  Renderer renderer(s.width, s.height);
  Eigen::AlignedBox3d box = sweptBox(result);
  if (box.isEmpty()) throw InfeasibleError("no insertion step has a shape: nothing to film");
  const Camera external =
      externalCamera(airway.landmarks, box, s.width, s.height, s.externalDirection);
  const ViewStyle tip = tipStyle(s), ext = externalStyle(s);
  const cv::Size size(options.view == MovieView::Both ? 2 * s.width : s.width, s.height);
  std::unique_ptr<MovieWriter> movie;
  std::unique_ptr<FrameSequence> frames;
  if (options.video)
    movie = std::make_unique<MovieWriter>(dir / (options.name + ".mp4"), size, s.fps);
  if (options.frames) frames = std::make_unique<FrameSequence>(dir);
  ProgressBar bar("movie", int(result.steps.size()));
  const InstrumentShape* last = nullptr;
  Scene scene;
  scene.airway = &renderAirway;
  if (options.tube) scene.rings = options.tube->rings();
  for (std::size_t k = 0; k < result.steps.size(); ++k) {
    const auto& shapes = result.steps[k].result.shapes;
    if (!shapes.empty()) last = &shapes.front();
    if (!last) continue;  // nothing fitted yet
    const auto tr = Clock::now();
    scene.instrument = {*last};
    cv::Mat picture;
    if (options.view != MovieView::Tip)
      picture = renderer.renderOverCachedAirway(scene, external, ext).color;
    if (options.view != MovieView::External) {
      Scene inside = scene;
      inside.rings.clear();
      const cv::Mat view =
          renderer.render(inside, tipCamera(*last, options.fovDeg, s.distortion), tip).color;
      picture = picture.empty() ? view : sideBySide(picture, view);
    }
    stats.renderMs += msSince(tr);
    const auto te = Clock::now();
    if (movie) movie->write(picture);
    if (frames) frames->write(picture);
    stats.encodeMs += msSince(te);
    ++stats.frames;
    bar.update(int(k + 1));
  }
  bar.finish();
  if (movie) {
    stats.fourcc = movie->fourcc();
    movie->finish();
    stats.video = dir / (options.name + ".mp4");
  }
  if (frames) frames->finish();
  stats.totalMs = msSince(t0);
  return stats;
}

}  // namespace endoguide
