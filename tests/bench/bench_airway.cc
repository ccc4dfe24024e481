// Foundation speed targets (issue 2): the real tree's Airway at 0.5 mm
// (<= 5 s, <= 1.5 GB peak RSS; issue 17: <= 2 s, <= 300 MB) and the SDF value
// query (<= 20 ns median; issue 17: bricks within ~1.5x of the dense grid).
#include <benchmark/benchmark.h>

#include <ctime>
#include <random>

#include "model/anatomy/airway.h"
#include "model/anatomy/branch_table.h"
#include "model/anatomy/phantoms.h"
#include "tests/bench/instruction_counter.h"
#include "tests/bench/peak_rss.h"

namespace endoguide {
namespace {

// Arguments: surface (0/1), spacing in 1/100 mm. peak_rss_MB is the
// process's: run one spacing per process (--benchmark_filter) to read it.
// ginstr: instructions a build in billions, its threads' included (the same
// under any load, where perf events are allowed); cpu_s: CPU seconds a build.
void BM_RealTreeAirway(benchmark::State& state) {
  const CenterlineGraph tree = readBranchTable(builtinTreePath());
  AirwayOptions options;
  options.sdfSpacing = double(state.range(1)) / 100;
  options.buildSurface = state.range(0) != 0;
  std::size_t triangles = 0, bytes = 0, voxels = 0;
  const InstructionCounter instructions(/*withThreads=*/true);
  const long long instr0 = instructions.read();
  const std::clock_t cpu0 = std::clock();
  for (auto _ : state) {
    Airway airway = airwayFromCenterline(tree, "tree", options);
    triangles = airway.surface.triangles.size();
    bytes = airway.sdf.memoryBytes();
    voxels = std::size_t(airway.sdf.voxels());
    benchmark::DoNotOptimize(airway.sdf.at(0, 0, 0));
  }
  const double n = double(state.iterations());
  state.counters["cpu_s"] = double(std::clock() - cpu0) / CLOCKS_PER_SEC / n;
  if (instr0 >= 0) state.counters["ginstr"] = double(instructions.read() - instr0) / n / 1e9;
  state.counters["triangles"] = double(triangles);
  state.counters["sdf_MB"] = double(bytes) / 1e6;
  state.counters["dense_MB"] = double(voxels) * 4 / 1e6;
  state.counters["peak_rss_MB"] = peakRssMb();
}
BENCHMARK(BM_RealTreeAirway)
    ->Args({1, 50})
    ->Args({0, 50})
    ->ArgNames({"surface", "spacing_cmm"})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2);
BENCHMARK(BM_RealTreeAirway)  // issue 17: must work within 4 GB (dense: 5.65 GB peak)
    ->Args({1, 25})
    ->Args({0, 25})
    ->ArgNames({"surface", "spacing_cmm"})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

// The real tree at 0.5 mm and 4096 points along the trachea and the main
// bronchi, where the scope goes.
struct Queries {
  Airway airway;
  std::vector<Eigen::Vector3d> points;
};
const Queries& queries() {
  static const Queries q = [] {
    Queries out;
    AirwayOptions o;
    o.sdfSpacing = 0.5;
    o.buildSurface = false;
    out.airway = airwayFromCenterline(readBranchTable(builtinTreePath()), "tree", o);
    std::mt19937 rng(7);
    std::normal_distribution<double> jitter(0, 4);
    const auto& g = out.airway.centerline;
    for (int i = 0; i < 4096; ++i) {
      const Branch& b = g.branches[std::size_t(i) % 3];
      const double t = double(i % 97) / 96;
      out.points.push_back(b.points.front() + t * (b.points.back() - b.points.front()) +
                           Eigen::Vector3d(jitter(rng), jitter(rng), jitter(rng)));
    }
    return out;
  }();
  return q;
}

void BM_SdfValue(benchmark::State& state) {
  const Queries& q = queries();
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(q.airway.sdf.value(q.points[i++ & 4095]));
  }
  state.counters["MB"] = double(q.airway.sdf.memoryBytes()) / 1e6;
  state.counters["dense_MB"] = double(q.airway.sdf.voxels()) * 4 / 1e6;
}
BENCHMARK(BM_SdfValue)->Repetitions(5)->ReportAggregatesOnly(true);

// The same queries on a dense copy with the dense grid's trilinear code (the
// SdfGrid before bricks, issue 17): the speed to compare with, same run.
void BM_SdfValueDenseCopy(benchmark::State& state) {
  const Queries& q = queries();
  const SdfGrid& g = q.airway.sdf;
  const std::vector<float> values = denseValues(g);
  const Eigen::Vector3i dims = g.dims;
  const auto value = [&](const Eigen::Vector3d& p) {
    const double inv = 1.0 / g.spacing;
    const double gx = (p.x() - g.origin.x()) * inv, gy = (p.y() - g.origin.y()) * inv,
                 gz = (p.z() - g.origin.z()) * inv;
    const int i = int(std::floor(gx)), j = int(std::floor(gy)), k = int(std::floor(gz));
    if (i < 0 || j < 0 || k < 0 || i + 1 >= dims.x() || j + 1 >= dims.y() || k + 1 >= dims.z())
      return g.band;
    const float fx = float(gx - i), fy = float(gy - j), fz = float(gz - k);
    const std::int64_t sx = 1, sy = dims.x(), sz = std::int64_t(dims.x()) * dims.y();
    const float* c = values.data() + g.index(i, j, k);
    const float c00 = c[0] + fx * (c[sx] - c[0]);
    const float c10 = c[sy] + fx * (c[sy + sx] - c[sy]);
    const float c01 = c[sz] + fx * (c[sz + sx] - c[sz]);
    const float c11 = c[sz + sy] + fx * (c[sz + sy + sx] - c[sz + sy]);
    const float c0 = c00 + fy * (c10 - c00), c1 = c01 + fy * (c11 - c01);
    return c0 + fz * (c1 - c0);
  };
  std::size_t differ = 0;
  for (const Eigen::Vector3d& p : q.points) differ += value(p) != g.value(p);
  if (differ) state.SkipWithError("the bricks' values differ from the dense copy's");
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(value(q.points[i++ & 4095]));
}
BENCHMARK(BM_SdfValueDenseCopy)->Repetitions(5)->ReportAggregatesOnly(true);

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
