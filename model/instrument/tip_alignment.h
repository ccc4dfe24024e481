#pragma once
// Aligning the bent tip with a target (Section 1.4.2, Figure 1.19): the
// needle parameters n = (alpha, beta, d) = f(F, t) of Equations 1.24-1.26
// and the dual f-bar(F, n) -> needle tip (Section 2.1.1).
//
// F is the first sleeve's frame (worldFromLink of the Sleeve1 link), which
// stays still while the tip bends. The shaft turns by alpha about F's z
// (right-handed, from F's x axis); the tip then bends by beta in the turned
// xz-plane (positive toward +x, the image "up" of the tip camera), the
// second sleeve lying on a radius of the semicircle whose centre C is
// tipToBendingCenter behind the straight tip. The needle leaves the outlet
// (second sleeve's frame) along the needle direction; d is its length
// beyond the outlet. With the outlet on the sleeve's axis this is exactly
// Eq. 1.24-1.26 (alpha = atan2 of t'' instead of arccos, so signed over
// the full circle); an off-axis outlet (the GIF-100's channel is 3 mm off
// the axis) is solved in closed form and reduces to them.
#include <Eigen/Geometry>
#include <optional>
#include <unordered_map>
#include <vector>

#include "model/geometry/sdf_grid.h"
#include "model/instrument/endoscope_spec.h"

namespace endoguide {

struct TipGeometry {
  double centerFromSleeve1 = 0;      // F's origin -> semicircle centre C along F's z, mm
  double sleeve2BaseFromCenter = 0;  // C -> second sleeve's base along the radius, mm
  double sleeve1Length = 0;          // mm
  double sleeve2Length = 0;          // mm
  double diameter = 0;               // bending section diameter, mm
  Eigen::Vector3d outlet =
      Eigen::Vector3d(0, 0, 0);  // outlet in the straight, unturned C frame, mm
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  // needle direction in that frame, unit
  double betaMinDeg = -90, betaMaxDeg = 90;              // bending range, deg
  double needleMaxMm = 0;  // longest needle extension, mm (0: unlimited)
};

struct NeedleParameters {
  double alphaDeg = 0;  // shaft rotation about F's z from F's x axis, deg, (-180, 180]
  double betaDeg = 0;   // tip deflection from a straight tip, deg
  double dMm = 0;       // needle length beyond the working-channel outlet, mm
};

// The tip geometry of a spec; InputError if it has no bending section.
TipGeometry tipGeometry(const EndoscopeSpec& spec);

// f(F, t): the needle parameters that put the needle tip at `target`;
// nullopt where no (alpha, beta, d >= 0) exists (a target closer to C
// than the outlet, or beside an off-axis outlet's blind cylinder).
std::optional<NeedleParameters> tipAlignment(const TipGeometry& g,
                                             const Eigen::Isometry3d& worldFromSleeve1,
                                             const Eigen::Vector3d& target);

// f-bar(F, n): the needle tip for needle parameters n.
Eigen::Vector3d needleTip(const TipGeometry& g, const Eigen::Isometry3d& worldFromSleeve1,
                          const NeedleParameters& n);

// The second sleeve's frame (the tip camera) after turning by alpha and bending by beta.
Eigen::Isometry3d worldFromBentSleeve2(const TipGeometry& g,
                                       const Eigen::Isometry3d& worldFromSleeve1, double alphaDeg,
                                       double betaDeg);

// f_free: tip alignment within the spec's bending range and needle length.
std::optional<NeedleParameters> alignFree(const TipGeometry& g,
                                          const Eigen::Isometry3d& worldFromSleeve1,
                                          const Eigen::Vector3d& target);

// f_coll (Experiment 2.5, Figure 2.6): f_free, and the tip must stay inside
// the lumen all the way while it bends: points along the bending part
// (sleeve 1's top to sleeve 2's base) and along sleeve 2 keep sdf <=
// -wallMargin while sleeve 2's axis swings, on a great circle, from its
// passive direction (the shape's own, which may already be bent by the
// wall; straight = F's z) to the target's. From a straight tip the swing is
// the bending plane's arc, 0 -> beta. One viewpoint; results are cached per
// 1 x 1 degree (alpha, beta) bin (the swing goes to the bin's centre).
class CollisionTip {
 public:
  CollisionTip(const TipGeometry& g, const SdfGrid& sdf, const Eigen::Isometry3d& worldFromSleeve1,
               double wallMarginMm = 0,
               const Eigen::Vector3d& passiveDirection = Eigen::Vector3d::UnitZ(),
               double stepDeg = 1);
  std::optional<NeedleParameters> align(const Eigen::Vector3d& target);
  // Largest |beta| (deg) reached from a straight tip without touching the
  // wall, bending toward +x (sign +1) or -x (sign -1) after turning by alpha.
  double freeBendDeg(double alphaDeg, int sign) const;
  // The swing from the passive direction to `direction` (F's frame, unit) stays inside.
  bool swingFree(const Eigen::Vector3d& direction) const;

 private:
  bool insideAlong(
      const Eigen::Vector3d& direction) const;  // sleeve 2 on the radius along it (F's frame)
  const TipGeometry& g_;
  const SdfGrid& sdf_;
  Eigen::Isometry3d worldFromSleeve1_;
  double margin_, step_;
  Eigen::Vector3d passive_;
  std::unordered_map<std::int64_t, bool> swings_;  // (alpha, beta) bin -> swing free
  mutable int passiveInside_ = -1;                 // insideAlong(passive): -1 not yet, 0, 1
};

// Tip angle -> bending-wheel angle by the spec's calibration table (Section 1.4.2).
inline double wheelAngleForTip(const EndoscopeSpec& spec, double betaDeg) {
  return spec.wheelAngleForTip(betaDeg);
}

}  // namespace endoguide
