// Vessels on a contrast CT (model/ct/ct_vessels.h) and the needle tracks'
// clearance from them (planning/vessel_clearance.h): a vessel placed where
// we know it is found at the right distance; specks, bone and a
// non-contrast CT are not vessels; the needles keep their distance, and a
// vessel across the best needle changes the plan.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "model/ct/ct_vessels.h"
#include "model/instrument/endoscope_spec.h"
#include "planning/k_coverage.h"
#include "planning/needle_grid.h"
#include "planning/needle_scans.h"
#include "planning/vessel_clearance.h"

namespace endoguide {
namespace {

// Soft tissue (+40 HU) at 0.5 mm, origin at world (-40, -40, 60) so that the box covers
// the GIF-100's needle reach ahead of an identity first-sleeve frame.
CtVolume tissue() {
  CtVolume ct;
  ct.dims = {160, 160, 160};
  ct.spacing = {0.5, 0.5, 0.5};
  ct.origin = {-40, -40, 60};
  ct.hu.assign(std::size_t(ct.voxels()), 40);
  return ct;
}

double segmentDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                       const Eigen::Vector3d& b) {
  const double l2 = (b - a).squaredNorm();
  const double t = l2 > 0 ? std::clamp((p - a).dot(b - a) / l2, 0.0, 1.0) : 0.0;
  return (p - (a + t * (b - a))).norm();
}

// A vessel: HU inside the capsule a-b of radius r (voxel centres).
void paintVessel(CtVolume& ct, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double r,
                 int hu) {
  for (int k = 0; k < ct.dims.z(); ++k)
    for (int j = 0; j < ct.dims.y(); ++j)
      for (int i = 0; i < ct.dims.x(); ++i)
        if (segmentDistance(ct.world({double(i), double(j), double(k)}), a, b) <= r)
          ct.hu[std::size_t(ct.index(i, j, k))] = std::int16_t(hu);
}

TEST(PlanningVesselClearance, AVesselWhereWePutItAtTheRightDistance) {
  CtVolume ct = tissue();
  const Eigen::Vector3d a(10, -30, 100), b(10, 30, 100);  // along y, 5 mm radius, at x = 10
  paintVessel(ct, a, b, 5, 320);
  const VesselMap m = mapVessels(ct, {0, 0, 100});
  ASSERT_TRUE(m.contrast) << m.note;
  EXPECT_EQ(m.regions, 1);
  EXPECT_NEAR(m.volumeMm3, M_PI * 25 * 60 + 4.0 / 3 * M_PI * 125, 0.08 * M_PI * 25 * 60);
  std::mt19937_64 rng(3);
  for (int t = 0; t < 200; ++t) {
    const Eigen::Vector3d p(-20 + 40 * double(rng() >> 11) * 0x1.0p-53,
                            -20 + 40 * double(rng() >> 11) * 0x1.0p-53,
                            80 + 40 * double(rng() >> 11) * 0x1.0p-53);
    const double truth = std::max(0.0, segmentDistance(p, a, b) - 5);
    if (truth > 30) continue;
    // Voxel quantization: the nearest vessel voxel centre within a voxel of the surface.
    EXPECT_NEAR(m.clearance(ct, p), truth, 0.75) << p.transpose();
  }
}

TEST(PlanningVesselClearance, SpecksBoneAndNonContrastAreNotVessels) {
  CtVolume ct = tissue();
  paintVessel(ct, {-10, 0, 90}, {-10, 0, 90}, 1.0, 320);  // a calcified speck, ~4 mm^3
  // A vertebra: marrow in the window inside cortical bone.
  paintVessel(ct, {15, -10, 110}, {15, 10, 110}, 8, 1200);
  paintVessel(ct, {15, -10, 110}, {15, 10, 110}, 6.5, 250);
  VesselMap m = mapVessels(ct, {0, 0, 100});
  EXPECT_FALSE(m.contrast) << m.note;
  EXPECT_EQ(m.rejectedSmall, 1);
  EXPECT_EQ(m.rejectedBone, 1);
  EXPECT_NE(m.note.find("non-contrast"), std::string::npos);
  EXPECT_EQ(m.clearance(ct, {0, 0, 100}), m.capMm);
  // The same vessel without contrast (blood +40 HU): nothing found.
  CtVolume plain = tissue();
  paintVessel(plain, {10, -30, 100}, {10, 30, 100}, 5, 45);
  EXPECT_FALSE(mapVessels(plain, {0, 0, 100}).contrast);
}

// Scans of a node 25 mm ahead of 40 jittered first-sleeve frames (f_free, GIF-100).
struct Site {
  EndoscopeSpec spec = readEndoscopeSpec(std::string(ENDOGUIDE_SOURCE_DIR) +
                                         "/assets/endoscopes/olympus-gif-100.json");
  TipGeometry tip = tipGeometry(spec);
  std::vector<Eigen::Isometry3d> frames;
  Scans scans;
};

const Site& site() {
  static const Site s = [] {
    Site s;
    std::mt19937_64 rng(11);
    auto u = [&](double lo, double hi) { return lo + (hi - lo) * double(rng() >> 11) * 0x1.0p-53; };
    for (int p = 0; p < 40; ++p) {
      Eigen::Isometry3d f = Eigen::Isometry3d::Identity();
      const Eigen::Vector3d axis = Eigen::Vector3d(u(-1, 1), u(-1, 1), u(-1, 1)).normalized();
      f.linear() = Eigen::AngleAxisd(u(0, 3) * M_PI / 180, axis).toRotationMatrix();
      f.translation() = Eigen::Vector3d(u(-0.8, 0.8), u(-0.8, 0.8), u(-0.8, 0.8));
      s.frames.push_back(f);
    }
    std::vector<Eigen::Vector3d> targets;
    while (targets.size() < 800) {
      const Eigen::Vector3d q(u(-1, 1), u(-1, 1), u(-1, 1));
      if (q.norm() <= 1) targets.push_back(Eigen::Vector3d(12, 0, 118) + 4 * q);
    }
    ScanOptions o;
    o.model = TipModel::Free;
    s.scans = scanTargets(s.tip, s.frames, targets, nullptr, o);
    return s;
  }();
  return s;
}

TEST(PlanningVesselClearance, NeedlesKeepTheirDistanceAndAVesselAcrossTheBestNeedleMovesIt) {
  const Site& s = site();
  const CoverageProblem before = buildCoverage(s.scans, {});
  const CoverageSolution best = greedyKCoverage(before, 1);
  ASSERT_EQ(best.cells.size(), 1u);
  // The best needle's track from the frame it covers first: a vessel of 1.5 mm radius laid
  // across its middle, at right angles.
  const Eigen::Vector3d n = before.center(best.cells[0]);
  int v = 0;
  while (!(before.set(best.cells[0])[v / 64] >> (v % 64) & 1)) ++v;
  const Eigen::Vector3d from = needleTip(s.tip, s.frames[v], {n.x(), n.y(), 0});
  const Eigen::Vector3d to = needleTip(s.tip, s.frames[v], {n.x(), n.y(), n.z()});
  const Eigen::Vector3d mid = 0.5 * (from + to), dir = (to - from).normalized();
  const Eigen::Vector3d across = dir.cross(Eigen::Vector3d::UnitX()).normalized();
  CtVolume ct = tissue();
  paintVessel(ct, mid - 15 * across, mid + 15 * across, 1.5, 350);
  // A contrast CT shows its large vessels: an "aorta" well away from every track.
  paintVessel(ct, {-30, -30, 70}, {-30, 30, 70}, 6, 350);
  const VesselMap map = mapVessels(ct, {12, 0, 118});
  ASSERT_TRUE(map.contrast) << map.note;
  const double margin = 2;
  const VesselCheck check = checkVessels(map, ct, s.tip, s.frames, s.scans, 0, margin, 2);
  ASSERT_TRUE(check.done);
  EXPECT_GT(check.rejected, 0);
  EXPECT_LT(check.rejected, int(s.scans.rows()));
  // Thread count does not matter.
  EXPECT_EQ(checkVessels(map, ct, s.tip, s.frames, s.scans, 0, margin, 1).clearanceMm,
            check.clearanceMm);
  const Scans kept = scansClearOfVessels(s.scans, check);
  EXPECT_EQ(kept.rows() + check.rejected, s.scans.rows());
  // Every kept scan's track, recomputed alone, keeps the margin (brute force).
  for (std::size_t r = 0; r < kept.rows(); r += 37)
    EXPECT_GE(trackClearance(map, ct, s.tip, s.frames[kept.viewpoint[r]],
                             {kept.alphaDeg[r], kept.betaDeg[r], kept.dMm[r]}, 0),
              margin);
  const CoverageProblem after = buildCoverage(kept, {});
  const CoverageSolution moved = greedyKCoverage(after, 1);
  ASSERT_EQ(moved.cells.size(), 1u);
  EXPECT_NE(after.center(moved.cells[0]), n) << "the vessel crosses the best needle's track";
  // Far from the tracks the same vessel changes nothing.
  CtVolume far = tissue();
  paintVessel(far, {-30, -30, 70}, {-30, 30, 70}, 6, 350);
  const VesselMap farMap = mapVessels(far, {12, 0, 118});
  ASSERT_TRUE(farMap.contrast);
  EXPECT_EQ(checkVessels(farMap, far, s.tip, s.frames, s.scans, 0, margin).rejected, 0);
}

TEST(PlanningVesselClearance, ClockHoursAndNoGoSectors) {
  EXPECT_EQ(clockHourOfAlpha(0), 12);
  EXPECT_EQ(clockHourOfAlpha(90), 3);
  EXPECT_EQ(clockHourOfAlpha(-90), 9);
  EXPECT_EQ(clockHourOfAlpha(179), 6);
  EXPECT_EQ(clockHourOfAlpha(-16), 11);
  VesselCheck c;
  c.done = true;
  for (int h : {4, 5, 6, 9}) c.sectorScans[h % 12] = 10, c.sectorRejected[h % 12] = 8;
  c.sectorScans[7] = 10, c.sectorRejected[7] = 2;  // a few tracks at 7: not no-go
  EXPECT_EQ(noGoSectors(c), "4-6 o'clock, 9 o'clock");
  c.done = false;
  EXPECT_EQ(noGoSectors(c), "");
}

}  // namespace
}  // namespace endoguide
