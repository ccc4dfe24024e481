// The exact signed distance of a union of capsules against brute force: the
// depth of a point inside is the shortest exit along any ray (each capsule
// cuts a ray in one interval; the ray leaves the union at the first gap),
// minimised over directions by a sphere of rays and pattern search. Error
// <= 0.1 x spacing inside and outside, at the junctions too; results do not
// depend on the thread count.
#include <gtest/gtest.h>

#include <random>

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

}  // namespace
}  // namespace endoguide
