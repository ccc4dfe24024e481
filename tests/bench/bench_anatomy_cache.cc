// The anatomy cache (issue 17): the real tree's Airway at 0.5 mm, built cold
// vs loaded warm (goal: load <= 100 ms), the file's size, and the decode
// alone (from memory, no file system), with the peak RSS of each.
#include <benchmark/benchmark.h>

#include <chrono>
#include <fstream>
#include <sstream>

#include "model/anatomy/phantoms.h"
#include "model/scenario/anatomy_cache.h"
#include "model/scenario/scenario.h"
#include "tests/bench/peak_rss.h"
#include "tests/bench/temporary_anatomy_cache.h"

namespace endoguide {
namespace {

namespace fs = std::filesystem;

AirwayOptions realTreeOptions(double spacing) {
  AirwayOptions o;
  o.sdfSpacing = spacing;
  return o;
}

// Cold: the cache is empty each time (build + encode + write).
void BM_RealTreeCold(benchmark::State& state) {
  const double spacing = double(state.range(0)) / 100;
  TemporaryAnatomyCache cache("bench-cache");
  double fileMb = 0;
  for (auto _ : state) {
    fs::remove_all(cache.dir);
    Airway a = loadAnatomyFile(builtinTreePath(), realTreeOptions(spacing));
    benchmark::DoNotOptimize(a.sdf.at(0, 0, 0));
    fileMb = double(fs::file_size(lastAnatomyCacheEvent().file)) / 1e6;
  }
  state.counters["file_MB"] = fileMb;
  state.counters["peak_rss_MB"] = peakRssMb();
}
BENCHMARK(BM_RealTreeCold)
    ->Arg(50)
    ->ArgName("spacing_cmm")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

// Warm: loaded from the file a cold run left (hashing the tree, reading,
// checking, decompressing, decoding).
void BM_RealTreeWarm(benchmark::State& state) {
  const double spacing = double(state.range(0)) / 100;
  TemporaryAnatomyCache cache("bench-cache");
  loadAnatomyFile(builtinTreePath(), realTreeOptions(spacing));
  const fs::path file = lastAnatomyCacheEvent().file;
  std::size_t values = 0, shared = 0;
  for (auto _ : state) {
    Airway a = loadAnatomyFile(builtinTreePath(), realTreeOptions(spacing));
    if (lastAnatomyCacheEvent().outcome != AnatomyCacheEvent::Hit) state.SkipWithError("no hit");
    values = std::size_t(a.sdf.voxels());
    shared = a.sdf.sharedBricks() * SdfGrid::kBrickVoxels * 4;
    benchmark::DoNotOptimize(a.sdf.at(0, 0, 0));
  }
  state.counters["file_MB"] = double(fs::file_size(file)) / 1e6;
  state.counters["dense_MB"] = double(values) * 4 / 1e6;
  state.counters["in_place_MB"] = double(shared) / 1e6;  // value bricks read from the mapping
}
BENCHMARK(BM_RealTreeWarm)
    ->Arg(50)
    ->ArgName("spacing_cmm")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(10);
// The same, CPU of the whole process (the checksum's second thread too).
BENCHMARK(BM_RealTreeWarm)
    ->Arg(50)
    ->ArgName("spacing_cmm")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(10)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

// The decode alone, from bytes in memory.
void BM_DecodeRealTree(benchmark::State& state) {
  static const std::string bytes = [] {
    const Airway a = loadAnatomyFile(builtinTreePath(), realTreeOptions(0.5));
    return encodeAirwayFile(a, "k");
  }();
  for (auto _ : state) {
    Airway a = decodeAirwayFile(bytes, "k");
    benchmark::DoNotOptimize(a.sdf.at(0, 0, 0));
  }
  state.counters["file_MB"] = double(bytes.size()) / 1e6;
}
BENCHMARK(BM_DecodeRealTree)->Unit(benchmark::kMillisecond)->Iterations(10);

}  // namespace
}  // namespace endoguide

BENCHMARK_MAIN();
