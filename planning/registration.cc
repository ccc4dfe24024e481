#include "planning/registration.h"

#include <cmath>
#include <future>
#include <iomanip>
#include <sstream>

#include "model/anatomy/airway_labels.h"
#include "model/base/error.h"
#include "model/base/parallel_tasks.h"
#include "render/instrument_view.h"

namespace endoguide {

const char* const kRotationZeroConvention =
    "roll_zero_deg is the shaft rotation, from the simulated instrument's orientation at the "
    "rotation site, that shows the main carina vertical (the two main-bronchus openings side by "
    "side). Positive = turning the shaft clockwise as seen by the operator looking down the scope "
    "toward the carina (right-handed about the viewing direction); the picture then turns "
    "counter-clockwise. Of the two rolls that show the carina vertical (180 deg apart), rotation "
    "zero is the one with the patient's right main bronchus on the right of the image, so values "
    "lie in (-180, 180]; the other is its twin (every alpha 180 deg off). The main bronchi are "
    "named by the anatomy (main_bronchi_named_by); main_bronchi says on which side of the image "
    "each lies at rotation zero (the registration view labels them R and L).";

namespace {

void checkCarina(const Airway& airway, const std::string& scenarioPath) {
  if (!airway.landmarks.hasCarina)
    throw inputError(scenarioPath, 0,
                     "field 'anatomy': has no main carina to register the bronchoscope to "
                     "(fewer than two branches leave the trachea, Section 3.2.3)");
}

// The best shape at the rotation site.
InstrumentShape rotationSiteShape(const Airway& airway, const InstrumentScenario& instrument,
                                  const ModelParams& best, double depthMm) {
  if (depthMm < instrument.spec.minimumDepth())
    throw InfeasibleError("the rotation site (" + std::to_string(depthMm) +
                          " mm) is shorter than the " + instrument.spec.name +
                          "'s bending section");
  const SimulationResult site =
      simulate(airway, instrument.spec, best, depthMm, instrument.start, nullptr);
  if (site.shapes.empty())
    throw InfeasibleError("no shape of the " + instrument.spec.name +
                          " fits at the rotation site, " + std::to_string(depthMm) + " mm");
  return site.shapes.front();
}

// Which of landmarks.mainBronchi (0 or 1) is the patient's right main
// bronchus: by the tree's anatomy (its source's lobe columns or the atlas
// match, airway_labels); by world direction (pointing to LPS -x) only when
// the labels do not name the landmarks' bronchi. `namedBy` says which.
int rightMainBronchusByAnatomy(const Airway& airway, std::string& namedBy) {
  const Landmarks& lm = airway.landmarks;
  const AirwayLabels labels = labelAirway(airway.centerline);
  for (int i = 0; i < 2; ++i)
    if (labels.rightMainBronchus >= 0 && labels.rightMainBronchus == lm.mainBronchi[i] &&
        labels.leftMainBronchus == lm.mainBronchi[1 - i]) {
      namedBy = "anatomy, " + labels.method + " labels (" + labels.sideCue + ")";
      return i;
    }
  namedBy =
      "world direction: the tree's labels do not name its main bronchi, so the right one "
      "is the one pointing to the patient's right (LPS -x)";
  return rightMainBronchus(lm);
}

// Rotation zero from the folded roll (-90, 90]: the roll, or the roll + 180
// deg, whichever shows the right main bronchus on the right of the image.
// Stays folded when the bronchi do not project into the view.
double unfoldRollZero(const Airway& airway, const Camera& cam, int right, double foldedDeg,
                      int width, int height) {
  const auto at = geometricCarinaRoll(airway, cam.rolled(foldedDeg), width, height);
  if (!at || at->centers[right].x() > at->centers[1 - right].x()) return foldedDeg;
  return foldedDeg > 0 ? foldedDeg - 180 : foldedDeg + 180;
}

// Which side of the image at rotation zero the right main bronchus opens on
// (when the bronchi project into the view) and the main bronchi's ids.
void nameBronchi(const Airway& airway, const Camera& cam, int width, int height,
                 CarinaRegistration& r) {
  const Landmarks& lm = airway.landmarks;
  const int right = r.rightMainBronchusIndex;
  const auto at = geometricCarinaRoll(airway, cam.rolled(r.rollZeroDeg), width, height);
  if (at) {
    const double rx = at->centers[right].x(), lx = at->centers[1 - right].x();
    r.rightBronchusImageSide = rx <= lx ? "left" : "right";
  }
  for (int i = 0; i < 2; ++i)
    r.mainBronchusIds[i] =
        airway.centerline.branches[lm.mainBronchi[i == 0 ? right : 1 - right]].id;
}

// The view turned to rotation zero with the reference line through the
// ridge (undistorted views only) and the openings the picture shows; `image`, if
// given, is r.image still being measured (its caption waits for it).
void drawTurnedView(const Airway& airway, const Scene& scene, const Camera& cam,
                    const RenderSettings& settings, Renderer& renderer, CarinaRegistration& r,
                    std::future<std::optional<CarinaOpenings>>* image = nullptr) {
  Camera rolled = cam.rolled(r.rollZeroDeg);
  rolled.distortion = settings.distortion;
  const RenderedImage frame = renderer.render(scene, rolled, tipStyle(settings), true);
  r.view = frame.color;
  r.shown = imageCarinaRoll(frame.depth);
  // Which opening is which: the main bronchi projected into the turned view.
  const int right = r.rightMainBronchusIndex;
  const auto at =
      geometricCarinaRoll(airway, rolled.rolled(0), renderer.width(), renderer.height());
  std::array<std::string, 2> labels;
  if (at) {
    if (!r.shown) r.shown = at;  // nothing measured in the picture: mark the projections
    // The measured opening nearer the right bronchus's projection is "R".
    const bool first = (r.shown->centers[0] - at->centers[right]).norm() <=
                       (r.shown->centers[1] - at->centers[right]).norm();
    labels = first ? std::array<std::string, 2>{"R", "L"} : std::array<std::string, 2>{"L", "R"};
  }
  const auto ridge = projectToPixel(rolled.rolled(0), renderer.width(), renderer.height(),
                                    airway.landmarks.carinaRidge);
  if (image) r.image = image->get();
  std::ostringstream caption;
  caption << std::fixed << std::setprecision(1) << "rotation zero " << r.rollZeroDeg << " deg";
  if (r.geometric && r.image) {  // the image's measure, unfolded as rotation zero was
    const double image = r.image->rollDeg + (r.rollZeroDeg - r.geometric->rollDeg);
    caption << " (image "
            << (image > 180     ? image - 360
                : image <= -180 ? image + 360
                                : image)
            << ")";
  }
  const double column = ridge && settings.distortion == 0 ? ridge->x() : -1;
  drawCarinaOverlay(r.view, r.shown, caption.str(), column, labels);
}

nlohmann::json openingsJson(const std::optional<CarinaOpenings>& o) {
  if (!o) return nullptr;
  return {{"roll_deg", o->rollDeg},
          {"openings_px",
           {{o->centers[0].x(), o->centers[0].y()}, {o->centers[1].x(), o->centers[1].y()}}}};
}

}  // namespace

CarinaRegistration registerCarinaGeometry(const Airway& airway,
                                          const InstrumentScenario& instrument,
                                          const RenderSettings& settings, int width, int height,
                                          const std::string& scenarioPath) {
  checkCarina(airway, scenarioPath);
  ModelParams best = instrument.params;  // the registration needs the best shape only
  best.p = 1;
  best.pLastSegment = 0;
  CarinaRegistration r;
  r.touch = carinaTouchDepth(airway, instrument.spec, best, instrument.start);
  r.rotationSiteDepthMm = r.touch.depthMm - kRotationSiteBackMm;
  r.rotationSiteShape = rotationSiteShape(airway, instrument, best, r.rotationSiteDepthMm);
  const Camera cam = tipCamera(r.rotationSiteShape, tipFovDeg(settings, instrument.spec), 0);
  r.fovDeg = cam.fovDeg;
  r.geometric = geometricCarinaRoll(airway, cam, width, height);
  r.rightMainBronchusIndex = rightMainBronchusByAnatomy(airway, r.mainBronchiNamedBy);
  if (r.geometric) {
    r.rollZeroDeg =
        unfoldRollZero(airway, cam, r.rightMainBronchusIndex, r.geometric->rollDeg, width, height);
    nameBronchi(airway, cam, width, height, r);
  }
  return r;
}

void drawCarinaRegistration(const Airway& airway, const RenderAirway& renderAirway,
                            const RenderSettings& settings, Renderer& renderer,
                            CarinaRegistration& r) {
  Scene scene;
  scene.airway = &renderAirway;
  const Camera cam = tipCamera(r.rotationSiteShape, r.fovDeg, 0);
  const RenderedImage frame = renderer.render(scene, cam, tipStyle(settings), true);
  if (r.geometric) {
    // Rotation zero is the geometric one, the picture's own measure only reported beside it:
    // measured (~32 ms a 384 x 384 depth map) on a second thread while the turned view is drawn.
    std::future<std::optional<CarinaOpenings>> image =
        std::async(workerCount(0) > 1 ? std::launch::async : std::launch::deferred,
                   [depth = frame.depth] { return imageCarinaRoll(depth); });
    drawTurnedView(airway, scene, cam, settings, renderer, r, &image);
    return;
  }
  r.image = imageCarinaRoll(frame.depth);  // rotation zero from the picture
  if (!r.image) throw InfeasibleError("the main carina is not in view from the rotation site");
  r.rollZeroDeg = unfoldRollZero(airway, cam, r.rightMainBronchusIndex, r.image->rollDeg,
                                 renderer.width(), renderer.height());
  nameBronchi(airway, cam, renderer.width(), renderer.height(), r);
  drawTurnedView(airway, scene, cam, settings, renderer, r);
}

CarinaRegistration registerCarina(const Airway& airway, const RenderAirway& renderAirway,
                                  const InstrumentScenario& instrument,
                                  const RenderSettings& settings, Renderer& renderer,
                                  const std::string& scenarioPath) {
  CarinaRegistration r = registerCarinaGeometry(airway, instrument, settings, renderer.width(),
                                                renderer.height(), scenarioPath);
  drawCarinaRegistration(airway, renderAirway, settings, renderer, r);
  return r;
}

nlohmann::json registrationToJson(const CarinaRegistration& r) {
  nlohmann::json j;
  j["carina_touch_depth_mm"] = r.touch.depthMm;
  j["carina_touch_by_stuck"] = r.touch.stuck;
  j["tip_to_ridge_mm"] = r.touch.tipToRidgeMm;
  j["rotation_site_back_mm"] = kRotationSiteBackMm;
  j["rotation_site_depth_mm"] = r.rotationSiteDepthMm;
  j["roll_zero_deg"] = r.rollZeroDeg;
  j["roll_geometric_deg"] = r.geometric ? nlohmann::json(r.geometric->rollDeg) : nullptr;
  j["roll_image_deg"] = r.image ? nlohmann::json(r.image->rollDeg) : nullptr;
  j["agreement_deg"] =
      r.geometric && r.image
          ? nlohmann::json(std::abs(wrapRoll(r.geometric->rollDeg - r.image->rollDeg)))
          : nullptr;
  j["roll_zero_from"] = r.geometric ? "geometric" : "image";
  j["sign_convention"] = kRotationZeroConvention;
  j["geometric"] = openingsJson(r.geometric);
  j["image"] = openingsJson(r.image);
  j["shown"] = openingsJson(r.shown);
  const Eigen::Isometry3d tip = r.rotationSiteShape.worldFromTip();
  const Eigen::Vector3d at = tip.translation(), axis = tip.linear().col(2);
  j["rotation_site_tip"] = {{"position_mm", {at.x(), at.y(), at.z()}},
                            {"direction", {axis.x(), axis.y(), axis.z()}}};
  j["fov_deg"] = r.fovDeg;
  const std::string other = r.rightBronchusImageSide == "left" ? "right" : "left";
  j["main_bronchi"] = {
      {{"bronchus", "right"},
       {"branch_id", r.mainBronchusIds[0]},
       {"image_side", r.rightBronchusImageSide}},
      {{"bronchus", "left"}, {"branch_id", r.mainBronchusIds[1]}, {"image_side", other}}};
  j["main_bronchi_named_by"] = r.mainBronchiNamedBy;
  return j;
}

}  // namespace endoguide
