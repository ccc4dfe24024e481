// The exact signed distance of a union of capsules against brute force: the
// depth of a point inside is the shortest exit along any ray (each capsule
// cuts a ray in one interval; the ray leaves the union at the first gap),
// minimised over directions by a sphere of rays and pattern search. Error
// <= 0.1 x spacing inside and outside, at the junctions too; results do not
// depend on the thread count.
#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "model/anatomy/branch_table.h"
#include "model/anatomy/phantoms.h"
#include "model/geometry/capsule_union_sdf.h"

namespace endoguide {
namespace {

// The interval of t in [0, T] where p + t w lies in capsule c (its distance is convex in t).
std::pair<double, double> rayInterval(const Capsule& c, const Eigen::Vector3d& p,
                                      const Eigen::Vector3d& w, double T) {
  auto f = [&](double t) { return capsuleDistance(c, p + t * w); };
  double a = 0, b = T;
  for (int i = 0; i < 64; ++i) {  // (2/3)^64 T < 1e-9 mm
    const double m1 = a + (b - a) / 3, m2 = b - (b - a) / 3;
    if (f(m1) < f(m2))
      b = m2;
    else
      a = m1;
  }
  const double tm = 0.5 * (a + b);
  if (f(tm) > 0) return {1, 0};
  auto edge = [&](double in, double out) {  // f(in) <= 0 < f(out)
    for (int i = 0; i < 48; ++i) {          // 2^-48 T < 1e-12 mm
      const double m = 0.5 * (in + out);
      if (f(m) <= 0)
        in = m;
      else
        out = m;
    }
    return in;
  };
  return {f(0) <= 0 ? 0.0 : edge(tm, 0), f(T) <= 0 ? T : edge(tm, T)};
}

double exitDistance(const std::vector<Capsule>& cs, const Eigen::Vector3d& p,
                    const Eigen::Vector3d& w) {
  std::vector<std::pair<double, double>> in;
  for (const Capsule& c : cs) {
    const auto i = rayInterval(c, p, w, 100);
    if (i.first <= i.second) in.push_back(i);
  }
  double t = 0;
  for (bool grew = true; grew;) {
    grew = false;
    for (const auto& [lo, hi] : in)
      if (lo <= t + 1e-12 && hi > t + 1e-12) t = hi, grew = true;
  }
  return t;
}

Eigen::Vector3d direction(double theta, double phi) {
  return {std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)};
}

// Depth of p inside the union by brute force.
double bruteDepth(const std::vector<Capsule>& cs, const Eigen::Vector3d& p) {
  const int n = 1000;
  std::vector<std::pair<double, Eigen::Vector2d>> rays;
  for (int i = 0; i < n; ++i) {
    const double theta = std::acos(1 - 2 * (i + 0.5) / n), phi = M_PI * (3 - std::sqrt(5.0)) * i;
    rays.push_back({exitDistance(cs, p, direction(theta, phi)), {theta, phi}});
  }
  std::sort(rays.begin(), rays.end(), [](auto& a, auto& b) { return a.first < b.first; });
  double best = INFINITY;
  for (int k = 0; k < 6; ++k) {
    Eigen::Vector2d x = rays[k].second;
    double v = rays[k].first;
    for (double step = 0.05; step > 1e-7;) {
      bool better = false;
      for (const Eigen::Vector2d& d :
           {Eigen::Vector2d(1, 0), Eigen::Vector2d(-1, 0), Eigen::Vector2d(0, 1),
            Eigen::Vector2d(0, -1), Eigen::Vector2d(1, 1), Eigen::Vector2d(-1, -1),
            Eigen::Vector2d(1, -1), Eigen::Vector2d(-1, 1)}) {
        const Eigen::Vector2d y = x + step * d;
        const double e = exitDistance(cs, p, direction(y.x(), y.y()));
        if (e < v) {
          v = e, x = y, better = true;
          break;
        }
      }
      if (!better) step /= 2;
    }
    best = std::min(best, v);
  }
  return best;
}

double unionDistance(const std::vector<Capsule>& cs, const Eigen::Vector3d& p) {
  double d = INFINITY;
  for (const Capsule& c : cs) d = std::min(d, capsuleDistance(c, p));
  return d > 0 ? d : -bruteDepth(cs, p);
}

struct Case {
  const char* name;
  std::vector<Capsule> capsules;
};

std::vector<Case> cases() {
  return {
      {"Y junction",
       {{{0, 0, 0}, {0, 0, -20}, 5},
        {{0, 0, -20}, {10, 0, -35}, 3.5},
        {{0, 0, -20}, {-8, 2, -33}, 4}}},
      {"crossing", {{{-15, 0, 0}, {15, 0, 0}, 3}, {{0, -12, -2}, {0, 12, 3}, 2.5}}},
      {"bent chain",
       {{{0, 0, 0}, {0, 0, -12}, 4},
        {{0, 0, -12}, {6, 1, -20}, 4},
        {{6, 1, -20}, {16, 1, -22}, 3}}},
  };
}

TEST(CapsuleUnionSdf, MatchesBruteForceInsideAndOutside) {
  for (const Case& c : cases()) {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
    for (const Capsule& k : c.capsules)
      lo = lo.cwiseMin(k.a.cwiseMin(k.b)), hi = hi.cwiseMax(k.a.cwiseMax(k.b));
    const double h = 0.5;
    SdfGrid exact = makeGrid(lo, hi, h, 6.0f), minimum = exact;
    const CapsuleUnionStats stats = rasterizeCapsuleUnion(c.capsules, exact, 2);
    rasterizeCapsules(c.capsules, minimum, 2);
    EXPECT_GT(stats.coveredNodes, 0) << c.name;
    std::mt19937 rng(7);
    int corrected = 0, plain = 0;
    double worst = 0, worstMinimum = 0;
    for (int it = 0; it < 200000 && corrected + plain < 160; ++it) {
      const int i = int(rng() % exact.dims.x()), j = int(rng() % exact.dims.y()),
                k = int(rng() % exact.dims.z());
      const float v = exact.at(i, j, k), m = minimum.at(i, j, k);
      if (!(std::abs(v) < exact.band - 0.5)) continue;
      const bool differs = std::abs(v - m) > 1e-6;
      if (!differs && plain >= 60) continue;  // most samples where the minimum was wrong
      (differs ? corrected : plain) += 1;
      const double truth = unionDistance(c.capsules, exact.voxelCenter(i, j, k));
      worst = std::max(worst, std::abs(v - truth));
      worstMinimum = std::max(worstMinimum, std::abs(m - truth));
    }
    EXPECT_GT(corrected, 20) << c.name;
    EXPECT_LE(worst, 0.1 * h) << c.name;
    EXPECT_GT(worstMinimum, 0.1 * h) << c.name << ": the capsule minimum is not exact here";
  }
}

TEST(CapsuleUnionSdf, SameForAnyThreadCount) {
  const Case c = cases()[0];
  SdfGrid a = makeGrid({-12, -8, -38}, {14, 8, 3}, 0.5, 6.0f), b = a;
  rasterizeCapsuleUnion(c.capsules, a, 1);
  rasterizeCapsuleUnion(c.capsules, b, 2);
  EXPECT_TRUE(sameValues(a, b));
}

// The capsule minimum as a loop over every voxel of each capsule's box
// (no row intervals, no skipped runs), with the rasterizer's arithmetic:
// along a row, |ap|^2 and ap . ab change by the same fixed steps from the
// box's edge, so its values are the rasterizer's bit for bit.
std::vector<float> perVoxelMinimum(const std::vector<Capsule>& capsules, const SdfGrid& grid) {
  std::vector<float> v(std::size_t(grid.voxels()), grid.band);
  const double h = grid.spacing, reach = grid.band + h;
  for (const Capsule& c : capsules) {
    const Eigen::Vector3d lo = c.a.cwiseMin(c.b) - Eigen::Vector3d::Constant(c.radius + reach);
    const Eigen::Vector3d hi = c.a.cwiseMax(c.b) + Eigen::Vector3d::Constant(c.radius + reach);
    const Eigen::Vector3i ilo =
        ((lo - grid.origin) / grid.spacing).array().floor().cast<int>().max(0);
    const Eigen::Vector3i ihi =
        ((hi - grid.origin) / grid.spacing).array().ceil().cast<int>().min(grid.dims.array() - 1);
    const Eigen::Vector3d ab = c.b - c.a;
    const double len2 = std::max(ab.squaredNorm(), 1e-300), inv = 1 / len2;
    const double far = c.radius + grid.band, far2 = far * far;
    for (int k = ilo.z(); k <= ihi.z(); ++k)
      for (int j = ilo.y(); j <= ihi.y(); ++j) {
        const Eigen::Vector3d ap = grid.voxelCenter(ilo.x(), j, k) - c.a;
        double dot = ap.dot(ab), n2 = ap.squaredNorm(), x = ap.x();
        for (int i = ilo.x(); i <= ihi.x(); ++i) {
          const double t = std::clamp(dot * inv, 0.0, 1.0);
          const double d2 = n2 - t * (2 * dot - t * len2);
          if (d2 < far2) {
            const float d = std::max(float(std::sqrt(std::max(d2, 0.0)) - c.radius), -grid.band);
            float& out = v[std::size_t(grid.index(i, j, k))];
            out = std::min(out, d);
          }
          dot += h * ab.x();
          n2 += h * (2 * x + h);
          x += h;
        }
      }
  }
  return v;
}

std::vector<Capsule> realTreeCapsules(Eigen::Vector3d& lo, Eigen::Vector3d& hi) {
  const CenterlineGraph tree = readBranchTable(builtinTreePath());
  std::vector<Capsule> capsules;  // as airwayFromCenterline makes them
  lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  for (const Branch& b : tree.branches)
    for (std::size_t i = 0; i + 1 < b.points.size(); ++i) {
      const double r = std::max(b.radii[i], b.radii[i + 1]);
      capsules.push_back({b.points[i], b.points[i + 1], r});
      for (const Eigen::Vector3d& p : {b.points[i], b.points[i + 1]})
        lo = lo.cwiseMin(p - Eigen::Vector3d::Constant(r)),
        hi = hi.cwiseMax(p + Eigen::Vector3d::Constant(r));
    }
  return capsules;
}

// The rasterizer (row intervals, runs it skips, bricks, slabs on threads)
// gives the per-voxel loop's values bit for bit: on the real tree at 1 mm
// and on a few random knots of capsules (another spacing, one and two threads).
TEST(CapsuleMinimum, RealTreeIsThePerVoxelLoopsBitForBit) {
  Eigen::Vector3d lo, hi;
  const std::vector<Capsule> capsules = realTreeCapsules(lo, hi);
  ASSERT_GT(capsules.size(), 1000u);
  for (double h : {1.0}) {
    SdfGrid grid = makeGrid(lo, hi, h, 8.0f);
    rasterizeCapsules(capsules, grid, 2);
    const std::vector<float> want = perVoxelMinimum(capsules, grid), got = denseValues(grid);
    ASSERT_EQ(want.size(), got.size());
    std::size_t differ = 0;
    for (std::size_t i = 0; i < want.size(); ++i) differ += std::memcmp(&want[i], &got[i], 4) != 0;
    EXPECT_EQ(differ, 0u) << "spacing " << h;
  }
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-10, 10), r(0.2, 4);
  for (int trial = 0; trial < 6; ++trial) {
    std::vector<Capsule> knot;
    for (int i = 0; i < 12; ++i)
      knot.push_back({{u(rng), u(rng), u(rng)}, {u(rng), u(rng), u(rng)}, r(rng)});
    SdfGrid grid = makeGrid({-14, -14, -14}, {14, 14, 14}, 0.37, 3.0f);
    rasterizeCapsules(knot, grid, 1 + trial % 2);
    const std::vector<float> want = perVoxelMinimum(knot, grid), got = denseValues(grid);
    EXPECT_EQ(0, std::memcmp(want.data(), got.data(), 4 * want.size())) << "knot " << trial;
  }
}

}  // namespace
}  // namespace endoguide
