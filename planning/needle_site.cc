#include "planning/needle_site.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>

namespace endoguide {

namespace {

constexpr double kDeg = 180.0 / M_PI;
constexpr double kLineToleranceMm = 1.5;  // target points this near the needle's line count
constexpr double kMarchMm = 0.1;          // step looking for the wall along the needle, mm

// The first point along the needle (outlet + t dir, 0 <= t <= length) where
// the SDF turns non-negative, refined by bisection; none if it never does.
std::optional<double> wallCrossing(const SdfGrid& sdf, const Eigen::Vector3d& outlet,
                                   const Eigen::Vector3d& dir, double length) {
  double prev = 0;
  for (double t = kMarchMm; t <= length + 1e-9; t += kMarchMm) {
    if (sdf.value(outlet + t * dir) < 0) {
      prev = t;
      continue;
    }
    double lo = prev, hi = t;
    for (int i = 0; i < 20; ++i) {
      const double mid = 0.5 * (lo + hi);
      (sdf.value(outlet + mid * dir) < 0 ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  }
  return std::nullopt;
}

struct OnBranch {
  int branch = -1;
  double arcMm = 0;                                 // from the branch's start, mm
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // nearest centerline point, mm
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // local centerline direction, unit
};

// p projected onto branch `b`'s centerline.
OnBranch onBranch(const CenterlineGraph& g, int b, const Eigen::Vector3d& p) {
  OnBranch o;
  o.branch = b;
  const auto& pts = g.branches[b].points;
  double best = std::numeric_limits<double>::infinity(), arc = 0;
  for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
    const Eigen::Vector3d a = pts[i], e = pts[i + 1] - a;
    const double t = std::clamp((p - a).dot(e) / std::max(1e-12, e.squaredNorm()), 0.0, 1.0);
    const Eigen::Vector3d q = a + t * e;
    if ((q - p).norm() < best) {
      best = (q - p).norm();
      o.arcMm = arc + t * e.norm(), o.point = q, o.axis = e.normalized();
    }
    arc += e.norm();
  }
  return o;
}

std::string carinaAtEnd(const CenterlineGraph& g, const AirwayLabels& labels, int b) {
  if (b == g.root()) return "main carina";
  std::vector<std::string> names;
  for (int c : g.branches[b].children)
    if (!labels.branches[c].name.empty()) names.push_back(labels.branches[c].name);
  if (names.size() >= 2) return "carina " + names[0] + "/" + names[1];
  const std::string& own = labels.branches[b].within;
  return own.empty() ? "the next carina" : "carina at the end of the " + own;
}

// Wang's TBNA stations (Wang, Chest 1994) as they correspond to IASLC ones
// (Xia et al., Thorac Cancer 2015): W1/W3/W5 -> 4R, W4/W6 -> 4L, W2/W8/W10
// -> 7, W7/W9 -> 11R, W11 -> 11L; the puncture site picks among them.
std::string wangStation(const std::string& iaslc, const std::string& airway,
                        const std::string& wall, double heightMm) {
  const bool anterior = wall.rfind("anterior", 0) == 0;
  if (iaslc == "4R") {
    if (airway == "RMB") return "W5 right main bronchus";
    return anterior && heightMm < 15 ? "W1 anterior carina" : "W3 right paratracheal";
  }
  if (iaslc == "4L") return airway == "LMB" ? "W6 left main bronchus" : "W4 aortopulmonary window";
  if (iaslc == "7") {
    if (airway == "trachea") return "W2 posterior carina";
    return airway == "BI" ? "W10 sub-subcarina" : "W8 subcarina";
  }
  if (iaslc == "11Rs" || iaslc == "10R") return "W7 right upper hilar";
  if (iaslc == "11Ri" || iaslc == "11R") return "W9 right lower hilar";
  if (iaslc == "11L" || iaslc == "10L") return "W11 left hilar";
  return "";
}

void describeTargetAlong(const std::vector<Eigen::Vector3d>& targetPoints,
                         const Eigen::Vector3d& puncture, const Eigen::Vector3d& dir,
                         NeedleSite& s) {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  s.lineToTargetMm = targetPoints.empty() ? 0 : std::numeric_limits<double>::infinity();
  for (const auto& p : targetPoints) {
    centre += p / double(targetPoints.size());
    const double t = (p - puncture).dot(dir);
    const double off = (p - puncture - t * dir).norm();
    s.lineToTargetMm = std::min(s.lineToTargetMm, off);
    if (off > kLineToleranceMm) continue;
    s.nearMm = std::min(s.nearMm.value_or(t), t);
    s.farMm = std::max(s.farMm.value_or(t), t);
  }
  s.centreMm = (centre - puncture).dot(dir);
}

}  // namespace

NeedleSite needleSite(const Airway& airway, const AirwayLabels& labels, const TipGeometry& tip,
                      const Eigen::Isometry3d& worldFromSleeve1, const NeedleParameters& needle,
                      double rollZeroDeg, const std::vector<Eigen::Vector3d>& targetPoints,
                      const LymphStation& station, int scopeBranch) {
  NeedleSite s;
  const Eigen::Vector3d outlet =
      needleTip(tip, worldFromSleeve1, {needle.alphaDeg, needle.betaDeg, 0});
  const Eigen::Vector3d dir =
      (needleTip(tip, worldFromSleeve1, {needle.alphaDeg, needle.betaDeg, 1}) - outlet)
          .normalized();
  const double reach = tip.needleMaxMm > 0 ? tip.needleMaxMm : std::max(needle.dMm, 40.0);
  const std::optional<double> wall =
      wallCrossing(airway.sdf, outlet, dir, std::max(reach, needle.dMm));
  if (!wall) return s;
  s.reachesWall = true;
  s.outletToWallMm = *wall;
  s.puncture = outlet + *wall * dir;
  s.needleBeyondWallMm = needle.dMm - *wall;
  s.maxBeyondWallMm = tip.needleMaxMm > 0 ? tip.needleMaxMm - *wall : 0;

  const CenterlineGraph& g = airway.centerline;
  // The airway punctured is the one the scope is in (near a carina the
  // puncture itself may lie nearer the neighbour's centerline).
  const OnBranch on =
      onBranch(g, scopeBranch >= 0 ? scopeBranch : g.nearestBranch(outlet), s.puncture);
  const Branch& b = g.branches[on.branch];
  s.airway = labels.branches[on.branch].within;
  s.branchId = b.id;
  // The wall the needle is pushed into: its direction across the bronchus.
  // (The puncture's offset from the centerline misleads near a carina: the
  // centerline runs through the bifurcation node, and an RMB puncture into
  // the subcarinal space lay lateral of the RMB's first segment.) The wall's
  // outward normal (SDF gradient) for a needle along the bronchus.
  Eigen::Vector3d radial = dir - dir.dot(on.axis) * on.axis;
  if (!(radial.norm() > 0.05)) {
    radial = airway.sdf.gradient(s.puncture);
    radial -= radial.dot(on.axis) * on.axis;
  }
  // Medial is toward the midline: the bronchus' side by its label (near the
  // carina an RMB puncture can lie left of the carina node), else by its centerline.
  const std::string& side = labels.branches[on.branch].side;
  const bool left = side.empty() ? on.point.x() > airway.landmarks.carina.x() : side == "left";
  s.wall = wallName(radial.normalized(), on.axis, on.branch == g.root(), left);

  // The trachea and the main bronchi count from the main carina (where the
  // operator registered); other airways from the nearer of their carinas.
  const double toEnd = b.length() - on.arcMm;
  const bool central = on.branch == g.root() || b.parent == g.root();
  const bool fromStart = on.branch != g.root() && (central || on.arcMm <= toEnd);
  s.distalOfCarina = fromStart;
  s.fromCarinaMm = fromStart ? on.arcMm : toEnd;
  s.carina = fromStart ? carinaAtEnd(g, labels, b.parent) : carinaAtEnd(g, labels, on.branch);
  if (s.airway == "trachea" || s.airway == "RMB" || s.airway == "LMB")
    s.interspaces = int(std::lround(s.fromCarinaMm / kCartilageInterspaceMm));

  const Eigen::Vector3d n = airway.sdf.gradient(s.puncture).normalized();
  s.wallAngleDeg = 90 - std::acos(std::clamp(std::abs(n.dot(dir)), 0.0, 1.0)) * kDeg;

  // Clock hour in the image at rotation zero (render/camera.h: +x up, +y right).
  const Eigen::Isometry3d worldFromCamera =
      worldFromBentSleeve2(tip, worldFromSleeve1, rollZeroDeg, 0) *
      Eigen::Translation3d(0, 0, tip.sleeve2Length);
  const Eigen::Vector3d v = worldFromCamera.inverse() * s.puncture;
  if (std::hypot(v.x(), v.y()) > std::tan(5 / kDeg) * std::abs(v.z())) {
    double deg = std::atan2(v.y(), v.x()) * kDeg;
    if (deg < 0) deg += 360;
    double hour = deg / 30;
    if (hour < 0.5) hour += 12;
    s.clockHour = hour;
  }
  describeTargetAlong(targetPoints, s.puncture, dir, s);
  s.wang = wangStation(station.station, s.airway, s.wall, station.heightMm);
  return s;
}

std::string clockText(const std::optional<double>& hour) {
  if (!hour) return "ahead";
  int h = int(std::lround(*hour)) % 12;
  if (h == 0) h = 12;
  return std::to_string(h) + " o'clock";
}

std::string wallName(const Eigen::Vector3d& radial, const Eigen::Vector3d& axis, bool trachea,
                     bool leftOfMidline) {
  const Eigen::Vector3d a = axis.normalized();
  // Patient axes, each with its two wall names (positive direction first).
  const std::string ml[2] = {trachea         ? "left"
                             : leftOfMidline ? "lateral"
                                             : "medial",
                             trachea         ? "right"
                             : leftOfMidline ? "medial"
                                             : "lateral"};
  struct PatientAxis {
    Eigen::Vector3d e;
    std::string plus, minus;
  };
  std::array<PatientAxis, 3> axes = {PatientAxis{Eigen::Vector3d::UnitY(), "posterior", "anterior"},
                                     PatientAxis{Eigen::Vector3d::UnitX(), ml[0], ml[1]},
                                     PatientAxis{Eigen::Vector3d::UnitZ(), "superior", "inferior"}};
  // The two most across the bronchus span its cross-section (stable: ties keep y, x, z).
  std::stable_sort(axes.begin(), axes.end(), [&](const PatientAxis& p, const PatientAxis& q) {
    return std::abs(p.e.dot(a)) < std::abs(q.e.dot(a));
  });
  const Eigen::Vector3d u1 = (axes[0].e - axes[0].e.dot(a) * a).normalized();
  Eigen::Vector3d u2 = axes[1].e - axes[1].e.dot(a) * a;
  u2 = (u2 - u2.dot(u1) * u1).normalized();
  const double c1 = radial.dot(u1), c2 = radial.dot(u2);
  std::pair<double, std::string> parts[2] = {
      {std::abs(c1), c1 >= 0 ? axes[0].plus : axes[0].minus},
      {std::abs(c2), c2 >= 0 ? axes[1].plus : axes[1].minus}};
  if (parts[1].first > parts[0].first) std::swap(parts[0], parts[1]);
  if (parts[1].first < kWallPairRatio * parts[0].first) return parts[0].second;
  return parts[0].second + "-" + parts[1].second;
}

}  // namespace endoguide
