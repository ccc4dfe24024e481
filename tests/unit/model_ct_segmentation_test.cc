// CT segmentation on synthetic CTs voxelized from the real tree (issue 6):
// the auto seed lies in the trachea, region growing stops before the lung,
// the mask's surface lies on the true lumen, the pipeline pieces invert.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "model/anatomy/airway.h"
#include "model/anatomy/branch_table.h"
#include "model/anatomy/phantoms.h"
#include "model/ct/ct_distance.h"
#include "model/ct/ct_segmentation.h"
#include "model/ct/synthetic_ct.h"
#include "model/geometry/surface_from_sdf.h"
#include "tests/unit/model_ct_util.h"

namespace endoguide {
namespace {

const SyntheticCt& syntheticCt() {
  return testing::syntheticCt08();
}

const AirwaySegmentation& segmentation() {
  static const AirwaySegmentation seg =
      segmentAirway(syntheticCt().ct, findTracheaSeed(syntheticCt().ct));
  return seg;
}

// The true lumen: capsules of the tree, on a fine grid.
const SdfGrid& trueLumen() {
  static const SdfGrid sdf = [] {
    AirwayOptions o;
    o.sdfSpacing = 0.4;
    o.buildSurface = false;
    return airwayFromCenterline(syntheticCt().tree, "truth", o).sdf;
  }();
  return sdf;
}

TEST(CtSynthetic, HuValuesWhereTheTreeSaysSo) {
  const SyntheticCt& s = syntheticCt();
  Eigen::Vector3i v;
  ASSERT_TRUE(s.ct.nearestVoxel(s.tracheaPoint, &v));
  EXPECT_LT(s.ct.hu[std::size_t(s.ct.index(v.x(), v.y(), v.z()))], -900);
  ASSERT_TRUE(s.ct.nearestVoxel(s.lesionCenter, &v));
  EXPECT_NEAR(s.ct.hu[std::size_t(s.ct.index(v.x(), v.y(), v.z()))], 30, 80);
  // A corner far from the tree is lung parenchyma.
  EXPECT_NEAR(s.ct.hu[0], -850, 100);
  EXPECT_GE(s.tree.generations(), 6);
}

TEST(CtSegmentation, SeedFoundInTheTrachea) {
  const SyntheticCt& s = syntheticCt();
  const Eigen::Vector3d seed = findTracheaSeed(s.ct);
  const Branch& trachea = s.tree.branches[0];
  double d = 0;
  EXPECT_EQ(s.tree.nearestBranch(seed, &d), 0);
  EXPECT_LT(d, 0.5 * trachea.radii.front());
}

TEST(CtSegmentation, RegionStopsBeforeTheLung) {
  const SyntheticCt& s = syntheticCt();
  const AirwaySegmentation& seg = segmentation();
  const SdfGrid& truth = trueLumen();
  std::int64_t outside = 0;
  for (std::int64_t i = 0; i < s.ct.voxels(); ++i)
    if (seg.mask[std::size_t(i)] &&
        truth.value(s.ct.world(s.ct.ijk(i).cast<double>())) > 1.5 * s.ct.spacing.x())
      ++outside;
  RecordProperty("threshold_hu", std::to_string(seg.thresholdHu));
  RecordProperty("voxels", std::to_string(seg.voxels));
  std::printf("threshold %.0f HU, %ld voxels, leak stopped %d, outside %ld\n", seg.thresholdHu,
              long(seg.voxels), int(seg.leakStopped), long(outside));
  EXPECT_LT(double(outside), 1e-3 * double(seg.voxels));
  EXPECT_LT(seg.thresholdHu, -300);
  // The volume grows monotonically with the threshold.
  for (std::size_t i = 1; i < seg.curve.size(); ++i)
    EXPECT_GE(seg.curve[i].second, seg.curve[i - 1].second);
}

TEST(CtSegmentation, SurfaceLiesOnTheTrueLumen) {
  const SyntheticCt& s = syntheticCt();
  const AirwaySegmentation& seg = segmentation();
  const VoxelSdf v = maskDistance(seg.mask, s.ct, seg.lo, seg.hi, 4.0f, true);
  const SdfGrid sdf = resampleToWorld(v, s.ct, s.ct.spacing.x());
  const TriangleMesh mesh = surfaceFromSdf(sdf);
  const double top = s.ct.world(s.ct.dims.cast<double>()).z() - 3;
  double sum = 0, n = 0;
  for (const Eigen::Vector3f& p : mesh.vertices) {
    if (p.z() > top) continue;  // the cap where the trachea leaves the volume
    sum += std::abs(trueLumen().value(p.cast<double>()));
    n += 1;
  }
  const double mean = sum / n;
  std::printf("mean surface distance %.3f mm (%.2f voxel), %zu vertices\n", mean,
              mean / s.ct.spacing.x(), mesh.vertices.size());
  EXPECT_LE(mean, 0.5 * s.ct.spacing.x());
}

TEST(CtDistance, ExactTransformMatchesBruteForce) {
  // A few random feature voxels on an anisotropic grid.
  const Eigen::Vector3i dims(13, 9, 7);
  const Eigen::Vector3d spacing(0.7, 1.1, 2.0);
  std::vector<float> f(std::size_t(dims.prod()), std::numeric_limits<float>::infinity());
  const std::vector<Eigen::Vector3i> features = {{1, 2, 3}, {12, 0, 6}, {6, 8, 0}, {3, 3, 3}};
  auto at = [&](int i, int j, int k) { return std::size_t(i + dims.x() * (j + dims.y() * k)); };
  for (const auto& p : features) f[at(p.x(), p.y(), p.z())] = 0;
  squaredDistanceTransform(f, dims, spacing);
  for (int k = 0; k < dims.z(); ++k)
    for (int j = 0; j < dims.y(); ++j)
      for (int i = 0; i < dims.x(); ++i) {
        double best = 1e30;
        for (const auto& p : features)
          best = std::min(best,
                          (Eigen::Vector3d(i - p.x(), j - p.y(), k - p.z()).cwiseProduct(spacing))
                              .squaredNorm());
        ASSERT_NEAR(f[at(i, j, k)], best, 1e-3 * (1 + best));
      }
}

TEST(CtDistance, SameForEveryThreadCount) {
  const Eigen::Vector3i dims(40, 33, 29);
  std::vector<float> base(std::size_t(dims.prod()), std::numeric_limits<float>::infinity());
  for (std::size_t i = 0; i < base.size(); i += 997) base[i] = 0;
  std::vector<float> one = base;
  squaredDistanceTransform(one, dims, {0.7, 1.1, 2.0}, 1);
  for (int threads : {2, 3, 8}) {
    std::vector<float> f = base;
    squaredDistanceTransform(f, dims, {0.7, 1.1, 2.0}, threads);
    EXPECT_EQ(f, one) << threads;
  }
}

TEST(CtSynthetic, SameVolumeForEveryThreadCount) {
  SyntheticCtOptions o;
  o.spacing = 2.0;
  o.maxGeneration = 3;
  o.threads = 1;
  const CenterlineGraph tree = readBranchTable(builtinTreePath());
  const CtVolume one = makeSyntheticCt(tree, o).ct;
  for (int threads : {2, 5}) {
    o.threads = threads;
    EXPECT_EQ(makeSyntheticCt(tree, o).ct.hu, one.hu) << threads;
  }
}

}  // namespace
}  // namespace endoguide
