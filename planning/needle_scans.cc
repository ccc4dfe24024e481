#include "planning/needle_scans.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <thread>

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
  int threads = o.threads > 0 ? o.threads : int(std::max(1u, std::thread::hardware_concurrency()));
  threads = std::max(1, std::min(threads, n));
  std::vector<Scans> parts(threads);
  std::vector<std::thread> pool;
  for (int w = 0; w < threads; ++w)
    pool.emplace_back([&, w] {
      for (int p = w * n / threads; p < (w + 1) * n / threads; ++p)
        scanViewpoint(tip, frames[p], passive.empty() ? Eigen::Vector3d::UnitZ() : passive[p], p,
                      targets, sdf, o, parts[w]);
    });
  for (auto& t : pool) t.join();
  Scans scans;
  scans.viewpoints = n;
  std::size_t rows = 0;
  for (const Scans& s : parts) rows += s.rows();
  scans.reserve(rows);
  for (const Scans& s : parts)  // contiguous viewpoint ranges, in order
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
