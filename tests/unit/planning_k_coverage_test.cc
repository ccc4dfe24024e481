// Maximum k-coverage and set cover: exact == brute force, greedy within
// (1 - 1/e) of exact, Algorithm 2.1's probabilities.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <random>

#include "planning/k_coverage.h"
#include "planning/needle_grid.h"
#include "planning/target.h"

namespace endoguide {
namespace {

// Random scans: each viewpoint scans a shifted blob of needle parameters,
// so neighbouring viewpoints overlap (as in Figure 2.5).
Scans randomScans(int viewpoints, int pointsPerView, std::uint64_t seed, double spread = 12) {
  std::mt19937_64 rng(seed);
  Scans s;
  s.viewpoints = viewpoints;
  for (int p = 0; p < viewpoints; ++p) {
    const double a0 = spread * (unitFromBits(rng()) - 0.5), b0 = 20 + spread * unitFromBits(rng()),
                 d0 = 10 + 0.5 * spread * unitFromBits(rng());
    for (int i = 0; i < pointsPerView; ++i)
      s.add(a0 + 6 * unitFromBits(rng()), b0 + 6 * unitFromBits(rng()),
            d0 + 2 * unitFromBits(rng()), p);
  }
  return s;
}

int coverOf(const CoverageProblem& pr, const std::vector<int>& cells) {
  std::vector<std::uint64_t> u(pr.words, 0);
  for (int c : cells)
    for (int w = 0; w < pr.words; ++w) u[w] |= pr.set(c)[w];
  int n = 0;
  for (auto w : u) n += std::popcount(w);
  return n;
}

// Best coverage over all subsets of at most k cells.
int bruteForce(const CoverageProblem& pr, int k, std::vector<int>& picks, int from = 0) {
  int best = coverOf(pr, picks);
  if (int(picks.size()) == k) return best;
  for (int c = from; c < pr.cells(); ++c) {
    picks.push_back(c);
    best = std::max(best, bruteForce(pr, k, picks, c + 1));
    picks.pop_back();
  }
  return best;
}

TEST(PlanningKCoverage, ExactEqualsBruteForceAndGreedyIsWithinBound) {
  int greedyBelowExact = 0, maxCells = 0;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    const Scans scans = randomScans(6 + seed % 30, 6, seed);
    const CoverageProblem pr = buildCoverage(scans, {});
    ASSERT_LE(pr.cells(), 60);
    maxCells = std::max(maxCells, pr.cells());
    for (int k = 1; k <= 3; ++k) {
      std::vector<int> picks;
      const int brute = bruteForce(pr, k, picks);
      const CoverageSolution exact = exactKCoverage(pr, k);
      const CoverageSolution greedy = greedyKCoverage(pr, k);
      EXPECT_TRUE(exact.optimal);
      EXPECT_EQ(exact.covered, brute) << "seed " << seed << " k " << k;
      EXPECT_EQ(coverOf(pr, exact.cells), exact.covered);
      EXPECT_LE(int(exact.cells.size()), k);
      EXPECT_EQ(coverOf(pr, greedy.cells), greedy.covered);
      EXPECT_GE(greedy.covered, (1 - std::pow(1 - 1.0 / k, k)) * exact.covered - 1e-9);
      EXPECT_GE(greedy.covered, (1 - 1 / std::exp(1.0)) * exact.covered);
      greedyBelowExact += greedy.covered < exact.covered;
    }
  }
  // The instances are hard enough that the greedy is sometimes not optimal.
  EXPECT_GT(greedyBelowExact, 0);
  EXPECT_GT(maxCells, 20);
}

TEST(PlanningKCoverage, GreedyProbabilitiesNonIncreasingAndSumAtMostOne) {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const Scans scans = randomScans(283, 50, seed, 40);
    const CoverageProblem pr = buildCoverage(scans, {});
    const CoverageSolution g = greedyKCoverage(pr, 1000);
    double cumulative = 0;
    for (std::size_t i = 0; i < g.gained.size(); ++i) {
      if (i > 0) {
        EXPECT_LE(g.gained[i], g.gained[i - 1]);
      }
      EXPECT_GT(g.gained[i], 0);
      cumulative += double(g.gained[i]) / pr.viewpoints;
    }
    EXPECT_LE(cumulative, 1 + 1e-12);
    EXPECT_EQ(g.covered, coverableViewpoints(pr));  // run to the end: every scan removed
    EXPECT_EQ(g.covered, 283);
  }
}

TEST(PlanningKCoverage, OneCandidateGivesOneNeedleWithProbabilityOne) {
  Scans scans = randomScans(1, 500, 7);
  const CoverageProblem pr = buildCoverage(scans, {});
  const CoverageSolution g = greedyKCoverage(pr, 5);
  ASSERT_EQ(g.cells.size(), 1u);
  EXPECT_EQ(g.gained[0], 1);
  EXPECT_EQ(double(g.gained[0]) / pr.viewpoints, 1.0);
}

TEST(PlanningKCoverage, GreedyPicksTheFirstMaximumInGridOrder) {
  // Two viewpoints each with two cells; cell (alpha 0) and (alpha 10) both
  // covered by both viewpoints: the first in alpha order wins.
  Scans s;
  s.viewpoints = 2;
  for (int p = 0; p < 2; ++p) s.add(10, 0, 0, p), s.add(0, 0, 0, p);
  const CoverageProblem pr = buildCoverage(s, {});
  const CoverageSolution g = greedyKCoverage(pr, 1);
  ASSERT_EQ(g.cells.size(), 1u);
  EXPECT_DOUBLE_EQ(pr.center(g.cells[0]).x(), 0.0);
}

TEST(PlanningKCoverage, SetCoverIsMinimal) {
  for (std::uint64_t seed = 1; seed <= 25; ++seed) {
    const Scans scans = randomScans(8 + seed % 20, 5, seed + 100, 30);
    const CoverageProblem pr = buildCoverage(scans, {});
    const int all = coverableViewpoints(pr);
    for (double fraction : {0.5, 0.9, 1.0}) {
      const int target = int(std::ceil(fraction * all));
      const CoverageSolution cover = minimumSetCover(pr, target);
      ASSERT_TRUE(cover.optimal);
      EXPECT_GE(coverOf(pr, cover.cells), target);
      const int m = int(cover.cells.size());
      if (m > 1 && m <= 4) {
        std::vector<int> picks;
        EXPECT_LT(bruteForce(pr, m - 1, picks), target) << "seed " << seed;
      }
    }
    EXPECT_THROW(minimumSetCover(pr, all + 1), std::invalid_argument);
  }
}

TEST(PlanningKCoverage, RejectsNonPositiveK) {
  const CoverageProblem pr = buildCoverage(randomScans(3, 4, 1), {});
  EXPECT_THROW(greedyKCoverage(pr, 0), std::invalid_argument);
}

}  // namespace
}  // namespace endoguide

#include "model/instrument/endoscope_spec.h"
#include "planning/needle_scans.h"

namespace endoguide {
namespace {

// Scans from tip alignment: independent of the thread count; every row's
// needle tip (f-bar) is its target point, so each viewpoint's best cell
// brings the needle within half a cell of the target.
TEST(PlanningScans, ThreadCountDoesNotChangeTheScans) {
  const TipGeometry tip = tipGeometry(readEndoscopeSpec(std::string(ENDOGUIDE_SOURCE_DIR) +
                                                        "/assets/endoscopes/olympus-gif-100.json"));
  std::mt19937_64 rng(4);
  std::vector<Eigen::Isometry3d> frames;
  for (int p = 0; p < 37; ++p) {
    Eigen::Isometry3d f = Eigen::Isometry3d::Identity();
    f.linear() = Eigen::AngleAxisd(0.3 * (unitFromBits(rng()) - 0.5), Eigen::Vector3d::UnitZ())
                     .toRotationMatrix();
    f.translation() =
        Eigen::Vector3d(4 * unitFromBits(rng()), 4 * unitFromBits(rng()), 4 * unitFromBits(rng()));
    frames.push_back(f);
  }
  TargetEllipsoid e;
  e.center = Eigen::Vector3d(30, 5, 46 + 42);
  e.points = 800;
  const auto targets = sampleEllipsoid(e);
  ScanOptions o;
  o.model = TipModel::Free;
  o.threads = 1;
  const Scans one = scanTargets(tip, frames, targets, nullptr, o);
  o.threads = 2;
  const Scans two = scanTargets(tip, frames, targets, nullptr, o);
  o.threads = 5;
  const Scans five = scanTargets(tip, frames, targets, nullptr, o);
  EXPECT_EQ(one.alphaDeg, two.alphaDeg);
  EXPECT_EQ(one.viewpoint, five.viewpoint);
  EXPECT_EQ(one.dMm, five.dMm);
  ASSERT_GT(one.rows(), 0u);
  for (std::size_t r = 0; r < one.rows(); r += 13) {
    const Eigen::Vector3d t =
        needleTip(tip, frames[one.viewpoint[r]], {one.alphaDeg[r], one.betaDeg[r], one.dMm[r]});
    double best = 1e9;
    for (const auto& q : targets) best = std::min(best, (q - t).norm());
    EXPECT_LT(best, 1e-4);  // quantized to 1e-6 deg / mm
  }
}

}  // namespace
}  // namespace endoguide
