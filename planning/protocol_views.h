#pragma once
// The pictures of the protocol: the carina registration view, an external
// overview of the workspace and the target, per needle the tip view after
// turning and bending with the needle's aim point, and per route step the
// tip view arriving and after the roll. Each group is drawn as soon as the
// planner knows what it shows (on the render worker, beside the planner:
// planning/render_worker.h), from copies of what it needs, so that a job
// never reads the Protocol the planner is still filling in.
#include <optional>
#include <vector>

#include "model/instrument/tip_alignment.h"
#include "planning/protocol.h"
#include "planning/registration.h"
#include "render/renderer.h"

namespace endoguide {

// The target as the pictures show it: the points' centroid and their farthest
// distance from it (nullopt without points).
std::optional<Lesion> targetLesion(const std::vector<Eigen::Vector3d>& targetPoints);

// The shapes with only the links that can cover a pixel of `camera`'s view: a link is left
// out when the box around its cylinder (1 mm wider and longer on every side) lies wholly
// beyond one of the six planes of the clip volume, so that it would make no fragment. Each
// translucent link of the overview is its own instance, blended in order, so the picture is
// the same without them (most of each shaft lies outside the overview).
std::vector<InstrumentShape> workspaceLinksInView(const std::vector<InstrumentShape>& workspace,
                                                  const Camera& camera, int width, int height);

// "carina.png": the registration's turned view, captioned with p's depths and rotation zero.
ProtocolView carinaView(const CarinaRegistration& registration, const Protocol& p);

// "overview.png": the candidate shapes from outside (the first one opaque), the target.
ProtocolView overviewView(const Airway& airway, const RenderAirway& renderAirway,
                          const RenderSettings& settings, Renderer& renderer,
                          const AirwayLabels& labels, const std::vector<InstrumentShape>& workspace,
                          const std::optional<Lesion>& lesion, double biopsyDepthMm);

// "route-<i>-arriving.png" and "route-<i>-rolled.png" per step, in the steps' order.
std::vector<ProtocolView> routeViews(const Airway& airway, const RenderAirway& renderAirway,
                                     const RenderSettings& settings, Renderer& renderer,
                                     const AirwayLabels& labels,
                                     const std::vector<RouteStep>& route,
                                     const std::optional<Lesion>& lesion);

// "needle-<i>.png" per needle: `shapes[i]` is needle i's representative candidate shape,
// `fovDeg` the tip camera's field of view (tipFovDeg).
std::vector<ProtocolView> needleViews(const Airway& airway, const RenderAirway& renderAirway,
                                      const TipGeometry& tip, const RenderSettings& settings,
                                      Renderer& renderer, const AirwayLabels& labels,
                                      const std::vector<ProtocolNeedle>& needles,
                                      const std::vector<InstrumentShape>& shapes,
                                      double rollZeroDeg, double fovDeg,
                                      const std::optional<Lesion>& lesion);

// The view with its aim point drawn in (for the PNG files; the sheet draws its own).
cv::Mat withAimMark(const ProtocolView& view);

}  // namespace endoguide
