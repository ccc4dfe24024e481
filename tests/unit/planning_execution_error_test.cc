// Needles under execution error (Experiment 3.6): Algorithm 2.1's
// probabilities at zero error, smaller ones as the error grows, the same
// bytes for a seed and any thread count, and the error-aware choice.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <random>

#include "model/base/error.h"
#include "model/base/json_fields.h"
#include "model/instrument/endoscope_spec.h"
#include "planning/execution_error.h"
#include "planning/k_coverage.h"
#include "planning/needle_scans.h"
#include "planning/protocol_inputs.h"

namespace endoguide {
namespace {

EndoscopeSpec gif100() {
  return readEndoscopeSpec(std::string(ENDOGUIDE_SOURCE_DIR) +
                           "/assets/endoscopes/olympus-gif-100.json");
}

// A biopsy site in miniature: |P| first-sleeve frames jittered around one
// pose (0.8 mm, 3 deg, as the candidate shapes of a workspace spread) and a
// 10 x 4 mm node 25 mm ahead and 15 mm to the side, scanned with f_free.
struct Site {
  EndoscopeSpec spec = gif100();
  TipGeometry tip = tipGeometry(spec);
  std::vector<Eigen::Isometry3d> frames;
  Scans scans;
  CoverageProblem problem;
  ExecutionGeometry geometry() const {
    ExecutionGeometry g;
    g.tip = &tip, g.worldFromSleeve1 = &frames, g.spec = &spec;
    g.alphaWindowCenterDeg = alphaWindowCenter(scans);
    return g;
  }
};

const Site& site() {
  static const Site s = [] {
    Site s;
    std::mt19937_64 rng(7);
    auto u = [&](double lo, double hi) { return lo + (hi - lo) * double(rng() >> 11) * 0x1.0p-53; };
    for (int p = 0; p < 60; ++p) {
      Eigen::Isometry3d f = Eigen::Isometry3d::Identity();
      const Eigen::Vector3d axis = Eigen::Vector3d(u(-1, 1), u(-1, 1), u(-1, 1)).normalized();
      f.linear() = Eigen::AngleAxisd(u(0, 3) * M_PI / 180, axis).toRotationMatrix();
      f.translation() = Eigen::Vector3d(u(-0.8, 0.8), u(-0.8, 0.8), u(-0.8, 0.8));
      s.frames.push_back(f);
    }
    std::vector<Eigen::Vector3d> targets;
    for (int i = 0; i < 1500; ++i) {
      Eigen::Vector3d q(u(-1, 1), u(-1, 1), u(-1, 1));
      if (q.norm() > 1) continue;
      targets.push_back(Eigen::Vector3d(15, 0, 95 + 25) +
                        Eigen::Vector3d(5 * q.x(), 2 * q.y(), 2 * q.z()));
    }
    ScanOptions o;
    o.model = TipModel::Free;
    s.scans = scanTargets(s.tip, s.frames, targets, nullptr, o);
    s.problem = buildCoverage(s.scans, {});
    return s;
  }();
  return s;
}

NeedlesUnderError underError(const std::vector<int>& cells, const ExecutionError& e,
                             int threads = 0) {
  return needlesUnderError(site().problem, cells, e, site().geometry(), threads);
}

TEST(PlanningExecutionError, SiteIsAPlausibleCoverageInstance) {
  const Site& s = site();
  ASSERT_GT(s.scans.rows(), 10000u);
  const CoverageSolution g = greedyKCoverage(s.problem, 5);
  EXPECT_GT(g.covered, s.problem.viewpoints / 2);
  EXPECT_LT(g.gained[0], s.problem.viewpoints);  // no needle covers all: a real choice
}

TEST(PlanningExecutionError, ZeroErrorIsAlgorithm21Exactly) {
  const CoverageSolution g = greedyKCoverage(site().problem, 5);
  const NeedlesUnderError e = underError(g.cells, ExecutionError{});
  const double P = site().problem.viewpoints;
  ASSERT_EQ(e.probability.size(), g.cells.size());
  EXPECT_GE(e.samples, kSamplesForHalfPercent);
  EXPECT_EQ(e.samples % site().problem.viewpoints, 0);
  double cumulative = 0;
  for (std::size_t i = 0; i < g.cells.size(); ++i) {
    cumulative += g.gained[i] / P;
    EXPECT_NEAR(e.probability[i], g.gained[i] / P, 1e-12) << "needle " << i + 1;
    EXPECT_NEAR(e.cumulative[i], cumulative, 1e-12);
    EXPECT_NEAR(e.alone[i], site().problem.count[g.cells[i]] / P, 1e-12);
  }
}

TEST(PlanningExecutionError, ShrinksAsTheErrorGrows) {
  const CoverageSolution g = greedyKCoverage(site().problem, 5);
  const ExecutionError base = experiment36Average();
  double previous = 2, first = 0, last = 0;
  for (double scale : {0.0, 0.5, 1.0, 2.0, 4.0}) {
    const NeedlesUnderError e = underError(g.cells, base.scaled(scale));
    const double c = e.cumulative.back();
    // Monotone within Monte Carlo noise (2 x the 0.5 % half width).
    EXPECT_LE(c, previous + 0.01) << "scale " << scale;
    previous = c;
    if (scale == 0) first = c;
    last = c;
  }
  EXPECT_LT(last, first - 0.1);  // four times Experiment 3.6's error costs coverage
}

TEST(PlanningExecutionError, EachParameterAloneCostsCoverage) {
  const CoverageSolution g = greedyKCoverage(site().problem, 3);
  const double nominal = double(g.covered) / site().problem.viewpoints;
  for (int which = 0; which < 5; ++which) {
    ExecutionError e;
    double* sd[] = {&e.rotationZeroDeg, &e.alphaDeg, &e.wheelDeg, &e.needleMm, &e.depthMm};
    *sd[which] = which < 3 ? 8 : 4;  // deg, mm: well above Experiment 3.6's
    EXPECT_LT(underError(g.cells, e).cumulative.back(), nominal - 0.02) << "parameter " << which;
  }
}

TEST(PlanningExecutionError, SeedFixesTheBytesAndThreadsDoNotMatter) {
  const CoverageSolution g = greedyKCoverage(site().problem, 4);
  const ExecutionError e = experiment36Average();
  const NeedlesUnderError a = underError(g.cells, e, 1);
  for (int threads : {1, 2, 3}) {
    const NeedlesUnderError b = underError(g.cells, e, threads);
    ASSERT_EQ(b.probability.size(), a.probability.size());
    EXPECT_EQ(0, std::memcmp(a.probability.data(), b.probability.data(),
                             a.probability.size() * sizeof(double)));
    EXPECT_EQ(0, std::memcmp(a.alone.data(), b.alone.data(), a.alone.size() * sizeof(double)));
  }
  ExecutionError other = e;
  other.seed = 2;
  EXPECT_NE(underError(g.cells, other).alone, a.alone);
  ExecutionError fewer = e;  // the choice's own samples, fewer to keep the test quick
  fewer.samples = 6000;
  EXPECT_EQ(expectedKCoverage(site().problem, 3, 1, fewer, site().geometry(), 1),
            expectedKCoverage(site().problem, 3, 1, fewer, site().geometry(), 3));
}

TEST(PlanningExecutionError, NoiseWithinHalfAPercentAt95) {
  const CoverageSolution g = greedyKCoverage(site().problem, 3);
  std::vector<double> c;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    ExecutionError e = experiment36Average();
    e.seed = seed;
    c.push_back(underError(g.cells, e).cumulative.back());
  }
  double mean = 0, var = 0;
  for (double x : c) mean += x / c.size();
  for (double x : c) var += (x - mean) * (x - mean) / (c.size() - 1);
  EXPECT_LT(1.96 * std::sqrt(var), 0.005 * 1.5);  // 1.5: the sd of 12 draws is itself noisy
}

TEST(PlanningExecutionError, ExpectedObjectiveIsTheGreedyAtZeroError) {
  // At zero error every sample of a viewpoint agrees: expected hits = |P|-share, the same
  // ties, the same cells as Algorithm 2.1 (when its picks lie among the candidates).
  const CoverageSolution g = greedyKCoverage(site().problem, 5);
  std::vector<int> counts = site().problem.count;
  std::sort(counts.rbegin(), counts.rend());
  const int floor = counts[std::min<int>(kExpectedCandidates, counts.size()) - 1];
  for (int c : g.cells) ASSERT_GT(site().problem.count[c], floor);
  EXPECT_EQ(expectedKCoverage(site().problem, 5, 1, ExecutionError{}, site().geometry()), g.cells);
}

TEST(PlanningExecutionError, ExpectedObjectiveCoversMoreUnderError) {
  const ExecutionError e = experiment36Average().scaled(2);
  const CoverageSolution g = greedyKCoverage(site().problem, 3);
  const std::vector<int> x = expectedKCoverage(site().problem, 3, 1, e, site().geometry());
  ExecutionError fresh = e;  // judged on draws it was not chosen on
  fresh.seed = 99;
  const double greedy = underError(g.cells, fresh).cumulative.back();
  const double expected = underError(x, fresh).cumulative.back();
  EXPECT_GE(expected, greedy - 0.005);
  std::printf("k = 3 under 2 x Experiment 3.6: greedy %.3f, expected %.3f\n", greedy, expected);
}

TEST(PlanningExecutionError, ScenarioKeysAndBadValues) {
  const nlohmann::json j = nlohmann::json::parse(R"({"needles": {"objective": "expected",
      "execution_error": {"preset": "worst", "depth_mm": 0, "scale": 0.5, "samples": 1000}}})");
  const NeedleSettings n = readNeedleSettings(JsonFields(j, "s.json", ""));
  EXPECT_TRUE(n.expectedObjective);
  EXPECT_DOUBLE_EQ(n.executionError.wheelDeg, experiment36Worst().wheelDeg * 0.5);
  EXPECT_EQ(n.executionError.depthMm, 0);
  EXPECT_EQ(n.executionError.samples, 1000);
  for (const char* bad : {R"({"needles": {"objective": "best"}})",
                          R"({"needles": {"execution_error": {"alpha_deg": -1}}})",
                          R"({"needles": {"execution_error": {"preset": "typical"}}})",
                          R"({"needles": {"execution_error": {"samples": 5}}})",
                          R"({"needles": {"execution_error": {"sigma": 1}}})"}) {
    const nlohmann::json b = nlohmann::json::parse(bad);
    try {
      readNeedleSettings(JsonFields(b, "s.json", ""));
      ADD_FAILURE() << bad;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("needles."), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace endoguide
