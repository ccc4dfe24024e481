// The FST's bend bound (FstProblem::bendBound, issue 11): pruning a branch by
// its energy plus the least bend its completion still needs gives the same
// shapes, bit for bit, as the unpruned search (exact FST and ~FST, p = 1 and
// p > 1, the M-path with Experiment 1.4's parameters), with no more calls.
// The continuous insertion of bench_instrument: the same shapes at every
// depth with and without the bound, and the calls it made before the search
// kept its straight chain (FstSearch::straightFails).
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "model/anatomy/phantoms.h"
#include "model/instrument/bounding_tube.h"
#include "model/instrument/instrument_model.h"
#include "tests/unit/model_instrument_fixtures.h"

namespace endoguide {
namespace {

using testing::coarse;
using testing::startAt;

// Same shapes, bit for bit; the bound never costs calls.
void expectSame(const Airway& a, const EndoscopeSpec& spec, ModelParams mp, double depth,
                const StartPose& s, const BoundingTube* tube, const char* name) {
  mp.bendBound = false;
  const SimulationResult off = simulate(a, spec, mp, depth, s, tube);
  mp.bendBound = true;
  const SimulationResult on = simulate(a, spec, mp, depth, s, tube);
  ASSERT_FALSE(off.stuck) << name;
  ASSERT_EQ(on.shapes.size(), off.shapes.size()) << name;
  for (std::size_t i = 0; i < on.shapes.size(); ++i) {
    EXPECT_EQ(on.shapes[i].energy, off.shapes[i].energy) << name << " shape " << i;
    ASSERT_EQ(on.shapes[i].links(), off.shapes[i].links()) << name;
    for (int l = 0; l < on.shapes[i].links(); ++l)
      EXPECT_EQ(on.shapes[i].worldFromLink[l].matrix(), off.shapes[i].worldFromLink[l].matrix())
          << name << " shape " << i << " link " << l;
  }
  EXPECT_LE(on.recursiveCalls, off.recursiveCalls) << name;
  std::printf("%s: %ld calls unpruned, %ld with the bend bound\n", name, off.recursiveCalls,
              on.recursiveCalls);
}

TEST(BendBound, ExactFstInABentTube) {
  const Airway bent = bentTube({100, 10, 60, 90}, coarse(1.0));
  const StartPose s = startAt({0, 0, -70}, Eigen::Vector3d(1, -1, -1).asDiagonal());
  ModelParams mp;
  mp.method = ModelMethod::Exact;
  for (int p : {1, 5}) {
    mp.p = p;
    expectSame(bent, uniformShaftSpec("bend bound test", 12, 6, 40, 8, 2), mp, 9 * 12.0, s, nullptr,
               p == 1 ? "exact, p = 1" : "exact, p = 5");
  }
}

TEST(BendBound, ApproxFstGif100InTheLungPhantom) {
  const Airway lung = lungPhantom(coarse(1.5));
  const EndoscopeSpec spec = readEndoscopeSpec(std::string(ENDOGUIDE_SOURCE_DIR) +
                                               "/assets/endoscopes/olympus-gif-100.json");
  const BoundingTube tube(routeToBranch(lung.centerline, lung.centerline.indexOfId(736)), 3.0);
  ModelParams mp;
  mp.nPrime = 6;
  mp.k = 2;
  mp.p = 20;
  expectSame(lung, spec, mp, 300, defaultStartPose(lung), &tube, "GIF-100, 300 mm, p = 20");
}

TEST(BendBound, ContinuousInsertionGif100InTheLungPhantom) {
  const Airway lung = lungPhantom(coarse(1.5));
  const EndoscopeSpec spec = readEndoscopeSpec(std::string(ENDOGUIDE_SOURCE_DIR) +
                                               "/assets/endoscopes/olympus-gif-100.json");
  const BoundingTube tube(routeToBranch(lung.centerline, lung.centerline.indexOfId(736)), 3.0);
  ModelParams mp;
  mp.nPrime = 6;
  mp.k = 2;
  const StartPose s = defaultStartPose(lung);
  const InsertionResult on = simulateInsertion(lung, spec, mp, 140, 380, 1, s, &tube);
  mp.bendBound = false;
  const InsertionResult off = simulateInsertion(lung, spec, mp, 140, 380, 1, s, &tube);
  ASSERT_EQ(on.steps.size(), off.steps.size());
  EXPECT_EQ(on.lastReachableMm, off.lastReachableMm);
  for (std::size_t d = 0; d < on.steps.size(); ++d) {
    const std::vector<InstrumentShape>& a = on.steps[d].result.shapes;
    const std::vector<InstrumentShape>& b = off.steps[d].result.shapes;
    ASSERT_EQ(a.size(), b.size()) << "step " << d;
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i].energy, b[i].energy) << "step " << d;
      EXPECT_EQ(a[i].minClearance, b[i].minClearance) << "step " << d;
      ASSERT_EQ(a[i].links(), b[i].links()) << "step " << d;
      for (int l = 0; l < a[i].links(); ++l)
        EXPECT_EQ(a[i].worldFromLink[l].matrix(), b[i].worldFromLink[l].matrix()) << "step " << d;
    }
  }
  EXPECT_LE(on.recursiveCalls, off.recursiveCalls);
  // As at 6fa6263 (bench_instrument's counters), before the kept chain.
  EXPECT_EQ(on.recursiveCalls, 34421);
  EXPECT_EQ(on.lastReachableMm, 368);
  EXPECT_EQ(on.steps.size(), 230u);  // 229 shapes, then stuck at 369 mm
  EXPECT_TRUE(on.stuck);
}

// The cross-tree ceiling (segmentStep in fst_approx.cc): at p = 1 the finer
// trees of the (u, v)-approximation search under the lowest energy a coarser
// one found. v = 3 trees, p = 1 in every segment (the closure too), and
// p = 1 with p = 7 on the closure, where the closure keeps the plain search.
TEST(BendBound, CrossTreeCeilingInABentTube) {
  const Airway bent = bentTube({100, 10, 60, 90}, coarse(1.0));
  const StartPose s = startAt({0, 0, -70}, Eigen::Vector3d(1, -1, -1).asDiagonal());
  const EndoscopeSpec spec = uniformShaftSpec("ceiling test", 12, 6, 40, 8, 3);
  ModelParams mp;
  mp.nPrime = 6;
  mp.k = 2;
  mp.p = 1;
  for (double depth : {120.0, 168.0, 216.0}) {
    mp.pLastSegment = 0;
    expectSame(bent, spec, mp, depth, s, nullptr, "bent tube, u 8 v 3, p 1");
    mp.pLastSegment = 7;
    expectSame(bent, spec, mp, depth, s, nullptr, "bent tube, u 8 v 3, p 1, closure p 7");
  }
}

// Experiment 1.4 as the text ran it (9 segments), u = 4 (the scenario's).
TEST(BendBound, MPathExperiment14) {
  const Airway m = mPath(coarse(2.0));
  Eigen::Matrix3d R;
  R << 0, 1, 0, 0, 0, 1, 1, 0, 0;
  ModelParams mp;
  mp.u = 4;
  mp.v = 1;
  mp.nPrime = 20;
  mp.k = 4;
  mp.p = 1;
  mp.pLastSegment = 7;
  mp.closureLinks = 12;
  expectSame(m, uniformShaftSpec("bend bound test", 20.45, 9.5, 50, 8, 3), mp, 900,
             startAt({0, 1, 0}, R), nullptr, "M-path, u = 4, v = 1");
}

}  // namespace
}  // namespace endoguide
