#include "planning/needle_scans.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "model/base/parallel_tasks.h"

namespace endoguide {

namespace {

void scanViewpoint(const TipGeometry& tip, const Eigen::Isometry3d& frame,
                   const Eigen::Vector3d& passive, int p,
                   const std::vector<Eigen::Vector3d>& targets, const SdfGrid* sdf,
                   const ScanOptions& o, Scans& out) {
  if (o.model == TipModel::Collision) {
    CollisionTip coll(tip, *sdf, frame, o.wallMarginMm, passive);
    for (const Eigen::Vector3d& t : targets)
      if (const auto n = coll.align(t))
        out.add(n->alphaDeg - o.alphaZeroDeg, n->betaDeg, n->dMm, p);
  } else {
    for (const Eigen::Vector3d& t : targets)
      if (const auto n = alignFree(tip, frame, t))
        out.add(n->alphaDeg - o.alphaZeroDeg, n->betaDeg, n->dMm, p);
  }
}

double wrapInto(double a, double center) {
  a = center + std::remainder(a - center, 360.0);
  return a <= center - 180 ? a + 360 : a;
}

double circularMeanDeg(const std::vector<double>& deg) {
  double s = 0, c = 0;
  for (double a : deg) s += std::sin(a * M_PI / 180), c += std::cos(a * M_PI / 180);
  return std::atan2(s, c) * 180 / M_PI;
}

}  // namespace

double alphaWindowCenter(const Scans& scans) {
  if (scans.rows() == 0) return 0;
  const double m = circularMeanDeg(scans.alphaDeg);
  return std::abs(m) > 90 ? std::round(m) : 0;
}

Scans scanTargets(const TipGeometry& tip, const std::vector<Eigen::Isometry3d>& frames,
                  const std::vector<Eigen::Vector3d>& targets, const SdfGrid* sdf,
                  const ScanOptions& o, const std::vector<Eigen::Vector3d>& passive) {
  if (o.model == TipModel::Collision && !sdf)
    throw std::logic_error("scanTargets: f_coll needs the SDF");
  if (!passive.empty() && passive.size() != frames.size())
    throw std::logic_error("scanTargets: one passive direction per frame");
  const int n = int(frames.size());
  std::vector<Scans> parts(n);  // one per viewpoint, joined in viewpoint order
  parallelTasks(n, o.threads, [&](int p, int) {
    scanViewpoint(tip, frames[p], passive.empty() ? Eigen::Vector3d::UnitZ() : passive[p], p,
                  targets, sdf, o, parts[p]);
  });
  Scans scans;
  scans.viewpoints = n;
  std::size_t rows = 0;
  for (const Scans& s : parts) rows += s.rows();
  scans.reserve(rows);
  for (const Scans& s : parts)
    for (std::size_t r = 0; r < s.rows(); ++r)
      scans.add(s.alphaDeg[r], s.betaDeg[r], s.dMm[r], s.viewpoint[r]);
  for (double& a : scans.alphaDeg) a = wrapInto(a, 0);
  const double center = alphaWindowCenter(scans);
  if (center != 0)
    for (double& a : scans.alphaDeg) a = wrapInto(a, center);
  for (std::vector<double>* axis : {&scans.alphaDeg, &scans.betaDeg, &scans.dMm})
    for (double& v : *axis) v = quantizeMicro(v);  // scans.csv reads back to these doubles
  return scans;
}

}  // namespace endoguide
