#include "model/instrument/tip_alignment.h"

#include <cmath>
#include <limits>

#include "model/base/error.h"

namespace endoguide {

namespace {

constexpr double kDeg = M_PI / 180;

// Rz(alpha) Ry(beta): turn the shaft, then bend toward the turned +x.
Eigen::Matrix3d turnAndBend(double alphaDeg, double betaDeg) {
  return (Eigen::AngleAxisd(alphaDeg * kDeg, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(betaDeg * kDeg, Eigen::Vector3d::UnitY()))
      .toRotationMatrix();
}

// Wraps degrees into (-180, 180].
double wrapDeg(double a) {
  a = std::remainder(a, 360.0);
  return a <= -180 ? a + 360 : a;
}

}  // namespace

TipGeometry tipGeometry(const EndoscopeSpec& s) {
  if (!s.hasBendingSection)
    throw inputError(
        s.file, 0,
        "endoscope '" + s.name + "' has no bending section: needle alignment needs a bendable tip");
  TipGeometry g;
  g.centerFromSleeve1 = s.bendingSectionLength() - s.tipToBendingCenter;
  g.sleeve2BaseFromCenter = s.tipToBendingCenter - s.sleeve2Length;
  g.sleeve1Length = s.sleeve1Length;
  g.sleeve2Length = s.sleeve2Length;
  g.diameter = s.bendingDiameter;
  g.outlet = s.needleOutlet + Eigen::Vector3d(0, 0, g.sleeve2BaseFromCenter);
  g.direction = s.needleDirection.normalized();
  g.betaMinDeg = s.bendingRangeMinDeg;
  g.betaMaxDeg = s.bendingRangeMaxDeg;
  g.needleMaxMm = s.needleMaxLength;
  return g;
}

std::optional<NeedleParameters> tipAlignment(const TipGeometry& g,
                                             const Eigen::Isometry3d& worldFromSleeve1,
                                             const Eigen::Vector3d& target) {
  // t' = (F T(z l))^-1 t: the target in the centre frame C.
  const Eigen::Vector3d q =
      worldFromSleeve1.linear().transpose() * (target - worldFromSleeve1.translation()) -
      Eigen::Vector3d(0, 0, g.centerFromSleeve1);
  const Eigen::Vector3d& w = g.outlet;
  const Eigen::Vector3d& u = g.direction;
  // d: |w + d u| = |t'| (Eq. 1.26 for an axial outlet: d = |t'| - r).
  const double wu = w.dot(u), disc = wu * wu - w.squaredNorm() + q.squaredNorm();
  if (disc < 0) return std::nullopt;
  const double d = -wu + std::sqrt(disc);
  if (d < 0) return std::nullopt;
  const Eigen::Vector3d v = w + d * u;  // the needle tip, straight tip, unturned
  // beta: the bend that brings v's z to t''s z (Eq. 1.25 for an axial outlet).
  const double rho = std::hypot(v.x(), v.z());
  if (!(rho > 0) || std::abs(q.z()) > rho) return std::nullopt;
  const double beta = std::acos(std::clamp(q.z() / rho, -1.0, 1.0)) - std::atan2(v.x(), v.z());
  // alpha: the turn that brings the bent v into t''s direction in the
  // xy-plane (Eq. 1.24, signed: atan2 instead of arccos).
  const double a = v.x() * std::cos(beta) + v.z() * std::sin(beta);
  double alpha = 0;
  if (std::hypot(q.x(), q.y()) > 1e-12 || std::hypot(a, v.y()) > 1e-12)
    alpha = std::atan2(q.y(), q.x()) - std::atan2(v.y(), a);
  return NeedleParameters{wrapDeg(alpha / kDeg), beta / kDeg, d};
}

Eigen::Vector3d needleTip(const TipGeometry& g, const Eigen::Isometry3d& worldFromSleeve1,
                          const NeedleParameters& n) {
  const Eigen::Vector3d local =
      turnAndBend(n.alphaDeg, n.betaDeg) * (g.outlet + n.dMm * g.direction);
  return worldFromSleeve1 * (local + Eigen::Vector3d(0, 0, g.centerFromSleeve1));
}

Eigen::Isometry3d worldFromBentSleeve2(const TipGeometry& g,
                                       const Eigen::Isometry3d& worldFromSleeve1, double alphaDeg,
                                       double betaDeg) {
  Eigen::Isometry3d centerFromSleeve2 = Eigen::Isometry3d::Identity();
  centerFromSleeve2.linear() = turnAndBend(alphaDeg, betaDeg);
  centerFromSleeve2.translation() =
      centerFromSleeve2.linear() * Eigen::Vector3d(0, 0, g.sleeve2BaseFromCenter);
  return worldFromSleeve1 * Eigen::Translation3d(0, 0, g.centerFromSleeve1) * centerFromSleeve2;
}

std::optional<NeedleParameters> alignFree(const TipGeometry& g,
                                          const Eigen::Isometry3d& worldFromSleeve1,
                                          const Eigen::Vector3d& target) {
  const auto n = tipAlignment(g, worldFromSleeve1, target);
  if (!n || n->betaDeg < g.betaMinDeg || n->betaDeg > g.betaMaxDeg) return std::nullopt;
  if (g.needleMaxMm > 0 && n->dMm > g.needleMaxMm) return std::nullopt;
  return n;
}

CollisionTip::CollisionTip(const TipGeometry& g, const SdfGrid& sdf,
                           const Eigen::Isometry3d& worldFromSleeve1, double wallMarginMm,
                           const Eigen::Vector3d& passiveDirection, double stepDeg)
    : g_(g),
      sdf_(sdf),
      worldFromSleeve1_(worldFromSleeve1),
      margin_(wallMarginMm),
      step_(stepDeg),
      passive_(passiveDirection.normalized()) {}

bool CollisionTip::insideAlong(const Eigen::Vector3d& dir) const {
  const Eigen::Vector3d c(0, 0, g_.centerFromSleeve1);
  const Eigen::Vector3d top1 = worldFromSleeve1_ * Eigen::Vector3d(0, 0, g_.sleeve1Length);
  const Eigen::Vector3d base2 = worldFromSleeve1_ * (c + g_.sleeve2BaseFromCenter * dir);
  const Eigen::Vector3d tip =
      worldFromSleeve1_ * (c + (g_.sleeve2BaseFromCenter + g_.sleeve2Length) * dir);
  const double spacing = std::max(0.5, std::min(2.0, sdf_.spacing));
  // Every point must be inside: the order does not change the answer, only
  // how soon a point outside is found. Sleeve 2 first, from its tip (the
  // point that swings farthest), then the bending part from base 2 back.
  const int n2 = int(std::ceil((tip - base2).norm() / spacing));
  for (int i = n2; i >= 0; --i)
    if (sdf_.value(base2 + (tip - base2) * (double(i) / std::max(n2, 1))) > -margin_) return false;
  const int n1 = int(std::ceil((base2 - top1).norm() / spacing));
  for (int i = n1; i >= 0; --i)
    if (sdf_.value(top1 + (base2 - top1) * (double(i) / std::max(n1, 1))) > -margin_) return false;
  return true;
}

double CollisionTip::freeBendDeg(double alphaDeg, int sign) const {
  const double limit = sign > 0 ? g_.betaMaxDeg : -g_.betaMinDeg;
  double reached = -1;  // -1: not even the straight tip is free
  for (double b = 0; b <= limit + 1e-9; b += step_) {
    if (!insideAlong(turnAndBend(alphaDeg, sign * b) * Eigen::Vector3d::UnitZ())) break;
    reached = b;
  }
  return reached;
}

bool CollisionTip::swingFree(const Eigen::Vector3d& to) const {
  const Eigen::Vector3d from = passive_, u = to.normalized();
  const double angle = std::acos(std::clamp(from.dot(u), -1.0, 1.0));
  Eigen::Vector3d axis = from.cross(u);
  if (axis.norm() < 1e-12)
    axis = from.unitOrthogonal();  // parallel (or opposite): any great circle
  axis.normalize();
  const int n = std::max(1, int(std::ceil(angle / (step_ * kDeg))));
  // Every swing starts at the passive direction (a turn by 0 leaves it as it is): checked once.
  if (passiveInside_ < 0) passiveInside_ = insideAlong(from) ? 1 : 0;
  if (!passiveInside_) return false;
  // Every step must be inside (the order does not change the answer): the
  // target's direction first, the one farthest from the passive, then back.
  for (int i = n; i >= 1; --i)
    if (!insideAlong(Eigen::AngleAxisd(angle * i / n, axis) * from)) return false;
  return true;
}

std::optional<NeedleParameters> CollisionTip::align(const Eigen::Vector3d& target) {
  const auto n = alignFree(g_, worldFromSleeve1_, target);
  if (!n) return std::nullopt;
  const int a = int(std::floor(n->alphaDeg)), b = int(std::floor(n->betaDeg));
  const std::int64_t key = std::int64_t(a + 720) * 4096 + (b + 2048);
  auto it = swings_.find(key);
  if (it == swings_.end())
    it = swings_.emplace(key, swingFree(turnAndBend(a + 0.5, b + 0.5) * Eigen::Vector3d::UnitZ()))
             .first;
  if (!it->second) return std::nullopt;
  return n;
}

}  // namespace endoguide
