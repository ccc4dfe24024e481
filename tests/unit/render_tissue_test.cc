// The wet look (issue 13): statistics of the pictures, never pixels.
// Tolerances are for llvmpipe and the coarse 1 mm test anatomy.
#include <gtest/gtest.h>

#include <complex>
#include <opencv2/imgproc.hpp>

#include "model/base/asset_dir.h"
#include "model/scenario/scenario.h"
#include "render/cartilage_rings.h"
#include "render/renderer.h"
#include "tests/unit/render_fixtures.h"

namespace endoguide {
namespace {

cv::Mat gray(const cv::Mat& bgr) {
  cv::Mat g;
  cv::cvtColor(bgr, g, cv::COLOR_BGR2GRAY);
  return g;
}

// On the trachea's axis `fromEntry` mm below the entry, looking along `dir` (image up `up`).
Camera tracheaPose(const Airway& a, double fromEntry, const Eigen::Vector3d& dir,
                   const Eigen::Vector3d& up) {
  const Branch& t = a.centerline.branches[0];
  Camera c;
  c.fovDeg = 120;
  const Eigen::Vector3d z = dir.normalized(), x = (up - up.dot(z) * z).normalized();
  c.worldFromCamera.linear() << x, z.cross(x), z;
  c.worldFromCamera.translation() = t.points.front() + fromEntry * t.direction();
  return c;
}

TEST(RenderTissue, WallFacingTheCameraHasASmallBrightHighlightAtItsFoot) {
  const Airway& a = test::realTree();
  const RenderAirway ra(a);
  Renderer r(256, 256);
  Scene s;
  s.airway = &ra;
  const Eigen::Vector3d axis = a.centerline.branches[0].direction();
  const Eigen::Vector3d back = (Eigen::Vector3d::UnitY() - axis.y() * axis).normalized();
  // Sideways at the posterior (membranous, ring-free) wall of the trachea's middle.
  const Camera cam = tracheaPose(a, 50, back, axis);
  for (const bool wet : {true, false}) {
    const cv::Mat g = gray(r.render(s, cam, wet ? tipViewStyle() : plainTipViewStyle()).color);
    double maxGrey = 0;
    cv::minMaxLoc(g, nullptr, &maxGrey);
    const cv::Mat bright = g >= 235;
    const double fraction = cv::countNonZero(bright) / double(g.total());
    if (!wet) {
      EXPECT_EQ(fraction, 0) << "the plain look has no highlight";
      continue;
    }
    EXPECT_GT(fraction, 0.0005) << "no highlight (max grey " << maxGrey << ")";
    // Small: from the tube's axis the wall faces the camera along a whole
    // circumference, so the highlight is a thin band across the picture.
    EXPECT_LT(fraction, 0.12) << "the highlight should be small";
    const cv::Moments m = cv::moments(bright, true);
    ASSERT_GT(m.m00, 0);
    // The wall's foot (normal toward the camera) is the image centre.
    EXPECT_NEAR(m.m10 / m.m00, 128, 32);
    EXPECT_NEAR(m.m01 / m.m00, 128, 32);
  }
}

// Strongest period (mm) of the trachea wall's brightness along the view
// axis, searched in [1.5, 12] mm, and its power over the mean power there.
double ringPeriod(const RenderedImage& f, double* prominence) {
  const double z0 = 6, z1 = 54, bin = 0.2;  // mm along the view axis
  const int n = int((z1 - z0) / bin);
  std::vector<double> sum(n, 0), count(n, 0);
  const cv::Mat g = gray(f.color);
  for (int y = 0; y < g.rows; ++y)
    for (int x = 0; x < g.cols; ++x) {
      const float z = f.depth.at<float>(y, x);
      const int k = int((z - z0) / bin);
      if (std::isfinite(z) && k >= 0 && k < n) sum[k] += g.at<uchar>(y, x), count[k] += 1;
    }
  std::vector<double> v(n);
  for (int k = 0; k < n; ++k) v[k] = count[k] > 0 ? sum[k] / count[k] : 0;
  // Detrend (the headlight's falloff): minus a 12 mm running mean.
  std::vector<double> d(n);
  const int h = int(6 / bin);
  for (int k = 0; k < n; ++k) {
    double m = 0;
    int c = 0;
    for (int j = std::max(0, k - h); j <= std::min(n - 1, k + h); ++j) m += v[j], ++c;
    d[k] = v[k] - m / c;
  }
  double best = 0, bestPeriod = 0, total = 0;
  int terms = 0;
  for (double period = 1.5; period <= 12; period += 0.05) {
    std::complex<double> acc = 0;
    for (int k = 0; k < n; ++k) acc += d[k] * std::polar(1.0, -2 * M_PI * (k * bin) / period);
    const double p = std::norm(acc);
    total += p, ++terms;
    if (p > best) best = p, bestPeriod = period;
  }
  *prominence = best / (total / terms);
  return bestPeriod;
}

TEST(RenderTissue, TracheaRingsHaveTheSetPeriod) {
  const Airway& a = test::realTree();
  const RenderAirway ra(a);
  Renderer r(256, 256);
  Scene s;
  s.airway = &ra;
  const Eigen::Vector3d axis = a.centerline.branches[0].direction();
  const Camera cam = tracheaPose(a, 10, axis, defaultUp(axis));
  for (const double period : {4.0, 6.0}) {
    ViewStyle style = tipViewStyle();
    style.ringPeriodMm = period;
    double prominence = 0;
    const double found = ringPeriod(r.render(s, cam, style, true), &prominence);
    EXPECT_NEAR(found, period, 0.1 * period);
    EXPECT_GT(prominence, 5) << "no clear ring pattern";
  }
  double plainProminence = 0;
  const double plainPeriod =
      ringPeriod(r.render(s, cam, plainTipViewStyle(), true), &plainProminence);
  EXPECT_TRUE(std::abs(plainPeriod - 4) > 0.4 || plainProminence < 5)
      << "the plain look has no rings";
}

// Tip views are anti-aliased by FXAA (render/scene.cc says why not MSAA):
// it blends across edges, so the picture's total variation drops, and it
// leaves pixels in flat regions (a 3x3 grey range under 10 levels, below
// the filter's contrast threshold of 0.05) bit for bit alone.
TEST(RenderTissue, FxaaSmoothsEdgesAndLeavesFlatWallsAlone) {
  const Airway& a = test::realTree();
  const RenderAirway ra(a);
  Renderer r(256, 256);
  Scene s;
  s.airway = &ra;
  const Eigen::Vector3d axis = a.centerline.branches[0].direction();
  const Camera cam = tracheaPose(a, 10, axis, defaultUp(axis));
  ViewStyle off = tipViewStyle();
  ASSERT_TRUE(off.fxaa);
  off.fxaa = false;
  const cv::Mat with = r.render(s, cam, tipViewStyle()).color,
                without = r.render(s, cam, off).color;
  auto variation = [](const cv::Mat& bgr) {
    cv::Mat g = gray(bgr), dx, dy;
    cv::absdiff(g.colRange(1, g.cols), g.colRange(0, g.cols - 1), dx);
    cv::absdiff(g.rowRange(1, g.rows), g.rowRange(0, g.rows - 1), dy);
    return cv::sum(dx)[0] + cv::sum(dy)[0];
  };
  EXPECT_LT(variation(with), 0.97 * variation(without));
  cv::Mat diff, changed;
  cv::absdiff(with, without, diff);
  cv::cvtColor(diff, changed, cv::COLOR_BGR2GRAY);
  const double fraction = cv::countNonZero(changed) / double(changed.total());
  EXPECT_GT(fraction, 0.001) << "FXAA changed nothing";
  EXPECT_LT(fraction, 0.5) << "FXAA should touch edges only";
  const cv::Mat g = gray(without);
  cv::Mat lo, hi;
  cv::erode(g, lo, cv::Mat::ones(3, 3, CV_8U));
  cv::dilate(g, hi, cv::Mat::ones(3, 3, CV_8U));
  const cv::Mat flat = (hi - lo) < 10;
  ASSERT_GT(cv::countNonZero(flat), int(g.total() / 10));
  cv::Mat flatChanged;
  cv::bitwise_and(changed > 0, flat, flatChanged);
  EXPECT_EQ(cv::countNonZero(flatChanged), 0);
}

TEST(RenderTissue, RingsOnlyInTheTracheaAndMainBronchiAndOpenPosteriorly) {
  const Airway& a = test::realTree();
  const RenderAirway ra(a);
  const std::vector<Eigen::Vector4f> c =
      cartilageRingCoordinates(a.surface, ra.cells(), a.centerline);
  ASSERT_EQ(c.size(), a.surface.vertices.size());
  const Branch& t = a.centerline.branches[0];
  const Eigen::Vector3d axis = t.direction();
  const Eigen::Vector3d back = (Eigen::Vector3d::UnitY() - axis.y() * axis).normalized();
  std::vector<const Branch*> ringed;  // the trachea and the main bronchi
  for (const Branch& b : a.centerline.branches)
    if (b.generation <= 1) ringed.push_back(&b);
  auto farFromRinged = [&](const Eigen::Vector3d& p) {  // > 20 mm from their centerlines
    for (const Branch* b : ringed)
      for (std::size_t i = 0; i + 1 < b->points.size(); ++i) {
        const Eigen::Vector3d a0 = b->points[i], ab = b->points[i + 1] - a0;
        const double t = std::clamp((p - a0).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
        if ((p - a0 - t * ab).norm() < 20) return false;
      }
    return true;
  };
  int anterior = 0, anteriorRinged = 0, posterior = 0, posteriorRinged = 0, deep = 0,
      deepRinged = 0;
  for (std::size_t v = 0; v < c.size(); ++v) {
    const Eigen::Vector3d p = a.surface.vertices[v].cast<double>();
    double dist = 0;
    const int b = a.centerline.nearestBranch(p, &dist);
    const double w = c[v].head<3>().norm();
    if (a.centerline.branches[b].generation >= 3 && farFromRinged(p)) ++deep, deepRinged += w > 0;
    if (b != 0) continue;
    const double along = (p - t.points.front()).dot(axis);
    if (along < 20 || along > t.length() - 20) continue;  // clear of the entry and the carina
    Eigen::Vector3d radial = p - t.points.front() - along * axis;
    const double c2 = radial.normalized().dot(back);
    if (c2 < -0.5) ++anterior, anteriorRinged += w > 0.99;
    if (c2 > 0.9) ++posterior, posteriorRinged += w > 0.01;
    if (w > 0) EXPECT_NEAR(c[v].w(), along, 2.0) << "arc length along the trachea";
  }
  ASSERT_GT(anterior, 100);
  ASSERT_GT(posterior, 20);
  EXPECT_EQ(anteriorRinged, anterior);
  EXPECT_EQ(posteriorRinged, 0);
  ASSERT_GT(deep, 1000);
  EXPECT_EQ(deepRinged, 0);
}

// A centerline extracted from a mesh wobbles (~0.2 mm every 1 mm step):
// the rings' arc length must still follow the trachea's axis smoothly, or
// the rings come out jagged (the mesh fly-through). Along every edge of the
// trachea's wall the arc length changes as the edge's extent along the
// axis, and it is the distance along the axis, up to one offset.
TEST(RenderTissue, RingArcLengthIsSmoothOnAMeshsWobblyCenterline) {
  AirwayOptions o;
  const Airway a = loadAnatomyFile(assetPath("anatomies/schmidt2004-gen3-lumen.ply"), o);
  const RenderAirway ra(a);
  const std::vector<Eigen::Vector4f> c =
      cartilageRingCoordinates(a.surface, ra.cells(), a.centerline);
  const Branch& t = a.centerline.branches[0];
  ASSERT_GT(t.points.size(), 20u) << "an extracted centerline has many points";
  const Eigen::Vector3d start = t.points.front(), axis = t.direction();
  auto inside = [&](int v) {
    const double along = (a.surface.vertices[v].cast<double>() - start).dot(axis);
    return c[v].head<3>().norm() > 0 && along > 15 && along < t.length() - 15;
  };
  std::vector<double> offsets;
  double worst = 0;
  int edges = 0;
  for (const Eigen::Vector3i& tri : a.surface.triangles)
    for (int e = 0; e < 3; ++e) {
      const int u = tri[e], v = tri[(e + 1) % 3];
      if (!inside(u) || !inside(v)) continue;
      const double du = (a.surface.vertices[v] - a.surface.vertices[u]).cast<double>().dot(axis);
      worst = std::max(worst, std::abs(double(c[v].w() - c[u].w()) - du));
      ++edges;
      offsets.push_back(c[u].w() - (a.surface.vertices[u].cast<double>() - start).dot(axis));
    }
  ASSERT_GT(edges, 3000);
  EXPECT_LT(worst, 0.15) << "mm of arc length off along one edge";
  std::sort(offsets.begin(), offsets.end());
  EXPECT_LT(offsets[offsets.size() * 999 / 1000] - offsets[offsets.size() / 1000], 0.6)
      << "mm spread of arc length minus the distance along the axis";
}

}  // namespace
}  // namespace endoguide
