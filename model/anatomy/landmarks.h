#pragma once
// Anatomical landmarks the instrument model and the protocol are measured from.
#include <Eigen/Core>
#include <array>
#include <optional>

#include "model/anatomy/centerline.h"
#include "model/geometry/sdf_grid.h"

namespace endoguide {

struct Landmarks {
  Eigen::Vector3d entry;                   // reference point r: top of the trachea model, mm
  Eigen::Vector3d tracheaAxis;             // unit, from the entry toward the carina
  Eigen::Vector3d carina;                  // main carina: the first bifurcation node, mm
  Eigen::Vector3d carinaRidge;             // on the wall between the two main bronchi, mm
  int trachea = 0;                         // branch index of the trachea
  bool hasCarina = false;                  // false for unbranched tubes (phantoms)
  std::array<int, 2> mainBronchi{-1, -1};  // branch indices of the two main bronchi
  std::array<Eigen::Vector3d, 2> mainBronchusDirection;  // unit, away from the carina
};

// Landmarks of a centerline graph whose root is the trachea and whose root
// ends in the main carina; the ridge is found on the SDF. `entry`, if
// given, overrides the root's start. An unbranched root (a tube phantom)
// has no carina: carina = ridge = the root's end. Throws InputError if the
// entry is not inside the lumen.
Landmarks computeLandmarks(const CenterlineGraph& graph, const SdfGrid& sdf,
                           const std::optional<Eigen::Vector3d>& entry, const std::string& source);

}  // namespace endoguide
