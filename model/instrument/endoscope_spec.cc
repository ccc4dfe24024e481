#include "model/instrument/endoscope_spec.h"

#include <algorithm>
#include <cmath>

#include "model/base/error.h"
#include "model/base/json_fields.h"

namespace endoguide {

namespace {

constexpr double kDeg = M_PI / 180;

void readShaft(const JsonFields& f, EndoscopeSpec& s) {
  f.allowOnly({"length_mm", "diameter_mm", "link_length_mm", "min_loop_radius_mm"});
  s.shaftLength = f.positive("length_mm", 0);
  s.shaftDiameter = f.positive("diameter_mm", 0);
  s.shaftLinkLength = f.positive("link_length_mm", 0);
  s.minLoopRadius = f.positive("min_loop_radius_mm", 0);
  if (s.shaftLinkLength >= 2 * s.minLoopRadius)
    f.fail("link_length_mm",
           "must be < 2 * min_loop_radius_mm (no loop of that radius can be "
           "formed from links this long, Def. 1.4.5)");
  if (s.shaftLinkLength > s.shaftLength) f.fail("link_length_mm", "must be <= length_mm");
}

void readBendingSection(const JsonFields& f, EndoscopeSpec& s) {
  f.allowOnly({"sleeve1_length_mm", "bendable_length_mm", "bendable_links", "sleeve2_length_mm",
               "diameter_mm", "bending_range_deg", "tip_to_bending_center_mm",
               "active_joint_range_deg"});
  s.hasBendingSection = true;
  s.sleeve1Length = f.positive("sleeve1_length_mm", 0);
  s.bendableLength = f.positive("bendable_length_mm", 0);
  s.bendingLinks = f.integer("bendable_links", 0);
  if (s.bendingLinks < 1) f.fail("bendable_links", "must be an integer >= 1");
  if (s.bendingLinkLength() >= 2 * s.minLoopRadius)
    f.fail("bendable_links",
           "bendable links (bendable_length_mm / bendable_links) must be shorter "
           "than 2 * shaft.min_loop_radius_mm");
  s.sleeve2Length = f.positive("sleeve2_length_mm", 0);
  s.bendingDiameter = f.positive("diameter_mm", 0);
  const auto& range = f.raw("bending_range_deg");
  if (!range.is_array() || range.size() != 2 || !range[0].is_number() || !range[1].is_number())
    f.fail("bending_range_deg", "expected [min_deg, max_deg]");
  s.bendingRangeMinDeg = range[0].get<double>();
  s.bendingRangeMaxDeg = range[1].get<double>();
  if (!(s.bendingRangeMinDeg <= 0 && s.bendingRangeMaxDeg >= 0 && s.bendingRangeMaxDeg <= 270 &&
        s.bendingRangeMinDeg >= -270))
    f.fail("bending_range_deg", "expected min in [-270, 0] and max in [0, 270]");
  s.tipToBendingCenter = f.positive("tip_to_bending_center_mm", 0);
  if (s.tipToBendingCenter >= s.bendingSectionLength())
    f.fail("tip_to_bending_center_mm", "must be shorter than the bending section");
  const double joints = s.bendingLinks + 1;
  const double widest = std::max(std::abs(s.bendingRangeMinDeg), s.bendingRangeMaxDeg);
  s.activeJointRangeDeg = f.positive("active_joint_range_deg", std::max(1.0, widest / joints));
  if (s.activeJointRangeDeg >= kMaxJointRangeDeg) f.fail("active_joint_range_deg", "must be < 90");
}

void readNeedle(const JsonFields& f, EndoscopeSpec& s) {
  f.allowOnly({"outlet_mm", "direction", "channel_diameter_mm", "max_length_mm"});
  if (f.has("outlet_mm")) s.needleOutlet = f.vector3("outlet_mm");
  if (f.has("direction")) {
    s.needleDirection = f.vector3("direction");
    if (!(s.needleDirection.norm() > 1e-9)) f.fail("direction", "must not be zero");
    s.needleDirection.normalize();
  }
  s.channelDiameter = f.positive("channel_diameter_mm", 2.0);
  s.needleMaxLength = f.number("max_length_mm", 0);
  if (s.needleMaxLength < 0) f.fail("max_length_mm", "must be >= 0");
}

void readJoint(const JsonFields& f, EndoscopeSpec& s) {
  f.allowOnly({"u", "v", "theta_deg"});
  s.jointU = f.integer("u", s.jointU);
  s.jointV = f.integer("v", s.jointV);
  if (s.jointU < 1 || s.jointU > 64) f.fail("u", "must be an integer in [1, 64]");
  if (s.jointV < 1 || s.jointV > 64) f.fail("v", "must be an integer in [1, 64]");
  s.thetaDeg = f.has("theta_deg") ? f.positive("theta_deg", 1) : 0;
  if (s.thetaDeg * s.jointV >= kMaxJointRangeDeg) f.fail("theta_deg", "v * theta_deg must be < 90");
}

void readWheel(const JsonFields& root, EndoscopeSpec& s) {
  const auto& table = root.raw("wheel_calibration");
  if (!table.is_array() || table.size() < 2)
    root.fail("wheel_calibration", "expected >= 2 pairs [wheel_deg, tip_deg]");
  for (std::size_t i = 0; i < table.size(); ++i) {
    const auto& row = table[i];
    if (!row.is_array() || row.size() != 2 || !row[0].is_number() || !row[1].is_number())
      root.fail("wheel_calibration",
                "row " + std::to_string(i) + ": expected [wheel_deg, tip_deg]");
    s.wheelCalibration.push_back({row[0].get<double>(), row[1].get<double>()});
    if (i > 0 && !(s.wheelCalibration[i].wheelDeg > s.wheelCalibration[i - 1].wheelDeg &&
                   s.wheelCalibration[i].tipDeg > s.wheelCalibration[i - 1].tipDeg))
      root.fail("wheel_calibration",
                "row " + std::to_string(i) + ": wheel and tip angles must both increase");
  }
}

double interpolate(const std::vector<WheelCalibrationPoint>& t, double x, bool fromTip) {
  auto key = [&](const WheelCalibrationPoint& p) { return fromTip ? p.tipDeg : p.wheelDeg; };
  auto value = [&](const WheelCalibrationPoint& p) { return fromTip ? p.wheelDeg : p.tipDeg; };
  if (t.empty()) return x;
  if (x <= key(t.front())) return value(t.front());
  for (std::size_t i = 1; i < t.size(); ++i)
    if (x <= key(t[i])) {
      const double a = (x - key(t[i - 1])) / (key(t[i]) - key(t[i - 1]));
      return value(t[i - 1]) + a * (value(t[i]) - value(t[i - 1]));
    }
  return value(t.back());
}

}  // namespace

double EndoscopeSpec::minimumDepth() const {
  return hasBendingSection ? bendingSectionLength() + 1e-6 : 1e-6;
}

double EndoscopeSpec::jointThetaDeg(int v, double overrideDeg) const {
  if (overrideDeg > 0) return overrideDeg;
  if (thetaDeg > 0 && v == 0) return thetaDeg;
  return 2 * std::asin(shaftLinkLength / (2 * minLoopRadius)) / kDeg / (v > 0 ? v : jointV);
}

double EndoscopeSpec::wheelAngleForTip(double tipDeg) const {
  return interpolate(wheelCalibration, tipDeg, true);
}
double EndoscopeSpec::tipAngleForWheel(double wheelDeg) const {
  return interpolate(wheelCalibration, wheelDeg, false);
}

EndoscopeSpec endoscopeSpecFromJson(const nlohmann::json& object, const std::string& file,
                                    const std::string& fieldPath) {
  const JsonFields f(object, file, fieldPath);
  f.allowOnly({"name", "source", "assumptions", "description", "shaft", "bending_section", "needle",
               "material", "joint", "wheel_calibration", "wheel_calibration_measured",
               "wheel_calibration_source", "camera"});
  EndoscopeSpec s;
  s.file = file;
  s.name = f.string("name");
  s.source = f.string("source", "");
  if (f.has("assumptions")) {
    const auto& a = f.raw("assumptions");
    if (!a.is_array()) f.fail("assumptions", "expected an array of strings");
    for (const auto& x : a) {
      if (!x.is_string()) f.fail("assumptions", "expected an array of strings");
      s.assumptions.push_back(x.get<std::string>());
    }
  }
  readShaft(f.object("shaft"), s);
  if (f.has("bending_section") && !f.raw("bending_section").is_null())
    readBendingSection(f.object("bending_section"), s);
  if (f.has("needle")) readNeedle(f.object("needle"), s);
  if (f.has("material")) {
    const JsonFields m = f.object("material");
    m.allowOnly({"alpha", "beta"});
    s.alpha = m.positive("alpha", s.alpha);
    s.beta = m.number("beta", s.beta);
    if (s.beta < 0) m.fail("beta", "must be >= 0");
  }
  if (f.has("joint")) readJoint(f.object("joint"), s);
  if (s.jointThetaDeg() * s.jointV >= kMaxJointRangeDeg)
    f.fail("joint", "joint range v * theta must be < 90 deg");
  if (s.hasBendingSection) {
    readWheel(f, s);
    s.wheelCalibrationMeasured = f.boolean("wheel_calibration_measured", false);
    s.wheelCalibrationSource = f.string("wheel_calibration_source", "");
    if (s.wheelCalibrationMeasured && s.wheelCalibrationSource.empty())
      f.fail("wheel_calibration_source", "a measured table must name its source");
  } else if (f.has("wheel_calibration")) {
    f.fail("wheel_calibration", "a catheter (no bending_section) has no bending wheel");
  }
  if (f.has("camera")) {
    const JsonFields c = f.object("camera");
    c.allowOnly({"fov_deg"});
    s.cameraFovDeg = c.positive("fov_deg", 0);
    if (s.cameraFovDeg >= 180) c.fail("fov_deg", "must be < 180");
  }
  if (s.hasBendingSection && s.bendingSectionLength() + s.shaftLinkLength > s.shaftLength)
    f.fail("shaft", "length_mm must exceed the bending section plus one shaft link");
  if (s.hasBendingSection && (s.needleOutlet.z() < 0 || s.needleOutlet.z() > s.sleeve2Length))
    f.fail("needle", "outlet_mm must lie within the second sleeve (0 <= z <= sleeve2_length_mm)");
  return s;
}

EndoscopeSpec readEndoscopeSpec(const std::string& path) {
  return endoscopeSpecFromJson(readJsonFile(path), path);
}

nlohmann::json endoscopeSpecToJson(const EndoscopeSpec& s) {
  using nlohmann::json;
  json j = {{"name", s.name},
            {"source", s.source},
            {"assumptions", s.assumptions},
            {"shaft",
             {{"length_mm", s.shaftLength},
              {"diameter_mm", s.shaftDiameter},
              {"link_length_mm", s.shaftLinkLength},
              {"min_loop_radius_mm", s.minLoopRadius}}},
            {"material", {{"alpha", s.alpha}, {"beta", s.beta}}},
            {"joint", {{"u", s.jointU}, {"v", s.jointV}, {"theta_deg", s.jointThetaDeg()}}}};
  if (s.hasBendingSection) {
    j["bending_section"] = {{"sleeve1_length_mm", s.sleeve1Length},
                            {"bendable_length_mm", s.bendableLength},
                            {"bendable_links", s.bendingLinks},
                            {"sleeve2_length_mm", s.sleeve2Length},
                            {"diameter_mm", s.bendingDiameter},
                            {"bending_range_deg", {s.bendingRangeMinDeg, s.bendingRangeMaxDeg}},
                            {"tip_to_bending_center_mm", s.tipToBendingCenter},
                            {"active_joint_range_deg", s.activeJointRangeDeg}};
    json wheel = json::array();
    for (const auto& w : s.wheelCalibration) wheel.push_back({w.wheelDeg, w.tipDeg});
    j["wheel_calibration"] = wheel;
    j["wheel_calibration_measured"] = s.wheelCalibrationMeasured;
    j["wheel_calibration_source"] = s.wheelCalibrationSource;
  }
  if (s.channelDiameter > 0)
    j["needle"] = {
        {"outlet_mm", {s.needleOutlet.x(), s.needleOutlet.y(), s.needleOutlet.z()}},
        {"direction", {s.needleDirection.x(), s.needleDirection.y(), s.needleDirection.z()}},
        {"channel_diameter_mm", s.channelDiameter},
        {"max_length_mm", s.needleMaxLength}};
  if (s.cameraFovDeg > 0) j["camera"] = {{"fov_deg", s.cameraFovDeg}};
  return j;
}

EndoscopeSpec uniformShaftSpec(const std::string& name, double linkMm, double diameterMm,
                               double loopRadiusMm, int u, int v, double thetaDeg) {
  nlohmann::json j = {{"name", name},
                      {"shaft",
                       {{"length_mm", 1000},
                        {"diameter_mm", diameterMm},
                        {"link_length_mm", linkMm},
                        {"min_loop_radius_mm", loopRadiusMm}}},
                      {"material", {{"alpha", 1.0}, {"beta", 0.5}}},
                      {"joint", {{"u", u}, {"v", v}}}};
  if (thetaDeg > 0) j["joint"]["theta_deg"] = thetaDeg;
  return endoscopeSpecFromJson(j, name);
}

}  // namespace endoguide
