#pragma once
// Deformation energy of piecewise linear shapes (Def. 1.4.10-1.4.14):
// E = alpha sum kappa_i^2 + beta sum tau_i^2 over the joints, with
// kappa = 2 tan(phi / 2) for the angle phi between adjacent links and
// tau = |b_{i-1} . n_i|, the binormal b = z_i x z_{i+1} / |.| and the
// principal normal n = (z_{i+1} - z_i) / |.| at each bent joint (the
// bisector direction of Def. 1.4.13). A straight joint has no osculating
// plane: it adds no torsion and the last bent joint's binormal carries over
// it (so a plane change across straight links still costs torsion).
#include <Eigen/Geometry>
#include <vector>

namespace endoguide {

struct TorsionState {
  Eigen::Vector3d binormal = Eigen::Vector3d::Zero();  // last bent joint's binormal, unit
  bool has = false;                                    // false until the first bent joint
};

// tau^2 of the joint from link direction z0 to z1 (unit), updating `state`;
// 0 for a straight joint. `bent` says whether the joint is bent at all.
inline double torsionSquared(const Eigen::Vector3d& z0, const Eigen::Vector3d& z1, bool bent,
                             TorsionState& state) {
  if (!bent) return 0;
  const Eigen::Vector3d b = z0.cross(z1).normalized();
  const Eigen::Vector3d n = (z1 - z0).normalized();
  const double tau = state.has ? state.binormal.dot(n) : 0.0;
  state.binormal = b;
  state.has = true;
  return tau * tau;
}

struct ShapeEnergy {
  double bending = 0;  // alpha sum kappa^2
  double torsion = 0;  // beta sum tau^2
  double total() const { return bending + torsion; }
};

// Energy of the chain whose links point along `directions` (unit, proximal
// to distal), the first joint measured from `startDirection` (the start link).
// Joints with an angle below `straightRad` count as straight.
ShapeEnergy shapeEnergy(const Eigen::Vector3d& startDirection,
                        const std::vector<Eigen::Vector3d>& directions, double alpha, double beta,
                        double straightRad = 1e-9);

}  // namespace endoguide
