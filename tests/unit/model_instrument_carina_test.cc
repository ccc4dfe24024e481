// The carina touch depth (Eq. 3.1's rl): the first depth at which the tip's
// flat face meets the wall at the carina ridge, in a phantom whose ridge is
// known analytically and for the GIF-100 in the lung phantom; the world-fixed
// start pose; and the scenario reader's instrument keys.
#include <gtest/gtest.h>

#include <sstream>

#include "model/anatomy/branch_table.h"
#include "model/anatomy/phantoms.h"
#include "model/base/error.h"
#include "model/instrument/instrument_model.h"
#include "model/scenario/instrument_scenario.h"
#include "tests/unit/model_test_util.h"

namespace endoguide {
namespace {

const Airway& lung() {
  static const Airway a = [] {
    AirwayOptions o;
    o.sdfSpacing = 2.0;
    o.buildSurface = false;
    return lungPhantom(o);
  }();
  return a;
}

EndoscopeSpec spec(const std::string& name) {
  return readEndoscopeSpec(std::string(ENDOGUIDE_SOURCE_DIR) + "/assets/endoscopes/" + name);
}

// A trachea (radius R) down -z to the carina node C, two main bronchi
// (radius rb) leaving C at +-theta from the axis in the xz-plane. A flat
// face of radius rho centred on the axis, coming down, first meets the
// crease between the bronchi at x = 0, |y| = rho, s = sqrt(rb^2 - rho^2) /
// sin(theta) below C (the crease rises away from its saddle at y = 0, so
// the face's rim meets it first), as long as the trachea's end cap does not
// cover that point (s^2 + rho^2 > R^2).
struct YPhantom {
  double R = 9, rb = 7, thetaDeg = 40, carinaZ = -100;
  double contactBelow(double rho) const {
    return std::sqrt(rb * rb - rho * rho) / std::sin(thetaDeg * M_PI / 180);
  }
  Airway build(const testing::TempDir& dir) const {
    const double t = thetaDeg * M_PI / 180, l = 60;
    std::ostringstream f;
    f << "id,parent,radius_mm,x1,y1,z1,x2,y2,z2\n"
      << "0,-1," << R << ",0,0,0,0,0," << carinaZ << "\n"
      << "1,0," << rb << ",0,0," << carinaZ << "," << l * std::sin(t) << ",0,"
      << carinaZ - l * std::cos(t) << "\n"
      << "2,0," << rb << ",0,0," << carinaZ << "," << -l * std::sin(t) << ",0,"
      << carinaZ - l * std::cos(t) << "\n";
    const std::string path = dir.file("y.csv", f.str());
    AirwayOptions o;
    o.sdfSpacing = 0.5;
    o.buildSurface = false;
    o.entry = Eigen::Vector3d(0, 0, -2);  // inside the trachea, no extension above it
    return airwayFromCenterline(readBranchTable(path), path, o);
  }
};

TEST(CarinaTouch, FaceMeetsAnAnalyticRidge) {
  testing::TempDir dir;
  const YPhantom y;
  const Airway a = y.build(dir);
  const EndoscopeSpec thin = spec("thin-bronchoscope-5mm.json");
  const double rho = thin.bendingDiameter / 2, s = y.contactBelow(rho);
  ASSERT_GT(s * s + rho * rho, y.R * y.R);  // the contact is on the crease, not the cap
  const StartPose start = defaultStartPose(a);
  const double top = start.worldFromStart.translation().z();
  const double analytic = top - (y.carinaZ - s);  // straight down the axis
  const CarinaTouch t = carinaTouchDepth(a, thin, ModelParams{}, start);
  EXPECT_FALSE(t.stuck);
  EXPECT_FALSE(t.passed);
  // The first grid depth within the tolerance, the grid and the SDF's trilinear error.
  EXPECT_GE(t.depthMm, analytic - kCarinaTouchToleranceMm - kCarinaTouchStepMm - 0.25);
  EXPECT_LE(t.depthMm, analytic + 0.25);
  EXPECT_LE(t.faceToWallMm, kCarinaTouchToleranceMm);
  // The contact: on the crease at the face's rim, |y| = rho.
  EXPECT_NEAR(std::abs(t.contact.y()), rho, 1.0);
  EXPECT_NEAR(t.contact.x(), 0, 1.0);
  EXPECT_NEAR(t.contact.z(), y.carinaZ - s, 1.0);
  // A rounded tip (a sphere of d/2 at the end) would have stopped d/2 short.
  EXPECT_GT(t.depthMm, analytic - rho);
}

TEST(CarinaTouch, Gif100InLungPhantom) {
  const Airway& a = lung();
  const StartPose start = defaultStartPose(a);
  const EndoscopeSpec gif = spec("olympus-gif-100.json");
  const CarinaTouch t = carinaTouchDepth(a, gif, ModelParams{}, start);
  const double straight = (a.landmarks.carinaRidge - a.landmarks.entry).norm();
  EXPECT_FALSE(t.stuck);
  EXPECT_LE(t.depthMm, straight + 1);
  EXPECT_GT(t.depthMm, straight - 25);
  EXPECT_NEAR(t.tipToRidgeMm,
              (t.shape.worldFromTip().translation() - a.landmarks.carinaRidge).norm(), 1e-9);
  if (!t.passed) {
    EXPECT_LE(t.faceToWallMm, kCarinaTouchToleranceMm);
    EXPECT_LE((t.contact - a.landmarks.carinaRidge).norm(), 11 + kCarinaTouchToleranceMm);
    // One step less: the face is still farther than the tolerance (or not at the ridge).
    const SimulationResult before =
        simulate(a, gif, ModelParams{}, t.depthMm - kCarinaTouchStepMm, start);
    ASSERT_FALSE(before.stuck);
    Eigen::Vector3d contact;
    const double clearance = faceToWall(a.sdf, before.shapes[0], &contact);
    EXPECT_TRUE(clearance > kCarinaTouchToleranceMm ||
                (contact - a.landmarks.carinaRidge).norm() > 11 + kCarinaTouchToleranceMm);
  }
}

TEST(StartPose, WorldFixedAnteriorAxis) {
  const Airway& a = lung();
  const StartPose s = defaultStartPose(a);
  const Eigen::Matrix3d R = s.worldFromStart.linear();
  const Eigen::Vector3d z = a.landmarks.tracheaAxis.normalized();
  EXPECT_TRUE(R.col(2).isApprox(z, 1e-12));
  EXPECT_NEAR(R.col(0).dot(z), 0, 1e-12);
  // x is LPS -y (anterior) with its trachea-axis part removed.
  const Eigen::Vector3d anterior = (-Eigen::Vector3d::UnitY() + z * z.y()).normalized();
  EXPECT_TRUE(R.col(0).isApprox(anterior, 1e-12));
  EXPECT_NEAR(R.determinant(), 1, 1e-12);
}

TEST(InstrumentScenario, ReadsKeysAndNamesBadFields) {
  testing::TempDir dir;
  const std::string spec =
      std::string(ENDOGUIDE_SOURCE_DIR) + "/assets/endoscopes/olympus-gif-100.json";
  auto scenario = [&](const std::string& extra) {
    return readScenario(dir.file("s.json", R"({"anatomy": {"phantom": "lung"}, "endoscope": ")" +
                                               spec + "\"" + extra + "}"));
  };
  const InstrumentScenario s = readInstrumentScenario(
      scenario(
          R"(, "route": {"branch": 736, "margin_mm": 4}, "model": {"method": "exact", "p": 3, "v": 2},
                 "insertion": {"depth_mm": 250})"),
      lung());
  EXPECT_EQ(s.params.method, ModelMethod::Exact);
  EXPECT_EQ(s.params.p, 3);
  EXPECT_EQ(s.params.v, 2);
  ASSERT_TRUE(s.tube.has_value());
  EXPECT_DOUBLE_EQ(s.tube->margin(), 4);
  EXPECT_DOUBLE_EQ(*s.depthMm, 250);
  EXPECT_TRUE(s.start.worldFromStart.translation().isApprox(lung().landmarks.entry));
  auto errorOf = [&](const std::string& extra) -> std::string {
    try {
      readInstrumentScenario(scenario(extra), lung());
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(errorOf(R"(, "model": {"p": 0})").find("model.p"), std::string::npos);
  EXPECT_NE(errorOf(R"(, "model": {"k": 9})").find("model.k"), std::string::npos);
  EXPECT_NE(errorOf(R"(, "model": {"method": "fast"})").find("model.method"), std::string::npos);
  EXPECT_NE(errorOf(R"(, "route": 99999)").find("route"), std::string::npos);
  EXPECT_NE(errorOf(R"(, "start": {"position_mm": [0, 0, 0]})").find("start.position_mm"),
            std::string::npos);
  EXPECT_NE(errorOf(R"(, "insertion": {"depth_mm": 1500})").find("insertion.depth_mm"),
            std::string::npos);
}

// Every form of "route" builds the junction tube (issue 11): the same
// membership as BoundingTube(graph, route, margin) around the left main
// bronchus's end, where it differs from the round tube (sibling branch 2).
TEST(InstrumentScenario, RouteIsTheJunctionTube) {
  testing::TempDir dir;
  const std::string spec =
      std::string(ENDOGUIDE_SOURCE_DIR) + "/assets/endoscopes/olympus-gif-100.json";
  const CenterlineGraph& g = lung().centerline;
  const int b736 = g.indexOfId(736);
  const Eigen::Vector3d end = g.branches[b736].points.back();
  std::ostringstream point;
  point.precision(17);
  point << "[" << end.x() << ", " << end.y() << ", " << end.z() << "]";
  const Eigen::Vector3d j = g.branches[g.indexOfId(1)].points.back();  // the LMB's end
  const struct {
    std::string route;
    double margin;
    Route expected;
  } forms[] = {{"736", 3, routeToBranch(g, b736)},
               {R"({"branch": 736, "margin_mm": 2})", 2, routeToBranch(g, b736)},
               {R"({"point_mm": )" + point.str() + "}", 3, routeToPoint(g, end)}};
  for (const auto& f : forms) {
    const InstrumentScenario s = readInstrumentScenario(
        readScenario(dir.file("r.json", R"({"anatomy": {"phantom": "lung"}, "endoscope": ")" +
                                            spec + R"(", "route": )" + f.route + "}")),
        lung());
    ASSERT_TRUE(s.tube.has_value()) << f.route;
    EXPECT_TRUE(s.tube->junctions()) << f.route;
    const BoundingTube junction(g, f.expected, f.margin), round(f.expected, f.margin);
    int differ = 0, n = 0;
    for (double x = -30; x <= 30; x += 2.5)
      for (double y = -30; y <= 30; y += 2.5)
        for (double z = -30; z <= 30; z += 2.5, ++n) {
          const Eigen::Vector3d p = j + Eigen::Vector3d(x, y, z);
          ASSERT_EQ(s.tube->contains(p), junction.contains(p))
              << f.route << " at " << p.transpose();
          differ += s.tube->contains(p) != round.contains(p);
        }
    EXPECT_GT(differ, 0) << f.route << ": the same as the round tube at all " << n << " points";
  }
}

}  // namespace
}  // namespace endoguide
