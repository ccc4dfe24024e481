// The k-needle strategy on the dissertation's instance size (Experiment
// 2.5): 283 candidate positions x 5000 target points, cells 5 x 5 x 2.
// The dissertation's Matlab Algorithm 2.1 took about two minutes.
#include <benchmark/benchmark.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "model/instrument/endoscope_spec.h"
#include "model/instrument/tip_alignment.h"
#include "planning/execution_error.h"
#include "planning/k_coverage.h"
#include "planning/needle_grid.h"
#include "planning/needle_scans.h"
#include "planning/protocol.h"
#include "planning/target.h"

namespace endoguide {
namespace {

struct Instance {
  TipGeometry tip;
  std::vector<Eigen::Isometry3d> frames;
  std::vector<Eigen::Vector3d> targets;
  Scans scans;
  CoverageProblem problem;
};

// A workspace-like spread of first-sleeve frames (a few mm, a few degrees)
// and a 10 x 4 mm ellipsoid beside the tip, reached with 20-60 deg of bend.
const Instance& instance() {
  static const Instance inst = [] {
    Instance in;
    in.tip = tipGeometry(readEndoscopeSpec(std::string(ENDOGUIDE_SOURCE_DIR) +
                                           "/assets/endoscopes/olympus-gif-100.json"));
    std::mt19937_64 rng(2002);
    auto u = [&](double s) { return s * (2 * unitFromBits(rng()) - 1); };
    for (int p = 0; p < 283; ++p) {
      Eigen::Isometry3d f = Eigen::Isometry3d::Identity();
      f.linear() = (Eigen::AngleAxisd(u(0.25), Eigen::Vector3d::UnitZ()) *
                    Eigen::AngleAxisd(u(0.08), Eigen::Vector3d::UnitX()) *
                    Eigen::AngleAxisd(u(0.08), Eigen::Vector3d::UnitY()))
                       .toRotationMatrix();
      f.translation() = Eigen::Vector3d(u(3), u(3), u(4));
      in.frames.push_back(f);
    }
    TargetEllipsoid e;
    e.center = Eigen::Vector3d(0, 0, in.tip.centerFromSleeve1) + Eigen::Vector3d(32, 6, 42);
    e.axes = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY()).toRotationMatrix();
    in.targets = sampleEllipsoid(e);
    ScanOptions o;
    o.model = TipModel::Free;
    in.scans = scanTargets(in.tip, in.frames, in.targets, nullptr, o);
    in.problem = buildCoverage(in.scans, {});
    return in;
  }();
  return inst;
}

void BM_Scans283x5000(benchmark::State& state) {
  const Instance& in = instance();
  ScanOptions o;
  o.model = TipModel::Free;
  o.threads = int(state.range(0));
  for (auto _ : state)
    benchmark::DoNotOptimize(scanTargets(in.tip, in.frames, in.targets, nullptr, o));
  state.counters["rows"] = double(in.scans.rows());
}
BENCHMARK(BM_Scans283x5000)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

// Algorithm 2.1 in full: bin the rows I into N^Delta (lines 1-8), then the greedy needles.
void BM_KcpGreedyFromScans(benchmark::State& state) {
  const Instance& in = instance();
  CoverageSolution s;
  for (auto _ : state) {
    const CoverageProblem pr = buildCoverage(in.scans, {});
    s = greedyKCoverage(pr, 1000);
    benchmark::DoNotOptimize(s);
  }
  state.counters["cells"] = in.problem.cells();
  state.counters["needles_to_100pct"] = double(s.cells.size());
}
BENCHMARK(BM_KcpGreedyFromScans)->Unit(benchmark::kMillisecond);

// Lines 10-25 only: the greedy over the binned cells.
void BM_KcpGreedyOnCells(benchmark::State& state) {
  const Instance& in = instance();
  for (auto _ : state) benchmark::DoNotOptimize(greedyKCoverage(in.problem, int(state.range(0))));
}
BENCHMARK(BM_KcpGreedyOnCells)->Arg(3)->Arg(6)->Unit(benchmark::kMicrosecond);

void BM_KcpExact(benchmark::State& state) {
  const Instance& in = instance();
  const int k = int(state.range(0));
  CoverageSolution exact, greedy = greedyKCoverage(in.problem, k);
  for (auto _ : state) {
    exact = exactKCoverage(in.problem, k);
    benchmark::DoNotOptimize(exact);
  }
  state.counters["greedy"] = greedy.covered;
  state.counters["exact"] = exact.covered;
  state.counters["optimal"] = exact.optimal;
  state.counters["nodes"] = double(exact.nodes);
}
BENCHMARK(BM_KcpExact)->Arg(2)->Arg(3)->Arg(4)->Unit(benchmark::kMillisecond);

// A harder instance for the exact search: 283 viewpoints whose scans are
// 6 x 6 x 2 blobs (5000 points each) spread over 25 x 25 x 10 of N: many
// overlapping cells of similar |V_i|.
void BM_KcpExactOverlapping(benchmark::State& state) {
  static const CoverageProblem pr = [] {
    std::mt19937_64 rng(7);
    Scans s;
    s.viewpoints = 283;
    for (int p = 0; p < 283; ++p) {
      const double a0 = 25 * unitFromBits(rng()), b0 = 20 + 25 * unitFromBits(rng()),
                   d0 = 10 * unitFromBits(rng());
      for (int i = 0; i < 5000; ++i)
        s.add(a0 + 6 * unitFromBits(rng()), b0 + 6 * unitFromBits(rng()),
              d0 + 2 * unitFromBits(rng()), p);
    }
    return buildCoverage(s, {});
  }();
  const int k = int(state.range(0));
  CoverageSolution exact;
  for (auto _ : state) {
    exact = exactKCoverage(pr, k);
    benchmark::DoNotOptimize(exact);
  }
  state.counters["cells"] = pr.cells();
  state.counters["greedy"] = greedyKCoverage(pr, k).covered;
  state.counters["exact"] = exact.covered;
  state.counters["optimal"] = exact.optimal;
  state.counters["nodes"] = double(exact.nodes);
}
BENCHMARK(BM_KcpExactOverlapping)->Arg(3)->Arg(5)->Unit(benchmark::kMillisecond);

void BM_SetCover99(benchmark::State& state) {
  const Instance& in = instance();
  const int target = int(std::ceil(0.99 * in.problem.viewpoints));
  CoverageSolution s;
  for (auto _ : state) {
    s = minimumSetCover(in.problem, target);
    benchmark::DoNotOptimize(s);
  }
  state.counters["needles"] = double(s.cells.size());
  state.counters["greedy_needles"] = double(greedyUntil(in.problem, 1000, target).cells.size());
  state.counters["optimal"] = s.optimal;
}
BENCHMARK(BM_SetCover99)->Unit(benchmark::kMillisecond);

// Five needles under Experiment 3.6's error (38 416 samples, depth error included: f-bar then f
// per sample and needle), and the error-aware choice of 5 over the 160 largest cells.
ExecutionGeometry geometryOf(const Instance& in) {
  ExecutionGeometry g;
  g.tip = &in.tip, g.worldFromSleeve1 = &in.frames;
  g.alphaWindowCenterDeg = alphaWindowCenter(in.scans);
  return g;
}

void BM_NeedlesUnderError(benchmark::State& state) {
  const Instance& in = instance();
  const CoverageSolution g = greedyKCoverage(in.problem, 5);
  const ExecutionGeometry geo = geometryOf(in);
  NeedlesUnderError e;
  for (auto _ : state)
    benchmark::DoNotOptimize(e = needlesUnderError(in.problem, g.cells, experiment36Average(), geo,
                                                   int(state.range(0))));
  state.counters["samples"] = e.samples;
  state.counters["hit_tests"] = double(e.samples) * double(g.cells.size());
}
BENCHMARK(BM_NeedlesUnderError)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

void BM_ExpectedKCoverage(benchmark::State& state) {
  const Instance& in = instance();
  const ExecutionGeometry geo = geometryOf(in);
  for (auto _ : state)
    benchmark::DoNotOptimize(
        expectedKCoverage(in.problem, 5, 1, experiment36Average(), geo, int(state.range(0))));
  state.counters["candidates"] = std::min(kExpectedCandidates, in.problem.cells());
}
BENCHMARK(BM_ExpectedKCoverage)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(1);

// The demo plan (lung phantom, GIF-100, p 150, no views) on K breathing states (issue 15,
// planning/breathing.h; amplitude 0.05; Arg 0: no "breathing" key). The library's anatomy cache
// is off: the rebuilt states' capsule rasterization is in the time.
void BM_DemoPlanBreathing(benchmark::State& state) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / "endoguide-bench-breathing";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / ("demo-" + std::to_string(state.range(0)) + ".json")).string();
  {
    std::ifstream in(std::string(ENDOGUIDE_SOURCE_DIR) + "/assets/scenarios/demo-lung-gif100.json");
    nlohmann::json c = nlohmann::json::parse(in);
    c["endoscope"] = std::string(ENDOGUIDE_SOURCE_DIR) + "/assets/endoscopes/olympus-gif-100.json";
    if (state.range(0) > 0)
      c["anatomy"]["breathing"] = {{"phases", state.range(0)}, {"amplitude", 0.05}};
    std::ofstream(path) << c.dump();
  }
  PlanOptions o;
  o.render = false;
  for (auto _ : state) benchmark::DoNotOptimize(planProtocols(path, o).front().needles.size());
}
BENCHMARK(BM_DemoPlanBreathing)->Arg(0)->Arg(3)->Unit(benchmark::kMillisecond)->Iterations(2);

// The whole command as the operator runs it (issue 17's goals: `demo` <= 1.0 s warm, <= 2.5 s
// cold; `plan` on the real tree, thin scope, p = 150, <= 2 s warm): the endoguide binary of this
// build (ENDOGUIDE_BIN overrides), wall time per run (real time: process start, planning, the
// pictures, writing every file, exit), the run's CPU and peak RSS as counters (wait4). Arg 0
// cold: a fresh anatomy cache directory per run (the anatomy built and stored, the first plan);
// 1 warm: the cache filled before the timed runs. Note the load beside the figures.
struct Run {
  double cpuS = 0, maxRssMb = 0;
  int status = -1;
};

Run runEndoguide(const std::vector<std::string>& args) {
  const char* bin = std::getenv("ENDOGUIDE_BIN");
  const std::string exe =
      bin ? bin
          : (std::filesystem::read_symlink("/proc/self/exe").parent_path().parent_path() /
             "endoguide")
                .string();
  std::vector<std::string> all = {exe};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t io;
  posix_spawn_file_actions_init(&io);
  posix_spawn_file_actions_addopen(&io, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&io, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  Run r;
  if (posix_spawn(&pid, exe.c_str(), &io, nullptr, argv.data(), environ) == 0) {
    rusage use{};
    int status = 0;
    if (wait4(pid, &status, 0, &use) == pid && WIFEXITED(status)) r.status = WEXITSTATUS(status);
    r.cpuS = use.ru_utime.tv_sec + use.ru_utime.tv_usec * 1e-6 + use.ru_stime.tv_sec +
             use.ru_stime.tv_usec * 1e-6;
    r.maxRssMb = use.ru_maxrss / 1024.0;
  }
  posix_spawn_file_actions_destroy(&io);
  return r;
}

void endToEnd(benchmark::State& state, const std::string& name, std::vector<std::string> command) {
  const bool warm = state.range(0) == 1;
  const std::filesystem::path root =
      std::filesystem::temp_directory_path() /
      ("endoguide-bench-e2e-" + name + "-" + std::to_string(getpid()));
  const std::filesystem::path cache = root / "cache", out = root / "out";
  std::filesystem::remove_all(root);
  command.insert(command.end(), {"--out", out.string()});
  auto args = [&] {
    std::vector<std::string> a = {"--cache", cache.string()};
    a.insert(a.end(), command.begin(), command.end());
    return a;
  };
  if (warm && runEndoguide(args()).status != 0) {
    state.SkipWithError("the untimed first run failed (is endoguide built?)");
    return;
  }
  double cpu = 0, rss = 0;
  for (auto _ : state) {
    if (!warm) {
      state.PauseTiming();
      std::filesystem::remove_all(cache);
      state.ResumeTiming();
    }
    const Run r = runEndoguide(args());
    if (r.status != 0) {
      state.SkipWithError(("endoguide exited " + std::to_string(r.status)).c_str());
      break;
    }
    cpu += r.cpuS, rss = std::max(rss, r.maxRssMb);
  }
  state.counters["cpu_s"] = benchmark::Counter(cpu, benchmark::Counter::kAvgIterations);
  state.counters["peak_rss_mb"] = rss;
  std::filesystem::remove_all(root);
}

void BM_DemoEndToEnd(benchmark::State& state) {
  endToEnd(state, "demo", {"demo"});
}
BENCHMARK(BM_DemoEndToEnd)
    ->ArgName("warm")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(5);

// tests/bench/scenarios/plan-thin-real-tree.json: the real tree at 0.6 mm, the thin scope, p = 150.
void BM_PlanThinRealTreeEndToEnd(benchmark::State& state) {
  endToEnd(state, "real-tree",
           {"plan",
            std::string(ENDOGUIDE_SOURCE_DIR) + "/tests/bench/scenarios/plan-thin-real-tree.json"});
}
BENCHMARK(BM_PlanThinRealTreeEndToEnd)
    ->ArgName("warm")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);

}  // namespace
}  // namespace endoguide

BENCHMARK_MAIN();
