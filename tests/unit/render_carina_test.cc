// Rotation zero (Section 3.2.3): invariances and the agreement of the two
// independent measurements. Tolerances: 1 deg for the rotation property
// (the issue's), 2 deg between the geometric and the image roll.
#include <gtest/gtest.h>

#include "model/anatomy/phantoms.h"
#include "render/carina_view.h"
#include "render/renderer.h"
#include "tests/unit/render_fixtures.h"

namespace endoguide {
namespace {

struct Rolls {
  double geometric, image;
};

Rolls measure(const Airway& a, const Eigen::Vector3d& up, double back = 30) {
  const RenderAirway ra(a);
  const int n = 256;
  Renderer r(n, n);
  Scene s;
  s.airway = &ra;
  const Camera cam = tracheaCamera(a.landmarks, back, up);
  const RenderedImage f = r.render(s, cam, tipViewStyle(), true);
  const auto geo = geometricCarinaRoll(a, cam, n, n);
  const auto img = imageCarinaRoll(f.depth);
  EXPECT_TRUE(geo && img) << a.source;
  return {geo ? geo->rollDeg : NAN, img ? img->rollDeg : NAN};
}

TEST(RenderCarina, WrapRollIsModulo180) {
  EXPECT_DOUBLE_EQ(wrapRoll(90), 90);
  EXPECT_DOUBLE_EQ(wrapRoll(-90), 90);
  EXPECT_DOUBLE_EQ(wrapRoll(100), -80);
  EXPECT_DOUBLE_EQ(wrapRoll(-350), 10);
  EXPECT_NEAR(rollToHorizontal({0, 0}, {10, 0}), 0, 1e-12);
  EXPECT_NEAR(rollToHorizontal({0, 0}, {10, -10}), -45,
              1e-12);  // rising to the right: turn the picture clockwise
}

TEST(RenderCarina, TurningTheAnatomyTurnsRotationZeroByTheSameAngle) {
  // The camera's frame is fixed in the world (it depends only on the trachea
  // axis, which the turn keeps), so rotation zero must follow the anatomy.
  const Airway& base = test::realTree();
  const Eigen::Vector3d up = defaultUp(base.landmarks.tracheaAxis);
  const Rolls r0 = measure(base, up);
  for (double g : {25.0, -40.0, 70.0}) {
    const Airway turned = test::rotatedRealTree(g);
    const Rolls rg = measure(turned, up);
    EXPECT_NEAR(wrapRoll(rg.geometric - r0.geometric - g), 0, 1.0) << "g = " << g;
    EXPECT_NEAR(wrapRoll(rg.image - r0.image - g), 0, 1.0) << "g = " << g;
  }
}

TEST(RenderCarina, GeometricAndImageRollsAgreeOnTheBuiltInAnatomies) {
  const Airway& tree = test::realTree();
  AirwayOptions o;
  o.sdfSpacing = 1.5;
  const Airway phantom = lungPhantom(o);
  for (const Airway* a : {&tree, &phantom})
    for (double upTurn : {0.0, 33.0, -61.0}) {
      const Eigen::Vector3d axis = a->landmarks.tracheaAxis;
      const Eigen::Vector3d up = Eigen::AngleAxisd(upTurn * M_PI / 180, axis) * defaultUp(axis);
      const Rolls r = measure(*a, up);
      EXPECT_LT(std::abs(wrapRoll(r.geometric - r.image)), 2.0)
          << a->source << " up turned " << upTurn;
    }
}

TEST(RenderCarina, TheRolledViewShowsTheCarinaVertical) {
  const Airway& a = test::realTree();
  const RenderAirway ra(a);
  const int n = 256;
  Renderer r(n, n);
  Scene s;
  s.airway = &ra;
  const Camera cam = tracheaCamera(a.landmarks, 30, defaultUp(a.landmarks.tracheaAxis));
  const auto geo = geometricCarinaRoll(a, cam, n, n);
  ASSERT_TRUE(geo);
  const Camera rolled = cam.rolled(geo->rollDeg);
  const auto after = imageCarinaRoll(r.render(s, rolled, tipViewStyle(), true).depth);
  ASSERT_TRUE(after);
  EXPECT_LT(std::abs(after->rollDeg), 2.0);
  EXPECT_GT(std::abs(after->centers[0].x() - after->centers[1].x()), n / 8.0) << "side by side";
}

TEST(RenderCarina, AViewFromTheTracheaTowardTheCarinaShowsTwoOpenings) {
  const Airway& a = test::realTree();
  const RenderAirway ra(a);
  Renderer r(200, 200);
  Scene s;
  s.airway = &ra;
  for (double back : {20.0, 35.0, 50.0}) {
    const Camera cam = tracheaCamera(a.landmarks, back, defaultUp(a.landmarks.tracheaAxis));
    const auto openings = imageCarinaRoll(r.render(s, cam, tipViewStyle(), true).depth);
    ASSERT_TRUE(openings) << back << " mm back";
    EXPECT_GT((openings->centers[0] - openings->centers[1]).norm(), 10) << back << " mm back";
  }
}

TEST(RenderCarina, ATubeHasNoCarina) {
  TubeParameters p;
  AirwayOptions o;
  o.sdfSpacing = 1.0;
  const Airway tube = straightTube(p, o);
  EXPECT_FALSE(geometricCarinaRoll(tube, tracheaCamera(tube.landmarks, 30, {1, 0, 0}), 64, 64));
}

}  // namespace
}  // namespace endoguide
