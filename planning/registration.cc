#include "planning/registration.h"

#include <cmath>
#include <cstdio>

#include "model/base/error.h"
#include "render/carina_view.h"
#include "render/instrument_view.h"

namespace endoguide {

CarinaRegistration registerCarina(const Airway& airway, const RenderAirway& renderAirway,
                                  const InstrumentScenario& instrument,
                                  const RenderSettings& settings, Renderer& renderer) {
  if (!airway.landmarks.hasCarina)
    throw InfeasibleError("the anatomy has no main carina to register the bronchoscope to");
  ModelParams best = instrument.params;  // the registration needs the best shape only
  best.p = 1;
  best.pLastSegment = 0;
  CarinaRegistration r;
  r.touch = carinaTouchDepth(airway, instrument.spec, best, instrument.start);
  r.rotationSiteDepthMm = r.touch.depthMm - kRotationSiteBackMm;
  if (r.rotationSiteDepthMm < instrument.spec.minimumDepth())
    throw InfeasibleError("the rotation site (" + std::to_string(r.rotationSiteDepthMm) +
                          " mm) is shorter than the " + instrument.spec.name +
                          "'s bending section");
  const SimulationResult site =
      simulate(airway, instrument.spec, best, r.rotationSiteDepthMm, instrument.start, nullptr);
  if (site.shapes.empty())
    throw InfeasibleError("no shape of the " + instrument.spec.name +
                          " fits at the rotation site, " + std::to_string(r.rotationSiteDepthMm) +
                          " mm");
  r.rotationSiteShape = site.shapes.front();
  Scene scene;
  scene.airway = &renderAirway;
  const Camera cam = tipCamera(r.rotationSiteShape, tipFovDeg(settings, instrument.spec), 0);
  const RenderedImage frame = renderer.render(scene, cam, tipStyle(settings), true);
  const auto geo = geometricCarinaRoll(airway, cam, renderer.width(), renderer.height());
  const auto img = imageCarinaRoll(frame.depth);
  if (!geo && !img) throw InfeasibleError("the main carina is not in view from the rotation site");
  if (geo) r.rollGeometricDeg = geo->rollDeg;
  if (img) r.rollImageDeg = img->rollDeg;
  r.rollZeroDeg = geo ? geo->rollDeg : img->rollDeg;
  // The view turned to rotation zero, the reference line through the ridge.
  const Camera rolled = cam.rolled(r.rollZeroDeg);
  r.view = renderer.render(scene, rolled, tipStyle(settings)).color;
  const auto ridge =
      projectToPixel(rolled, renderer.width(), renderer.height(), airway.landmarks.carinaRidge);
  char caption[96];
  std::snprintf(caption, sizeof caption, "rotation zero %.1f deg", r.rollZeroDeg);
  drawCarinaOverlay(r.view,
                    geometricCarinaRoll(airway, rolled, renderer.width(), renderer.height()),
                    caption, ridge ? ridge->x() : -1);
  return r;
}

}  // namespace endoguide
