#include "model/geometry/rigid_registration.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <unsupported/Eigen/LevenbergMarquardt>
#include <unsupported/Eigen/NumericalDiff>

namespace endoguide {

namespace {

// Closest point of segment [a, b] to q, as the fraction t in [0, 1].
double segmentParameter(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                        const Eigen::Vector3d& q) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  if (len2 <= 0) return 0;
  return std::clamp((q - a).dot(ab) / len2, 0.0, 1.0);
}

Eigen::Isometry3d isometryFromParams(const Eigen::VectorXd& x) {
  const Eigen::Vector3d w = x.tail<3>();
  const double angle = w.norm();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  if (angle > 0) t.linear() = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
  t.translation() = x.head<3>();
  return t;
}

// Residuals T(x) * T0 * p_i - closest point on the curve: 3 per point.
struct CurveResiduals : Eigen::DenseFunctor<double> {
  const Points3* points;
  const Points3* curve;
  Eigen::Isometry3d start;
  CurveResiduals(const Points3& p, const Points3& c, const Eigen::Isometry3d& t0)
      : DenseFunctor<double>(6, 3 * int(p.size())), points(&p), curve(&c), start(t0) {}
  int operator()(const InputType& x, ValueType& r) const {
    const Eigen::Isometry3d t = isometryFromParams(x) * start;
    for (size_t i = 0; i < points->size(); ++i) {
      const Eigen::Vector3d q = t * (*points)[i];
      r.segment<3>(3 * i) = q - closestPointOnPolyline(*curve, q).point;
    }
    return 0;
  }
};

double rms(const Points3& points, const Points3& curve, const Eigen::Isometry3d& t) {
  double sum = 0;
  for (const Eigen::Vector3d& p : points) {
    const double d = closestPointOnPolyline(curve, t * p).distanceMm;
    sum += d * d;
  }
  return std::sqrt(sum / double(points.size()));
}

struct Start {
  Eigen::Isometry3d transform;
  double rmsMm;
  double offsetMm;
  bool reversed;
};

// Umeyama starts for every offset and both orders, lowest rms first.
std::vector<Start> umeyamaStarts(const Points3& points, const Points3& curve, double stepMm) {
  const std::vector<double> curveArc = arcLengths(curve);
  std::vector<Start> starts;
  for (bool reversed : {false, true}) {
    Points3 ordered = points;
    if (reversed) std::reverse(ordered.begin(), ordered.end());
    const std::vector<double> sigma = arcLengths(ordered);
    const double slack = std::max(0.0, curveArc.back() - sigma.back());
    const int offsets = int(std::floor(slack / stepMm)) + 1;
    for (int k = 0; k <= offsets; ++k) {
      const double o = std::min(slack, k * stepMm);  // the last one is flush with the curve's end
      Points3 target(ordered.size());
      for (size_t i = 0; i < ordered.size(); ++i)
        target[i] = pointAtArcLength(curve, curveArc, o + sigma[i]);
      const Eigen::Isometry3d t = umeyamaRigid(ordered, target);
      starts.push_back({t, rms(points, curve, t), o, reversed});
    }
  }
  std::stable_sort(starts.begin(), starts.end(),
                   [](const Start& a, const Start& b) { return a.rmsMm < b.rmsMm; });
  return starts;
}

}  // namespace

std::vector<double> arcLengths(const Points3& polyline) {
  std::vector<double> arc(polyline.size(), 0.0);
  for (size_t i = 1; i < polyline.size(); ++i)
    arc[i] = arc[i - 1] + (polyline[i] - polyline[i - 1]).norm();
  return arc;
}

Eigen::Vector3d pointAtArcLength(const Points3& polyline, const std::vector<double>& arc,
                                 double s) {
  if (s <= 0 || polyline.size() == 1) return polyline.front();
  if (s >= arc.back()) return polyline.back();
  const size_t i = size_t(std::upper_bound(arc.begin(), arc.end(), s) - arc.begin());  // arc[i] > s
  const double len = arc[i] - arc[i - 1];
  const double t = len > 0 ? (s - arc[i - 1]) / len : 0;
  return polyline[i - 1] + t * (polyline[i] - polyline[i - 1]);
}

PolylinePoint closestPointOnPolyline(const Points3& polyline, const Eigen::Vector3d& q) {
  PolylinePoint best;
  best.point = polyline.front();
  best.distanceMm = (q - polyline.front()).norm();
  double arc = 0;
  for (size_t i = 1; i < polyline.size(); ++i) {
    const Eigen::Vector3d& a = polyline[i - 1];
    const Eigen::Vector3d& b = polyline[i];
    const double t = segmentParameter(a, b, q);
    const Eigen::Vector3d c = a + t * (b - a);
    const double d = (q - c).norm();
    const double len = (b - a).norm();
    if (d < best.distanceMm) best = {c, arc + t * len, d};
    arc += len;
  }
  return best;
}

Points3 subPolyline(const Points3& polyline, double s0, double s1) {
  const std::vector<double> arc = arcLengths(polyline);
  Points3 out{pointAtArcLength(polyline, arc, s0)};
  for (size_t i = 0; i < polyline.size(); ++i)
    if (arc[i] > s0 && arc[i] < s1) out.push_back(polyline[i]);
  out.push_back(pointAtArcLength(polyline, arc, s1));
  return out;
}

Eigen::Isometry3d umeyamaRigid(const Points3& src, const Points3& dst) {
  if (src.size() != dst.size() || src.size() < 3)
    throw std::invalid_argument("umeyamaRigid: needs >= 3 point pairs");
  Eigen::Matrix3Xd a(3, src.size()), b(3, dst.size());
  for (size_t i = 0; i < src.size(); ++i) {
    a.col(i) = src[i];
    b.col(i) = dst[i];
  }
  Eigen::Isometry3d t;
  t.matrix() = Eigen::umeyama(a, b, false);
  return t;
}

CurveRegistration registerPointsToCurve(const Points3& points, const Points3& curve,
                                        const CurveRegistrationOptions& options) {
  if (points.size() < 3 || curve.size() < 2)
    throw std::invalid_argument("registerPointsToCurve: needs >= 3 points and >= 2 vertices");
  const std::vector<Start> starts = umeyamaStarts(points, curve, options.offsetStepMm);
  CurveRegistration best;
  best.rmsMm = INFINITY;
  const int refine = std::min<int>(options.refineBest, int(starts.size()));
  for (int k = 0; k < refine; ++k) {
    CurveResiduals residuals(points, curve, starts[k].transform);
    Eigen::NumericalDiff<CurveResiduals> diff(residuals);
    Eigen::LevenbergMarquardt<Eigen::NumericalDiff<CurveResiduals>> lm(diff);
    lm.setMaxfev(options.maxFunctionEvals);
    lm.setXtol(1e-12);
    lm.setFtol(1e-12);
    Eigen::VectorXd x = Eigen::VectorXd::Zero(6);
    lm.minimize(x);
    const Eigen::Isometry3d t = isometryFromParams(x) * starts[k].transform;
    const double r = rms(points, curve, t);
    if (r < best.rmsMm) {
      best.curveFromPoints = t;
      best.rmsMm = r;
      best.initialRmsMm = starts[k].rmsMm;
      best.offsetMm = starts[k].offsetMm;
      best.reversed = starts[k].reversed;
      best.functionEvals = int(lm.nfev());
    }
  }
  return best;
}

HausdorffDistances modifiedHausdorff(const Points3& a, const Points3& b) {
  HausdorffDistances h;
  auto directed = [](const Points3& from, const Points3& to, std::vector<double>& d) {
    double sum = 0;
    for (const Eigen::Vector3d& p : from) {
      d.push_back(closestPointOnPolyline(to, p).distanceMm);
      sum += d.back();
    }
    return from.empty() ? 0.0 : sum / double(from.size());
  };
  h.meanAToB = directed(a, b, h.aToB);
  h.meanBToA = directed(b, a, h.bToA);
  h.modified = std::max(h.meanAToB, h.meanBToA);
  for (double d : h.aToB) h.classic = std::max(h.classic, d);
  for (double d : h.bToA) h.classic = std::max(h.classic, d);
  return h;
}

PlaneFit fitPlane(const Points3& points) {
  if (points.size() < 3) throw std::invalid_argument("fitPlane: needs >= 3 points");
  PlaneFit f;
  for (const Eigen::Vector3d& p : points) f.centroid += p;
  f.centroid /= double(points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& p : points) cov += (p - f.centroid) * (p - f.centroid).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  f.normal = eig.eigenvectors().col(0);  // smallest eigenvalue first
  double sum = 0;
  for (const Eigen::Vector3d& p : points) {
    const double d = std::abs((p - f.centroid).dot(f.normal));
    sum += d * d;
    f.maxMm = std::max(f.maxMm, d);
  }
  f.rmsMm = std::sqrt(sum / double(points.size()));
  return f;
}

}  // namespace endoguide
