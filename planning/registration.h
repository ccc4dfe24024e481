#pragma once
// Registering the virtual with the real bronchoscope (Section 3.2.3, Figure
// 3.4): the insertion depth at which the tip touches the main carina (the
// zero of l), the rotation site kRotationSiteBackMm back, and there the
// shaft rotation at which the carina appears vertical (the zero of alpha).
// The one registration both `endoguide carina` and `endoguide plan` run.
#include <array>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "model/instrument/instrument_model.h"
#include "render/carina_view.h"
#include "render/render_settings.h"
#include "render/renderer.h"

namespace endoguide {

// Figure 3.7, line 3: withdraw the bronchoscope this far from the carina
// touch to the rotation site, mm.
constexpr double kRotationSiteBackMm = 30;

// How roll_zero_deg is measured, in words (carina.json, protocol.json).
extern const char* const kRotationZeroConvention;

struct CarinaRegistration {
  CarinaTouch touch;                  // carina touch depth rl and its shape
  double rotationSiteDepthMm = 0;     // rl - kRotationSiteBackMm, mm
  InstrumentShape rotationSiteShape;  // the best shape there
  double fovDeg = 0;                  // the tip camera's field of view, deg
  double rollZeroDeg = 0;             // rotation zero, deg, (-180, 180] (kRotationZeroConvention)
  std::optional<CarinaOpenings> geometric;  // main bronchi projected into the unturned view
  std::optional<CarinaOpenings> image;      // openings found in the rendered depth image
  std::optional<CarinaOpenings> shown;      // openings found in the turned view (the overlay)
  // At rotation zero: the patient's right main bronchus opens on this side
  // of the image ("right"; "left" only if the roll could not be unfolded,
  // "" if the bronchi are not in view); the 180 deg twin swaps them.
  std::string rightBronchusImageSide;
  int rightMainBronchusIndex = 0;  // which of landmarks.mainBronchi is the right one (0, 1)
  std::string mainBronchiNamedBy;  // how right was told from left, in words
  std::array<int, 2> mainBronchusIds{-1, -1};  // branch ids: [0] right, [1] left main bronchus
  cv::Mat view;  // BGR tip view turned to rotation zero (lens distortion applied), overlay drawn
};

// The registration with the best shape (selectivity 1) at every depth.
// InputError naming `scenarioPath` and field 'anatomy' if the anatomy has no
// main carina; InfeasibleError if the carina is never touched, the rotation
// site is shorter than the bending section or the carina is not in view.
CarinaRegistration registerCarina(const Airway& airway, const RenderAirway& renderAirway,
                                  const InstrumentScenario& instrument,
                                  const RenderSettings& settings, Renderer& renderer,
                                  const std::string& scenarioPath);

// registerCarina in two parts, so the planner can go on while a render
// worker draws (registerCarina is the one followed by the other). The
// first: touch, rotation site, the main bronchi's names and, when they
// project into the view, rotation zero (geometric) and the image sides;
// nothing is drawn. `width` x `height`: the views' size.
CarinaRegistration registerCarinaGeometry(const Airway& airway,
                                          const InstrumentScenario& instrument,
                                          const RenderSettings& settings, int width, int height,
                                          const std::string& scenarioPath);
// The second: the rotation site's view, the image roll (rotation zero from
// it when there is no geometric one) and the turned view with its overlay.
// InfeasibleError if the carina is in neither.
void drawCarinaRegistration(const Airway& airway, const RenderAirway& renderAirway,
                            const RenderSettings& settings, Renderer& renderer,
                            CarinaRegistration& r);

// The fields of carina.json (also under "registration" in protocol.json).
nlohmann::json registrationToJson(const CarinaRegistration& r);

}  // namespace endoguide
