// Research tools' speed (issue 16): the reachability map of the real tree to
// generation 8 with the thin 5 mm bronchoscope (target <= 60 s on 2 cores),
// the same for the BF-1TH190, and the registration of 30 markers to a 44-link shape.
#include <benchmark/benchmark.h>

#include <random>

#include "model/geometry/rigid_registration.h"
#include "model/instrument/reachability.h"
#include "model/scenario/instrument_scenario.h"
#include "model/scenario/scenario.h"

namespace endoguide {
namespace {

std::string asset(const std::string& rel) {
  return std::string(ENDOGUIDE_SOURCE_DIR) + "/assets/" + rel;
}

struct RealTree {
  Airway airway;
  InstrumentScenario instrument;
  RealTree() {
    const Scenario s = readScenario(asset("scenarios/thin-bronchoscope-real-tree.json"));
    AirwayOptions o;
    o.buildSurface = false;
    airway = loadScenarioAnatomy(s, o);
    instrument = readInstrumentScenario(s, airway);
  }
};
const RealTree& tree() {
  static const RealTree t;
  return t;
}

// Arg 0: 0 = thin 5 mm (the scenario's), 1 = BF-1TH190; arg 1: active bending (reach
// --active-bending: the bending section's joints get the spec's active range).
void BM_Reach_RealTree_Gen8(benchmark::State& state) {
  const RealTree& t = tree();
  const EndoscopeSpec spec = state.range(0) == 0
                                 ? t.instrument.spec
                                 : readEndoscopeSpec(asset("endoscopes/olympus-bf-1th190.json"));
  ModelParams params = t.instrument.params;
  params.activeBending = state.range(1) != 0;
  ReachOptions o;
  o.generations = 8;
  o.stepMm = 2;
  o.tubeMarginMm = 2;
  ReachMap m;
  for (auto _ : state) {
    m = reachability(t.airway, spec, params, t.instrument.start, o);
    benchmark::DoNotOptimize(m.branches.data());
  }
  state.counters["branches"] = double(m.branches.size());
  state.counters["reached"] = m.reached;
  state.counters["partial"] = m.partial;
  state.counters["never"] = m.never;
  state.counters["insertions"] = m.simulatedBranches;
  state.counters["calls"] = double(m.recursiveCalls);
}
BENCHMARK(BM_Reach_RealTree_Gen8)
    ->Args({0, 0})
    ->Args({1, 0})
    ->Args({0, 1})
    ->Args({1, 1})
    ->Unit(benchmark::kSecond)
    ->Iterations(1);

void BM_RegisterMarkers(benchmark::State& state) {
  Points3 curve{Eigen::Vector3d::Zero()};
  Eigen::Matrix3d frame = Eigen::Matrix3d::Identity();
  for (int i = 0; i < 44; ++i) {
    frame = frame * Eigen::AngleAxisd(0.3 * std::sin(0.4 * i), Eigen::Vector3d::UnitX());
    curve.push_back(curve.back() + 20.45 * frame.col(2));
  }
  const std::vector<double> arc = arcLengths(curve);
  std::mt19937 rng(1);
  std::normal_distribution<double> n(0, 0.5);
  const Eigen::Isometry3d g(Eigen::AngleAxisd(1.0, Eigen::Vector3d(1, 2, 3).normalized()));
  Points3 markers;
  for (int i = 0; i < 30; ++i)
    markers.push_back(g * (pointAtArcLength(curve, arc, 100 + 25.0 * i) +
                           Eigen::Vector3d(n(rng), n(rng), n(rng))));
  CurveRegistration r;
  for (auto _ : state) {
    r = registerPointsToCurve(markers, curve);
    benchmark::DoNotOptimize(r.rmsMm);
  }
  state.counters["rms_mm"] = r.rmsMm;
}
BENCHMARK(BM_RegisterMarkers)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace endoguide

BENCHMARK_MAIN();
