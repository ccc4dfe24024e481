// Where a needle goes: the clock hour against the sheet's sign conventions
// (alpha + = clockwise as the operator sees it, beta + = toward the image
// top), the puncture against the tube's analytic wall, and the target's
// size against the ellipsoid it was sampled from.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <vector>

#include "model/anatomy/phantoms.h"
#include "model/base/asset_dir.h"
#include "model/instrument/endoscope_spec.h"
#include "planning/needle_site.h"
#include "planning/target.h"

namespace endoguide {
namespace {

// Wide enough for the GIF-100's bent tip (its outlet swings ~46 mm aside at 70 deg).
constexpr double kTubeRadius = 60;

struct TubeCase {
  Airway airway;
  AirwayLabels labels;
  TipGeometry tip;
  Eigen::Isometry3d worldFromSleeve1 = Eigen::Isometry3d::Identity();
};

// GIF-100 straight down the middle of a 120 mm tube along -z, its sleeve-1
// frame 150 mm deep, its x axis turned 0.4 rad about the tube axis.
const TubeCase& tubeCase() {
  static const TubeCase c = [] {
    TubeCase t;
    AirwayOptions o;
    o.sdfSpacing = 1.0;
    o.buildSurface = false;
    o.referenceAboveCarinaMm = 0;
    TubeParameters tp;
    tp.radius = kTubeRadius;
    tp.length = 400;
    t.airway = straightTube(tp, o);
    t.labels = labelAirway(t.airway.centerline);
    t.tip = tipGeometry(readEndoscopeSpec(assetPath("endoscopes/olympus-gif-100.json")));
    t.worldFromSleeve1.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).matrix() *
                                  Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()).matrix();
    t.worldFromSleeve1.translation() = Eigen::Vector3d(0, 0, -150);
    return t;
  }();
  return c;
}

NeedleSite siteFor(double alphaFromZeroDeg, double betaDeg, double rollZeroDeg) {
  const TubeCase& c = tubeCase();
  return needleSite(c.airway, c.labels, c.tip, c.worldFromSleeve1,
                    {rollZeroDeg + alphaFromZeroDeg, betaDeg, 15}, rollZeroDeg, {}, {});
}

TEST(NeedleSite, ClockHourFollowsTheSheetsConventions) {
  for (double rollZero : {0.0, 37.0, -120.0}) {
    SCOPED_TRACE(rollZero);
    // Tip up at rotation zero: the needle goes to the image top.
    EXPECT_EQ(clockText(siteFor(0, 60, rollZero).clockHour), "12 o'clock");
    // Each 30 deg clockwise (as the operator sees it) is one hour later (the
    // outlet sits off the camera's axis: the hours are offset, not stretched).
    const NeedleSite zero = siteFor(0, 60, rollZero);
    ASSERT_TRUE(zero.clockHour);
    for (int h = 1; h < 12; ++h) {
      const NeedleSite s = siteFor(30 * h, 60, rollZero);
      ASSERT_TRUE(s.clockHour);
      EXPECT_NEAR(std::fmod(*s.clockHour - *zero.clockHour + 24, 12), h, 0.05)
          << "alpha " << 30 * h;
      EXPECT_EQ(clockText(s.clockHour), std::to_string(h) + " o'clock");
    }
    // Tip down is 6 o'clock.
    EXPECT_EQ(clockText(siteFor(0, -60, rollZero).clockHour), "6 o'clock");
  }
}

TEST(NeedleSite, PunctureLiesOnTheTubesWall) {
  for (double alpha : {0.0, 45.0, 170.0}) {
    const NeedleSite s = siteFor(alpha, 80, 0);
    ASSERT_TRUE(s.reachesWall);
    EXPECT_NEAR(std::hypot(s.puncture.x(), s.puncture.y()), kTubeRadius, 0.2);
    EXPECT_GT(s.wallAngleDeg, 0);
    EXPECT_LE(s.wallAngleDeg, 90);
    EXPECT_EQ(s.airway, "trachea");
    EXPECT_NEAR(s.needleBeyondWallMm, 15 - s.outletToWallMm, 1e-9);
  }
}

TEST(NeedleSite, StraightNeedleInAWideTubeStaysInTheLumen) {
  EXPECT_FALSE(siteFor(0, 0, 0).reachesWall);
}

TEST(TargetMetrics, TheEllipsoidItWasSampledFrom) {
  TargetEllipsoid e;
  e.center = Eigen::Vector3d(3, -4, 20);
  e.semiAxes = Eigen::Vector3d(10, 4, 3);
  e.axes = Eigen::AngleAxisd(0.7, Eigen::Vector3d(0, 0, 1)).matrix();  // turned in the axial plane
  e.points = 20000;
  const TargetMetrics m = targetMetrics(sampleEllipsoid(e));
  EXPECT_NEAR((m.centre - e.center).norm(), 0, 0.1);
  EXPECT_NEAR(m.diametersMm.x(), 20, 0.4);
  EXPECT_NEAR(m.diametersMm.y(), 8, 0.2);
  EXPECT_NEAR(m.diametersMm.z(), 6, 0.15);
  EXPECT_NEAR(m.volumeMl, 4.0 / 3.0 * M_PI * 10 * 4 * 3 / 1000, 0.01);
  EXPECT_NEAR(m.shortAxisMm, 8, 0.2);  // the axial section is 20 x 8 mm
}

}  // namespace
}  // namespace endoguide

namespace endoguide {
namespace {

// A direction in a bronchus' cross-section at angle theta from the first
// in-plane axis (the patient axis most across it) toward the second.
Eigen::Vector3d inPlane(const Eigen::Vector3d& axis, const Eigen::Vector3d& e1,
                        const Eigen::Vector3d& e2, double theta) {
  const Eigen::Vector3d a = axis.normalized();
  const Eigen::Vector3d u1 = (e1 - e1.dot(a) * a).normalized();
  Eigen::Vector3d u2 = e2 - e2.dot(a) * a;
  u2 = (u2 - u2.dot(u1) * u1).normalized();
  return std::cos(theta) * u1 + std::sin(theta) * u2;
}

int parts(const std::string& wall) {
  return 1 + int(std::count(wall.begin(), wall.end(), '-'));
}

std::string opposite(const std::string& w) {
  static const std::vector<std::pair<std::string, std::string>> pairs = {{"anterior", "posterior"},
                                                                         {"medial", "lateral"},
                                                                         {"superior", "inferior"},
                                                                         {"left", "right"}};
  std::string out;
  std::size_t at = 0;
  while (at <= w.size()) {
    const std::size_t dash = std::min(w.find('-', at), w.size());
    std::string word = w.substr(at, dash - at);
    for (const auto& [a, b] : pairs) word = word == a ? b : word == b ? a : word;
    out += (out.empty() ? "" : "-") + word;
    at = dash + 1;
  }
  return out;
}

// Around an RMB-like bronchus (right, down, a little back) the 360 degrees
// of the cross-section fall into eight 45-degree sectors: one wall within
// 22.5 degrees of an in-plane axis, two beyond; the opposite direction names the
// opposite wall; the radial direction's length does not matter.
TEST(NeedleSiteWall, EightSectorsInTheCrossSection) {
  const Eigen::Vector3d rmb = Eigen::Vector3d(-0.6, 0.2, -0.77).normalized();
  for (int deg = 0; deg < 360; ++deg) {
    if (std::abs(std::remainder(deg - 22.5, 45.0)) < 0.6) continue;  // the sector borders
    const double th = deg * M_PI / 180;
    const Eigen::Vector3d r = inPlane(rmb, Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX(), th);
    const std::string w = wallName(r, rmb, false, false);
    const double off = std::abs(std::remainder(double(deg), 90.0));  // from the nearest axis
    SCOPED_TRACE(std::to_string(deg) + " " + w);
    EXPECT_EQ(parts(w), off < 22.5 ? 1 : 2);
    EXPECT_EQ(wallName(-r, rmb, false, false), opposite(w));
    EXPECT_EQ(wallName(3.0 * r, -rmb, false, false), w);  // the axis' sense does not matter
  }
}

// The case that read "posterior": from the RMB (right of the midline) toward
// the subcarinal space, medial and posterior alike in the bronchus' own
// cross-section, while in patient axes the medial part mostly lies along the bronchus.
TEST(NeedleSiteWall, RmbIntoTheSubcarinalSpaceIsMedialPosterior) {
  const Eigen::Vector3d rmb = Eigen::Vector3d(-0.6, 0.2, -0.77).normalized();
  const Eigen::Vector3d r =
      inPlane(rmb, Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX(), 40 * M_PI / 180);
  const std::string w = wallName(r, rmb, false, false);
  EXPECT_EQ(w, "posterior-medial");
  EXPECT_EQ(
      wallName(inPlane(rmb, Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX(), 50 * M_PI / 180),
               rmb, false, false),
      "medial-posterior");
  // Left of the midline +x is lateral; in the trachea it is "left".
  EXPECT_EQ(wallName(r, rmb, false, true), "posterior-lateral");
  const Eigen::Vector3d down = -Eigen::Vector3d::UnitZ();
  EXPECT_EQ(wallName(Eigen::Vector3d(1, 1, 0).normalized(), down, true, false), "posterior-left");
  EXPECT_EQ(wallName(Eigen::Vector3d(1, 0.3, 0).normalized(), down, true, false), "left");
}

}  // namespace
}  // namespace endoguide
