#pragma once
// Registering the virtual with the real bronchoscope (Section 3.2.3, Figure
// 3.4): the insertion depth at which the tip touches the main carina (the
// zero of l), the rotation site 30 mm back, and there the shaft rotation at
// which the carina appears vertical (the zero of alpha). The same steps as
// `endoguide carina` (app/carina_command.cc), callable from planning.
#include <opencv2/core.hpp>
#include <optional>

#include "model/instrument/instrument_model.h"
#include "render/render_settings.h"
#include "render/renderer.h"

namespace endoguide {

constexpr double kRotationSiteBackMm = 30;  // Figure 3.7, line 3

struct CarinaRegistration {
  CarinaTouch touch;                       // carina touch depth rl and its shape
  double rotationSiteDepthMm = 0;          // rl - 30 mm
  InstrumentShape rotationSiteShape;       // the best shape there
  double rollZeroDeg = 0;                  // rotation zero, deg (render/carina_view.h convention)
  std::optional<double> rollGeometricDeg;  // from the projected main bronchi, deg
  std::optional<double> rollImageDeg;      // from the rendered depth image, deg
  cv::Mat view;  // BGR tip view turned to rotation zero, vertical line drawn
};

// InfeasibleError if the carina is never touched, the rotation site is
// shorter than the bending section or the carina is not in view.
CarinaRegistration registerCarina(const Airway& airway, const RenderAirway& renderAirway,
                                  const InstrumentScenario& instrument,
                                  const RenderSettings& settings, Renderer& renderer);

}  // namespace endoguide
