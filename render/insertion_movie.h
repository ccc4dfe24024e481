#pragma once
// Movies of an insertion simulation (Figures 1.32-1.34): one frame per depth
// step, the external view (the airway translucent, the instrument's best
// shape coloured by part) and/or the tip view, side by side for "both".
#include <filesystem>
#include <string>

#include "model/anatomy/airway.h"
#include "model/instrument/instrument_model.h"
#include "render/render_settings.h"

namespace endoguide {

enum class MovieView { Tip, External, Both };

// "tip" | "external" | "both"; InputError naming `option` otherwise.
MovieView parseMovieView(const std::string& text, const std::string& option);

struct MovieOptions {
  MovieView view = MovieView::Both;
  bool video = true;                   // DIR/<name>.mp4
  bool frames = false;                 // DIR/frames/00001.png ...
  std::string name = "insertion";      // movie file stem
  RenderSettings settings;             // size per view, fov, fps, styles
  double fovDeg = 120;                 // tip camera, deg
  const BoundingTube* tube = nullptr;  // rings drawn in the external view (optional)
};

struct MovieStats {
  int frames = 0;
  double renderMs = 0, encodeMs = 0, totalMs = 0;  // ms
  std::string fourcc;                              // the H.264 tag that opened
  std::filesystem::path video;                     // written movie, if any
};

// Writes the movie of `result` (steps without a shape show the last shape
// that fitted) into `dir`, with a progress bar on a terminal.
MovieStats writeInsertionMovie(const Airway& airway, const InsertionResult& result,
                               const MovieOptions& options, const std::filesystem::path& dir);

}  // namespace endoguide
