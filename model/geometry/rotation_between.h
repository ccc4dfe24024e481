#pragma once
// The shortest rotation taking one direction to another: Eigen's
// Quaterniond::FromTwoVectors, compiled once here. Its opposite-direction
// case instantiates a JacobiSVD, ~29 G instructions (~15 s) of compiling in
// every file that calls it; the same bits from one file.
#include <Eigen/Geometry>

namespace endoguide {

// `from`, `to`: any nonzero vectors (their lengths do not matter); a half turn
// about an axis normal to them when they are opposite.
Eigen::Quaterniond rotationBetween(const Eigen::Vector3d& from, const Eigen::Vector3d& to);

}  // namespace endoguide
