// The render setup (issue 17): RenderAirway's cells and slice contours and
// its first gpu() (normals, ring coordinates, the coarse level, the upload),
// cold (built, then stored in the cache) and warm (read from the render
// cache, uploaded from the mapping), for the demo's lung phantom (1.5 mm)
// and the real tree of the thin plan (tests/bench/scenarios/
// plan-thin-real-tree.json, 0.6 mm). Goals: warm <= ~50 ms (demo), <= ~150
// ms (real tree). The anatomy comes through the anatomy cache (its key is the
// render cache's), loaded once before the timing.
// Counters: cpu_ms, the process's CPU per setup (every thread); with
// threads:1 the model's pool runs inline and minstr (this thread's
// instructions, millions, where perf events are allowed) is the whole work,
// the same under any load.
#include <benchmark/benchmark.h>

#include <ctime>
#include <filesystem>
#include <optional>

#include "model/base/parallel_tasks.h"
#include "model/scenario/anatomy_cache.h"
#include "model/scenario/scenario.h"
#include "render/gl_context.h"
#include "render/render_cache.h"
#include "render/scene.h"
#include "tests/bench/instruction_counter.h"
#include "tests/bench/peak_rss.h"
#include "tests/bench/temporary_anatomy_cache.h"

namespace endoguide {
namespace {

namespace fs = std::filesystem;

// The render files of `dir`'s cache removed (the anatomy's stay).
void removeRenderFiles(const fs::path& dir) {
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".render") fs::remove(e.path());
}

std::string scenarioPath(int anatomy) {
  return std::string(ENDOGUIDE_SOURCE_DIR) +
         (anatomy == 0 ? "/assets/scenarios/demo-lung-gif100.json"
                       : "/tests/bench/scenarios/plan-thin-real-tree.json");
}

// Args: anatomy (0 the demo's lung phantom, 1 the real tree), warm (0 cold, 1 warm),
// threads (0 the default, 1 inline).
void BM_RenderSetup(benchmark::State& state) {
  const int anatomy = int(state.range(0));
  const bool warm = state.range(1) != 0;
  setDefaultThreads(int(state.range(2)));
  const TemporaryAnatomyCache cache("bench-render-cache");
  const Airway airway = loadScenarioAnatomy(readScenario(scenarioPath(anatomy)));
  if (airway.cacheKey.empty()) state.SkipWithError("the anatomy has no cache key");
  GlContext::shared();
  {
    const RenderAirway first(airway);  // stores the render file
    first.gpu();
  }
  const InstructionCounter instructions;
  const long long instr0 = instructions.read();
  double cpuSec = 0;
  bool hits = true;
  std::optional<RenderAirway> ra;
  for (auto _ : state) {
    state.PauseTiming();  // the last one's GL objects go, the cold one's file too
    ra.reset();
    if (!warm) removeRenderFiles(cache.dir);
    state.ResumeTiming();
    const std::clock_t cpu0 = std::clock();
    ra.emplace(airway);
    ra->gpu();
    cpuSec += double(std::clock() - cpu0) / CLOCKS_PER_SEC;
    hits = hits && ra->fromCache() == warm;
  }
  ra.reset();
  if (!hits) state.SkipWithError(warm ? "not read from the cache" : "read from the cache");
  const double n = double(state.iterations());
  state.counters["cpu_ms"] = 1e3 * cpuSec / n;
  if (instr0 >= 0) state.counters["minstr"] = double(instructions.read() - instr0) / n / 1e6;
  state.counters["triangles"] = double(airway.surface.triangles.size());
  std::uintmax_t bytes = 0;
  for (const auto& e : fs::directory_iterator(cache.dir))
    if (e.path().extension() == ".render") bytes += e.file_size();
  state.counters["render_file_MB"] = double(bytes) / 1e6;
  state.counters["peak_rss_MB"] = peakRssMb();
  setDefaultThreads(0);
}
BENCHMARK(BM_RenderSetup)
    ->ArgNames({"anatomy", "warm", "threads"})
    ->ArgsProduct({{0, 1}, {0, 1}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(0.5);

}  // namespace
}  // namespace endoguide

BENCHMARK_MAIN();
