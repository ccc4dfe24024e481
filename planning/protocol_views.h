#pragma once
// The pictures of the protocol: the carina registration view, an external
// overview of the workspace and the target, and per needle the tip view
// after turning and bending, with the needle's aim point.
#include "model/instrument/tip_alignment.h"
#include "planning/protocol.h"
#include "planning/registration.h"
#include "render/renderer.h"

namespace endoguide {

// Fills p.views: "carina.png", "overview.png", "needle-<i>.png".
void renderProtocolViews(const Airway& airway, const RenderAirway& renderAirway,
                         const TipGeometry& tip, const RenderSettings& settings, Renderer& renderer,
                         const CarinaRegistration& registration, Protocol& p);

// The view with its aim point drawn in (for the PNG files; the sheet draws its own).
cv::Mat withAimMark(const ProtocolView& view);

}  // namespace endoguide
