// Rigid registration of markers to a curve, modified Hausdorff distance, plane fit:
// known transforms come back, noise gives an MHD near its level, brute-force distances.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "model/geometry/rigid_registration.h"

namespace endoguide {
namespace {

// A chain of 20 mm links turning in 3D (no symmetry a registration could slide along).
Points3 bentChain(int links = 40) {
  Points3 p{Eigen::Vector3d::Zero()};
  Eigen::Matrix3d frame = Eigen::Matrix3d::Identity();
  for (int i = 0; i < links; ++i) {
    frame = frame * Eigen::AngleAxisd(0.25 * std::sin(0.3 * i), Eigen::Vector3d::UnitX()) *
            Eigen::AngleAxisd(0.15 * std::cos(0.17 * i), Eigen::Vector3d::UnitY());
    p.push_back(p.back() + 20.0 * frame.col(2));
  }
  return p;
}

Eigen::Isometry3d randomIsometry(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  const Eigen::Quaterniond q = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = q.toRotationMatrix();
  t.translation() = Eigen::Vector3d(n(rng), n(rng), n(rng)) * 300.0;
  return t;
}

// Markers every `spacing` mm from arc length s0 to s1, moved by `moved` and perturbed by sigma.
Points3 markers(const Points3& curve, double s0, double s1, double spacing,
                const Eigen::Isometry3d& moved, double sigma, std::mt19937& rng) {
  const std::vector<double> arc = arcLengths(curve);
  std::normal_distribution<double> n(0, 1);
  Points3 m;
  for (double s = s0; s <= s1 + 1e-9; s += spacing) {
    Eigen::Vector3d p = pointAtArcLength(curve, arc, s);
    if (sigma > 0) p += Eigen::Vector3d(n(rng), n(rng), n(rng)) * sigma;
    m.push_back(moved * p);
  }
  return m;
}

// Max displacement of the curve's vertices under the registration error T * G.
double curveError(const Points3& curve, const Eigen::Isometry3d& estimate,
                  const Eigen::Isometry3d& moved) {
  double e = 0;
  for (const Eigen::Vector3d& p : curve) e = std::max(e, (estimate * (moved * p) - p).norm());
  return e;
}

TEST(RigidRegistration, UmeyamaInvertsAKnownTransform) {
  std::mt19937 rng(1);
  const Points3 a = bentChain(10);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::Isometry3d g = randomIsometry(rng);
    Points3 b;
    for (const Eigen::Vector3d& p : a) b.push_back(g * p);
    const Eigen::Isometry3d t = umeyamaRigid(a, b);
    EXPECT_LT((t.matrix() - g.matrix()).norm(), 1e-9);
    EXPECT_NEAR(t.linear().determinant(), 1.0, 1e-12);  // a rotation, never a reflection
  }
}

TEST(RigidRegistration, ClosestPointMatchesBruteForce) {
  const Points3 curve = bentChain(12);
  const std::vector<double> arc = arcLengths(curve);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-60, 260);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d q(u(rng), u(rng), u(rng));
    double brute = INFINITY;
    for (double s = 0; s <= arc.back(); s += 0.01)
      brute = std::min(brute, (pointAtArcLength(curve, arc, s) - q).norm());
    const PolylinePoint c = closestPointOnPolyline(curve, q);
    EXPECT_LE(c.distanceMm, brute + 1e-9);
    EXPECT_NEAR(c.distanceMm, brute, 1e-3);
    EXPECT_NEAR((pointAtArcLength(curve, arc, c.arcLengthMm) - c.point).norm(), 0, 1e-9);
  }
}

TEST(RigidRegistration, ExactMarkersGiveTheTransformBack) {
  const Points3 curve = bentChain();
  std::mt19937 rng(3);
  for (int trial = 0; trial < 4; ++trial) {
    const Eigen::Isometry3d g = randomIsometry(rng);
    // A part of the instrument only (as markers cover it), in either order.
    Points3 m = markers(curve, 137, 637, 25, g, 0, rng);
    if (trial % 2) std::reverse(m.begin(), m.end());
    const CurveRegistration r = registerPointsToCurve(m, curve);
    EXPECT_LT(r.rmsMm, 1e-5);
    EXPECT_LT(curveError(curve, r.curveFromPoints, g), 1e-3);
    EXPECT_EQ(r.reversed, trial % 2 == 1);
  }
}

TEST(RigidRegistration, NoisyMarkersGiveTheTransformAndAnMhdNearTheNoise) {
  const Points3 curve = bentChain();
  std::mt19937 rng(4);
  for (double sigma : {0.2, 0.5, 1.0}) {
    for (int trial = 0; trial < 3; ++trial) {
      const Eigen::Isometry3d g = randomIsometry(rng);
      const Points3 m = markers(curve, 60, 760, 25, g, sigma, rng);
      const CurveRegistration r = registerPointsToCurve(m, curve);
      // 29 markers over 700 mm: the pose is known to a few sigma over the whole curve.
      EXPECT_LT(curveError(curve, r.curveFromPoints, g), 5 * sigma) << sigma;
      Points3 registered;
      for (const Eigen::Vector3d& p : m) registered.push_back(r.curveFromPoints * p);
      const HausdorffDistances h = modifiedHausdorff(registered, curve);
      // A marker's distance to the curve is the 2D part of the 3D noise: mean
      // sigma * sqrt(pi / 2) = 1.25 sigma, less what the fit absorbs.
      EXPECT_GT(h.meanAToB, 0.6 * sigma) << sigma;
      EXPECT_LT(h.meanAToB, 1.8 * sigma) << sigma;
      EXPECT_LE(r.rmsMm, r.initialRmsMm + 1e-12);  // LM never worsens its start
    }
  }
}

TEST(ModifiedHausdorff, SymmetricInvariantAndBlindToResampling) {
  std::mt19937 rng(6);
  const Points3 a = bentChain(15);
  const Points3 b = markers(a, 3, 290, 7, Eigen::Isometry3d::Identity(), 0, rng);
  const HausdorffDistances ab = modifiedHausdorff(a, b);
  const HausdorffDistances ba = modifiedHausdorff(b, a);
  EXPECT_DOUBLE_EQ(ab.modified, ba.modified);
  EXPECT_DOUBLE_EQ(ab.classic, ba.classic);
  // b lies on a: b -> a is zero; a -> b only sees a's ends beyond b's (3 mm and 10 mm).
  EXPECT_NEAR(ab.meanBToA, 0, 1e-9);
  EXPECT_NEAR(ab.classic, 10, 1e-9);
  const Eigen::Isometry3d g = randomIsometry(rng);
  Points3 ga, gb;
  for (const Eigen::Vector3d& p : a) ga.push_back(g * p);
  for (const Eigen::Vector3d& p : b) gb.push_back(g * p);
  EXPECT_NEAR(modifiedHausdorff(ga, gb).modified, ab.modified, 1e-9);
  // A shifted copy: every vertex is exactly the shift away (perpendicular to a planar chain).
  Points3 flat, lifted;
  for (int i = 0; i < 10; ++i) flat.emplace_back(10.0 * i, (i % 3) * 4.0, 0);
  for (const Eigen::Vector3d& p : flat) lifted.push_back(p + Eigen::Vector3d(0, 0, 1.5));
  EXPECT_NEAR(modifiedHausdorff(flat, lifted).modified, 1.5, 1e-12);
}

TEST(PlaneFit, RecoversATiltedPlane) {
  std::mt19937 rng(7);
  const Eigen::Isometry3d g = randomIsometry(rng);
  Points3 p;
  std::uniform_real_distribution<double> u(-100, 100);
  for (int i = 0; i < 15; ++i) {  // each (x, y) above and below: the plane z = 0 is exact
    const double x = u(rng), y = u(rng);
    p.push_back(g * Eigen::Vector3d(x, y, 0.5));
    p.push_back(g * Eigen::Vector3d(x, y, -0.5));
  }
  const PlaneFit f = fitPlane(p);
  EXPECT_NEAR(std::abs(f.normal.dot(g.linear().col(2))), 1, 1e-9);
  EXPECT_NEAR(f.rmsMm, 0.5, 1e-3);
  EXPECT_NEAR(f.maxMm, 0.5, 1e-3);
}

}  // namespace
}  // namespace endoguide
