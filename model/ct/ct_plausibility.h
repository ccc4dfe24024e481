#pragma once
// Only airways are airways: the checks a CT's segmented tree must pass
// before anything is planned on it (a trachea-like tube, a main carina of
// plausible bronchi, lung parenchyma on both sides), so that an abdominal
// CT's bowel gas is refused instead of "segmented".
#include <nlohmann/json.hpp>
#include <string>

#include "model/anatomy/centerline.h"
#include "model/ct/ct_volume.h"

namespace endoguide {

struct PlausibilityLimits {
  double minTracheaMm = 20;                    // trachea-like tube at least this long, mm
  double minBronchusRadiusMm = 3;              // each main bronchus at least this wide (radius), mm
  double minAngleDeg = 50, maxAngleDeg = 120;  // angle between the main bronchi, deg
  double lungLoHu = -975, lungHuHi = -600;     // parenchyma (3x3 in-plane mean), HU
  double minLungMl = 400;                      // parenchyma on each side of the carina, mL
};

struct AirwayChecks {
  bool trachea = false, carina = false, lungs = false;  // which passed
  double tracheaMm = 0;                                 // root length the CT shows, mm
  double bronchusRadiiMm[2] = {0, 0};                   // the two widest children, mm
  double angleDeg = 0;                                  // between their initial directions
  double lungMl[2] = {0, 0};                            // parenchyma right (-x) and left (+x), mL
  std::string failure;  // the first check that failed, in words ("" when all passed)

  bool passed() const { return failure.empty(); }
  nlohmann::json toJson() const;  // segment.json's "checks"
};

// The checks on a centerline graph extracted from `ct` (root = the trachea
// as the CT shows it, before any proximal extension).
AirwayChecks checkAirway(const CtVolume& ct, const CenterlineGraph& graph,
                         const PlausibilityLimits& limits = {});

}  // namespace endoguide
