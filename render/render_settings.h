#pragma once
// The scenario's "render" section (assets/scenarios/README.md, Rendering)
// and the command-line pieces every picture command shares.
#include <Eigen/Core>
#include <optional>
#include <string>

#include "model/scenario/scenario.h"
#include "render/camera.h"
#include "render/scene.h"

namespace endoguide {

struct RenderSettings {
  int width = 512, height = 512;  // pixels
  double fovDeg = 0;              // tip camera, deg; 0 = the endoscope spec's (else 120)
  double distortion = 0;          // barrel distortion in [0, 1] (render/distortion.h)
  double lightMm = 15;            // headlight: full brightness at this distance, mm
  bool xray = false;              // tip views show the target through the wall
  AirwayStyle externalAirway = AirwayStyle::Translucent;  // external views
  std::optional<Eigen::Vector3d> externalDirection;       // view direction, world; default: frontal
  double fps = 25;                                        // movies, frames per second
  TissueLook look = TissueLook::Wet;  // tip views: "style": "wet" (default) or "plain"
};

// Reads "render" (absent: defaults); InputError naming the field.
RenderSettings readRenderSettings(const Scenario& scenario);

// "WxH" -> (W, H); InputError naming `option` unless 1 <= W, H <= 8192.
std::pair<int, int> parseImageSize(const std::string& text, const std::string& option);

// The target lesion drawn in pictures, if the scenario has one:
// "target": {"center_mm": [x, y, z], and "radius_mm" or "semi_axes_mm"}, or
// {"ct_seed_mm": [x, y, z], "window_hu": [lo, hi]}: the lesion grown in the
// anatomy's CT (its centroid, the radius holding all its voxels). Only these
// keys are read here; planning/ validates the rest.
std::optional<Lesion> scenarioLesion(const Scenario& scenario);

// Frontal external view direction of an airway (perpendicular to the
// trachea axis and to the line between the main bronchi), and head up.
Eigen::Vector3d frontalDirection(const Landmarks& landmarks);

// The external camera of a scene: frontal (or `direction`), framing `box`.
Camera externalCamera(const Landmarks& landmarks, const Eigen::AlignedBox3d& box, int width,
                      int height, const std::optional<Eigen::Vector3d>& direction);

// Style of a tip view / an external view under these settings.
ViewStyle tipStyle(const RenderSettings& s);
ViewStyle externalStyle(const RenderSettings& s);

}  // namespace endoguide
