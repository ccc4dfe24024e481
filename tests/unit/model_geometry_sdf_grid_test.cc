// SDF grids made to size (issue 11: the proximal extension's grown copy):
// makeGrid with `also` gives the lattice makeGrid then growGrid gives,
// growGrid keeps the old values on their lattice points and copies nothing
// when the grid covers the box already.
#include <gtest/gtest.h>

#include <random>

#include "model/anatomy/airway.h"
#include "model/anatomy/branch_table.h"
#include "model/anatomy/phantoms.h"
#include "model/anatomy/proximal_extension.h"
#include "model/geometry/capsule_union_sdf.h"
#include "model/geometry/sdf_grid.h"

namespace endoguide {
namespace {

TEST(SdfGrid, MadeUpFrontEqualsGrownAfterwards) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-30, 30);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector3d lo(u(rng), u(rng), u(rng));
    const Eigen::Vector3d hi = lo + Eigen::Vector3d(10 + u(rng) + 30, 40, 5 + u(rng) + 30);
    const double h = 0.5 + 0.05 * trial;
    const Eigen::Vector3d alsoLo(u(rng), u(rng), u(rng) - 40), alsoHi = alsoLo.array() + 20;
    SdfGrid grown = makeGrid(lo, hi, h, 4.0f);
    // Something written before growing stays on its lattice point.
    std::uniform_int_distribution<int> pick(0, int(grown.voxels()) - 1);
    std::vector<std::pair<Eigen::Vector3d, float>> written;
    for (int i = 0; i < 50; ++i) {
      const int n = pick(rng);
      const int x = n % grown.dims.x(), y = (n / grown.dims.x()) % grown.dims.y(),
                z = n / (grown.dims.x() * grown.dims.y());
      grown.set(x, y, z, -float(i) / 16);
      written.emplace_back(grown.voxelCenter(x, y, z), -float(i) / 16);
    }
    growGrid(grown, alsoLo, alsoHi);
    const SdfGrid upFront = makeGrid(lo, hi, h, 4.0f, Eigen::AlignedBox3d(alsoLo, alsoHi));
    EXPECT_EQ(upFront.dims, grown.dims);
    EXPECT_EQ(upFront.origin, grown.origin);  // bit for bit: the same arithmetic
    EXPECT_EQ(upFront.voxels(), grown.voxels());
    // Both cover the box and the original one.
    for (const Eigen::Vector3d& p : {lo, hi, alsoLo, alsoHi}) {
      EXPECT_TRUE((p.array() >= upFront.origin.array() - 1e-9).all());
      EXPECT_TRUE((p.array() <= upFront.maxCorner().array() + 1e-9).all());
    }
    for (const auto& [p, v] : written) {
      const Eigen::Vector3d g = (p - grown.origin) / h;
      const Eigen::Vector3i ijk = g.array().round().cast<int>();
      EXPECT_LT((g - ijk.cast<double>()).norm(), 1e-6);  // still a lattice point
      EXPECT_EQ(grown.at(ijk.x(), ijk.y(), ijk.z()), v);
    }
    const std::vector<float> all = denseValues(upFront);
    EXPECT_EQ(std::count(all.begin(), all.end(), 4.0f), std::ptrdiff_t(all.size()));
    EXPECT_EQ(upFront.valueBricks(), 0u);  // nothing written: tiles only
  }
}

TEST(SdfGrid, GrowingACoveredBoxCopiesNothing) {
  SdfGrid grid = makeGrid({0, 0, 0}, {20, 10, 30}, 0.5, 3.0f);
  grid.set(17, 0, 0, -1);
  const float* data = grid.brickValues(grid.brickNumber(2, 0, 0));
  const Eigen::Vector3i dims = grid.dims;
  growGrid(grid, {1, 1, 1}, {19, 9, 29});
  EXPECT_EQ(grid.brickValues(grid.brickNumber(2, 0, 0)), data);
  EXPECT_EQ(grid.dims, dims);
  EXPECT_EQ(grid.at(17, 0, 0), -1);
  const SdfGrid same = makeGrid({0, 0, 0}, {20, 10, 30}, 0.5, 3.0f, Eigen::AlignedBox3d());
  EXPECT_EQ(same.dims, dims);
}

// The real tree with r 200 mm above the carina (the source shows less: a
// 76 mm extension): airwayFromCenterline's grid, sized up front, holds the
// same values, bit for bit, as the grid made for the capsules and then grown
// by extendSdf (the flow before).
TEST(SdfGrid, TreeAirwaySizedUpFrontEqualsTheGrownOne) {
  const CenterlineGraph tree = readBranchTable(builtinTreePath());
  AirwayOptions o;
  o.sdfSpacing = 1.0;
  o.buildSurface = false;
  o.referenceAboveCarinaMm = 200;
  const Airway airway = airwayFromCenterline(tree, "tree", o);
  ASSERT_GT(airway.proximal.lengthMm, 10);
  std::vector<Capsule> capsules;
  Eigen::AlignedBox3d box;
  for (const Branch& b : tree.branches)
    for (std::size_t i = 0; i + 1 < b.points.size(); ++i) {
      const double r = std::max(b.radii[i], b.radii[i + 1]);
      capsules.push_back({b.points[i], b.points[i + 1], r});
      for (const Eigen::Vector3d& p : {b.points[i], b.points[i + 1]})
        box.extend(p - Eigen::Vector3d::Constant(r)).extend(p + Eigen::Vector3d::Constant(r));
    }
  SdfGrid grown = makeGrid(box.min(), box.max(), o.sdfSpacing, o.band);
  rasterizeCapsuleUnion(capsules, grown);
  const Eigen::Vector3i before = grown.dims;
  extendSdf(planProximalExtension(tree, o.referenceAboveCarinaMm), grown);
  EXPECT_NE(grown.dims, before);  // the old flow grows (copies)
  EXPECT_EQ(airway.sdf.dims, grown.dims);
  EXPECT_EQ(airway.sdf.origin, grown.origin);
  ASSERT_EQ(airway.sdf.voxels(), grown.voxels());
  std::size_t differ = 0;
  float worst = 0;
  for (int k = 0; k < grown.dims.z(); ++k)
    for (int j = 0; j < grown.dims.y(); ++j)
      for (int i = 0; i < grown.dims.x(); ++i)
        if (airway.sdf.at(i, j, k) != grown.at(i, j, k)) {
          ++differ;
          worst = std::max(worst, std::abs(airway.sdf.at(i, j, k) - grown.at(i, j, k)));
        }
  EXPECT_EQ(differ, 0u) << "largest difference " << worst << " mm";
  EXPECT_TRUE(sameValues(airway.sdf, grown));
}

}  // namespace
}  // namespace endoguide
