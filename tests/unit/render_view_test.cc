// Rendered views: statistics and geometry, never exact pixels. Tolerances
// are for llvmpipe (no GPU) and the coarse 1 mm test anatomy.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "model/base/error.h"
#include "model/geometry/rotation_between.h"
#include "render/carina_view.h"
#include "render/distortion.h"
#include "render/renderer.h"
#include "tests/unit/render_fixtures.h"

namespace endoguide {
namespace {

cv::Mat gray(const cv::Mat& bgr) {
  cv::Mat g;
  cv::cvtColor(bgr, g, cv::COLOR_BGR2GRAY);
  return g;
}

// Mean grey inside the central disk of radius r (fraction of the width) and
// in the ring beyond 0.8 of the half width.
void centerAndRim(const cv::Mat& g, double r, double* center, double* rim) {
  cv::Mat inner = cv::Mat::zeros(g.size(), CV_8U), outer = cv::Mat::zeros(g.size(), CV_8U);
  const cv::Point c(g.cols / 2, g.rows / 2);
  cv::circle(inner, c, int(r * g.cols), 255, cv::FILLED);
  outer.setTo(255);
  cv::circle(outer, c, int(0.4 * g.cols), 0, cv::FILLED);
  *center = cv::mean(g, inner)[0];
  *rim = cv::mean(g, outer)[0];
}

TEST(RenderView, TracheaViewIsNotBlankAndTheLumenIsDarkInTheMiddle) {
  const Airway& a = test::realTree();
  const RenderAirway ra(a);
  Renderer r(256, 256);
  Scene s;
  s.airway = &ra;
  const Camera cam = tracheaCamera(a.landmarks, 60, defaultUp(a.landmarks.tracheaAxis));
  const RenderedImage f = r.render(s, cam, tipViewStyle());
  const cv::Mat g = gray(f.color);
  cv::Scalar mean, sd;
  cv::meanStdDev(g, mean, sd);
  EXPECT_GT(sd[0], 20) << "a flat picture";
  EXPECT_GT(mean[0], 30) << "nearly black";
  double center, rim;
  centerAndRim(g, 0.06, &center, &rim);
  EXPECT_LT(center, 0.5 * rim) << "the far lumen should be darker than the near wall";
  EXPECT_GT(f.triangles, 0);
  EXPECT_LT(f.triangles, ra.triangles() / 2) << "culling should drop most of the tree";
}

TEST(RenderView, TipViewOfAStraightTubeLooksDownALitTube) {
  TubeParameters p;
  p.length = 120;
  AirwayOptions o;
  o.sdfSpacing = 0.8;
  const Airway a = straightTube(p, o);
  const RenderAirway ra(a);
  Renderer r(200, 200);
  Scene s;
  s.airway = &ra;
  InstrumentShape shape;  // one link on the tube's axis, tip 20 mm down
  Eigen::Isometry3d f = Eigen::Isometry3d::Identity();
  f.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).matrix();  // z -> -z
  shape.worldFromLink = {f};
  shape.length = {20};
  shape.diameter = {5};
  shape.part = {LinkPart::Sleeve2};
  const RenderedImage frame = r.render(s, tipCamera(shape), tipViewStyle());
  double center, rim;
  centerAndRim(gray(frame.color), 0.05, &center, &rim);
  EXPECT_LT(center, 0.3 * rim);
  EXPECT_GT(rim, 60);
}

TEST(RenderView, PortalCullingDrawsWhatTheWholeMeshDraws) {
  const Airway& a = test::realTree();
  const RenderAirway ra(a);
  Renderer r(192, 192);
  Scene s;
  s.airway = &ra;
  const int target = a.centerline.indexOfId(1715);
  ASSERT_GE(target, 0);
  const auto cams =
      routeCameras(routeToBranch(a.centerline, target), 10, defaultUp(a.landmarks.tracheaAxis));
  for (std::size_t k = 0; k < cams.size(); ++k) {
    r.culling = true;
    const RenderedImage culled = r.render(s, cams[k], tipViewStyle());
    r.culling = false;
    const RenderedImage full = r.render(s, cams[k], tipViewStyle());
    cv::Mat diff;
    cv::absdiff(gray(culled.color), gray(full.color), diff);
    const double differing = cv::countNonZero(diff > 12) / double(diff.total());
    EXPECT_LT(differing, 0.003) << "camera " << k;  // < 0.3% of the pixels
    EXPECT_LE(culled.triangles, full.triangles);
  }
}

TEST(RenderView, DepthMatchesARayMarchedThroughTheSdf) {
  const Airway& a = test::realTree();
  const RenderAirway ra(a);
  const int n = 129;
  Renderer r(n, n);
  Scene s;
  s.airway = &ra;
  const Camera cam = tracheaCamera(a.landmarks, 40, defaultUp(a.landmarks.tracheaAxis)).rolled(20);
  const RenderedImage f = r.render(s, cam, tipViewStyle(), true);
  for (const Eigen::Vector2d& ndc :
       {Eigen::Vector2d(0, 0), Eigen::Vector2d(0.6, 0.1), Eigen::Vector2d(-0.3, -0.7)}) {
    // Ray through the pixel centre at this position, marched until the SDF turns positive.
    const int col = int((ndc.x() + 1) / 2 * n), row = int((1 - ndc.y()) / 2 * n);
    const Eigen::Vector2d t = tanHalfExtents(cam, n, n);
    const double right = (2.0 * (col + 0.5) / n - 1) * t.x(),
                 up = (1 - 2.0 * (row + 0.5) / n) * t.y();
    const Eigen::Vector3d dir = cam.worldFromCamera.linear() * Eigen::Vector3d(up, right, 1);
    double z = 0;
    for (; z < 300 && a.sdf.value(cam.position() + z * dir) < 0; z += 0.05) {
    }
    const float rendered = f.depth.at<float>(row, col);
    ASSERT_TRUE(std::isfinite(rendered));
    EXPECT_NEAR(rendered, z, 1.0) << "pixel " << col << "," << row;  // 1 mm: the 1 mm SDF's mesh
  }
}

TEST(RenderView, ProjectionAgreesWithTheRasterizer) {
  // A small sphere drawn at a known point lands where projectToPixel says.
  Renderer r(160, 120);
  Scene s;
  const Camera cam = lookAt({0, 0, 0}, {0, 0, 100}, {1, 0, 0}, 90);
  const Eigen::Vector3d p(12, -20, 100);
  s.lesion = Lesion{p, 1.5};
  ViewStyle style = tipViewStyle();
  style.headlight = false;  // no falloff: the sphere is 100 mm away
  const RenderedImage f = r.render(s, cam, style);
  const cv::Moments m = cv::moments(gray(f.color) > 10, true);
  ASSERT_GT(m.m00, 0);
  const auto px = projectToPixel(cam, 160, 120, p);
  ASSERT_TRUE(px);
  EXPECT_NEAR(m.m10 / m.m00 + 0.5, px->x(), 0.75);
  EXPECT_NEAR(m.m01 / m.m00 + 0.5, px->y(), 0.75);
  EXPECT_LT(px->y(), 60) << "+x is image up";
  EXPECT_LT(px->x(), 80) << "-y is image left";
}

TEST(RenderView, CachedAirwayFramesEqualFullFrames) {
  const Airway& a = test::realTree();
  const RenderAirway ra(a);
  Renderer r(200, 200);
  Scene s;
  s.airway = &ra;
  InstrumentShape shape;
  Eigen::Isometry3d f = Eigen::Isometry3d::Identity();
  f.linear() = rotationBetween(Eigen::Vector3d::UnitZ(), a.landmarks.tracheaAxis).matrix();
  f.translation() = a.landmarks.entry;
  shape.worldFromLink = {f};
  shape.length = {80};
  shape.diameter = {6};
  shape.part = {LinkPart::Shaft};
  s.instrument = {shape};
  Eigen::AlignedBox3d box(a.landmarks.entry);
  box.extend(a.landmarks.carina);
  box.min().array() -= 30;
  box.max().array() += 30;
  const Camera cam = frameRegion(box, {0, 1, 0}, {0, 0, 1}, 200, 200);
  const ViewStyle style = externalViewStyle();
  for (double len : {60.0, 100.0}) {
    s.instrument[0].length = {len};
    const cv::Mat full = r.render(s, cam, style).color;
    const cv::Mat cached = r.renderOverCachedAirway(s, cam, style).color;
    cv::Mat diff;
    cv::absdiff(gray(full), gray(cached), diff);
    EXPECT_LT(cv::countNonZero(diff > 6) / double(diff.total()), 0.001);
  }
}

TEST(RenderView, BadSizesAreInputErrors) {
  EXPECT_THROW(Renderer(0, 10), InputError);
  EXPECT_THROW(Renderer(10, 8193), InputError);
  EXPECT_NO_THROW(Renderer(1, 1));
}

TEST(RenderView, DistortionKeepsTheCentreAndTheCorners) {
  cv::Mat img(101, 101, CV_32F);
  for (int y = 0; y < 101; ++y)
    for (int x = 0; x < 101; ++x) img.at<float>(y, x) = float(std::hypot(x - 50, y - 50));
  Camera cam;
  cam.distortion = 0;
  cv::Mat same = applyDistortion(img, cam, true);
  EXPECT_LT(cv::norm(same, img, cv::NORM_INF), 1e-4);
  cam.distortion = 1;
  const cv::Mat barrel = applyDistortion(img, cam, false);
  EXPECT_NEAR(barrel.at<float>(50, 50), 0, 1e-3);
  EXPECT_LT(barrel.at<float>(50, 75), img.at<float>(50, 75)) << "barrel: the middle is magnified";
  EXPECT_NEAR(barrel.at<float>(0, 0), img.at<float>(0, 0), 3.0) << "the corners stay";
}

}  // namespace
}  // namespace endoguide
