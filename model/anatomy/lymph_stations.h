#pragma once
// The IASLC lymph-node station of a point (Rusch et al., J Thorac Oncol
// 2009; 4: 568-577) from the airway alone, and the airway frame the rules
// are written in.
//
// The IASLC borders are partly airway (trachea, carina, main, intermediate
// and lobar bronchi) and partly vascular (innominate vein, azygos vein,
// aortic arch, pulmonary arteries). endoguide sees only the airway, so the
// vascular borders are stood in for by heights along the trachea; each
// result carries the rule that decided it, in words, and "approximate"
// where a vascular border was replaced:
//  - above the main carina: 4 up to kStation4TopMm, 2 up to kStation2TopMm,
//    1 above (stand-ins for the innominate vein / aortic arch and the
//    sternal notch); right (R) up to the trachea's LEFT lateral wall, as
//    IASLC draws it; behind the trachea, between its walls: 3p;
//  - below the carina and between the main bronchi (the right one continued
//    by the bronchus intermedius), down to the lower of the BI's and the
//    left lower lobe bronchus' origins: 7; between them but lower: 8;
//  - otherwise the airway whose wall is nearest decides: the first
//    kTracheobronchialAngleMm of a main bronchus 4R/4L (the azygos vein and
//    the left pulmonary artery cross there), the rest of a main bronchus
//    10R/10L; in the angle between two lobar bronchi 11Rs (RUL | BI), 11Ri
//    (RML | RLL), 11L (LUL | LLL); beside the BI 11R; beside a lobar
//    bronchus 12R/12L; segmental 13, beyond 14.
// Stations 3a, 5, 6 and 9 are vascular or pleural: never returned.
#include <Eigen/Core>
#include <string>

#include "model/anatomy/airway_labels.h"
#include "model/anatomy/centerline.h"
#include "model/anatomy/landmarks.h"

namespace endoguide {

constexpr double kStation4TopMm = 30;            // 4 | 2 border above the carina, mm
constexpr double kStation2TopMm = 75;            // 2 | 1 border above the carina, mm
constexpr double kTracheobronchialAngleMm = 10;  // 4 | 10 border down a main bronchus, mm
constexpr double kInterlobarReachMm = 15;        // how far from a spur station 11 reaches, mm

// The frame the station rules use: origin at the main carina, z up the
// trachea, x from the right to the left main bronchus (perpendicular to
// z), y = z x x (posterior in a patient lying as LPS has him).
struct AirwayFrame {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();    // main carina (bifurcation node), world mm
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();  // columns x (to the left), y, z (up), world
  Eigen::Vector3d local(const Eigen::Vector3d& world) const {
    return axes.transpose() * (world - origin);
  }
};

struct LymphStation {
  std::string station;        // "7", "4R", "11Rs", ...; "" if the airway has no main carina
  std::string name;           // "subcarinal", "right lower paratracheal", ...
  std::string rule;           // what decided, in words (with "approximate" where it applies)
  std::string airway;         // the named airway whose wall is nearest ("" if none)
  double heightMm = 0;        // above the main carina along the trachea, mm (negative: below)
  double wallDistanceMm = 0;  // from the nearest airway wall (centerline distance - radius), mm
};

// The frame of a labelled airway; false if it has no main carina or the
// labels name no main bronchi.
bool airwayFrame(const CenterlineGraph& graph, const Landmarks& landmarks,
                 const AirwayLabels& labels, AirwayFrame& frame);

// The IASLC station of `point` (world mm), by the rules above.
LymphStation lymphStation(const CenterlineGraph& graph, const Landmarks& landmarks,
                          const AirwayLabels& labels, const Eigen::Vector3d& point);

}  // namespace endoguide
