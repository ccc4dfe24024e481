// Only airways are airways (issue 10): a chest CT passes every check; gas in
// soft tissue (an abdomen: bowel loops, no lungs) is refused naming what is
// missing, whatever its shape.
#include <gtest/gtest.h>

#include "model/base/error.h"
#include "model/ct/ct_airway.h"
#include "tests/unit/model_ct_util.h"

namespace endoguide {
namespace {

Branch tube(int parent, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double r) {
  Branch x;
  x.parent = parent;
  x.points = {a, b};
  x.radii = {r, r};
  return x;
}

// Gas in soft tissue: no lung anywhere.
CtVolume abdomen(CenterlineGraph gas) {
  for (std::size_t i = 0; i < gas.branches.size(); ++i) gas.branches[i].id = int(i);
  gas.linkChildren();
  SyntheticCtOptions o;
  o.spacing = 1.0;
  o.lungHu = 30;
  o.lesionRadius = 0;
  return makeSyntheticCt(gas, o).ct;
}

std::string refusal(const CtVolume& ct) {
  try {
    airwayFromCt(ct);
  } catch (const InputError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(CtPlausibility, ChestCtPassesEveryCheck) {
  const SyntheticCt& s = testing::syntheticCt08();
  CtAirwayOptions o;
  o.airway.buildSurface = false;
  const CtAirway a = airwayFromCt(s.ct, o);
  EXPECT_TRUE(a.checks.passed()) << a.checks.failure;
  EXPECT_TRUE(a.checks.trachea && a.checks.carina && a.checks.lungs);
  EXPECT_GT(a.checks.tracheaMm, 100);
  EXPECT_GT(a.checks.angleDeg, 50);
  EXPECT_LT(a.checks.angleDeg, 120);
  EXPECT_GT(std::min(a.checks.lungMl[0], a.checks.lungMl[1]), 400);
}

TEST(CtPlausibility, AGasTubeHasNoCarina) {
  CenterlineGraph g;
  g.branches = {tube(-1, {0, 0, 0}, {0, 0, -70}, 9)};
  const std::string why = refusal(abdomen(g));
  EXPECT_NE(why.find("no main carina found"), std::string::npos) << why;
  EXPECT_NE(why.find("is this a chest CT?"), std::string::npos) << why;
}

TEST(CtPlausibility, AForkOfGasWithoutLungsIsNoAirway) {
  // Shaped like a trachea and its main bronchi, but in soft tissue.
  CenterlineGraph g;
  const double s = std::sin(35 * M_PI / 180), c = std::cos(35 * M_PI / 180);
  g.branches = {
      tube(-1, {0, 0, 0}, {0, 0, -50}, 8),
      tube(0, {0, 0, -50}, Eigen::Vector3d(0, 0, -50) + 40 * Eigen::Vector3d(s, 0, -c), 5),
      tube(0, {0, 0, -50}, Eigen::Vector3d(0, 0, -50) + 40 * Eigen::Vector3d(-s, 0, -c), 5)};
  const std::string why = refusal(abdomen(g));
  EXPECT_NE(why.find("no lung parenchyma"), std::string::npos) << why;
}

TEST(CtPlausibility, ForkTooNarrowOrTooFlatIsNoCarina) {
  CenterlineGraph g;
  // Two 2 mm "bronchi" 170 deg apart: no main carina.
  g.branches = {tube(-1, {0, 0, 0}, {0, 0, -50}, 8), tube(0, {0, 0, -50}, {40, 0, -53}, 2),
                tube(0, {0, 0, -50}, {-40, 0, -53}, 2)};
  const CtVolume ct = abdomen(g);
  CtAirwayOptions o;
  o.airway.buildSurface = false;
  const std::string why = refusal(ct);
  EXPECT_NE(why.find("no main carina found"), std::string::npos) << why;
}

}  // namespace
}  // namespace endoguide
