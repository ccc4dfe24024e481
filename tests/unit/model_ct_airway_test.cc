// CT -> Airway on synthetic CTs of the real tree (issue 6): the carina, the
// generations, no leak, the surface on the true lumen, the centerline
// inside it, the lesion; the same world result whatever the storage order.
#include <gtest/gtest.h>

#include <cmath>

#include "model/base/error.h"
#include "model/ct/ct_airway.h"
#include "model/ct/ct_lesion.h"
#include "tests/unit/model_ct_util.h"

namespace endoguide {
namespace {

const CtAirway& ctAirway() {
  static const CtAirway a = airwayFromCt(testing::syntheticCt08().ct);
  return a;
}

const SdfGrid& trueLumen() {
  static const SdfGrid sdf = [] {
    AirwayOptions o;
    o.sdfSpacing = 0.4;
    o.buildSurface = false;
    return airwayFromCenterline(testing::syntheticCt08().tree, "truth", o).sdf;
  }();
  return sdf;
}

double volumeTop() {
  const CtVolume& ct = testing::syntheticCt08().ct;
  return ct.world(ct.dims.cast<double>() - Eigen::Vector3d::Ones()).z();
}

TEST(CtAirway, CarinaAndGenerationsRecovered) {
  const SyntheticCt& s = testing::syntheticCt08();
  const Airway& a = ctAirway().airway;
  const double carinaError = (a.landmarks.carina - s.tree.branches[0].points.back()).norm();
  std::printf("carina error %.2f mm, %zu branches, %d generations, threshold %.0f HU\n",
              carinaError, a.centerline.branches.size(), a.centerline.generations(),
              ctAirway().thresholdHu);
  EXPECT_LT(carinaError, 2.0);
  EXPECT_GE(a.centerline.generations(), 5);
  EXPECT_TRUE(a.landmarks.hasCarina);
  EXPECT_TRUE(ctAirway().seedFound);
  EXPECT_TRUE(ctAirway().leakStopped);
}

TEST(CtAirway, NoLeakIntoTheLung) {
  const SdfGrid& sdf = ctAirway().airway.sdf;
  std::int64_t inside = 0, far = 0;
  for (int k = 0; k < sdf.dims.z(); ++k)
    for (int j = 0; j < sdf.dims.y(); ++j)
      for (int i = 0; i < sdf.dims.x(); ++i)
        if (sdf.at(i, j, k) < 0) {
          ++inside;
          far += trueLumen().value(sdf.voxelCenter(i, j, k)) > 1.5 * sdf.spacing;
        }
  EXPECT_GT(inside, 50000);
  EXPECT_LT(double(far), 1e-3 * double(inside));
}

TEST(CtAirway, SurfaceWithinHalfAVoxelOfTheTrueLumen) {
  const TriangleMesh& mesh = ctAirway().airway.surface;
  double sum = 0, n = 0;
  for (const Eigen::Vector3f& p : mesh.vertices)
    if (p.z() < volumeTop() - 3) sum += std::abs(trueLumen().value(p.cast<double>())), n += 1;
  const double mean = sum / n, voxel = testing::syntheticCt08().ct.spacing.x();
  std::printf("mean surface distance %.3f mm = %.2f voxel over %zu triangles\n", mean, mean / voxel,
              mesh.triangles.size());
  EXPECT_LE(mean, 0.5 * voxel);
}

TEST(CtAirway, CenterlineRunsInsideTheTrueLumen) {
  for (const Branch& b : ctAirway().airway.centerline.branches)
    for (const Eigen::Vector3d& p : b.points)
      if (p.z() < volumeTop() - 3) EXPECT_LT(trueLumen().value(p), 0.5) << p.transpose();
}

TEST(CtAirway, LesionFromSeedAndWindow) {
  const SyntheticCt& s = testing::syntheticCt08();
  const SegmentedLesion lesion = segmentLesion(s.ct, s.lesionCenter + Eigen::Vector3d(1, -1, 0.5));
  const double trueVolume = 4.0 / 3.0 * M_PI * std::pow(s.lesionRadius, 3);
  EXPECT_LT((lesion.center - s.lesionCenter).norm(), 0.3);
  EXPECT_NEAR(lesion.volumeMm3, trueVolume, 0.1 * trueVolume);
  EXPECT_EQ(lesion.points.size(), lesion.voxels.size());
  ASSERT_FALSE(lesion.mesh.empty());
  double worst = 0;
  for (const Eigen::Vector3f& p : lesion.mesh.vertices)
    worst = std::max(worst, std::abs((p.cast<double>() - s.lesionCenter).norm() - s.lesionRadius));
  EXPECT_LT(worst, s.ct.spacing.x());
  // A window that takes in the lung leaks; a seed in the lumen is outside the window.
  LesionOptions wide;
  wide.loHu = -1000;
  EXPECT_THROW(segmentLesion(s.ct, s.lesionCenter, wide), InputError);
  EXPECT_THROW(segmentLesion(s.ct, s.tracheaPoint), InputError);
}

// The same CT stored with its i and k axes reversed (direction columns
// negated, origin at the other corner): the same airway in the world.
TEST(CtAirway, StorageOrderDoesNotMoveTheAnatomy) {
  SyntheticCtOptions o;
  o.spacing = 1.2;
  o.maxGeneration = 3;
  o.lesionRadius = 0;
  const CtVolume ct = makeSyntheticCt(readBranchTable(builtinTreePath()), o).ct;
  CtVolume flipped = ct;
  flipped.origin = ct.world(Eigen::Vector3d(ct.dims.x() - 1, 0, ct.dims.z() - 1));
  flipped.direction.col(0) *= -1, flipped.direction.col(2) *= -1;
  for (int k = 0; k < ct.dims.z(); ++k)
    for (int j = 0; j < ct.dims.y(); ++j)
      for (int i = 0; i < ct.dims.x(); ++i)
        flipped.hu[std::size_t(flipped.index(ct.dims.x() - 1 - i, j, ct.dims.z() - 1 - k))] =
            ct.hu[std::size_t(ct.index(i, j, k))];
  CtAirwayOptions options;
  options.airway.buildSurface = false;
  const CtAirway a = airwayFromCt(ct, options), b = airwayFromCt(flipped, options);
  EXPECT_EQ(a.voxels, b.voxels);
  EXPECT_EQ(a.thresholdHu, b.thresholdHu);
  EXPECT_LT((a.seed - b.seed).norm(), 1e-6);
  EXPECT_LT((a.airway.landmarks.carina - b.airway.landmarks.carina).norm(), 0.5);
  EXPECT_EQ(a.airway.centerline.branches.size(), b.airway.centerline.branches.size());
}

// Thick slices (an anisotropic CT, 0.8 x 0.8 x 1.6 mm): the same trachea and carina.
TEST(CtAirway, ThickSlices) {
  SyntheticCtOptions o;
  o.spacing = 0.8;
  o.sliceFactor = 2;
  o.maxGeneration = 4;
  o.lesionRadius = 0;
  const SyntheticCt s = makeSyntheticCt(readBranchTable(builtinTreePath()), o);
  ASSERT_NEAR(s.ct.spacing.z(), 1.6, 1e-9);
  CtAirwayOptions options;
  options.airway.buildSurface = false;
  const Airway a = airwayFromCt(s.ct, options).airway;
  const Branch& trachea = s.tree.branches[0];
  EXPECT_LT((a.landmarks.carina - trachea.points.back()).norm(), 2.0);
  // The root runs from the top of the volume to the carina.
  EXPECT_NEAR(a.centerline.branches[0].length(), (a.landmarks.entry - trachea.points.back()).norm(),
              10);
  EXPECT_GE(a.centerline.generations(), 4);
}

}  // namespace
}  // namespace endoguide
