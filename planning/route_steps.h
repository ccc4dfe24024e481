#pragma once
// Turn by turn to the biopsy site: at every bifurcation past the main
// carina along the route, the branch to take, the roll that brings its
// opening to the top of the bronchoscope image, the flexion and the depth.
//
// The image's orientation is carried from the registration (the rotation
// site's tip camera at rotation zero) along the route's centerline by
// parallel transport, each roll kept once made: a model of a shaft that
// transmits torque without twisting (an assumption, stated on the sheet).
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "model/anatomy/airway_labels.h"
#include "model/anatomy/centerline.h"
#include "render/camera.h"

namespace endoguide {

struct RouteStep {
  int generation = 0;       // of the branch to take
  std::string take;         // its name, or "branch <id>" if unnamed
  std::string other;        // the other opening(s) at this bifurcation, names
  int branchId = -1;        // the source's id of the branch to take
  double pastCarinaMm = 0;  // along the route from the main carina to the bifurcation, mm
  double clockBefore = 12;  // where the opening appears before the roll, clock hour [0.5, 12.5)
  double rollDeg = 0;       // shaft roll to bring it to 12 o'clock, deg (+ = clockwise, operator)
  double flexDeg = 0;       // tip up by the branching angle (parent to child direction), deg
  Camera arriving;          // tip camera arriving (before the roll), for the thumbnails
  Camera rolled;            // the same after the roll
};

// The steps from `start` (the tip camera at rotation zero at the rotation
// site) along `route` to its end; bifurcations behind `start` are skipped.
std::vector<RouteStep> routeSteps(const CenterlineGraph& graph, const AirwayLabels& labels,
                                  const Route& route, const Camera& start);

}  // namespace endoguide
