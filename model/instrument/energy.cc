#include "model/instrument/energy.h"

#include <cmath>

namespace endoguide {

ShapeEnergy shapeEnergy(const Eigen::Vector3d& startDirection,
                        const std::vector<Eigen::Vector3d>& directions, double alpha, double beta,
                        double straightRad) {
  ShapeEnergy e;
  TorsionState state;
  Eigen::Vector3d prev = startDirection.normalized();
  for (const Eigen::Vector3d& d : directions) {
    const Eigen::Vector3d z = d.normalized();
    const double phi = std::atan2(prev.cross(z).norm(), prev.dot(z));
    const bool bent = phi > straightRad;
    const double kappa = bent ? 2 * std::tan(phi / 2) : 0;
    e.bending += alpha * kappa * kappa;
    e.torsion += beta * torsionSquared(prev, z, bent, state);
    prev = z;
  }
  return e;
}

}  // namespace endoguide
