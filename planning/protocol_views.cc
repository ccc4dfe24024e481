#include "planning/protocol_views.h"

#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "render/camera.h"
#include "render/instrument_view.h"
#include "render/opening_labels.h"

namespace endoguide {

namespace {

std::optional<Lesion> lesionOf(const Protocol& p) {
  if (p.targetPoints.empty()) return std::nullopt;
  Lesion l;
  l.center = Eigen::Vector3d::Zero();
  for (const auto& t : p.targetPoints) l.center += t / double(p.targetPoints.size());
  l.radius = 0;
  for (const auto& t : p.targetPoints) l.radius = std::max(l.radius, (t - l.center).norm());
  return l;
}

}  // namespace

void renderProtocolViews(const Airway& airway, const RenderAirway& renderAirway,
                         const TipGeometry& tip, const RenderSettings& settings, Renderer& renderer,
                         const CarinaRegistration& reg, Protocol& p) {
  char text[160];
  std::snprintf(text, sizeof text,
                "rotation site %.0f mm (carina touch %.0f mm - %.0f), rotation zero %+.1f°",
                p.rotationSiteDepthMm, p.carinaTouchDepthMm, kRotationSiteBackMm, p.rollZeroDeg);
  p.views.push_back({"carina.png", reg.view, text, std::nullopt});

  Scene outside;
  outside.airway = &renderAirway;
  outside.workspace = p.workspace;
  outside.instrument = {p.workspace.front()};
  outside.lesion = lesionOf(p);
  // Frame the region of interest: the bending sections, the last shaft links and the target.
  Eigen::AlignedBox3d box;
  for (const InstrumentShape& s : p.workspace) {
    for (int i = std::max(0, s.firstLink(LinkPart::Sleeve1) - 2); i < s.links(); ++i)
      box.extend(s.worldFromLink[i].translation());
    box.extend(s.worldFromTip().translation());
  }
  if (outside.lesion) {
    box.extend(outside.lesion->center - Eigen::Vector3d::Constant(outside.lesion->radius));
    box.extend(outside.lesion->center + Eigen::Vector3d::Constant(outside.lesion->radius));
  }
  box.min().array() -= 15;
  box.max().array() += 15;
  const Camera ext = externalCamera(airway.landmarks, box, renderer.width(), renderer.height(),
                                    settings.externalDirection);
  std::snprintf(text, sizeof text, "workspace: %d shapes at %.0f mm, target (magenta)",
                int(p.workspace.size()), p.biopsyDepthMm);
  // Named openings on every view (issue 13): the overview sees through its
  // translucent wall, so only the main and lobar bronchi there.
  auto labelled = [&](const Scene& scene, const Camera& cam, const ViewStyle& style, int deepest) {
    RenderedImage f = renderer.render(scene, cam, style, true);
    drawOpeningLabels(f.color,
                      visibleOpenings(airway.centerline, p.labels, f.camera, f.depth, 4, deepest));
    return f;
  };
  p.views.push_back({"overview.png", labelled(outside, ext, externalStyle(settings), 2).color, text,
                     std::nullopt});

  Scene inside;
  inside.airway = &renderAirway;
  inside.lesion = outside.lesion;
  ViewStyle style = tipStyle(settings);
  style.xray = true;  // the target behind the wall
  const double fov = tipFovDeg(settings, p.spec);
  for (const ProtocolNeedle& n : p.needles) {
    const InstrumentShape& shape = p.workspace[n.representative];
    const Eigen::Isometry3d f = shape.worldFromLink[shape.firstLink(LinkPart::Sleeve1)];
    const double alphaModel = n.alphaDeg + p.rollZeroDeg;  // scans hold alpha - rotation zero
    Camera cam;
    cam.worldFromCamera = worldFromBentSleeve2(tip, f, alphaModel, n.betaDeg) *
                          Eigen::Translation3d(0, 0, tip.sleeve2Length);
    cam.fovDeg = fov;
    const Eigen::Vector3d aim = needleTip(tip, f, {alphaModel, n.betaDeg, n.dMm});
    // Projected with the camera drawn with: a tip on the wall is pulled back into the lumen.
    const RenderedImage view = labelled(inside, cam, style, 1000);
    const auto px = projectToPixel(view.camera, renderer.width(), renderer.height(), aim);
    std::snprintf(text, sizeof text, "%d: α %+.0f°, wheel %+.0f°, d %.0f mm", n.index, n.alphaDeg,
                  n.wheelDeg, n.dMm);
    p.views.push_back({"needle-" + std::to_string(n.index) + ".png", view.color, text, px});
  }
  const ViewStyle plain = tipStyle(settings);
  for (std::size_t i = 0; i < p.route.size(); ++i) {
    const RouteStep& s = p.route[i];
    const std::string stem = "route-" + std::to_string(i + 1);
    p.routeViews.push_back({stem + "-arriving.png", labelled(inside, s.arriving, plain, 1000).color,
                            "arriving", std::nullopt});
    p.routeViews.push_back({stem + "-rolled.png", labelled(inside, s.rolled, plain, 1000).color,
                            "after the roll: " + s.take + " up", std::nullopt});
  }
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
