// The continuous insertion on several threads (simulateInsertion): workers
// take the depths in order, each starting from the ~FST cache after the last
// depth that changed it. The results must not depend on the thread count:
// every step's shapes bit for bit, the calls, where it stops, the progress
// calls, the error of a depth that passes the budget and that of a progress
// call.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "model/anatomy/phantoms.h"
#include "model/base/error.h"
#include "model/instrument/bounding_tube.h"
#include "model/instrument/instrument_model.h"
#include "tests/unit/model_instrument_fixtures.h"

namespace endoguide {
namespace {

using testing::coarse;
using testing::startAt;

bool sameBits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

void expectSameShape(const InstrumentShape& a, const InstrumentShape& b, const std::string& what) {
  EXPECT_TRUE(sameBits(a.energy, b.energy)) << what;
  EXPECT_TRUE(sameBits(a.bendingEnergy, b.bendingEnergy)) << what;
  EXPECT_TRUE(sameBits(a.torsionEnergy, b.torsionEnergy)) << what;
  EXPECT_TRUE(sameBits(a.minClearance, b.minClearance)) << what;
  ASSERT_EQ(a.links(), b.links()) << what;
  for (int l = 0; l < a.links(); ++l) {
    const Eigen::Matrix4d& x = a.worldFromLink[l].matrix();
    const Eigen::Matrix4d& y = b.worldFromLink[l].matrix();
    EXPECT_EQ(std::memcmp(x.data(), y.data(), sizeof(double) * 16), 0) << what << ", link " << l;
    EXPECT_EQ(a.length[l], b.length[l]) << what;
    EXPECT_EQ(a.diameter[l], b.diameter[l]) << what;
  }
}

void expectSame(const InsertionResult& a, const InsertionResult& b, const std::string& what) {
  ASSERT_EQ(a.steps.size(), b.steps.size()) << what;
  EXPECT_EQ(a.recursiveCalls, b.recursiveCalls) << what;
  EXPECT_EQ(a.lastReachableMm, b.lastReachableMm) << what;
  EXPECT_EQ(a.stuck, b.stuck) << what;
  EXPECT_EQ(a.stuckAtMm, b.stuckAtMm) << what;
  for (std::size_t d = 0; d < a.steps.size(); ++d) {
    const SimulationResult& x = a.steps[d].result;
    const SimulationResult& y = b.steps[d].result;
    const std::string at = what + ", step " + std::to_string(d);
    EXPECT_EQ(a.steps[d].depthMm, b.steps[d].depthMm) << at;
    EXPECT_EQ(x.recursiveCalls, y.recursiveCalls) << at;
    EXPECT_EQ(x.segments, y.segments) << at;
    EXPECT_EQ(x.stuck, y.stuck) << at;
    ASSERT_EQ(x.shapes.size(), y.shapes.size()) << at;
    for (std::size_t i = 0; i < x.shapes.size(); ++i) expectSameShape(x.shapes[i], y.shapes[i], at);
    ASSERT_EQ(x.tentacles.size(), y.tentacles.size()) << at;
    for (std::size_t i = 0; i < x.tentacles.size(); ++i)
      expectSameShape(x.tentacles[i], y.tentacles[i], at + " tentacle");
  }
}

struct Lung {
  Airway airway = lungPhantom(coarse(1.5));
  EndoscopeSpec spec = readEndoscopeSpec(std::string(ENDOGUIDE_SOURCE_DIR) +
                                         "/assets/endoscopes/olympus-gif-100.json");
  BoundingTube tube{routeToBranch(airway.centerline, airway.centerline.indexOfId(736)), 3.0};
  StartPose start = defaultStartPose(airway);
};
const Lung& lung() {
  static const Lung l;
  return l;
}

// bench_instrument's insertion: 140 -> 380 mm in 1 mm steps, stuck at 369 mm.
TEST(InsertionThreads, Gif100LungPhantomSameOnAnyThreadCount) {
  const Lung& c = lung();
  ModelParams mp;
  mp.nPrime = 6;
  mp.k = 2;
  mp.threads = 1;
  std::vector<int> order1;
  const InsertionResult one =
      simulateInsertion(c.airway, c.spec, mp, 140, 380, 1, c.start, &c.tube,
                        [&](int i, int n) { order1.push_back(i * 1000 + n); });
  EXPECT_EQ(one.recursiveCalls, 34421);
  EXPECT_EQ(one.lastReachableMm, 368);
  EXPECT_EQ(one.steps.size(), 230u);
  EXPECT_TRUE(one.stuck);
  ASSERT_EQ(order1.size(), one.steps.size());
  for (std::size_t i = 0; i < order1.size(); ++i) EXPECT_EQ(order1[i], int(i) * 1000 + 241);
  for (int threads : {2, 3, 0}) {
    mp.threads = threads;
    std::vector<int> order;
    const InsertionResult many =
        simulateInsertion(c.airway, c.spec, mp, 140, 380, 1, c.start, &c.tube,
                          [&](int i, int n) { order.push_back(i * 1000 + n); });
    expectSame(one, many, "threads " + std::to_string(threads));
    EXPECT_EQ(order, order1) << "threads " + std::to_string(threads);
  }
}

// A beam of p = 3 in every segment with its tentacles kept, active bending,
// 2 mm steps: another cache and another closure.
TEST(InsertionThreads, Gif100BeamSameOnAnyThreadCount) {
  const Lung& c = lung();
  ModelParams mp;
  mp.nPrime = 6;
  mp.k = 2;
  mp.p = 3;
  mp.workspace = Workspace::Beam;
  mp.activeBending = true;
  mp.keepTentacles = true;
  mp.threads = 1;
  const InsertionResult one =
      simulateInsertion(c.airway, c.spec, mp, 200, 330, 2, c.start, &c.tube);
  EXPECT_GT(one.steps.size(), 20u);
  for (int threads : {2, 4}) {
    mp.threads = threads;
    expectSame(one, simulateInsertion(c.airway, c.spec, mp, 200, 330, 2, c.start, &c.tube),
               "beam, threads " + std::to_string(threads));
  }
}

// The exact FST (no cache) in a bent tube, into the cap where it is stuck.
TEST(InsertionThreads, ExactInABentTubeSameOnAnyThreadCount) {
  const Airway bent = bentTube({100, 10, 60, 90}, coarse(1.0));
  const StartPose s = startAt({0, 0, -70}, Eigen::Vector3d(1, -1, -1).asDiagonal());
  const EndoscopeSpec spec = uniformShaftSpec("threads test", 12, 6, 40, 8, 2);
  ModelParams mp;
  mp.method = ModelMethod::Exact;
  mp.threads = 1;
  const InsertionResult one = simulateInsertion(bent, spec, mp, 24, 72, 6, s);
  EXPECT_GT(one.steps.size(), 3u);
  for (int threads : {2, 3}) {
    mp.threads = threads;
    expectSame(one, simulateInsertion(bent, spec, mp, 24, 72, 6, s),
               "exact, threads " + std::to_string(threads));
  }
}

// A budget that a deeper depth passes: the same error, after the same
// progress calls, on any thread count.
TEST(InsertionThreads, BudgetErrorSameOnAnyThreadCount) {
  const Lung& c = lung();
  ModelParams mp;
  mp.nPrime = 6;
  mp.k = 2;
  mp.threads = 1;
  const InsertionResult full =
      simulateInsertion(c.airway, c.spec, mp, 140, 300, 1, c.start, &c.tube);
  long most = 0;
  int first = 0;  // the first step that takes `most` calls
  for (std::size_t i = 0; i < full.steps.size(); ++i)
    if (full.steps[i].result.recursiveCalls > most) {
      most = full.steps[i].result.recursiveCalls;
      first = int(i);
    }
  ASSERT_GT(first, 0);
  mp.maxRecursiveCalls = most - 1;
  // The error's message and the depths reported before it.
  const auto run = [&](std::string& error, std::vector<int>& order) {
    try {
      simulateInsertion(c.airway, c.spec, mp, 140, 300, 1, c.start, &c.tube,
                        [&](int i, int) { order.push_back(i); });
    } catch (const InfeasibleError& e) {
      error = e.what();
    }
  };
  std::string error1;
  std::vector<int> order1;
  run(error1, order1);
  EXPECT_NE(error1.find("max_recursive_calls"), std::string::npos) << error1;
  // Every depth before the first that needs `most` calls is reported, none after it.
  EXPECT_EQ(int(order1.size()), first);
  for (int threads : {2, 3}) {
    mp.threads = threads;
    std::string error;
    std::vector<int> order;
    run(error, order);
    EXPECT_EQ(error, error1) << "threads " << threads;
    EXPECT_EQ(order, order1) << "threads " << threads;
  }
}

// A progress call that throws (a cancelled run) ends the insertion there:
// its error, after the same progress calls, on any thread count.
TEST(InsertionThreads, ProgressErrorSameOnAnyThreadCount) {
  const Lung& c = lung();
  ModelParams mp;
  mp.nPrime = 6;
  mp.k = 2;
  for (int threads : {1, 2, 3}) {
    mp.threads = threads;
    std::vector<int> order;
    std::string error;
    try {
      simulateInsertion(c.airway, c.spec, mp, 140, 200, 1, c.start, &c.tube, [&](int i, int) {
        order.push_back(i);
        if (i == 7) throw std::runtime_error("cancelled at step 7");
      });
    } catch (const std::runtime_error& e) {
      error = e.what();
    }
    EXPECT_EQ(error, "cancelled at step 7") << "threads " << threads;
    EXPECT_EQ(order, std::vector<int>({0, 1, 2, 3, 4, 5, 6, 7})) << "threads " << threads;
  }
}

}  // namespace
}  // namespace endoguide
