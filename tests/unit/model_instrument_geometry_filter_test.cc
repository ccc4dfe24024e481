// The end zone's circle table (model/instrument/geometry_filter.h): the
// same doubles as cos and sin computed in place, for every n, from any
// number of threads at once. The end zone's inside test (its points in
// another order) answers as the clearance over every point does.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <random>
#include <thread>
#include <vector>

#include "model/anatomy/phantoms.h"
#include "model/instrument/geometry_filter.h"

namespace endoguide {
namespace {

bool sameBits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

TEST(ModelInstrumentGeometryFilter, UnitCircleIsCosAndSinBitForBit) {
  for (int n : {1, 2, 6, 7, 8, 13, 38, 100, 1023, 1024, 1025, 3000}) {
    const std::vector<CosSin>& t = unitCircle(n);
    ASSERT_EQ(int(t.size()), n);
    for (int a = 0; a < n; ++a) {
      const double phi = 2 * M_PI * a / n;
      EXPECT_TRUE(sameBits(t[a].c, std::cos(phi))) << n << " " << a;
      EXPECT_TRUE(sameBits(t[a].s, std::sin(phi))) << n << " " << a;
    }
  }
  EXPECT_TRUE(unitCircle(0).empty());
}

TEST(ModelInstrumentGeometryFilter, UnitCircleFromManyThreads) {
  std::vector<std::thread> threads;
  std::vector<int> bad(4, 0);
  for (int k = 0; k < 4; ++k)
    threads.emplace_back([k, &bad] {
      for (int n = 6; n < 200; ++n) {
        const std::vector<CosSin>& t = unitCircle(n);
        if (int(t.size()) != n || !sameBits(t[n - 1].c, std::cos(2 * M_PI * (n - 1) / n))) ++bad[k];
      }
    });
  for (std::thread& t : threads) t.join();
  for (int k = 0; k < 4; ++k) EXPECT_EQ(bad[k], 0);
}

// Flat ends all over the lung phantom, near and through its walls, of the
// GIF-100's size and smaller: endZoneInside is endZoneClearance(early) >= 0
// and the clearance over every point >= 0, every time; the clearance with a
// bound is min(bound, the clearance without), found at the same point.
TEST(ModelInstrumentGeometryFilter, EndZoneInsideIsTheClearanceOverEveryPoint) {
  AirwayOptions o;
  o.sdfSpacing = 1.5;
  o.buildSurface = false;
  const Airway lung = lungPhantom(o);
  GeometryFilter g;
  g.sdf = &lung.sdf;
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(-1, 1), unit(0, 1);
  int in = 0, out = 0;
  for (int q = 0; q < 3000; ++q) {
    const Branch& b = lung.centerline.branches[rng() % lung.centerline.branches.size()];
    const std::size_t at = rng() % b.points.size();
    const double lumen = b.radii[at];
    // Half of them well inside (small, near the centerline, along the
    // branch), the rest anywhere around the wall.
    const bool tame = q % 2 == 0;
    const double radius = tame         ? lumen * (0.15 + 0.4 * unit(rng))
                          : q % 3 == 0 ? 5.5
                                       : 0.5 + 5 * unit(rng);
    const double length = tame ? lumen * (0.2 + unit(rng)) : q % 4 == 1 ? 35 : 1 + 20 * unit(rng);
    const Eigen::Vector3d base =
        b.points[at] + (tame ? 0.3 : 1.0) * lumen * Eigen::Vector3d(u(rng), u(rng), u(rng));
    Eigen::Matrix3d R =
        Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
    if (tame) {
      const Eigen::Vector3d z =
          (b.direction() + 0.3 * Eigen::Vector3d(u(rng), u(rng), u(rng))).normalized();
      R = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), z).toRotationMatrix() *
          Eigen::AngleAxisd(M_PI * u(rng), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    }
    const double z0 = std::max(0.0, length - radius);
    const bool inside = g.endZoneInside(base, R, z0, length, radius);
    EXPECT_EQ(inside, g.endZoneClearance(base, R, z0, length, radius, nullptr, true) >= 0) << q;
    Eigen::Vector3d where(NAN, NAN, NAN);
    const double full = g.endZoneClearance(base, R, z0, length, radius, &where, false);
    EXPECT_EQ(inside, full >= 0) << q;
    // With a bound: min(bound, full) bit for bit, the same point when below it.
    for (double bound : {full - 0.5, full, std::nextafter(full, INFINITY), full + 0.5, -1.0, 2.0,
                         double(INFINITY)}) {
      Eigen::Vector3d atBound(NAN, NAN, NAN);
      const double c =
          g.endZoneClearance(base, R, z0, length, radius, &atBound, false, false, bound);
      EXPECT_TRUE(sameBits(c, std::min(bound, full))) << q << " " << bound;
      if (full < bound) EXPECT_EQ(std::memcmp(where.data(), atBound.data(), sizeof where), 0) << q;
      if (!(full < bound)) EXPECT_TRUE(std::isnan(atBound.x())) << q;
    }
    (inside ? in : out) += 1;
  }
  EXPECT_GT(in, 600) << out;
  EXPECT_GT(out, 600) << in;
}

// SdfCellMin: an interpolated point is SdfGrid::value bit for bit, and a
// skipped one (a bound > best) has -value > best, at points clustered in
// cells (0.3 mm apart) and spread, inside, across and beyond the grid.
TEST(ModelInstrumentGeometryFilter, CellMinIsTheValueOrABoundAboveBest) {
  AirwayOptions o;
  o.sdfSpacing = 1.5;
  o.buildSurface = false;
  const Airway lung = lungPhantom(o);
  const SdfGrid& sdf = lung.sdf;
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> u(-1, 1), unit(0, 1);
  const Eigen::Vector3d lo = sdf.origin, hi = sdf.maxCorner();
  int skipped = 0, exact = 0;
  for (int q = 0; q < 400; ++q) {
    SdfCellMin cells(sdf);
    const Branch& b = lung.centerline.branches[rng() % lung.centerline.branches.size()];
    Eigen::Vector3d p = q % 10 == 0 ? Eigen::Vector3d(lo + (hi - lo).cwiseProduct(Eigen::Vector3d(
                                                               unit(rng), unit(rng), unit(rng))))
                                    : b.points[rng() % b.points.size()];
    if (q % 25 == 0) p = hi + Eigen::Vector3d(u(rng), u(rng), u(rng));  // across the far faces
    double best = q % 3 == 0 ? INFINITY : 4 * u(rng);
    for (int s = 0; s < 300; ++s) {
      p += (s % 50 == 0 ? 3.0 : 0.3) * Eigen::Vector3d(u(rng), u(rng), u(rng));
      const double m = -double(sdf.value(p)), c = cells.clearance(p, best);
      if (std::memcmp(&m, &c, sizeof m) == 0) {
        ++exact;
      } else {
        ++skipped;
        EXPECT_GT(c, best) << q << " " << s;
        EXPECT_GT(m, best) << q << " " << s;
      }
      if (q % 2 == 0) best = std::min(best, m);
    }
  }
  EXPECT_GT(skipped, 10000) << exact;
  EXPECT_GT(exact, 10000) << skipped;
}

}  // namespace
}  // namespace endoguide
