#include "render/render_settings.h"

#include <cmath>
#include <cstdio>

#include "model/base/error.h"
#include "model/ct/ct_io.h"
#include "model/ct/ct_lesion.h"
#include "render/renderer.h"

namespace endoguide {

RenderSettings readRenderSettings(const Scenario& scenario) {
  RenderSettings s;
  if (!scenario.json.contains("render")) return s;
  const JsonFields r = scenario.fields().object("render");
  r.allowOnly({"size", "fov_deg", "distortion", "light_mm", "xray", "external_airway",
               "external_direction", "fps", "style"});
  if (r.has("size")) {
    const nlohmann::json& v = r.raw("size");
    if (!v.is_array() || v.size() != 2 || !v[0].is_number_integer() || !v[1].is_number_integer())
      r.fail("size", "expected [width, height] in pixels");
    s.width = v[0].get<int>(), s.height = v[1].get<int>();
    if (s.width < 1 || s.height < 1 || s.width > kMaxImageSize || s.height > kMaxImageSize)
      r.fail("size", "each side must be 1.." + std::to_string(kMaxImageSize) + " pixels");
  }
  s.fovDeg = r.number("fov_deg", 0);
  if (r.has("fov_deg") && !(s.fovDeg > 0 && s.fovDeg < 179))
    r.fail("fov_deg", "must be in (0, 179)");
  s.distortion = r.number("distortion", 0);
  if (!(s.distortion >= 0 && s.distortion <= 1)) r.fail("distortion", "must be in [0, 1]");
  s.lightMm = r.positive("light_mm", s.lightMm);
  s.xray = r.boolean("xray", false);
  const std::string style = r.string("external_airway", "translucent");
  if (style == "translucent")
    s.externalAirway = AirwayStyle::Translucent;
  else if (style == "contours")
    s.externalAirway = AirwayStyle::Contours;
  else if (style == "tissue")
    s.externalAirway = AirwayStyle::Tissue;
  else if (style == "hidden")
    s.externalAirway = AirwayStyle::Hidden;
  else
    r.fail("external_airway", "expected translucent, contours, tissue or hidden");
  if (r.has("external_direction")) {
    const Eigen::Vector3d d = r.vector3("external_direction");
    if (!(d.norm() > 0)) r.fail("external_direction", "must not be zero");
    s.externalDirection = d.normalized();
  }
  s.fps = r.positive("fps", s.fps);
  const std::string look = r.string("style", "wet");
  if (look == "wet")
    s.look = TissueLook::Wet;
  else if (look == "plain")
    s.look = TissueLook::Plain;
  else
    r.fail("style", "expected wet or plain");
  return s;
}

std::pair<int, int> parseImageSize(const std::string& text, const std::string& option) {
  int w = 0, h = 0;
  char x = 0, extra = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || (x != 'x' && x != 'X'))
    throw inputError(option, 0, "'" + text + "': expected WxH, e.g. 512x512");
  if (w < 1 || h < 1 || w > kMaxImageSize || h > kMaxImageSize)
    throw inputError(
        option, 0,
        "'" + text + "': each side must be 1.." + std::to_string(kMaxImageSize) + " pixels");
  return {w, h};
}

namespace {

// "ct_seed_mm": the lesion grown in the anatomy's own CT, as `plan` grows it
// (planning/target.h), drawn as the sphere about its centroid that holds
// every voxel of it.
Lesion ctSeedLesion(const Scenario& scenario, const JsonFields& f) {
  const JsonFields anatomy = scenario.fields().object("anatomy");
  if (!anatomy.has("ct")) f.fail("ct_seed_mm", "needs a CT anatomy ('anatomy.ct')");
  LesionOptions o;
  if (f.has("window_hu")) {
    const nlohmann::json& w = f.raw("window_hu");
    if (!w.is_array() || w.size() != 2 || !w[0].is_number() || !w[1].is_number() ||
        !(w[0].get<double>() < w[1].get<double>()))
      f.fail("window_hu", "must be [lo, hi] with lo < hi (HU)");
    o.loHu = w[0].get<double>(), o.hiHu = w[1].get<double>();
  }
  const CtVolume ct = readCtVolume(scenario.resolve(anatomy.string("ct")));
  const SegmentedLesion grown = segmentLesion(ct, f.vector3("ct_seed_mm"), o);
  Lesion l;
  l.center = grown.center;
  l.radius = 0;
  for (const Eigen::Vector3d& p : grown.points)
    l.radius = std::max(l.radius, (p - l.center).norm());
  l.radius += 0.5 * ct.spacing.norm();  // to the voxels' far corners
  return l;
}

}  // namespace

std::optional<Lesion> scenarioLesion(const Scenario& scenario) {
  if (!scenario.json.contains("target") || !scenario.json["target"].is_object())
    return std::nullopt;
  const nlohmann::json& t = scenario.json["target"];
  const JsonFields f(t, scenario.path, "target");
  if (t.contains("ct_seed_mm")) return ctSeedLesion(scenario, f);
  if (!t.contains("center_mm")) return std::nullopt;
  Lesion l;
  l.center = f.vector3("center_mm");
  if (t.contains("radius_mm"))
    l.radius = f.positive("radius_mm", 5);
  else if (t.contains("semi_axes_mm"))
    l.radius = f.vector3("semi_axes_mm").cwiseAbs().maxCoeff();
  return l;
}

Eigen::Vector3d frontalDirection(const Landmarks& lm) {
  const Eigen::Vector3d axis = lm.tracheaAxis.normalized();
  Eigen::Vector3d side =
      lm.hasCarina ? Eigen::Vector3d(lm.mainBronchusDirection[0] - lm.mainBronchusDirection[1])
                   : defaultUp(axis);
  side -= side.dot(axis) * axis;
  if (side.norm() < 1e-6) side = defaultUp(axis);
  Eigen::Vector3d d = axis.cross(side.normalized());
  if (d.y() < 0) d = -d;  // LPS: look from the front (anterior, -y) toward the back
  return d.normalized();
}

Camera externalCamera(const Landmarks& landmarks, const Eigen::AlignedBox3d& box, int width,
                      int height, const std::optional<Eigen::Vector3d>& direction) {
  const Eigen::Vector3d d = direction ? *direction : frontalDirection(landmarks);
  Eigen::Vector3d up = -landmarks.tracheaAxis;
  if (std::abs(up.normalized().dot(d)) > 0.99) up = defaultUp(d);
  return frameRegion(box, d, up, width, height, true);
}

ViewStyle tipStyle(const RenderSettings& s) {
  ViewStyle v = s.look == TissueLook::Plain ? plainTipViewStyle() : tipViewStyle();
  v.lightDistance = s.lightMm;
  v.xray = s.xray;
  return v;
}

ViewStyle externalStyle(const RenderSettings& s) {
  ViewStyle v = externalViewStyle();
  v.airway = s.externalAirway;
  if (v.airway == AirwayStyle::Tissue) v.background = Eigen::Vector3f(0.1f, 0.1f, 0.12f);
  return v;
}

}  // namespace endoguide
