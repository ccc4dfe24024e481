#pragma once
// The mechanical specification of a flexible endoscope or catheter
// (Table 1.1, Def. 1.4.15-1.4.16, Figure 1.18, Section 1.4.2), read from
// assets/endoscopes/*.json. Constant once loaded. Lengths mm, angles deg.
//
// Proximal to distal the instrument is: elastic shaft (links of
// shaftLinkLength, diameter shaftDiameter), first rigid sleeve, the flexible
// bending part (bendingLinks links), second rigid sleeve (optics, camera,
// needle outlet). A catheter has no bending section (hasBendingSection false).
#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

namespace endoguide {

// The one limit on a joint's range v * theta (Def. 1.4.4): below a right
// angle, for the shaft's joints (spec, model parameters) and the active ones.
constexpr double kMaxJointRangeDeg = 90;

struct WheelCalibrationPoint {
  double wheelDeg;  // bending-wheel angle, deg (positive = "up")
  double tipDeg;    // resulting tip angle from a straight tip, deg
};

struct EndoscopeSpec {
  std::string name;                      // e.g. "OLYMPUS GIF-100"
  std::string source;                    // where the values come from
  std::string file;                      // the spec file ("" if inline)
  std::vector<std::string> assumptions;  // values that are neither in the text nor from a datasheet

  // Shaft (Def. 1.4.9).
  double shaftLength = 0;      // working length: the deepest possible insertion, mm
  double shaftDiameter = 0;    // mm
  double shaftLinkLength = 0;  // model link length l, mm
  double minLoopRadius = 0;  // maximum flexibility r: radius of the smallest loop, mm (Def. 1.4.5)

  // Bending section (Def. 1.4.15); all zero for a catheter.
  bool hasBendingSection = false;
  double sleeve1Length = 0;       // first rigid sleeve, mm
  double bendableLength = 0;      // flexible bending part, mm
  int bendingLinks = 0;           // links in the bending part (each bendableLength / bendingLinks)
  double sleeve2Length = 0;       // second rigid sleeve (tip), mm
  double bendingDiameter = 0;     // mm
  double bendingRangeMinDeg = 0;  // most negative tip deflection ("down"), deg (<= 0)
  double bendingRangeMaxDeg = 0;  // most positive tip deflection ("up"), deg (>= 0)
  double tipToBendingCenter =
      0;  // tip -> centre of the tip's bending semicircle, mm (49 for the GIF-100)
  double activeJointRangeDeg =
      0;  // per-joint range in the bending section in active bending mode, deg

  // Needle (Section 1.4.2, Def. 1.4.16 example): in the second sleeve's frame
  // (z along the sleeve, base at z = 0, tip at z = sleeve2Length).
  Eigen::Vector3d needleOutlet = Eigen::Vector3d::Zero();      // mm
  Eigen::Vector3d needleDirection = Eigen::Vector3d::UnitZ();  // unit
  double channelDiameter = 0;                                  // working channel, mm (informative)
  double needleMaxLength = 0;  // longest needle extension, mm (0 = not given)

  // Material (Def. 1.4.10): resistance to bending alpha and to twisting beta.
  double alpha = 1;
  double beta = 1;

  // Discrete joint (Def. 1.4.4): u axes, v increments of theta. theta is
  // derived from minLoopRadius and shaftLinkLength (Def. 1.4.5) unless given.
  int jointU = 8;
  int jointV = 3;
  double thetaDeg = 0;  // 0 = derived: v theta = 2 asin(l / 2r)

  std::vector<WheelCalibrationPoint> wheelCalibration;  // (>= 2) increasing wheel angles
  bool wheelCalibrationMeasured = false;  // the table was measured on the scope (Section 1.4.2)
  std::string wheelCalibrationSource;     // where the table comes from
  double cameraFovDeg = 0;                // diagonal field of view of the tip camera, deg

  // Derived.
  double bendingLinkLength() const { return bendingLinks > 0 ? bendableLength / bendingLinks : 0; }
  double bendingSectionLength() const { return sleeve1Length + bendableLength + sleeve2Length; }
  int bendingSectionLinks() const { return hasBendingSection ? bendingLinks + 2 : 0; }
  double minimumDepth() const;  // the shortest modelled instrument, mm
  // The joint increment theta, deg (Def. 1.4.5-1.4.6), the one place it is
  // computed: `overrideDeg` if > 0; else thetaDeg if given and v is the
  // spec's (v = 0); else f~(l, r) / v with v = `v` or the spec's jointV.
  double jointThetaDeg(int v = 0, double overrideDeg = 0) const;
  // Wheel angle for a tip angle by linear interpolation of the calibration
  // table (Section 1.4.2); clamps to the table's ends.
  double wheelAngleForTip(double tipDeg) const;
  double tipAngleForWheel(double wheelDeg) const;
};

// Reads and validates a spec; InputError naming the file and the field.
EndoscopeSpec readEndoscopeSpec(const std::string& path);

// A scope that is only a shaft of equal links, 1000 mm long, material
// alpha 1, beta 0.5 (the calibration instruments of Experiments 1.1, 1.2 and
// 1.4, and catheters for tests): link length, diameter and least loop radius
// in mm, joint u x v; thetaDeg 0 leaves the joint's default increment.
EndoscopeSpec uniformShaftSpec(const std::string& name, double linkMm, double diameterMm,
                               double loopRadiusMm, int u, int v, double thetaDeg = 0);
// From a JSON object (`file` and `fieldPath` only name it in errors).
EndoscopeSpec endoscopeSpecFromJson(const nlohmann::json& object, const std::string& file,
                                    const std::string& fieldPath = "");
nlohmann::json endoscopeSpecToJson(const EndoscopeSpec& spec);

}  // namespace endoguide
