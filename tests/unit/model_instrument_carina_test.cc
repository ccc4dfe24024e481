// The insertion depth at which the GIF-100's tip touches the main carina of
// the lung phantom, and the scenario reader's instrument keys.
#include <gtest/gtest.h>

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

EndoscopeSpec gif100() {
  return readEndoscopeSpec(std::string(ENDOGUIDE_SOURCE_DIR) +
                           "/assets/endoscopes/olympus-gif-100.json");
}

TEST(CarinaTouch, Gif100InLungPhantom) {
  const Airway& a = lung();
  const StartPose start = defaultStartPose(a);
  const CarinaTouch t = carinaTouchDepth(a, gif100(), ModelParams{}, start);
  const double straight = (a.landmarks.carinaRidge - a.landmarks.entry).norm();
  // The trachea is straight: the tip reaches the ridge about a radius plus
  // the tolerance short of the straight-line distance.
  EXPECT_GT(t.depthMm, straight - 5.5 - 2.0 - 8.0);
  EXPECT_LE(t.depthMm, straight);
  // Touching: within radius + tolerance of the ridge, or at its level.
  auto touches = [&](const InstrumentShape& s) {
    const Eigen::Vector3d d = s.worldFromTip().translation() - a.landmarks.carinaRidge;
    return d.norm() <= 7.5 + 1e-9 || d.dot(a.landmarks.tracheaAxis) >= -7.5;
  };
  EXPECT_TRUE(touches(t.shape));
  EXPECT_NEAR(t.tipToRidgeMm,
              (t.shape.worldFromTip().translation() - a.landmarks.carinaRidge).norm(), 1e-9);
  // One millimetre less does not touch.
  const SimulationResult before = simulate(a, gif100(), ModelParams{}, t.depthMm - 1, start);
  ASSERT_FALSE(before.stuck);
  EXPECT_FALSE(touches(before.shapes[0]));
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

}  // namespace
}  // namespace endoguide
