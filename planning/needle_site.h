#pragma once
// Where a needle goes, in the bronchoscopist's words: the airway and wall
// it punctures, how far from which carina (in the trachea and the main
// bronchi from the main carina, with the cartilage interspaces; elsewhere
// from the nearer carina), the clock hour in the bronchoscope image at rotation zero,
// the angle to the wall, and how deep the target lies along the needle.
//
// Clock hours: the tip image at rotation zero (the shaft turned to rotation
// zero, the tip straight), 12 at the image top, counted clockwise as the
// operator sees the screen. The image is the bronchoscope's own, not the
// CT's: for an operator at the patient's head it is mirrored against an
// axial CT slice, so the anatomical wall (anterior, medial, ...) is named
// beside the hour.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "model/anatomy/airway.h"
#include "model/anatomy/airway_labels.h"
#include "model/anatomy/lymph_stations.h"
#include "model/instrument/instrument_shape.h"
#include "model/instrument/tip_alignment.h"

namespace endoguide {

constexpr double kCartilageInterspaceMm = 4;  // ring + interspace in trachea and main bronchi, mm

struct NeedleSite {
  bool reachesWall = false;  // false: the needle stays in the lumen over its length
  Eigen::Vector3d puncture = Eigen::Vector3d::Zero();  // where the needle crosses the wall, mm
  std::string airway;                                  // named airway punctured ("" if unnamed)
  int branchId = -1;                                   // the source's id of that branch
  std::string wall;                 // anatomical wall: "anterior", "posterior-medial" (wallName)
  std::string carina;               // the carina the distance is measured from ("main carina", ...)
  double fromCarinaMm = 0;          // from that carina along the airway, mm
  bool distalOfCarina = true;       // the puncture is distal (deeper) of it
  std::optional<int> interspaces;   // cartilage interspaces (trachea and main bronchi only)
  std::optional<double> clockHour;  // [0.5, 12.5): 12 = image top at rotation zero; none if ahead
  double wallAngleDeg = 0;          // needle to the wall's tangent plane (90 = perpendicular), deg
  double outletToWallMm = 0;        // along the needle, mm
  double needleBeyondWallMm = 0;    // d - outletToWall: how deep the needle tip goes, mm
  double maxBeyondWallMm = 0;       // the spec's needle reach - outletToWall (0: no limit), mm
  // Target along the needle from the wall: its near edge, centre and far
  // edge (points within kLineToleranceMm of the needle's line), mm.
  std::optional<double> nearMm, farMm;
  double centreMm = 0;
  double lineToTargetMm = 0;  // the needle's line to the nearest target point, mm (0: through it)
  std::string wang;  // Wang's TBNA station where one corresponds ("" if none), e.g. "W8 subcarina"
};

// The site of needle (alphaModelDeg, betaDeg, dMm) of sleeve-1 frame F
// (`worldFromSleeve1`) in `airway`; alpha in the model's frame (rotation
// zero + the sheet's alpha). `targetPoints` world mm; `station` the target's.
// The airway punctured is `scopeBranch` (the biopsy site's branch index, the
// one the scope is in), or, if -1, the branch nearest the needle's outlet.
NeedleSite needleSite(const Airway& airway, const AirwayLabels& labels, const TipGeometry& tip,
                      const Eigen::Isometry3d& worldFromSleeve1, const NeedleParameters& needle,
                      double rollZeroDeg, const std::vector<Eigen::Vector3d>& targetPoints,
                      const LymphStation& station, int scopeBranch = -1);

// "3 o'clock" for 3.2; "ahead" if none.
std::string clockText(const std::optional<double>& hour);

// The wall a radial direction points at (needleSite: the needle's direction
// across the bronchus, the wall it is pushed into), named in the bronchus'
// own cross-section (normal to `axis`):
// the two patient axes most across the bronchus (of anterior/posterior y,
// medial/lateral x, superior/inferior z; in the trachea left/right for x)
// projected into it and made orthonormal, the radial direction's angle there
// picks one of eight 45-degree sectors: one wall within 22.5 degrees of an
// axis, else the two, the dominant first (the second component at least
// tan 22.5 deg = kWallPairRatio of the first). In a main bronchus medial is
// toward the midline (`leftOfMidline`: the bronchus lies left of it, by its
// label's side, else by its centerline against the main carina): a
// direction medial and posterior alike across the RMB reads "posterior-medial"
// or "medial-posterior" (the patient axes alone read "posterior": the medial
// part lies largely along the oblique bronchus).
constexpr double kWallPairRatio = 0.41421356237;  // tan(22.5 deg)
std::string wallName(const Eigen::Vector3d& radial, const Eigen::Vector3d& axis, bool trachea,
                     bool leftOfMidline);

}  // namespace endoguide
