#include "planning/protocol_views.h"

#include <algorithm>
#include <array>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "render/camera.h"
#include "render/instrument_view.h"
#include "render/opening_labels.h"

namespace endoguide {

namespace {

// A view with the named openings it shows (issue 13).
RenderedImage labelledView(const Airway& airway, const AirwayLabels& labels, Renderer& renderer,
                           const Scene& scene, const Camera& cam, const ViewStyle& style,
                           int deepest) {
  RenderedImage f = renderer.render(scene, cam, style, true);
  drawOpeningLabels(f.color,
                    visibleOpenings(airway.centerline, labels, f.camera, f.depth, 4, deepest));
  return f;
}

}  // namespace

std::vector<InstrumentShape> workspaceLinksInView(const std::vector<InstrumentShape>& workspace,
                                                  const Camera& camera, int width, int height) {
  const Eigen::Matrix4d clip =
      (projectionMatrix(camera, width, height) * viewMatrix(camera)).cast<double>();
  std::vector<InstrumentShape> shown;
  shown.reserve(workspace.size());
  for (const InstrumentShape& s : workspace) {
    InstrumentShape t;
    t.energy = s.energy, t.bendingEnergy = s.bendingEnergy, t.torsionEnergy = s.torsionEnergy;
    t.minClearance = s.minClearance;
    for (int i = 0; i < s.links(); ++i) {
      const double r = 0.5 * s.diameter[i] + 1;
      const Eigen::Matrix4d m = clip * s.worldFromLink[i].matrix();
      // Outside a plane: every corner's (x, y, z) beyond +-w on the same side.
      std::array<bool, 6> out;
      out.fill(true);
      for (int c = 0; c < 8; ++c) {
        const Eigen::Vector4d q =
            m * Eigen::Vector4d(c & 1 ? r : -r, c & 2 ? r : -r, c & 4 ? s.length[i] + 1 : -1, 1);
        for (int a = 0; a < 3; ++a) {
          out[2 * a] = out[2 * a] && q[a] > q[3];
          out[2 * a + 1] = out[2 * a + 1] && q[a] < -q[3];
        }
      }
      if (std::find(out.begin(), out.end(), true) != out.end()) continue;
      t.worldFromLink.push_back(s.worldFromLink[i]);
      t.length.push_back(s.length[i]);
      t.diameter.push_back(s.diameter[i]);
      t.part.push_back(s.part[i]);
    }
    shown.push_back(std::move(t));
  }
  return shown;
}

std::optional<Lesion> targetLesion(const std::vector<Eigen::Vector3d>& targetPoints) {
  if (targetPoints.empty()) return std::nullopt;
  Lesion l;
  l.center = Eigen::Vector3d::Zero();
  for (const auto& t : targetPoints) l.center += t / double(targetPoints.size());
  l.radius = 0;
  for (const auto& t : targetPoints) l.radius = std::max(l.radius, (t - l.center).norm());
  return l;
}

ProtocolView carinaView(const CarinaRegistration& reg, const Protocol& p) {
  char text[160];
  std::snprintf(text, sizeof text,
                "rotation site %.0f mm (carina touch %.0f mm - %.0f), rotation zero %+.1f°",
                p.rotationSiteDepthMm, p.carinaTouchDepthMm, kRotationSiteBackMm, p.rollZeroDeg);
  return {"carina.png", reg.view, text, std::nullopt};
}

ProtocolView overviewView(const Airway& airway, const RenderAirway& renderAirway,
                          const RenderSettings& settings, Renderer& renderer,
                          const AirwayLabels& labels, const std::vector<InstrumentShape>& workspace,
                          const std::optional<Lesion>& lesion, double biopsyDepthMm) {
  Scene outside;
  outside.airway = &renderAirway;
  outside.instrument = {workspace.front()};
  outside.lesion = lesion;
  // Frame the region of interest: the bending sections, the last shaft links and the target.
  Eigen::AlignedBox3d box;
  for (const InstrumentShape& s : workspace) {
    for (int i = std::max(0, s.firstLink(LinkPart::Sleeve1) - 2); i < s.links(); ++i)
      box.extend(s.worldFromLink[i].translation());
    box.extend(s.worldFromTip().translation());
  }
  if (lesion) {
    box.extend(lesion->center - Eigen::Vector3d::Constant(lesion->radius));
    box.extend(lesion->center + Eigen::Vector3d::Constant(lesion->radius));
  }
  box.min().array() -= 15;
  box.max().array() += 15;
  const Camera ext = externalCamera(airway.landmarks, box, renderer.width(), renderer.height(),
                                    settings.externalDirection);
  outside.workspace = workspaceLinksInView(workspace, ext, renderer.width(), renderer.height());
  char text[160];
  std::snprintf(text, sizeof text, "workspace: %d shapes at %.0f mm, target (magenta)",
                int(workspace.size()), biopsyDepthMm);
  // The overview sees through its translucent wall, so only the main and lobar bronchi there.
  return {"overview.png",
          labelledView(airway, labels, renderer, outside, ext, externalStyle(settings), 2).color,
          text, std::nullopt};
}

std::vector<ProtocolView> routeViews(const Airway& airway, const RenderAirway& renderAirway,
                                     const RenderSettings& settings, Renderer& renderer,
                                     const AirwayLabels& labels,
                                     const std::vector<RouteStep>& route,
                                     const std::optional<Lesion>& lesion) {
  Scene inside;
  inside.airway = &renderAirway;
  inside.lesion = lesion;
  const ViewStyle plain = tipStyle(settings);
  std::vector<ProtocolView> views;
  for (std::size_t i = 0; i < route.size(); ++i) {
    const RouteStep& s = route[i];
    const std::string stem = "route-" + std::to_string(i + 1);
    views.push_back({stem + "-arriving.png",
                     labelledView(airway, labels, renderer, inside, s.arriving, plain, 1000).color,
                     "arriving", std::nullopt});
    views.push_back({stem + "-rolled.png",
                     labelledView(airway, labels, renderer, inside, s.rolled, plain, 1000).color,
                     "after the roll: " + s.take + " up", std::nullopt});
  }
  return views;
}

std::vector<ProtocolView> needleViews(const Airway& airway, const RenderAirway& renderAirway,
                                      const TipGeometry& tip, const RenderSettings& settings,
                                      Renderer& renderer, const AirwayLabels& labels,
                                      const std::vector<ProtocolNeedle>& needles,
                                      const std::vector<InstrumentShape>& shapes,
                                      double rollZeroDeg, double fovDeg,
                                      const std::optional<Lesion>& lesion) {
  Scene inside;
  inside.airway = &renderAirway;
  inside.lesion = lesion;
  ViewStyle style = tipStyle(settings);
  style.xray = true;  // the target behind the wall
  std::vector<ProtocolView> views;
  for (std::size_t i = 0; i < needles.size(); ++i) {
    const ProtocolNeedle& n = needles[i];
    const InstrumentShape& shape = shapes[i];
    const Eigen::Isometry3d f = shape.worldFromLink[shape.firstLink(LinkPart::Sleeve1)];
    const double alphaModel = n.alphaDeg + rollZeroDeg;  // scans hold alpha - rotation zero
    Camera cam;
    cam.worldFromCamera = worldFromBentSleeve2(tip, f, alphaModel, n.betaDeg) *
                          Eigen::Translation3d(0, 0, tip.sleeve2Length);
    cam.fovDeg = fovDeg;
    const Eigen::Vector3d aim = needleTip(tip, f, {alphaModel, n.betaDeg, n.dMm});
    // Projected with the camera drawn with: a tip on the wall is pulled back into the lumen.
    const RenderedImage view = labelledView(airway, labels, renderer, inside, cam, style, 1000);
    const auto px = projectToPixel(view.camera, renderer.width(), renderer.height(), aim);
    char text[160];
    std::snprintf(text, sizeof text, "%d: α %+.0f°, wheel %+.0f°, d %.0f mm", n.index, n.alphaDeg,
                  n.wheelDeg, n.dMm);
    views.push_back({"needle-" + std::to_string(n.index) + ".png", view.color, text, px});
  }
  return views;
}

cv::Mat withAimMark(const ProtocolView& v) {
  cv::Mat out = v.image.clone();
  if (!v.aim) return out;
  const int r = std::max(4, out.cols / 40), t = std::max(1, out.cols / 256);
  const cv::Point c(int(std::lround(v.aim->x())), int(std::lround(v.aim->y())));
  cv::circle(out, c, r, {0, 0, 0}, t + 2, cv::LINE_AA);
  cv::circle(out, c, r, {40, 240, 30}, t, cv::LINE_AA);
  cv::line(out, c + cv::Point(-2 * r, 0), c + cv::Point(-r / 2, 0), {40, 240, 30}, t, cv::LINE_AA);
  cv::line(out, c + cv::Point(r / 2, 0), c + cv::Point(2 * r, 0), {40, 240, 30}, t, cv::LINE_AA);
  cv::line(out, c + cv::Point(0, -2 * r), c + cv::Point(0, -r / 2), {40, 240, 30}, t, cv::LINE_AA);
  cv::line(out, c + cv::Point(0, r / 2), c + cv::Point(0, 2 * r), {40, 240, 30}, t, cv::LINE_AA);
  return out;
}

}  // namespace endoguide
