// Endoscope specifications: the shipped files load, bad values are rejected naming the field.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "model/base/error.h"
#include "model/base/json_fields.h"
#include "model/instrument/endoscope_spec.h"

namespace endoguide {
namespace {

std::string asset(const std::string& name) {
  return (std::filesystem::path(ENDOGUIDE_SOURCE_DIR) / "assets/endoscopes" / name).string();
}

nlohmann::json gif100Json() {
  return readJsonFile(asset("olympus-gif-100.json"));
}

std::string errorOf(const nlohmann::json& j) {
  try {
    endoscopeSpecFromJson(j, "spec.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(EndoscopeSpec, ShippedSpecsLoad) {
  for (const char* name : {"olympus-gif-100.json", "thin-bronchoscope-5mm.json",
                           "catheter-1.5mm.json", "olympus-bf-1th190.json"}) {
    const EndoscopeSpec s = readEndoscopeSpec(asset(name));
    EXPECT_FALSE(s.name.empty()) << name;
    EXPECT_GT(s.jointThetaDeg(), 0) << name;
    // Round trip through JSON gives the same spec.
    const EndoscopeSpec t = endoscopeSpecFromJson(endoscopeSpecToJson(s), "rt.json");
    EXPECT_DOUBLE_EQ(t.jointThetaDeg(), s.jointThetaDeg()) << name;
    EXPECT_EQ(t.bendingSectionLinks(), s.bendingSectionLinks()) << name;
    EXPECT_DOUBLE_EQ(t.tipToBendingCenter, s.tipToBendingCenter) << name;
  }
}

TEST(EndoscopeSpec, Gif100MatchesTable11) {
  const EndoscopeSpec s = readEndoscopeSpec(asset("olympus-gif-100.json"));
  EXPECT_DOUBLE_EQ(s.shaftLength, 1000);
  EXPECT_DOUBLE_EQ(s.shaftDiameter, 9.5);
  EXPECT_DOUBLE_EQ(s.bendingSectionLength(), 95);
  EXPECT_DOUBLE_EQ(s.bendingDiameter, 11);
  EXPECT_DOUBLE_EQ(s.tipToBendingCenter, 49);
  EXPECT_EQ(s.bendingSectionLinks(), 4);  // Table 1.3
  // Def. 1.4.5: v theta = 2 asin(l / 2r).
  EXPECT_NEAR(s.jointThetaDeg() * s.jointV, 2 * std::asin(28.5 / 100) * 180 / M_PI, 1e-9);
  EXPECT_NEAR(s.wheelAngleForTip(30), 30, 1e-9);
}

TEST(EndoscopeSpec, CatheterHasNoBendingSection) {
  const EndoscopeSpec s = readEndoscopeSpec(asset("catheter-1.5mm.json"));
  EXPECT_FALSE(s.hasBendingSection);
  EXPECT_EQ(s.bendingSectionLinks(), 0);
  EXPECT_DOUBLE_EQ(s.jointThetaDeg(), 2);
}

TEST(EndoscopeSpec, WheelTableInterpolatesAndInverts) {
  nlohmann::json j = gif100Json();
  j["wheel_calibration"] = {{-100, -80}, {0, 0}, {50, 30}, {100, 90}};
  const EndoscopeSpec s = endoscopeSpecFromJson(j, "spec.json");
  EXPECT_NEAR(s.wheelAngleForTip(15), 25, 1e-9);
  EXPECT_NEAR(s.wheelAngleForTip(60), 75, 1e-9);
  for (double tip : {-70.0, -10.0, 5.0, 29.0, 88.0})
    EXPECT_NEAR(s.tipAngleForWheel(s.wheelAngleForTip(tip)), tip, 1e-9);
}

TEST(EndoscopeSpec, BadValuesNameTheField) {
  nlohmann::json j = gif100Json();
  j["shaft"]["diameter_mm"] = 0;
  EXPECT_NE(errorOf(j).find("shaft.diameter_mm"), std::string::npos) << errorOf(j);
  j = gif100Json();
  j["shaft"]["link_length_mm"] = -3;
  EXPECT_NE(errorOf(j).find("shaft.link_length_mm"), std::string::npos);
  j = gif100Json();
  j["shaft"]["min_loop_radius_mm"] = 10;  // 28.5 mm links cannot form a 10 mm loop
  EXPECT_NE(errorOf(j).find("shaft.link_length_mm"), std::string::npos);
  j = gif100Json();
  j["bending_section"]["bendable_links"] = 0;
  EXPECT_NE(errorOf(j).find("bending_section.bendable_links"), std::string::npos);
  j = gif100Json();
  j["bending_section"]["tip_to_bending_center_mm"] = 200;
  EXPECT_NE(errorOf(j).find("bending_section.tip_to_bending_center_mm"), std::string::npos);
  j = gif100Json();
  j["wheel_calibration"] = {{0, 0}, {-10, 5}};
  EXPECT_NE(errorOf(j).find("wheel_calibration"), std::string::npos);
  j = gif100Json();
  j["shaft"]["colour"] = "black";
  EXPECT_NE(errorOf(j).find("shaft.colour"), std::string::npos);
  j = gif100Json();
  j["joint"]["u"] = 0;
  EXPECT_NE(errorOf(j).find("joint.u"), std::string::npos);
}

// Values the text gives (Experiments 3.6/3.7, Figure 1.32), the wheel
// table's status and the assumptions, listed.
TEST(EndoscopeSpec, Gif100FollowsTheText) {
  const EndoscopeSpec s = readEndoscopeSpec(std::string(ENDOGUIDE_SOURCE_DIR) +
                                            "/assets/endoscopes/olympus-gif-100.json");
  EXPECT_DOUBLE_EQ(s.needleMaxLength, 30);                             // "about 3 cm" at most
  EXPECT_DOUBLE_EQ(s.activeJointRangeDeg * (s.bendingLinks + 1), 90);  // Figure 1.32
  EXPECT_DOUBLE_EQ(s.bendingRangeMinDeg, -90);
  EXPECT_DOUBLE_EQ(s.bendingRangeMaxDeg, 90);
  EXPECT_FALSE(s.wheelCalibrationMeasured);
  EXPECT_FALSE(s.wheelCalibrationSource.empty());
  EXPECT_GE(s.assumptions.size(), 3u);
  nlohmann::json j = gif100Json();
  j["wheel_calibration_measured"] = true;
  j.erase("wheel_calibration_source");
  EXPECT_NE(errorOf(j).find("wheel_calibration_source"), std::string::npos);
  j = gif100Json();
  j["assumptions"] = "alpha";
  EXPECT_NE(errorOf(j).find("assumptions"), std::string::npos);
}

}  // namespace
}  // namespace endoguide
