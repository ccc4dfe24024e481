#pragma once
// The discrete ball-and-socket joint (Def. 1.4.4) as a precomputed look-up
// table of rotations (Eq. 1.7): F_{i+1} = F_i T(z l_i) R[c]. Entry 0 is the
// straight joint; entry 1 + (j - 1) u + i rotates by j theta about axis i,
// the axes equally spaced in the link's xy-plane (axis 0 = the link's x).
// Entries are ordered by increasing angle, hence increasing bending energy.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace endoguide {

using JointChoice = std::uint16_t;  // an index into a JointTable

struct JointTable {
  int u = 0, v = 0;                       // axes, increments per axis
  double theta = 0;                       // increment, rad
  std::vector<Eigen::Matrix3d> rotation;  // (u v + 1) rotations, link frame
  std::vector<double> kappa2;  // (u v + 1) curvature^2 (2 tan(j theta / 2))^2 (Def. 1.4.14)
  std::vector<int> increment;  // (u v + 1) j, 0 for the straight joint
  std::vector<int> axis;       // (u v + 1) i, -1 for the straight joint

  int size() const { return int(rotation.size()); }
  // All entries: the full joint (exact FST).
  std::vector<JointChoice> allChoices() const;
  // Straight plus the u entries of increment j (the (u, v)-approximation's tree j, Alg. 1.1).
  std::vector<JointChoice> ringChoices(int j) const;
};

JointTable makeJointTable(int u, int v, double thetaRad);

}  // namespace endoguide
