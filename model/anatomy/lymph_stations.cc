#include "model/anatomy/lymph_stations.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <sstream>

#include "model/anatomy/branch_direction.h"

namespace endoguide {

namespace {

constexpr double kDeg = 180.0 / M_PI;
constexpr double kCrotchSlackDeg = 40;  // how far out of the two bronchi's plane 11 still holds

struct NearestPoint {
  double distance = std::numeric_limits<double>::infinity();  // to the centerline, mm
  double radius = 0;                                          // lumen radius there, mm
  double arcMm = 0;                                           // from the branch's start, mm
  Eigen::Vector3d point = Eigen::Vector3d::Zero();            // on the centerline, mm
};

NearestPoint nearestOn(const Branch& b, const Eigen::Vector3d& p) {
  NearestPoint best;
  double arc = 0;
  for (std::size_t i = 0; i + 1 < b.points.size(); ++i) {
    const Eigen::Vector3d a = b.points[i], e = b.points[i + 1] - a;
    const double len = e.norm();
    const double t = len > 0 ? std::clamp((p - a).dot(e) / (len * len), 0.0, 1.0) : 0.0;
    const Eigen::Vector3d q = a + t * e;
    if ((q - p).norm() < best.distance)
      best = {(q - p).norm(), b.radii[i] + t * (b.radii[i + 1] - b.radii[i]), arc + t * len, q};
    arc += len;
  }
  return best;
}

// The branch whose wall is nearest (centerline distance - radius).
int nearestWall(const CenterlineGraph& g, const Eigen::Vector3d& p, NearestPoint& at) {
  int best = -1;
  for (std::size_t b = 0; b < g.branches.size(); ++b) {
    const NearestPoint n = nearestOn(g.branches[b], p);
    if (best < 0 || n.distance - n.radius < at.distance - at.radius) best = int(b), at = n;
  }
  return best;
}

// The child of `b` with the larger subtree (the main continuation).
int mainChild(const CenterlineGraph& g, int b) {
  std::function<int(int)> size = [&](int i) {
    int n = 1;
    for (int c : g.branches[i].children) n += size(c);
    return n;
  };
  int best = -1;
  for (int c : g.branches[b].children)
    if (best < 0 || size(c) > size(best)) best = c;
  return best;
}

// The labelled branch `name`, else the main continuation of `parent`.
int labelledOr(const CenterlineGraph& g, const AirwayLabels& labels, const char* name, int parent) {
  const int b = labels.find(name);
  return b >= 0 ? b : parent >= 0 ? mainChild(g, parent) : -1;
}

// x (frame) where the chain of branches crosses height h going down; none
// if it never does.
std::optional<double> chainX(const CenterlineGraph& g, const std::vector<int>& chain,
                             const AirwayFrame& f, double h) {
  std::vector<Eigen::Vector3d> pts;
  for (int b : chain)
    if (b >= 0)
      for (const auto& p : g.branches[b].points) pts.push_back(f.local(p));
  for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
    const double z0 = pts[i].z(), z1 = pts[i + 1].z();
    if ((z0 - h) * (z1 - h) > 0 || z0 == z1) continue;
    const double t = (h - z0) / (z1 - z0);
    return pts[i].x() + t * (pts[i + 1].x() - pts[i].x());
  }
  return std::nullopt;
}

// Whether p lies in the angle between the two main children of `spur`'s
// branch end, within kInterlobarReachMm of the spur.
bool inCrotch(const CenterlineGraph& g, int spur, const Eigen::Vector3d& p) {
  if (spur < 0 || g.branches[spur].children.size() < 2) return false;
  const Eigen::Vector3d s = g.branches[spur].points.back(), v = p - s;
  const double reach = std::max(kInterlobarReachMm, 3 * g.branches[spur].radii.back());
  if (v.norm() > reach || v.norm() < 1e-9) return false;
  const int c1 = mainChild(g, spur);
  int c2 = -1;
  for (int c : g.branches[spur].children)
    if (c != c1 && (c2 < 0 || g.branches[c].radii.front() > g.branches[c2].radii.front())) c2 = c;
  const Eigen::Vector3d d1 = leavingDirection(g.branches[c1]),
                        d2 = leavingDirection(g.branches[c2]);
  auto angle = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * kDeg;
  };
  const double a1 = angle(v, d1), a2 = angle(v, d2), a12 = angle(d1, d2);
  return a1 < a12 && a2 < a12 && a1 + a2 <= a12 + kCrotchSlackDeg;
}

std::string mm(double v) {
  std::ostringstream s;
  s.precision(0);
  s << std::fixed << std::abs(v) << " mm";
  return s.str();
}

LymphStation paratracheal(const CenterlineGraph& g, const AirwayFrame& f, const Eigen::Vector3d& p,
                          LymphStation st) {
  const NearestPoint t = nearestOn(g.branches[0], p);
  const Eigen::Vector3d q = f.axes.transpose() * (p - t.point);
  st.airway = "trachea";
  if (q.y() > t.radius && std::abs(q.x()) < t.radius) {
    st.station = "3p", st.name = "retrotracheal";
    st.rule = "behind the trachea, between its lateral walls, " + mm(st.heightMm) +
              " above the main carina";
    return st;
  }
  const bool right = q.x() < t.radius;  // IASLC: R reaches the trachea's left lateral wall
  const std::string side = right ? "R" : "L", sideName = right ? "right" : "left";
  std::string level = "4", what = "lower paratracheal", border = "";
  if (st.heightMm > kStation2TopMm)
    level = "1", what = "low cervical / supraclavicular",
    border = "the 2 | 1 border (sternal notch) taken at " + mm(kStation2TopMm);
  else if (st.heightMm > kStation4TopMm)
    level = "2", what = "upper paratracheal",
    border = "the 4 | 2 border taken at " + mm(kStation4TopMm);
  else
    border = "the 4 | 2 border taken at " + mm(kStation4TopMm);
  st.station = level + side, st.name = sideName + " " + what;
  st.rule = mm(st.heightMm) + " above the main carina, " +
            (right ? "right of the trachea's left lateral wall" : "left of the trachea") + "; " +
            border + " above the carina (approximate: the vessels that draw it are not modelled)";
  return st;
}

}  // namespace

bool airwayFrame(const CenterlineGraph& g, const Landmarks& lm, const AirwayLabels& labels,
                 AirwayFrame& f) {
  if (!lm.hasCarina || labels.rightMainBronchus < 0 || labels.leftMainBronchus < 0) return false;
  const Eigen::Vector3d z = -lm.tracheaAxis.normalized();
  Eigen::Vector3d x = leavingDirection(g.branches[labels.leftMainBronchus]) -
                      leavingDirection(g.branches[labels.rightMainBronchus]);
  x -= x.dot(z) * z;
  if (x.norm() < 1e-9) return false;
  x.normalize();
  f.origin = lm.carina;
  f.axes.col(0) = x, f.axes.col(1) = z.cross(x), f.axes.col(2) = z;
  return true;
}

LymphStation lymphStation(const CenterlineGraph& g, const Landmarks& lm, const AirwayLabels& labels,
                          const Eigen::Vector3d& p) {
  LymphStation st;
  AirwayFrame f;
  NearestPoint at;
  const int nearest = nearestWall(g, p, at);
  st.wallDistanceMm = at.distance - at.radius;
  if (!airwayFrame(g, lm, labels, f)) {
    st.rule = "the airway has no main carina with named main bronchi: no station";
    return st;
  }
  const Eigen::Vector3d l = f.local(p);
  st.heightMm = l.z();
  if (st.heightMm > 0) return paratracheal(g, f, p, st);

  const int rmb = labels.rightMainBronchus, lmb = labels.leftMainBronchus;
  const int bi = labelledOr(g, labels, "BI", rmb), lll = labelledOr(g, labels, "LLL", lmb);
  const int rll = labelledOr(g, labels, "RLL", bi);
  const std::optional<double> xr = chainX(g, {rmb, bi, rll}, f, st.heightMm),
                              xl = chainX(g, {lmb, lll}, f, st.heightMm);
  if (xr && xl && *xr < l.x() && l.x() < *xl) {
    const double low = std::min(bi >= 0 ? f.local(g.branches[bi].points.back()).z() : -1e9,
                                f.local(g.branches[lmb].points.back()).z());
    st.airway = "main carina";
    if (st.heightMm >= low) {
      st.station = "7", st.name = "subcarinal";
      st.rule = mm(st.heightMm) +
                " below the main carina, between the main bronchi (the right one continued by "
                "the bronchus intermedius), above the lower lobe bronchi";
    } else {
      st.station = "8", st.name = "paraesophageal";
      st.rule = "between the lower lobe bronchi, below the bronchus intermedius";
    }
    return st;
  }

  const BranchLabel& lab = labels.branches[nearest];
  st.airway = lab.within;
  const std::string w = lab.within;
  const bool right = lab.side == "right" || (lab.side.empty() && l.x() < 0);
  const std::string side = right ? "R" : "L", sideName = right ? "right" : "left";
  auto set = [&](const std::string& s, const std::string& name, const std::string& rule) {
    st.station = s, st.name = name, st.rule = rule;
    return st;
  };
  const std::string beside = "nearest airway wall: " + (w.empty() ? "an unnamed bronchus" : w);
  if (w == "trachea")
    return set("4" + side, sideName + " lower paratracheal",
               beside + ", just below the carina's level");
  if (w == "RMB" || w == "LMB") {
    if (at.arcMm < kTracheobronchialAngleMm)
      return set("4" + side, sideName + " lower paratracheal",
                 beside + ", within " + mm(kTracheobronchialAngleMm) +
                     " of the carina (tracheobronchial angle; approximate: the " +
                     (right ? "azygos vein" : "left pulmonary artery") +
                     " that draws the 4 | 10 border is not modelled)");
    if (inCrotch(g, nearest, p))
      return set(right ? "11Rs" : "11L", sideName + " interlobar",
                 "in the angle between the " + std::string(right ? "RUL and BI" : "LUL and LLL"));
    return set("10" + side, sideName + " hilar", beside);
  }
  if (w == "BI" || w == "RUL" || w == "RML" || w == "RLL") {
    if (inCrotch(g, rmb, p))
      return set("11Rs", "right interlobar (superior)", "between RUL and BI");
    if (inCrotch(g, bi, p))
      return set("11Ri", "right interlobar (inferior)", "between RML and RLL");
    if (w == "BI") return set("11R", "right interlobar", beside);
    return set("12R", "right lobar", beside);
  }
  if (w == "LUL" || w == "LLL" || w == "lingula") {
    if (inCrotch(g, lmb, p)) return set("11L", "left interlobar", "between LUL and LLL");
    return set("12L", "left lobar", beside);
  }
  if (!w.empty()) {  // segmental
    const int named = labels.find(w);
    const int below =
        named >= 0 ? g.branches[nearest].generation - g.branches[named].generation : 0;
    return below <= 0 ? set("13" + side, sideName + " segmental", beside)
                      : set("14" + side, sideName + " subsegmental", beside);
  }
  const int gen = g.branches[nearest].generation;
  const std::string byGen = beside + " of generation " + std::to_string(gen) + " (by generation)";
  if (gen <= 1) return set("10" + side, sideName + " hilar", byGen);
  if (gen <= 3) return set("12" + side, sideName + " lobar", byGen);
  if (gen == 4) return set("13" + side, sideName + " segmental", byGen);
  return set("14" + side, sideName + " subsegmental", byGen);
}

}  // namespace endoguide
