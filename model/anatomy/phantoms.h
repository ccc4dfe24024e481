#pragma once
// Built-in phantoms, made by code (geometry documented in assets/scenarios/README.md).
#include "model/anatomy/airway.h"

namespace endoguide {

struct TubeParameters {
  double length = 250;     // straight: total length; bent: each straight part, mm
  double radius = 10;      // lumen radius, mm
  double bendRadius = 60;  // bent: radius of the bend's centerline arc, mm
  double angleDeg = 90;    // bent: bend angle, deg
};

// A straight tube along -z from the origin (entry at the top, like a trachea).
Airway straightTube(const TubeParameters& p, const AirwayOptions& options);
// A straight part along -z, an arc of bendRadius turning toward +x, a second straight part.
Airway bentTube(const TubeParameters& p, const AirwayOptions& options);

// The "M"-shaped calibration path of Experiment 1.4: planar (the xy-plane),
// 1050 mm long along its centerline, a 50 x 50 mm box cross-section, eight
// corner points; entered at the origin along +y.
Airway mPath(const AirwayOptions& options);
std::vector<Eigen::Vector3d> mPathCorners();  // (8) centerline corner points, mm

// The lung phantom of Experiment 3.6: the built-in real tree scaled so that
// its trachea is 30 mm wide.
Airway lungPhantom(const AirwayOptions& options);
double lungPhantomScale();      // the scale that makes the trachea 30 mm wide
std::string builtinTreePath();  // assets/anatomies/schmidt2004-human-bronchial-tree.csv

}  // namespace endoguide
