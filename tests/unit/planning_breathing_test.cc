// The breathing ensemble (planning/breathing.h): phases and weights, shares, the union of the
// phases' scans and the per-phase probabilities (brute force), and the plan on the lung
// phantom: one phase or amplitude 0 is the plain plan exactly, the union holds each phase's
// P, results do not depend on the thread count, bad keys name the file and the key.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <set>

#include "model/base/error.h"
#include "model/base/parallel_tasks.h"
#include "planning/breathing.h"
#include "planning/k_coverage.h"
#include "planning/protocol.h"
#include "tests/unit/model_test_util.h"

namespace endoguide {
namespace {

TEST(BreathingPhases, StatesWeightsAndScales) {
  BreathingSettings s;
  s.amplitude = 0.1;
  for (int K = 1; K <= kMaxBreathingPhases; ++K)
    for (bool insp : {false, true}) {
      s.phases = K, s.ctInspiration = insp;
      const std::vector<BreathingPhase> ph = breathingPhases(s);
      ASSERT_EQ(int(ph.size()), K);
      double sum = 0;
      for (const BreathingPhase& p : ph) {
        sum += p.weight;
        EXPECT_GT(p.weight, 0);
      }
      EXPECT_NEAR(sum, 1, 1e-12);
      EXPECT_EQ(ph[0].state, insp ? 1 : 0);  // the CT's state first
      EXPECT_EQ(ph[0].scale, 1.0);
      EXPECT_NE(ph[0].name.find("(CT)"), std::string::npos);
      for (int j = 0; j < K; ++j) {
        // Lengths relative to the CT: (1 + a b) / (1 + a b_CT).
        EXPECT_NEAR(ph[j].scale, (1 + 0.1 * ph[j].state) / (1 + 0.1 * ph[0].state), 1e-12);
        // Symmetric weights (the arcsine law), states evenly spaced.
        EXPECT_NEAR(ph[j].weight, ph[K - 1 - j].weight, 1e-12);
        if (K > 1) EXPECT_NEAR(std::abs(ph[j].state - ph[0].state), double(j) / (K - 1), 1e-12);
      }
      if (K > 1) EXPECT_EQ(ph.back().state, insp ? 0 : 1);
    }
  s.ctInspiration = false;
  s.phases = 2;
  EXPECT_NEAR(breathingPhases(s)[1].weight, 0.5, 1e-12);
  s.phases = 3;
  for (const BreathingPhase& p : breathingPhases(s)) EXPECT_NEAR(p.weight, 1.0 / 3, 1e-12);
  s.phases = 5;  // more time near the ends of the cycle than in the middle
  const auto five = breathingPhases(s);
  EXPECT_GT(five[0].weight, five[1].weight);
  EXPECT_GT(five[1].weight, five[2].weight);
  s.amplitude = 0;  // every state is the CT's: one phase
  EXPECT_EQ(breathingPhases(s).size(), 1u);
}

TEST(BreathingPhases, SharesFollowTheWeights) {
  std::mt19937_64 rng(5);
  for (int n = 0; n < 200; ++n) {
    const int K = 1 + int(rng() % 9);
    std::vector<int> sizes;
    std::vector<double> w;
    for (int j = 0; j < K; ++j) sizes.push_back(20 + int(rng() % 200)), w.push_back(1 + rng() % 7);
    const std::vector<int> sh = phaseShares(sizes, w);
    const int least = *std::min_element(sizes.begin(), sizes.end());
    const double most = *std::max_element(w.begin(), w.end());
    int total = 0;
    for (int j = 0; j < K; ++j) {
      EXPECT_LE(sh[j], sizes[j]);
      EXPECT_GE(sh[j], 1);
      EXPECT_LE(std::abs(sh[j] - least * w[j] / most), 0.5 + 1e-9);
      total += sh[j];
    }
    double wsum = 0;
    for (double x : w) wsum += x;
    for (int j = 0; j < K; ++j)  // each phase's share of P is its weight to within 1 / |P|
      EXPECT_LE(std::abs(double(sh[j]) / total - w[j] / wsum), double(K) / total + 1e-12);
  }
  EXPECT_EQ(phaseShares({150, 150, 140}, {1, 1, 1}), (std::vector<int>{140, 140, 140}));
}

// Random scans per phase; the union against a brute-force count.
TEST(BreathingUnion, PhaseProbabilitiesAddUpToTheNeedlesP) {
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 30; ++trial) {
    const int K = 1 + int(rng() % 4);
    std::vector<Scans> phases(K);
    std::vector<int> sizes;
    for (int j = 0; j < K; ++j) {
      const int P = 5 + int(rng() % 70);
      phases[j].viewpoints = P;
      sizes.push_back(P);
      for (int r = 0; r < 400; ++r)
        phases[j].add(double(rng() % 40) - 20, double(rng() % 30), double(rng() % 12),
                      int(rng() % P));
    }
    std::vector<double> w(K, 1.0);
    w[0] = 1.5;
    const std::vector<int> shares = phaseShares(sizes, w);
    const Scans u = unionScans(phases, shares);
    std::vector<int> offsets;
    int total = 0;
    for (int j = 0; j < K; ++j) offsets.push_back(total), total += shares[j];
    ASSERT_EQ(u.viewpoints, total);
    // Every kept row of every phase is in the union, renumbered; nothing else.
    std::size_t kept = 0;
    for (int j = 0; j < K; ++j)
      for (std::size_t r = 0; r < phases[j].rows(); ++r) kept += phases[j].viewpoint[r] < shares[j];
    ASSERT_EQ(u.rows(), kept);
    const CoverageProblem pr = buildCoverage(u, {5, 5, 2});
    const CoverageSolution g = greedyKCoverage(pr, 4);
    const PhaseProbabilities pp = phaseProbabilities(pr, g.cells, offsets, shares);
    ASSERT_EQ(pp.probability.size(), g.cells.size());
    std::vector<char> taken(std::size_t(total), 0);
    for (std::size_t i = 0; i < g.cells.size(); ++i) {
      double weighted = 0;
      for (int j = 0; j < K; ++j) {
        // Brute force: the phase's viewpoints in the cell's set, not taken before.
        int gained = 0, covered = 0;
        for (int v = offsets[j]; v < offsets[j] + shares[j]; ++v) {
          const bool in = pr.set(g.cells[i])[v / 64] >> (v % 64) & 1;
          if (in && !taken[v]) ++gained;
          covered += in || taken[v];
        }
        EXPECT_DOUBLE_EQ(pp.probability[i][j], double(gained) / shares[j]);
        EXPECT_DOUBLE_EQ(pp.cumulative[i][j], double(covered) / shares[j]);
        weighted += pp.probability[i][j] * shares[j];
      }
      // The needle's p over P is the phases' p weighted by their shares.
      EXPECT_NEAR(weighted, g.gained[i], 1e-9);
      for (int v = 0; v < total; ++v)
        if (pr.set(g.cells[i])[v / 64] >> (v % 64) & 1) taken[v] = 1;
    }
    // The union widens the needle domain: on the union's grid, the cells of each phase's rows
    // are cells of the union, holding that phase's viewpoints (renumbered).
    for (int j = 0; j < K; ++j)
      for (std::size_t r = 0; r < phases[j].rows(); ++r) {
        if (phases[j].viewpoint[r] >= shares[j]) continue;
        const Eigen::Vector3i i =
            pr.grid.nearest({phases[j].alphaDeg[r], phases[j].betaDeg[r], phases[j].dMm[r]});
        int found = -1;
        for (int d = 0; d < pr.cells(); ++d)
          if (pr.index[d] == i) found = d;
        ASSERT_GE(found, 0);
        const int v = phases[j].viewpoint[r] + offsets[j];
        EXPECT_TRUE(pr.set(found)[v / 64] >> (v % 64) & 1);
      }
  }
}

// The small lung-phantom case (tests/cli/lib.sh's lung_case), fewer samples.
std::string lungCase(const testing::TempDir& dir, const std::string& name,
                     const nlohmann::json& breathing) {
  nlohmann::json c = {
      {"anatomy", {{"phantom", "lung"}, {"sdf_spacing_mm", 1.5}}},
      {"endoscope", std::string(ENDOGUIDE_SOURCE_DIR) + "/assets/endoscopes/olympus-gif-100.json"},
      {"model", {{"method", "approx"}, {"n_prime", 6}, {"k", 2}, {"p", 30}}},
      {"target",
       {{"center_mm", {333.8, 247.1, 349.5}},
        {"semi_axes_mm", {5, 2, 2}},
        {"axes", {{0.6567, 0.3057, -0.6895}, {0.0, 0.9142, 0.4053}, {-0.7542, 0.2662, -0.6003}}},
        {"points", 800}}},
      {"biopsy_site", {{"branch", 1}, {"offset_mm", 60}}},
      {"needles", {{"k", 3}, {"coverage", 0.9}, {"execution_error", {{"samples", 3000}}}}},
      {"render", {{"size", {64, 64}}}}};
  if (!breathing.is_null()) c["anatomy"]["breathing"] = breathing;
  return dir.file(name, c.dump());
}

Protocol plan(const std::string& path) {
  PlanOptions o;
  o.render = false;
  return planProtocols(path, o).front();
}

void expectSameNeedles(const Protocol& a, const Protocol& b) {
  ASSERT_EQ(a.needles.size(), b.needles.size());
  for (std::size_t i = 0; i < a.needles.size(); ++i) {
    const ProtocolNeedle &x = a.needles[i], &y = b.needles[i];
    EXPECT_EQ(x.alphaDeg, y.alphaDeg);
    EXPECT_EQ(x.betaDeg, y.betaDeg);
    EXPECT_EQ(x.dMm, y.dMm);
    EXPECT_EQ(x.probability, y.probability);
    EXPECT_EQ(x.cumulative, y.cumulative);
    EXPECT_EQ(x.probabilityWithError, y.probabilityWithError);
    EXPECT_EQ(x.cumulativeWithError, y.cumulativeWithError);
  }
}

struct Plans {
  testing::TempDir dir;
  Protocol plain, one, flat, ensemble;
  Plans() {
    plain = plan(lungCase(dir, "plain.json", nullptr));
    one = plan(lungCase(dir, "one.json", {{"phases", 1}, {"amplitude", 0.1}}));
    flat = plan(lungCase(dir, "flat.json", {{"phases", 3}, {"amplitude", 0}}));
    ensemble = plan(lungCase(dir, "three.json", {{"phases", 3}, {"amplitude", 0.08}}));
  }
};

const Plans& plans() {
  static const Plans p;
  return p;
}

TEST(BreathingPlan, OnePhaseOrAmplitudeZeroIsThePlainPlan) {
  const Plans& p = plans();
  for (const Protocol* q : {&p.one, &p.flat}) {
    ASSERT_EQ(q->phases.size(), 1u);
    EXPECT_EQ(q->workspace.size(), p.plain.workspace.size());
    EXPECT_EQ(q->scans.alphaDeg, p.plain.scans.alphaDeg);
    EXPECT_EQ(q->scans.viewpoint, p.plain.scans.viewpoint);
    expectSameNeedles(*q, p.plain);
    for (const ProtocolNeedle& n : q->needles) {
      ASSERT_EQ(n.phaseProbability.size(), 1u);
      EXPECT_EQ(n.phaseProbability[0], n.probability);  // one phase: P's own p
    }
  }
  EXPECT_TRUE(p.plain.needles.front().phaseProbability.empty());
}

TEST(BreathingPlan, TheUnionHoldsEachPhasesCandidatesAndWidensP) {
  const Plans& p = plans();
  const Protocol& e = p.ensemble;
  ASSERT_EQ(e.phases.size(), 3u);
  int total = 0;
  for (const ProtocolPhase& ph : e.phases) {
    EXPECT_EQ(ph.offset, total);
    EXPECT_EQ(ph.candidates, ph.fitted);  // equal weights, p shapes each
    total += ph.candidates;
  }
  ASSERT_EQ(int(e.workspace.size()), total);
  // Phase 0 is the CT's anatomy: the plain plan's candidates and scans, exactly.
  ASSERT_EQ(e.phases[0].candidates, int(p.plain.workspace.size()));
  for (std::size_t s = 0; s < p.plain.workspace.size(); ++s)
    EXPECT_TRUE(e.workspace[s].worldFromTip().isApprox(p.plain.workspace[s].worldFromTip(), 0));
  std::size_t phase0 = 0;
  while (phase0 < e.scans.rows() && e.scans.viewpoint[phase0] < e.phases[0].candidates) ++phase0;
  ASSERT_EQ(phase0, p.plain.scans.rows());
  for (std::size_t r = 0; r < phase0; ++r)
    EXPECT_EQ(e.scans.alphaDeg[r], p.plain.scans.alphaDeg[r]);
  // The other phases: inspiration moves the target and the tips (longer branches).
  EXPECT_EQ(e.phases[0].targetShiftMm, 0);
  EXPECT_GT(e.phases[2].targetShiftMm, e.phases[1].targetShiftMm);
  EXPECT_GT(e.phases[1].targetShiftMm, 1);
  const Eigen::Vector3d tip0 = e.workspace[0].worldFromTip().translation();
  const Eigen::Vector3d tip2 = e.workspace[e.phases[2].offset].worldFromTip().translation();
  EXPECT_GT((tip0 - tip2).norm(), 0.5);
  // Wider: on the union's grid, every cell the plain plan's scans fall in is a cell of the
  // union, and the union has more.
  const CoverageProblem unionPr = buildCoverage(e.scans, e.settings.cell);
  std::set<std::int64_t> unionCells, plainCells;
  for (int c = 0; c < unionPr.cells(); ++c)
    unionCells.insert(unionPr.grid.linear(unionPr.index[c]));
  for (std::size_t r = 0; r < p.plain.scans.rows(); ++r)
    plainCells.insert(unionPr.grid.linear(unionPr.grid.nearest(
        {p.plain.scans.alphaDeg[r], p.plain.scans.betaDeg[r], p.plain.scans.dMm[r]})));
  EXPECT_TRUE(
      std::includes(unionCells.begin(), unionCells.end(), plainCells.begin(), plainCells.end()));
  EXPECT_GT(unionCells.size(), plainCells.size());
  // The needles planned on the CT's state alone are the plain plan's, covering in that state
  // what the plain plan covers.
  ASSERT_EQ(e.ctOnlyNeedles.size(), p.plain.needles.size());
  for (std::size_t i = 0; i < e.ctOnlyNeedles.size(); ++i) {
    double alpha = std::remainder(e.ctOnlyNeedles[i].x(), 360.0);
    if (alpha <= -180) alpha += 360;
    EXPECT_EQ(alpha, p.plain.needles[i].alphaDeg);
    EXPECT_EQ(e.ctOnlyNeedles[i].y(), p.plain.needles[i].betaDeg);
    EXPECT_EQ(e.ctOnlyNeedles[i].z(), p.plain.needles[i].dMm);
  }
  EXPECT_NEAR(e.phases[0].ctOnlyCoverage, p.plain.needles.back().cumulative, 1e-12);
  for (const ProtocolPhase& ph : e.phases) {
    EXPECT_GE(ph.ctOnlyCoverage, 0);
    EXPECT_LE(ph.ctOnlyCoverage, 1);
  }
  // Per-phase p: weighted by the shares they give the needle's p over P.
  for (const ProtocolNeedle& n : e.needles) {
    ASSERT_EQ(n.phaseProbability.size(), 3u);
    double w = 0;
    for (std::size_t j = 0; j < 3; ++j) w += n.phaseProbability[j] * e.phases[j].candidates;
    EXPECT_NEAR(w / total, n.probability, 1e-12);
  }
}

TEST(BreathingPlan, ResultsDoNotDependOnTheThreadCount) {
  const Plans& p = plans();
  setDefaultThreads(1);
  const Protocol single =
      plan(lungCase(p.dir, "three-1.json", {{"phases", 3}, {"amplitude", 0.08}}));
  setDefaultThreads(0);
  ASSERT_EQ(single.workspace.size(), p.ensemble.workspace.size());
  for (std::size_t s = 0; s < single.workspace.size(); ++s)
    EXPECT_TRUE(
        single.workspace[s].worldFromTip().isApprox(p.ensemble.workspace[s].worldFromTip(), 0));
  EXPECT_EQ(single.scans.alphaDeg, p.ensemble.scans.alphaDeg);
  expectSameNeedles(single, p.ensemble);
  for (std::size_t i = 0; i < single.needles.size(); ++i)
    EXPECT_EQ(single.needles[i].phaseProbability, p.ensemble.needles[i].phaseProbability);
}

TEST(BreathingPlan, BadKeysNameTheFileAndTheKey) {
  testing::TempDir dir;
  const std::pair<nlohmann::json, std::string> bad[] = {
      {{{"phases", 0}}, "anatomy.breathing.phases"},
      {{{"phases", 10}}, "anatomy.breathing.phases"},
      {{{"phases", 2.5}}, "anatomy.breathing.phases"},
      {{{"amplitude", 0.1}}, "anatomy.breathing.phases"},
      {{{"phases", 3}, {"amplitude", -0.1}}, "anatomy.breathing.amplitude"},
      {{{"phases", 3}, {"amplitude", "big"}}, "anatomy.breathing.amplitude"},
      {{{"phases", 3}, {"ct_phase", "mid"}}, "anatomy.breathing.ct_phase"},
      {{{"phases", 3}, {"period_s", 4}}, "period_s"},
      {nlohmann::json(3), "anatomy.breathing"},
  };
  int i = 0;
  for (const auto& [b, key] : bad) {
    const std::string path = lungCase(dir, "bad" + std::to_string(i++) + ".json", b);
    try {
      plan(path);
      ADD_FAILURE() << b.dump() << ": no error";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace endoguide
