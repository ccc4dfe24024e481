#include "model/ct/ct_plausibility.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "model/anatomy/branch_direction.h"
#include "model/base/parallel_tasks.h"

namespace endoguide {

namespace {

double medianRadius(const Branch& b) {
  std::vector<double> r = b.radii;
  std::nth_element(r.begin(), r.begin() + std::ptrdiff_t(r.size() / 2), r.end());
  return r[r.size() / 2];
}

// Parenchyma on each side of the plane x = splitX (LPS: -x is the patient's
// right), mL: voxels whose 3x3 in-plane mean lies in the lung window, on
// every second voxel in-plane and slices about 2 mm apart.
std::array<double, 2> lungVolumes(const CtVolume& ct, double splitX, const PlausibilityLimits& l) {
  const int nx = ct.dims.x(), ny = ct.dims.y(), nz = ct.dims.z();
  const int sk = std::max(1, int(std::lround(2.0 / ct.spacing.z())));
  const int slices = (nz + sk - 1) / sk;
  std::vector<std::array<double, 2>> perSlice(std::size_t(slices), {0, 0});
  const double voxelMl = ct.spacing.prod() * 4 * sk / 1000;
  const Eigen::RowVector3d xRow = ct.direction.row(0).cwiseProduct(ct.spacing.transpose());
  parallelTasks(slices, 0, [&](int task, int) {
    const int k = task * sk;
    const std::int16_t* s = ct.hu.data() + std::size_t(ct.index(0, 0, k));
    for (int j = 1; j + 1 < ny; j += 2)
      for (int i = 1; i + 1 < nx; i += 2) {
        int sum = 0;
        for (int b = -1; b <= 1; ++b)
          for (int a = -1; a <= 1; ++a) sum += s[(j + b) * nx + i + a];
        const double mean = sum / 9.0;
        if (mean < l.lungLoHu || mean > l.lungHuHi) continue;
        const double x = ct.origin.x() + xRow.dot(Eigen::Vector3d(i, j, k));
        perSlice[std::size_t(task)][x < splitX ? 0 : 1] += voxelMl;
      }
  });
  std::array<double, 2> total{0, 0};
  for (const auto& v : perSlice) total[0] += v[0], total[1] += v[1];
  return total;
}

std::string fmt(const char* format, double a, double b = 0, double c = 0) {
  char s[200];
  std::snprintf(s, sizeof s, format, a, b, c);
  return s;
}

}  // namespace

nlohmann::json AirwayChecks::toJson() const {
  return {{"trachea", {{"passed", trachea}, {"length_mm", tracheaMm}}},
          {"carina",
           {{"passed", carina},
            {"main_bronchus_radii_mm", {bronchusRadiiMm[0], bronchusRadiiMm[1]}},
            {"angle_deg", angleDeg}}},
          {"lungs", {{"passed", lungs}, {"right_ml", lungMl[0]}, {"left_ml", lungMl[1]}}},
          {"passed", passed()},
          {"failure", failure}};
}

AirwayChecks checkAirway(const CtVolume& ct, const CenterlineGraph& graph,
                         const PlausibilityLimits& l) {
  AirwayChecks c;
  auto fail = [&](const std::string& why) {
    if (c.failure.empty()) c.failure = why + ": is this a chest CT?";
  };
  if (graph.branches.empty()) {
    fail("no airway tree found");
    return c;
  }
  const Branch& root = graph.branches[std::size_t(graph.root())];
  c.tracheaMm = root.length();
  c.trachea = c.tracheaMm >= l.minTracheaMm;
  if (!c.trachea)
    fail(fmt("no trachea found (the airway's first tube is %.0f mm long, a trachea >= %.0f mm)",
             c.tracheaMm, l.minTracheaMm));
  std::vector<int> children = root.children;
  std::stable_sort(children.begin(), children.end(), [&](int a, int b) {
    return medianRadius(graph.branches[std::size_t(a)]) >
           medianRadius(graph.branches[std::size_t(b)]);
  });
  if (children.size() >= 2) {
    const Branch& a = graph.branches[std::size_t(children[0])];
    const Branch& b = graph.branches[std::size_t(children[1])];
    c.bronchusRadiiMm[0] = medianRadius(a), c.bronchusRadiiMm[1] = medianRadius(b);
    c.angleDeg =
        std::acos(std::clamp(leavingDirection(a).dot(leavingDirection(b)), -1.0, 1.0)) * 180 / M_PI;
    c.carina = c.bronchusRadiiMm[1] >= l.minBronchusRadiusMm && c.angleDeg >= l.minAngleDeg &&
               c.angleDeg <= l.maxAngleDeg;
  }
  if (!c.carina)
    fail(children.size() < 2
             ? std::string("no main carina found (the trachea does not divide)")
             : fmt("no main carina found (main bronchi of radius %.1f and %.1f mm, %.0f deg apart; "
                   "need >= 3 mm and 50-120 deg)",
                   c.bronchusRadiiMm[0], c.bronchusRadiiMm[1], c.angleDeg));
  const auto lungs = lungVolumes(ct, root.points.back().x(), l);
  c.lungMl[0] = lungs[0], c.lungMl[1] = lungs[1];
  c.lungs = lungs[0] >= l.minLungMl && lungs[1] >= l.minLungMl;
  if (!c.lungs)
    fail(
        fmt("no lung parenchyma on both sides (%.0f mL right, %.0f mL left between -975 and "
            "-600 HU; need %.0f mL each)",
            lungs[0], lungs[1], l.minLungMl));
  return c;
}

}  // namespace endoguide
