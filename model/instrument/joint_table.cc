#include "model/instrument/joint_table.h"

#include <Eigen/Geometry>
#include <cmath>
#include <stdexcept>

namespace endoguide {

JointTable makeJointTable(int u, int v, double thetaRad) {
  if (u < 1 || v < 1 || !(thetaRad > 0) || u * v + 1 > 65535)
    throw std::logic_error("joint table: bad u, v or theta");
  JointTable t;
  t.u = u;
  t.v = v;
  t.theta = thetaRad;
  t.rotation.push_back(Eigen::Matrix3d::Identity());
  t.kappa2.push_back(0);
  t.increment.push_back(0);
  t.axis.push_back(-1);
  for (int j = 1; j <= v; ++j)
    for (int i = 0; i < u; ++i) {
      const double phi = 2 * M_PI * i / u;
      const Eigen::Vector3d axis(std::cos(phi), std::sin(phi), 0);
      t.rotation.push_back(Eigen::AngleAxisd(j * thetaRad, axis).toRotationMatrix());
      const double kappa = 2 * std::tan(j * thetaRad / 2);
      t.kappa2.push_back(kappa * kappa);
      t.increment.push_back(j);
      t.axis.push_back(i);
    }
  return t;
}

std::vector<JointChoice> JointTable::allChoices() const {
  std::vector<JointChoice> c(rotation.size());
  for (std::size_t i = 0; i < c.size(); ++i) c[i] = JointChoice(i);
  return c;
}

std::vector<JointChoice> JointTable::ringChoices(int j) const {
  std::vector<JointChoice> c{0};
  for (int i = 0; i < u; ++i) c.push_back(JointChoice(1 + (j - 1) * u + i));
  return c;
}

}  // namespace endoguide
