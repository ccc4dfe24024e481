// Instrument model speed (issue 3): ~FST for the GIF-100 in the lung phantom
// (<= 2 ms at 380 mm), the continuous insertion 140 -> 380 mm in 1 mm steps
// (<= 0.5 s), the exact FST at n = 17 in the bent tube (<= 1 s), and
// Experiments 1.1/1.2: recursive calls against n = 1..31 for FST and ~FST
// with the fitted growth (polynomial, linear) printed.
#include <benchmark/benchmark.h>

#include <Eigen/Dense>
#include <cstdio>

#include "model/anatomy/phantoms.h"
#include "model/base/error.h"
#include "model/instrument/bounding_tube.h"
#include "model/instrument/instrument_model.h"

namespace endoguide {
namespace {

std::string asset(const std::string& rel) {
  return std::string(ENDOGUIDE_SOURCE_DIR) + "/assets/" + rel;
}

struct LungCase {
  Airway airway;
  EndoscopeSpec spec;
  StartPose start;
  std::optional<BoundingTube> tube;
  ModelParams params;
  LungCase() {
    AirwayOptions o;
    o.sdfSpacing = 1.5;  // as the scenario gif100-lung-phantom.json
    o.buildSurface = false;
    airway = lungPhantom(o);
    spec = readEndoscopeSpec(asset("endoscopes/olympus-gif-100.json"));
    start = defaultStartPose(airway);
    tube.emplace(routeToBranch(airway.centerline, airway.centerline.indexOfId(736)), 3.0);
    params.nPrime = 6;
    params.k = 2;
  }
};
const LungCase& lung() {
  static const LungCase c;
  return c;
}

void BM_ApproxFst_Gif100_LungPhantom(benchmark::State& state) {
  const LungCase& c = lung();
  ModelParams p = c.params;
  p.threads = int(state.range(1));
  SimulationResult r;
  for (auto _ : state) {
    r = simulate(c.airway, c.spec, p, double(state.range(0)), c.start, &*c.tube);
    benchmark::DoNotOptimize(r.shapes.data());
  }
  state.counters["links"] = r.links;
  state.counters["calls"] = double(r.recursiveCalls);
  state.counters["stuck"] = r.stuck;
}
BENCHMARK(BM_ApproxFst_Gif100_LungPhantom)
    ->ArgsProduct({{300, 360, 380}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);

void BM_ContinuousInsertion_Gif100_140_380(benchmark::State& state) {
  const LungCase& c = lung();
  ModelParams p = c.params;
  p.threads = int(state.range(0));
  InsertionResult r;
  for (auto _ : state) {
    r = simulateInsertion(c.airway, c.spec, p, 140, 380, 1, c.start, &*c.tube);
    benchmark::DoNotOptimize(r.steps.data());
  }
  state.counters["shapes"] = double(r.steps.size() - (r.stuck ? 1 : 0));
  state.counters["last_reachable_mm"] = r.lastReachableMm;
  state.counters["calls"] = double(r.recursiveCalls);
}
BENCHMARK(BM_ContinuousInsertion_Gif100_140_380)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

StartPose downZ(double z) {
  StartPose s;
  s.worldFromStart.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
  s.worldFromStart.translation() = Eigen::Vector3d(0, 0, z);
  return s;
}

void BM_ExactFst_BentTube_n17(benchmark::State& state) {
  AirwayOptions o;
  o.sdfSpacing = 1.0;
  o.buildSurface = false;
  static const Airway bent = bentTube({100, 10, 60, 90}, o);
  const EndoscopeSpec spec = uniformShaftSpec("bench", 15, 6, 40, 8, int(state.range(0)));
  ModelParams p;
  p.method = ModelMethod::Exact;
  SimulationResult r;
  for (auto _ : state) {
    r = simulate(bent, spec, p, 17 * 15.0, downZ(-1), nullptr);
    benchmark::DoNotOptimize(r.shapes.data());
  }
  state.counters["calls"] = double(r.recursiveCalls);
  state.counters["stuck"] = r.stuck;
}
BENCHMARK(BM_ExactFst_BentTube_n17)->Arg(1)->Arg(3)->Unit(benchmark::kMillisecond)->Iterations(3);

// Least squares polynomial of `degree` through (x, y); coefficients highest first.
Eigen::VectorXd polyfit(const std::vector<double>& x, const std::vector<double>& y, int degree) {
  Eigen::MatrixXd A(x.size(), degree + 1);
  for (std::size_t i = 0; i < x.size(); ++i)
    for (int d = 0; d <= degree; ++d) A(i, d) = std::pow(x[i], degree - d);
  return A.colPivHouseholderQr().solve(Eigen::Map<const Eigen::VectorXd>(y.data(), y.size()));
}

// Experiments 1.1 and 1.2: a catheter (1.5 mm, 2.4 mm links) in a bent 4 mm
// vessel, n = 1..31 links; FST with u = 8, v = 1 and ~FST with n' = 10,
// k = 5, u = 8, v = 20, theta = 2 deg.
void BM_Experiment_1_1_1_2_RecursiveCalls(benchmark::State& state) {
  AirwayOptions o;
  o.sdfSpacing = 0.3;
  o.buildSurface = false;
  static const Airway vessel = bentTube({30, 2, 15, 90}, o);
  const EndoscopeSpec fstSpec = uniformShaftSpec("bench", 2.4, 1.5, 5, 8, 1, 10);
  const EndoscopeSpec approxSpec = uniformShaftSpec("bench", 2.4, 1.5, 5, 8, 20, 2);
  ModelParams exact, approx;
  exact.method = ModelMethod::Exact;
  exact.bendBound = approx.bendBound = false;  // the text's createFST: its call counts
  approx.nPrime = 10;
  approx.k = 5;
  std::vector<double> n, fst, tilde;
  for (auto _ : state) {
    n.clear();
    fst.clear();
    tilde.clear();
    for (int links = 1; links <= 31; ++links) {
      const double depth = links * 2.4;
      n.push_back(links);
      fst.push_back(double(simulate(vessel, fstSpec, exact, depth, downZ(-0.5)).recursiveCalls));
      tilde.push_back(
          double(simulate(vessel, approxSpec, approx, depth, downZ(-0.5)).recursiveCalls));
    }
  }
  const Eigen::VectorXd p4 = polyfit(n, fst, 4), p1 = polyfit(n, tilde, 1);
  std::printf("Experiments 1.1/1.2 (recursive calls, n = 1..31):\n  n    FST   ~FST\n");
  for (std::size_t i = 0; i < n.size(); ++i)
    std::printf("  %2.0f %8.0f %8.0f\n", n[i], fst[i], tilde[i]);
  std::printf("  FST fit:  y = %.3g x^4 + %.3g x^3 + %.3g x^2 + %.3g x + %.3g\n", p4[0], p4[1],
              p4[2], p4[3], p4[4]);
  std::printf("  ~FST fit: y = %.4g x + %.4g\n", p1[0], p1[1]);
  state.counters["fst_calls_n31"] = fst.back();
  state.counters["approx_calls_n31"] = tilde.back();
  state.counters["approx_slope"] = p1[0];
}
BENCHMARK(BM_Experiment_1_1_1_2_RecursiveCalls)->Unit(benchmark::kMillisecond)->Iterations(1);

// Experiment 1.4 as the text ran it (n = 44, n' = 20, k = 4, p = 1, p = 7 on
// the last segment, closure 12 links: 9 segments) in the M-path, with the
// 8-axis joint of Experiments 1.1/1.2: u = 8, v = 1 (Arg 1) and v = 3
// (Arg 3). Target (issue 11): <= 2 s each. Arg 2 of the name: 1 = with the
// bend bound (FstProblem::bendBound, exact), 0 = without.
void BM_MPath_Experiment_1_4(benchmark::State& state) {
  AirwayOptions o;
  o.sdfSpacing = 2.0;
  o.buildSurface = false;
  static const Airway airway = mPath(o);
  const EndoscopeSpec spec = uniformShaftSpec("GIF-100, 20.45 mm links", 20.45, 9.5, 50, 8, 3);
  StartPose start;
  start.worldFromStart.linear() << 0, 1, 0, 0, 0, 1, 1, 0, 0;
  start.worldFromStart.translation() = Eigen::Vector3d(0, 1, 0);
  ModelParams mp;
  mp.u = 8;
  mp.v = int(state.range(0));
  mp.nPrime = 20;
  mp.k = 4;
  mp.p = 1;
  mp.pLastSegment = 7;
  mp.closureLinks = 12;
  mp.bendBound = state.range(1) != 0;
  // v = 3 is not tractable yet (session 4: segment 1's finest tree found no
  // leaf in > 4 min): capped at 20 M calls, reported as over the budget.
  mp.maxRecursiveCalls = mp.v == 1 ? 2'000'000'000 : 20'000'000;
  SimulationResult r;
  for (auto _ : state) {
    try {
      r = simulate(airway, spec, mp, 900, start);
    } catch (const InfeasibleError& e) {
      state.SkipWithError(e.what());
      return;
    }
  }
  state.counters["segments"] = r.segments;
  state.counters["calls"] = double(r.recursiveCalls);
  state.counters["stuck"] = r.stuck;
}
BENCHMARK(BM_MPath_Experiment_1_4)
    ->ArgsProduct({{1, 3}, {1, 0}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

}  // namespace
}  // namespace endoguide

BENCHMARK_MAIN();
