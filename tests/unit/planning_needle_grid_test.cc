// The needle grid of Appendix A.3 and the scans CSV.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include "model/geometry/triangle_mesh.h"
#include "planning/needle_grid.h"
#include "planning/target.h"

namespace endoguide {
namespace {

TEST(PlanningNeedleGrid, AnchorsAtFloorOfMinimumAndRoundsToNearest) {
  Scans s;
  s.viewpoints = 1;
  s.add(-7.3, 12.6, 3.2, 0);
  s.add(4.9, 30.0, 9.9, 0);
  const NeedleGrid g = needleGridFor(s, {});
  EXPECT_EQ(g.origin, Eigen::Vector3d(-8, 12, 3));
  // alpha -7.3 -> -8 (0.7 away, -3 is 4.3 away); 4.9 -> 2 (2.9 away) vs 7 (2.1): 7.
  EXPECT_EQ(g.nearest({-7.3, 12.6, 3.2}), Eigen::Vector3i(0, 0, 0));
  EXPECT_EQ(g.center(g.nearest({4.9, 30.0, 9.9})), Eigen::Vector3d(7, 32, 9));
  // Ties go up, as Matlab's interp1 'nearest': -5.5 is halfway between -8 and -3.
  EXPECT_EQ(g.nearest({-5.5, 12, 3}).x(), 1);
  // Grid floor(min) : cell : ceil(max) + cell has every nearest point inside.
  EXPECT_EQ(g.dims.x(), 4);  // -8 -3 2 7
  for (int a = 0; a < 3; ++a) EXPECT_LT(g.nearest({4.9, 30.0, 9.9})[a], g.dims[a]);
}

TEST(PlanningNeedleGrid, EveryRowLandsInACellWithinHalfACell) {
  std::mt19937_64 rng(3);
  Scans s;
  s.viewpoints = 50;
  for (int i = 0; i < 20000; ++i)
    s.add(360 * unitFromBits(rng()) - 180, 90 * unitFromBits(rng()), 40 * unitFromBits(rng()),
          int(rng() % 50));
  const CoverageProblem pr = buildCoverage(s, {4, 3, 1.5});
  int total = 0;
  for (int c = 0; c < pr.cells(); ++c) {
    total += pr.count[c];
    for (int a = 0; a < 3; ++a) EXPECT_LT(pr.index[c][a], pr.grid.dims[a]);
    if (c > 0) {
      EXPECT_LT(pr.grid.linear(pr.index[c - 1]), pr.grid.linear(pr.index[c]));
    }
  }
  EXPECT_LE(total, int(s.rows()));
  for (std::size_t r = 0; r < s.rows(); r += 97) {
    const Eigen::Vector3d n(s.alphaDeg[r], s.betaDeg[r], s.dMm[r]);
    const Eigen::Vector3d c = pr.grid.center(pr.grid.nearest(n));
    EXPECT_LE(((n - c).cwiseAbs().array() / pr.grid.cell.array()).maxCoeff(), 0.5 + 1e-12);
  }
}

TEST(PlanningNeedleGrid, ScansCsvRoundTrips) {
  Scans s;
  s.viewpoints = 3;
  s.add(-12.25, 33.5, 7.125, 0);
  s.add(179.5, 0.0, 0.5, 2);
  const auto path = std::filesystem::temp_directory_path() / "endoguide_scans_test.csv";
  writeScansCsv(s, path);
  const Scans r = readScansCsv(path.string());
  std::filesystem::remove(path);
  EXPECT_EQ(r.viewpoints, 3);
  EXPECT_EQ(r.alphaDeg, s.alphaDeg);
  EXPECT_EQ(r.viewpoint, s.viewpoint);
  EXPECT_EQ(scansCsv(s).substr(0, 34), "alpha_deg,beta_deg,d_mm,viewpoint\n");
}

// scans.csv's rows are formatted with std::to_chars, or from the integer k for a quantized
// value (the double nearest k / 1e6): byte for byte what "%.6f,%.6f,%.6f,%d" prints, on random
// doubles, rounding ties, signed zeros, tiny and huge values, and quantized values of every
// magnitude up to and beyond the integer path's bound (1e9).
TEST(PlanningNeedleGrid, ScansCsvRowsArePrintfsBytes) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> angle(-180, 180), exponent(-12, 300);
  std::vector<double> values = {0.0,    -0.0,   5e-7,        -5e-7,        0.0000015,
                                2.5e-6, 1e-300, 179.9999995, -179.9999995, 1.7976931348623157e308};
  for (int i = 0; i < 3000; ++i) values.push_back(angle(rng));
  for (int i = 0; i < 300; ++i) values.push_back((i % 2 ? -1 : 1) * std::pow(10.0, exponent(rng)));
  for (int i = 0; i < 300; ++i) values.push_back(quantizeMicro(angle(rng)));
  std::uniform_real_distribution<double> magnitude(-8, 9.5);
  for (int i = 0; i < 3000; ++i)
    values.push_back(quantizeMicro((i % 2 ? -1 : 1) * std::pow(10.0, magnitude(rng))));
  for (double v : {quantizeMicro(-1e-8), quantizeMicro(-4.9e-7), quantizeMicro(999999999.999999),
                   quantizeMicro(-999999999.999999), 1e9, -1e9, quantizeMicro(1e9 + 0.5)})
    values.push_back(v);
  Scans s;
  std::string expected = "alpha_deg,beta_deg,d_mm,viewpoint\n";
  std::vector<char> line(1100);
  for (std::size_t i = 0; i < values.size(); ++i) {
    const double a = values[i], b = values[(i * 7 + 3) % values.size()],
                 d = values[(i * 13 + 5) % values.size()];
    const int p = int(i % 1000);
    s.add(a, b, d, p);
    expected.append(line.data(), std::size_t(std::snprintf(line.data(), line.size(),
                                                           "%.6f,%.6f,%.6f,%d\n", a, b, d, p + 1)));
  }
  EXPECT_EQ(scansCsv(s), expected);
}

TEST(PlanningTarget, EllipsoidSamplesAreInsideAndDeterministic) {
  TargetEllipsoid e;
  e.center = {10, -20, 30};
  e.axes = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const auto a = sampleEllipsoid(e), b = sampleEllipsoid(e);
  ASSERT_EQ(a.size(), 5000u);
  EXPECT_EQ(a, b);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero(), extent = Eigen::Vector3d::Zero();
  for (const auto& p : a) {
    const Eigen::Vector3d local = e.axes.transpose() * (p - e.center);
    EXPECT_LE(local.cwiseQuotient(e.semiAxes).norm(), 1 + 1e-12);
    extent = extent.cwiseMax(local.cwiseAbs());
    mean += p / a.size();
  }
  EXPECT_LT((mean - e.center).norm(), 0.1);
  EXPECT_NEAR(extent.x(), 5, 0.1);  // 10 x 4 mm
  EXPECT_NEAR(extent.y(), 2, 0.1);
}

}  // namespace
}  // namespace endoguide

namespace endoguide {
namespace {

// scans.csv reads back to the same doubles: the same grid, the same cells.
TEST(PlanningNeedleGrid, QuantizedScansRoundTripExactly) {
  std::mt19937_64 rng(11);
  Scans s;
  s.viewpoints = 7;
  for (int i = 0; i < 5000; ++i)
    s.add(quantizeMicro(360 * unitFromBits(rng()) - 180), quantizeMicro(90 * unitFromBits(rng())),
          quantizeMicro(-3 + 30 * unitFromBits(rng())), int(rng() % 7));
  const auto path = std::filesystem::temp_directory_path() / "endoguide_scans_exact.csv";
  writeScansCsv(s, path);
  const Scans r = readScansCsv(path.string());
  std::filesystem::remove(path);
  EXPECT_EQ(r.alphaDeg, s.alphaDeg);
  EXPECT_EQ(r.betaDeg, s.betaDeg);
  EXPECT_EQ(r.dMm, s.dMm);
  const CoverageProblem a = buildCoverage(s, {}), b = buildCoverage(r, {});
  EXPECT_EQ(a.bits, b.bits);
  EXPECT_EQ(a.grid.origin, b.grid.origin);
}

}  // namespace
}  // namespace endoguide

namespace endoguide {
namespace {

TEST(PlanningTarget, MeshSamplesLieInsideAClosedMesh) {
  TriangleMesh cube;  // [0, 4] x [0, 2] x [0, 1], outward winding
  for (int i = 0; i < 8; ++i)
    cube.vertices.emplace_back(4.f * (i & 1), 2.f * ((i >> 1) & 1), 1.f * ((i >> 2) & 1));
  const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : faces) {
    cube.triangles.emplace_back(f[0], f[1], f[2]);
    cube.triangles.emplace_back(f[0], f[2], f[3]);
  }
  const auto a = sampleInsideMesh(cube, 3000, 9), b = sampleInsideMesh(cube, 3000, 9);
  ASSERT_EQ(a.size(), 3000u);
  EXPECT_EQ(a, b);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : a) {
    EXPECT_TRUE(p.x() >= 0 && p.x() <= 4 && p.y() >= 0 && p.y() <= 2 && p.z() >= 0 && p.z() <= 1);
    mean += p / 3000.0;
  }
  EXPECT_LT((mean - Eigen::Vector3d(2, 1, 0.5)).norm(), 0.1);
  EXPECT_THROW(sampleInsideMesh(TriangleMesh{}, 10), std::invalid_argument);
}

}  // namespace
}  // namespace endoguide
