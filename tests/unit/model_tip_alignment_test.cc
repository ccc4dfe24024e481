// Tip alignment (Section 1.4.2): f-bar(F, f(F, t)) = t, Eq. 1.24-1.26 for an
// axial outlet, and the collision model f_coll in a tube.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <utility>

#include "model/anatomy/phantoms.h"
#include "model/instrument/endoscope_spec.h"
#include "model/instrument/tip_alignment.h"

namespace endoguide {
namespace {

constexpr double kDeg = M_PI / 180;

EndoscopeSpec gif100() {
  return readEndoscopeSpec(std::string(ENDOGUIDE_SOURCE_DIR) +
                           "/assets/endoscopes/olympus-gif-100.json");
}

double uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * double(rng() >> 11) * 0x1.0p-53;
}

Eigen::Isometry3d randomFrame(std::mt19937_64& rng) {
  Eigen::Quaterniond q(uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, -1, 1),
                       uniform(rng, -1, 1));
  Eigen::Isometry3d f = Eigen::Isometry3d::Identity();
  f.linear() = q.normalized().toRotationMatrix();
  f.translation() =
      Eigen::Vector3d(uniform(rng, -300, 300), uniform(rng, -300, 300), uniform(rng, -300, 300));
  return f;
}

TEST(ModelTipAlignment, GeometryOfTheGif100) {
  const TipGeometry g = tipGeometry(gif100());
  EXPECT_DOUBLE_EQ(g.centerFromSleeve1, 95 - 49);  // 25 + 35 + 35 - 49
  EXPECT_DOUBLE_EQ(g.sleeve2BaseFromCenter, 49 - 35);
  EXPECT_DOUBLE_EQ(g.outlet.z(), 49);  // the outlet at the tip, 49 mm from C
  // Straight tip: f-bar(F, (0, 0, 0)) is the outlet, the bent sleeve 2 is the straight one.
  const Eigen::Isometry3d f = Eigen::Isometry3d::Identity();
  EXPECT_LT((needleTip(g, f, {}) - Eigen::Vector3d(0, -3, 95)).norm(), 1e-12);
  EXPECT_LT((worldFromBentSleeve2(g, f, 0, 0).translation() - Eigen::Vector3d(0, 0, 60)).norm(),
            1e-12);
  // Bending by +90 deg swings the tip toward +x, around C.
  EXPECT_LT(
      (worldFromBentSleeve2(g, f, 0, 90) * Eigen::Vector3d(0, 0, 35) - Eigen::Vector3d(49, 0, 46))
          .norm(),
      1e-12);
}

TEST(ModelTipAlignment, DualInvertsAlignmentOverRandomFramesAndTargets) {
  std::mt19937_64 rng(42);
  TipGeometry offset = tipGeometry(gif100());
  TipGeometry tilted = offset;  // an oblique needle from an off-axis outlet
  tilted.outlet = Eigen::Vector3d(1.5, -2.5, 47);
  tilted.direction = Eigen::Vector3d(0.1, -0.05, 1).normalized();
  int solved = 0;
  for (const TipGeometry* g : {&offset, &tilted}) {
    for (int i = 0; i < 20000; ++i) {
      const Eigen::Isometry3d f = randomFrame(rng);
      // Targets around the tip, 40..90 mm from C, in every direction.
      const Eigen::Vector3d dir =
          Eigen::Vector3d(uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, -1, 1))
              .normalized();
      const Eigen::Vector3d t =
          f * (Eigen::Vector3d(0, 0, g->centerFromSleeve1) + uniform(rng, 40, 90) * dir);
      const auto n = tipAlignment(*g, f, t);
      if (!n) continue;
      ++solved;
      EXPECT_LT((needleTip(*g, f, *n) - t).norm(), 1e-9) << "target " << t.transpose();
      EXPECT_GT(n->alphaDeg, -180);
      EXPECT_LE(n->alphaDeg, 180);
      EXPECT_GE(n->dMm, 0);
    }
  }
  EXPECT_GT(solved, 30000);  // only targets behind the outlet's reach fail
}

TEST(ModelTipAlignment, AlignmentInvertsTheDualForBentTips) {
  std::mt19937_64 rng(7);
  const TipGeometry g = tipGeometry(gif100());
  for (int i = 0; i < 5000; ++i) {
    const Eigen::Isometry3d f = randomFrame(rng);
    const NeedleParameters n{uniform(rng, -179, 179), uniform(rng, 10, 150), uniform(rng, 0, 40)};
    const auto m = tipAlignment(g, f, needleTip(g, f, n));
    ASSERT_TRUE(m);
    EXPECT_NEAR(m->alphaDeg, n.alphaDeg, 1e-7);
    EXPECT_NEAR(m->betaDeg, n.betaDeg, 1e-7);
    EXPECT_NEAR(m->dMm, n.dMm, 1e-9);
  }
}

TEST(ModelTipAlignment, AxialOutletIsEquations124To126) {
  std::mt19937_64 rng(9);
  TipGeometry g = tipGeometry(gif100());
  g.outlet = Eigen::Vector3d(0, 0, 49);  // r = 49 mm, the needle along the radius
  for (int i = 0; i < 5000; ++i) {
    const Eigen::Isometry3d f = randomFrame(rng);
    const Eigen::Vector3d t =
        f * Eigen::Vector3d(uniform(rng, -60, 60), uniform(rng, -60, 60), uniform(rng, 0, 150));
    // F = F T(z l); t' = F^-1 t; t'' = t' projected into z = 0.
    const Eigen::Vector3d tp = (f * Eigen::Translation3d(0, 0, g.centerFromSleeve1)).inverse() * t;
    const Eigen::Vector3d tpp(tp.x(), tp.y(), 0);
    if (tp.norm() < 49) continue;
    const double alpha =
        std::acos(tpp.dot(Eigen::Vector3d::UnitX()) / tpp.norm()) / kDeg;                // (1.24)
    const double beta = std::acos(tp.dot(Eigen::Vector3d::UnitZ()) / tp.norm()) / kDeg;  // (1.25)
    const double d = tp.norm() - 49;                                                     // (1.26)
    const auto n = tipAlignment(g, f, t);
    ASSERT_TRUE(n);
    EXPECT_NEAR(std::abs(n->alphaDeg), alpha, 1e-7);  // Eq. 1.24 is unsigned ...
    EXPECT_EQ(n->alphaDeg >= 0, tp.y() >= 0);         // ... atan2 adds the sign
    EXPECT_NEAR(n->betaDeg, beta, 1e-7);
    EXPECT_NEAR(n->dMm, d, 1e-9);
  }
}

TEST(ModelTipAlignment, FreeModelHonoursTheBendingRangeAndNeedleLength) {
  const TipGeometry g = tipGeometry(gif100());
  const Eigen::Isometry3d f = Eigen::Isometry3d::Identity();
  ASSERT_GT(g.needleMaxMm, 10);  // the spec's needle (30 mm, Exp. 3.6)
  EXPECT_TRUE(alignFree(g, f, needleTip(g, f, {30, 80, 10})));
  EXPECT_FALSE(alignFree(g, f, needleTip(g, f, {30, 100, 10})));  // beyond +90 deg
  EXPECT_TRUE(alignFree(g, f, needleTip(g, f, {30, 40, g.needleMaxMm - 1})));
  EXPECT_FALSE(alignFree(g, f, needleTip(g, f, {30, 40, g.needleMaxMm + 5})));  // beyond the needle
}

TEST(ModelTipAlignment, WheelAngleFollowsTheCalibrationTable) {
  EndoscopeSpec s = gif100();
  s.wheelCalibration = {{0, 0}, {30, 20}, {60, 50}, {90, 90}};
  EXPECT_DOUBLE_EQ(wheelAngleForTip(s, 20), 30);
  EXPECT_DOUBLE_EQ(wheelAngleForTip(s, 35), 45);
  EXPECT_DOUBLE_EQ(wheelAngleForTip(s, 70), 75);
}

// A straight tube of radius 10 mm and the GIF-100's tip on its axis 100 mm
// down it, looking down the tube (the tip frame's z is the world's -z).
struct TubeTip {
  Airway airway;
  TipGeometry g;
  Eigen::Isometry3d f = Eigen::Isometry3d::Identity();
};

TubeTip tubeTip(double lengthMm) {
  AirwayOptions options;
  options.buildSurface = false;
  options.sdfSpacing = 0.5;
  TubeParameters tube;
  tube.radius = 10;
  tube.length = lengthMm;
  TubeTip t{straightTube(tube, options), tipGeometry(gif100())};
  t.f.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  t.f.translation() = Eigen::Vector3d(0, 0, -100);
  return t;
}

// The unit direction at azimuth a and polar angle b (deg) in the tip's frame.
Eigen::Vector3d dir(double a, double b) {
  return Eigen::Vector3d(std::sin(b * kDeg) * std::cos(a * kDeg),
                         std::sin(b * kDeg) * std::sin(a * kDeg), std::cos(b * kDeg));
}

// In a straight tube of radius R, with the scope on the axis, the tip's
// axis touches the wall when C + 49 mm at beta reaches the wall: 49 sin(beta) = R.
TEST(ModelTipAlignment, CollisionModelStopsTheTipAtTheWall) {
  const TubeTip t = tubeTip(250);
  const Airway& airway = t.airway;
  const TipGeometry& g = t.g;
  const Eigen::Isometry3d& f = t.f;
  const double expected = std::asin(10.0 / 49) / kDeg;  // 11.77 deg
  for (double margin : {0.0, 2.0}) {
    CollisionTip tip(g, airway.sdf, f, margin);
    const double want = std::asin((10.0 - margin) / 49) / kDeg;
    for (double alpha : {-170.0, -45.0, 0.0, 33.0, 90.0}) {
      EXPECT_NEAR(tip.freeBendDeg(alpha, +1), want, 1.3) << "alpha " << alpha;
      EXPECT_NEAR(tip.freeBendDeg(alpha, -1), want, 1.3);
    }
  }
  CollisionTip tip(g, airway.sdf, f, 0);
  std::mt19937_64 rng(5);
  int kept = 0, dropped = 0;
  for (int i = 0; i < 3000; ++i) {
    const NeedleParameters n{uniform(rng, -180, 180), uniform(rng, 0, 30), uniform(rng, 0, 15)};
    const Eigen::Vector3d t = needleTip(g, f, n);
    const auto c = tip.align(t);
    const auto free = alignFree(g, f, t);
    ASSERT_TRUE(free);
    if (c) {
      ++kept;
      EXPECT_EQ(c->betaDeg, free->betaDeg);  // f_coll is f_free where the tip fits
      EXPECT_LE(c->betaDeg, expected + 0.5);
    } else {
      ++dropped;
      EXPECT_GE(free->betaDeg, expected - 1.5);
    }
  }
  EXPECT_GT(kept, 0);
  EXPECT_GT(dropped, 0);
}

}  // namespace
}  // namespace endoguide

namespace endoguide {
namespace {

// A passively bent tip (pushed 8 deg toward +x by the wall) swings from
// there: targets near its own direction need no swing; the swing to the
// far side passes through the straight tip; beyond the wall nothing goes.
TEST(ModelTipAlignment, CollisionSwingStartsAtThePassiveTip) {
  const TubeTip t = tubeTip(TubeParameters{}.length);
  const Airway& airway = t.airway;
  const TipGeometry& g = t.g;
  const Eigen::Isometry3d& f = t.f;
  const Eigen::Vector3d bent(std::sin(8 * kDeg), 0, std::cos(8 * kDeg));
  CollisionTip tip(g, airway.sdf, f, 0, bent);
  EXPECT_TRUE(tip.swingFree(dir(0, 8)));    // no swing at all
  EXPECT_TRUE(tip.swingFree(dir(180, 6)));  // across the straight tip to the other side
  EXPECT_TRUE(tip.swingFree(dir(90, 9)));   // sideways
  EXPECT_FALSE(tip.swingFree(dir(0, 14)));  // 49 sin(14) > 10: through the wall
  EXPECT_FALSE(tip.swingFree(dir(180, 14)));
  // The same targets through align(): f_coll accepts them iff the swing is free.
  EXPECT_TRUE(tip.align(needleTip(g, f, {0, 8, 10})));
  EXPECT_FALSE(tip.align(needleTip(g, f, {0, 15, 10})));
  // A passive tip already through the wall reaches nothing.
  CollisionTip stuck(g, airway.sdf, f, 0, dir(0, 20));
  EXPECT_FALSE(stuck.align(needleTip(g, f, {0, 20, 10})));
  EXPECT_FALSE(stuck.align(needleTip(g, f, {0, 0, 10})));
}

// swingFree checks the passive direction once per CollisionTip (issue 17): one
// tip asked for many swings answers as a fresh tip asked for each alone, with
// the passive direction inside or through the wall.
TEST(ModelTipAlignment, SwingsOfOneTipEqualFreshTipsSwings) {
  const TubeTip t = tubeTip(TubeParameters{}.length);
  const Airway& airway = t.airway;
  const TipGeometry& g = t.g;
  const Eigen::Isometry3d& f = t.f;
  std::mt19937_64 rng(17);
  int free = 0, blocked = 0;
  for (double passiveBeta : {0.0, 8.0, 20.0}) {  // 20 deg: the passive tip is through the wall
    CollisionTip shared(g, airway.sdf, f, 0, dir(30, passiveBeta));
    for (int i = 0; i < 300; ++i) {
      const Eigen::Vector3d d = dir(uniform(rng, -180, 180), uniform(rng, 0, 25));
      const bool fresh = CollisionTip(g, airway.sdf, f, 0, dir(30, passiveBeta)).swingFree(d);
      EXPECT_EQ(shared.swingFree(d), fresh) << "passive " << passiveBeta << ", swing " << i;
      (fresh ? free : blocked) += 1;
      if (passiveBeta == 20.0) EXPECT_FALSE(fresh);
    }
  }
  EXPECT_GT(free, 0);
  EXPECT_GT(blocked, 0);
}

// f_coll's swing in the order the text gives it (issue 17: swingFree now
// looks at the target's end first): every step from the passive direction,
// every point of the bending part and of sleeve 2, as the code had it, gives
// the same answer for random swings, with and without a wall margin.
bool swingFreeInOrder(const TipGeometry& g, const SdfGrid& sdf, const Eigen::Isometry3d& f,
                      double margin, const Eigen::Vector3d& passive, const Eigen::Vector3d& to) {
  auto insideAlong = [&](const Eigen::Vector3d& d) {
    const Eigen::Vector3d c(0, 0, g.centerFromSleeve1);
    const Eigen::Vector3d top1 = f * Eigen::Vector3d(0, 0, g.sleeve1Length);
    const Eigen::Vector3d base2 = f * (c + g.sleeve2BaseFromCenter * d);
    const Eigen::Vector3d tip = f * (c + (g.sleeve2BaseFromCenter + g.sleeve2Length) * d);
    const double spacing = std::max(0.5, std::min(2.0, sdf.spacing));
    for (const auto& [a, b] : {std::pair{top1, base2}, std::pair{base2, tip}}) {
      const int n = int(std::ceil((b - a).norm() / spacing));
      for (int i = 0; i <= n; ++i)
        if (sdf.value(a + (b - a) * (double(i) / std::max(n, 1))) > -margin) return false;
    }
    return true;
  };
  const Eigen::Vector3d from = passive.normalized(), u = to.normalized();
  const double angle = std::acos(std::clamp(from.dot(u), -1.0, 1.0));
  Eigen::Vector3d axis = from.cross(u);
  if (axis.norm() < 1e-12) axis = from.unitOrthogonal();
  axis.normalize();
  const int n = std::max(1, int(std::ceil(angle / kDeg)));
  if (!insideAlong(from)) return false;
  for (int i = 1; i <= n; ++i)
    if (!insideAlong(Eigen::AngleAxisd(angle * i / n, axis) * from)) return false;
  return true;
}

TEST(ModelTipAlignment, SwingFreeIsEveryStepInOrder) {
  const TubeTip t = tubeTip(TubeParameters{}.length);
  std::mt19937_64 rng(23);
  int free = 0, blocked = 0;
  for (double margin : {0.0, 1.5})
    for (double passiveBeta : {0.0, 8.0, 12.0}) {
      CollisionTip tip(t.g, t.airway.sdf, t.f, margin, dir(-40, passiveBeta));
      for (int i = 0; i < 200; ++i) {
        const Eigen::Vector3d d = dir(uniform(rng, -180, 180), uniform(rng, 0, 25));
        const bool want =
            swingFreeInOrder(t.g, t.airway.sdf, t.f, margin, dir(-40, passiveBeta), d);
        EXPECT_EQ(tip.swingFree(d), want) << margin << " " << passiveBeta << " " << i;
        (want ? free : blocked) += 1;
      }
    }
  EXPECT_GT(free, 100);
  EXPECT_GT(blocked, 100);
}

}  // namespace
}  // namespace endoguide
