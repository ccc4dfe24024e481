#include "planning/vessel_clearance.h"

#include <algorithm>
#include <cmath>

#include "model/base/parallel_tasks.h"

namespace endoguide {

double trackClearance(const VesselMap& vessels, const CtVolume& ct, const TipGeometry& tip,
                      const Eigen::Isometry3d& f, const NeedleParameters& n, double alphaZeroDeg) {
  const NeedleParameters model{n.alphaDeg + alphaZeroDeg, n.betaDeg, n.dMm};
  const Eigen::Vector3d from = needleTip(tip, f, {model.alphaDeg, model.betaDeg, 0});
  const Eigen::Vector3d to = needleTip(tip, f, model);
  const int steps = std::max(1, int(std::ceil((to - from).norm() / kTrackStepMm)));
  double least = vessels.capMm;
  for (int s = 0; s <= steps; ++s)
    least = std::min(least, vessels.clearance(ct, from + (to - from) * (double(s) / steps)));
  return least;
}

int clockHourOfAlpha(double alphaDeg) {
  const int h = int(std::lround(alphaDeg / 30.0)) % 12;
  return h <= 0 ? h + 12 : h;
}

VesselCheck checkVessels(const VesselMap& vessels, const CtVolume& ct, const TipGeometry& tip,
                         const std::vector<Eigen::Isometry3d>& frames, const Scans& scans,
                         double alphaZeroDeg, double marginMm, int threads) {
  VesselCheck c;
  c.marginMm = marginMm;
  c.note = vessels.note;
  if (!vessels.contrast) return c;
  c.done = true;
  c.clearanceMm.assign(scans.rows(), float(vessels.capMm));
  // Rows are grouped by viewpoint: one task per viewpoint's run of rows.
  std::vector<std::size_t> start(std::size_t(scans.viewpoints) + 1, scans.rows());
  for (std::size_t r = scans.rows(); r-- > 0;) start[std::size_t(scans.viewpoint[r])] = r;
  for (int v = scans.viewpoints - 1; v >= 0; --v)
    start[std::size_t(v)] = std::min(start[std::size_t(v)], start[std::size_t(v) + 1]);
  parallelTasks(scans.viewpoints, threads, [&](int v, int) {
    for (std::size_t r = start[std::size_t(v)]; r < start[std::size_t(v) + 1]; ++r)
      c.clearanceMm[r] =
          float(trackClearance(vessels, ct, tip, frames[std::size_t(v)],
                               {scans.alphaDeg[r], scans.betaDeg[r], scans.dMm[r]}, alphaZeroDeg));
  });
  for (std::size_t r = 0; r < scans.rows(); ++r) {
    const int h = clockHourOfAlpha(scans.alphaDeg[r]) % 12;
    ++c.sectorScans[std::size_t(h)];
    if (c.clearanceMm[r] < marginMm) ++c.rejected, ++c.sectorRejected[std::size_t(h)];
  }
  return c;
}

Scans scansClearOfVessels(const Scans& scans, const VesselCheck& check) {
  if (!check.done) return scans;
  Scans out;
  out.viewpoints = scans.viewpoints;
  for (std::size_t r = 0; r < scans.rows(); ++r)
    if (check.clearanceMm[r] >= check.marginMm)
      out.add(scans.alphaDeg[r], scans.betaDeg[r], scans.dMm[r], scans.viewpoint[r]);
  return out;
}

std::string noGoSectors(const VesselCheck& check, double share) {
  if (!check.done) return "";
  std::vector<int> hours;
  for (int h = 1; h <= 12; ++h) {
    const int i = h % 12;
    if (check.sectorScans[std::size_t(i)] > 0 &&
        check.sectorRejected[std::size_t(i)] > share * check.sectorScans[std::size_t(i)])
      hours.push_back(h);
  }
  std::string out;
  for (std::size_t a = 0; a < hours.size();) {  // runs of consecutive hours
    std::size_t b = a;
    while (b + 1 < hours.size() && hours[b + 1] == hours[b] + 1) ++b;
    if (!out.empty()) out += ", ";
    out += std::to_string(hours[a]);
    if (b > a) out += "-" + std::to_string(hours[b]);
    out += " o'clock";
    a = b + 1;
  }
  return out;
}

}  // namespace endoguide
