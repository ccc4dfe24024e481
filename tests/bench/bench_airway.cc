// Foundation speed targets (issue 2): the real tree's Airway at 0.5 mm
// (<= 5 s, <= 1.5 GB peak RSS) and the SDF value query (<= 20 ns median).
#include <benchmark/benchmark.h>

#include <random>

#include "model/anatomy/airway.h"
#include "model/anatomy/branch_table.h"
#include "model/anatomy/phantoms.h"
#include "tests/bench/peak_rss.h"

namespace endoguide {
namespace {

void BM_RealTreeAirway(benchmark::State& state) {
  const CenterlineGraph tree = readBranchTable(builtinTreePath());
  AirwayOptions options;
  options.sdfSpacing = 0.5;
  options.buildSurface = state.range(0) != 0;
  std::size_t triangles = 0;
  for (auto _ : state) {
    Airway airway = airwayFromCenterline(tree, "tree", options);
    triangles = airway.surface.triangles.size();
    benchmark::DoNotOptimize(airway.sdf.values.data());
  }
  state.counters["triangles"] = double(triangles);
  state.counters["peak_rss_MB"] = peakRssMb();
}
BENCHMARK(BM_RealTreeAirway)
    ->Arg(1)
    ->Arg(0)
    ->ArgName("surface")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2);

void BM_SdfValue(benchmark::State& state) {
  static const Airway airway = [] {
    AirwayOptions o;
    o.sdfSpacing = 0.5;
    o.buildSurface = false;
    return airwayFromCenterline(readBranchTable(builtinTreePath()), "tree", o);
  }();
  // Points along the trachea and the main bronchi, where the scope goes.
  std::vector<Eigen::Vector3d> points;
  std::mt19937 rng(7);
  std::normal_distribution<double> jitter(0, 4);
  const auto& g = airway.centerline;
  for (int i = 0; i < 4096; ++i) {
    const Branch& b = g.branches[std::size_t(i) % 3];
    const double t = double(i % 97) / 96;
    points.push_back(b.points.front() + t * (b.points.back() - b.points.front()) +
                     Eigen::Vector3d(jitter(rng), jitter(rng), jitter(rng)));
  }
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(airway.sdf.value(points[i++ & 4095]));
  }
}
BENCHMARK(BM_SdfValue)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_SdfGradient(benchmark::State& state) {
  TubeParameters p;
  AirwayOptions o;
  o.buildSurface = false;
  const Airway tube = straightTube(p, o);
  const Eigen::Vector3d q(3, 2, -50);
  for (auto _ : state) benchmark::DoNotOptimize(tube.sdf.gradient(q));
}
BENCHMARK(BM_SdfGradient);

}  // namespace
}  // namespace endoguide

BENCHMARK_MAIN();
