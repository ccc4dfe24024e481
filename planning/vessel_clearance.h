#pragma once
// Bleeding is the feared complication of TBNA: every scan's needle track
// (outlet -> the target point it reaches, a straight needle) is measured
// against the contrast CT's vessels (model/ct/ct_vessels.h), and the scans
// whose track comes within the margin are removed before k-coverage.
#include <Eigen/Geometry>
#include <array>
#include <string>
#include <vector>

#include "model/ct/ct_vessels.h"
#include "model/instrument/tip_alignment.h"
#include "planning/scans.h"

namespace endoguide {

constexpr double kTrackStepMm = 0.5;  // the track is sampled this finely, mm

struct VesselCheck {
  bool done = false;  // false: no contrast CT (or no CT): nothing checked
  std::string note;   // what the map found, or why there was no check
  double marginMm = 2;
  std::vector<float> clearanceMm;  // (scan rows) the track's least clearance, mm (capped)
  int rejected = 0;                // scans within the margin
  // Clock hours 1..12 at the site (index h % 12, alpha from rotation zero / 30 deg): scans and
  // those within the margin.
  std::array<int, 12> sectorScans{}, sectorRejected{};
};

// The least clearance along the needle track of n (scans' alpha, i.e. from rotation zero)
// from the first-sleeve frame F, mm.
double trackClearance(const VesselMap& vessels, const CtVolume& ct, const TipGeometry& tip,
                      const Eigen::Isometry3d& worldFromSleeve1, const NeedleParameters& n,
                      double alphaZeroDeg);

// Every row of `scans` (viewpoint v from frames[v]); threads over viewpoints, the result
// does not depend on their number.
VesselCheck checkVessels(const VesselMap& vessels, const CtVolume& ct, const TipGeometry& tip,
                         const std::vector<Eigen::Isometry3d>& frames, const Scans& scans,
                         double alphaZeroDeg, double marginMm, int threads = 0);

// The scans whose clearance is at least the margin (all of them if !check.done).
Scans scansClearOfVessels(const Scans& scans, const VesselCheck& check);

// The clock hour (1..12) of a scans' alpha: 12 at alpha 0, + clockwise, 30 deg per hour.
int clockHourOfAlpha(double alphaDeg);

// "4-6 o'clock, 9 o'clock" for the hours where more than `share` of the scans are within
// the margin; "" if none.
std::string noGoSectors(const VesselCheck& check, double share = 0.5);

}  // namespace endoguide
