#pragma once
// Helpers shared by the instrument model's tests.
#include <Eigen/Geometry>

#include "model/anatomy/airway.h"
#include "model/instrument/instrument_model.h"

namespace endoguide::testing {

// An Airway's options at `spacing` mm, without a surface (the instrument needs the SDF only).
inline AirwayOptions coarse(double spacing) {
  AirwayOptions o;
  o.sdfSpacing = spacing;
  o.buildSurface = false;
  return o;
}

// The instrument's start frame at `p` (mm, world) with axes `R` (world from start).
inline StartPose startAt(const Eigen::Vector3d& p, const Eigen::Matrix3d& R) {
  StartPose s;
  s.worldFromStart.linear() = R;
  s.worldFromStart.translation() = p;
  return s;
}

}  // namespace endoguide::testing
