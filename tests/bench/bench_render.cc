// Renderer speed (issue 4): 512x512 tip views of the real-size tree's
// surface along a route (read-back included), the same path rendered by VTK
// 9.1 in its own process under Xvfb in the same run, and a 240-step
// insertion movie (simulation, rendering, encoding).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "model/anatomy/branch_table.h"
#include "model/anatomy/mesh_airway.h"
#include "model/anatomy/phantoms.h"
#include "model/instrument/instrument_model.h"
#include "model/scenario/instrument_scenario.h"
#include "model/scenario/scenario.h"
#include "render/fxaa.h"
#include "render/insertion_movie.h"
#include "render/renderer.h"
#include "render/video.h"
#include "tests/bench/instruction_counter.h"

namespace endoguide {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
constexpr int kSize = 512;
constexpr int kPathFrames = 240;

struct RealTree {
  Airway airway = airwayFromCenterline(readBranchTable(builtinTreePath()), "real tree", {});
  RenderAirway render{airway};
  std::vector<Camera> path =
      routeCameras(routeToBranch(airway.centerline, airway.centerline.indexOfId(1715)), kPathFrames,
                   defaultUp(airway.landmarks.tracheaAxis), 120);
};

RealTree& tree() {
  static RealTree t;
  return t;
}

double ourFps(Renderer& r, const Scene& s, const std::vector<Camera>& path, double* drawn) {
  r.render(s, path[0], tipViewStyle());
  long tris = 0;
  const auto t0 = Clock::now();
  for (const Camera& c : path) tris += r.render(s, c, tipViewStyle()).triangles;
  const double sec = std::chrono::duration<double>(Clock::now() - t0).count();
  *drawn = double(tris) / path.size();
  return path.size() / sec;
}

void BM_TipView512RealTree(benchmark::State& state) {
  RealTree& t = tree();
  Renderer r(kSize, kSize);
  r.culling = state.range(0) != 0;
  Scene s;
  s.airway = &t.render;
  std::size_t k = 0;
  long tris = 0;
  for (auto _ : state) {
    const RenderedImage f = r.render(s, t.path[k++ % t.path.size()], tipViewStyle());
    benchmark::DoNotOptimize(f.color.data);
    tris += f.triangles;
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["fps"] =
      benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["triangles_drawn"] = double(tris) / state.iterations();
  state.counters["mesh_triangles"] = t.render.triangles();
}
BENCHMARK(BM_TipView512RealTree)
    ->Arg(1)
    ->Arg(0)
    ->ArgName("culling")
    ->Unit(benchmark::kMillisecond)
    ->MinTime(3)
    ->UseRealTime();

// The wet look (the default) against the plain one, at 512 x 512 and
// 1280 x 720 (issue 13); samples >= 0 replaces the style's anti-aliasing
// (FXAA) by that multisampling (0: none, 4: llvmpipe's 4x MSAA).
// An iteration draws the same 30 frames spread over the whole route
// (trachea to a segmental bronchus), after one untimed frame that uploads the
// mesh, so runs of different lengths time the same frames. cpu_ms is the
// process's CPU time per frame: with LP_NUM_THREADS=0 llvmpipe renders in the
// calling thread and that is the whole render work, whatever the load;
// minstr, its instructions per frame in millions (where perf events are
// allowed), is the same under any load.
// The instruction counter inherits threads (tests/bench/instruction_counter.h): with
// LP_NUM_THREADS=0 the whole render work (FXAA's second half included).
void BM_TipViewLookRealTree(benchmark::State& state) {
  RealTree& t = tree();
  const int w = int(state.range(0)), h = int(state.range(1));
  ViewStyle style = state.range(2) ? tipViewStyle() : plainTipViewStyle();
  if (state.range(3) >= 0) style.samples = int(state.range(3)), style.fxaa = false;
  Renderer r(w, h);
  Scene s;
  s.airway = &t.render;
  std::vector<Camera> frames;
  for (std::size_t k = 0; k < t.path.size(); k += 8) frames.push_back(t.path[k]);
  r.render(s, frames[0], style);
  // The frames as PNGs (ENDOGUIDE_BENCH_PNG_OUT=DIR), or compared with
  // earlier ones (ENDOGUIDE_BENCH_PNG_REF=DIR): a change that makes the
  // renderer faster must leave the pictures as they were.
  const std::string name = std::to_string(w) + "x" + std::to_string(h) + "_wet" +
                           std::to_string(state.range(2)) + "_s" + std::to_string(state.range(3));
  if (const char* dir = std::getenv("ENDOGUIDE_BENCH_PNG_OUT"))
    for (std::size_t k = 0; k < frames.size(); ++k)
      cv::imwrite(std::string(dir) + "/" + name + "_" + std::to_string(k) + ".png",
                  r.render(s, frames[k], style).color);
  if (const char* dir = std::getenv("ENDOGUIDE_BENCH_PNG_REF")) {
    double maxDiff = 0, changed = 0, pixels = 0, sumDiff = 0;
    for (std::size_t k = 0; k < frames.size(); ++k) {
      const cv::Mat ref =
          cv::imread(std::string(dir) + "/" + name + "_" + std::to_string(k) + ".png");
      const cv::Mat now = r.render(s, frames[k], style).color;
      if (ref.size() != now.size()) {
        state.SkipWithError(("no reference picture in " + std::string(dir)).c_str());
        return;
      }
      cv::Mat d, g;
      cv::absdiff(ref, now, d);
      double lo = 0, hi = 0;
      cv::minMaxLoc(d.reshape(1), &lo, &hi);
      maxDiff = std::max(maxDiff, hi);
      cv::transform(d, g, cv::Matx13f(1, 1, 1));
      changed += cv::countNonZero(g > 0), pixels += double(g.total());
      sumDiff += cv::sum(d)[0] + cv::sum(d)[1] + cv::sum(d)[2];
    }
    state.counters["ref_max_diff"] = maxDiff;
    state.counters["ref_changed_pct"] = 100 * changed / pixels;
    state.counters["ref_mean_diff"] = sumDiff / (3 * pixels);
  }
  long tris = 0;
  const InstructionCounter instructions(/*withThreads=*/true);
  const long long instr0 = instructions.read();
  const std::clock_t cpu0 = std::clock();
  for (auto _ : state)
    for (const Camera& c : frames) {
      const RenderedImage f = r.render(s, c, style);
      benchmark::DoNotOptimize(f.color.data);
      tris += f.triangles;
    }
  const double n = double(state.iterations() * frames.size());
  state.counters["cpu_ms"] = 1000.0 * double(std::clock() - cpu0) / CLOCKS_PER_SEC / n;
  if (instr0 >= 0)  // the render work only with LP_NUM_THREADS=0
    state.counters["minstr"] = double(instructions.read() - instr0) / n / 1e6;
  state.counters["fps"] = benchmark::Counter(n, benchmark::Counter::kIsRate);
  state.counters["triangles_drawn"] = double(tris) / n;
}
BENCHMARK(BM_TipViewLookRealTree)
    ->Args({512, 512, 1, -1})
    ->Args({512, 512, 1, 4})
    ->Args({512, 512, 1, 0})
    ->Args({512, 512, 0, -1})
    ->Args({1280, 720, 1, -1})
    ->Args({1280, 720, 1, 4})
    ->Args({1280, 720, 1, 0})
    ->Args({1280, 720, 0, -1})
    ->ArgNames({"w", "h", "wet", "samples"})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2)
    ->UseRealTime();

// The CPU FXAA alone (render/fxaa.h) over the wet look's 30 frames drawn without
// anti-aliasing, at 512 x 512 and 1280 x 720: minstr a frame, edge_pct the pixels it filtered.
void BM_FxaaRealTree(benchmark::State& state) {
  RealTree& t = tree();
  const int w = int(state.range(0)), h = int(state.range(1));
  ViewStyle style = tipViewStyle();
  style.fxaa = false;
  Renderer r(w, h);
  Scene s;
  s.airway = &t.render;
  std::vector<cv::Mat> frames;
  for (std::size_t k = 0; k < t.path.size(); k += 8) {
    cv::Mat bgra;
    cv::cvtColor(r.render(s, t.path[k], style).color, bgra, cv::COLOR_BGR2BGRA);
    frames.push_back(bgra);
  }
  double changed = 0;
  for (const cv::Mat& f : frames) {
    cv::Mat out, plain, d;
    fxaaBgraToBgr(f, out);
    cv::cvtColor(f, plain, cv::COLOR_BGRA2BGR);
    cv::absdiff(out, plain, d);
    cv::transform(d, d, cv::Matx13f(1, 1, 1));
    changed += cv::countNonZero(d);
  }
  cv::Mat out;
  const InstructionCounter instructions(/*withThreads=*/true);
  const long long instr0 = instructions.read();
  for (auto _ : state)
    for (const cv::Mat& f : frames) {
      fxaaBgraToBgr(f, out);
      benchmark::DoNotOptimize(out.data);
    }
  const double n = double(state.iterations() * frames.size());
  if (instr0 >= 0) state.counters["minstr"] = double(instructions.read() - instr0) / n / 1e6;
  state.counters["changed_pct"] = 100 * changed / (double(frames.size()) * w * h);
  state.counters["fps"] = benchmark::Counter(n, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_FxaaRealTree)
    ->Args({512, 512})
    ->Args({1280, 720})
    ->ArgNames({"w", "h"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The PNG writer (render/video.h: libpng, SUB filter, render/video.cc's zlib settings) over the
// wet look's frames of the route, at 512 x 512 and 1280 x 720: an image sequence's cost a frame
// beside its rendering, and kb the file's size.
void BM_WritePngRealTree(benchmark::State& state) {
  RealTree& t = tree();
  const int w = int(state.range(0)), h = int(state.range(1));
  Renderer r(w, h);
  Scene s;
  s.airway = &t.render;
  std::vector<cv::Mat> frames;
  for (std::size_t k = 0; k < t.path.size(); k += 8)
    frames.push_back(r.render(s, t.path[k], tipViewStyle()).color);
  const std::filesystem::path file = std::filesystem::temp_directory_path() /
                                     ("endoguide-bench-png-" + std::to_string(getpid()) + ".png");
  double bytes = 0;
  const std::clock_t cpu0 = std::clock();
  for (auto _ : state)
    for (const cv::Mat& f : frames) {
      writePng(file, f);
      bytes += double(std::filesystem::file_size(file));
    }
  const double n = double(state.iterations() * frames.size());
  std::filesystem::remove(file);
  state.counters["cpu_ms"] = 1000.0 * double(std::clock() - cpu0) / CLOCKS_PER_SEC / n;
  state.counters["kb"] = bytes / n / 1024;
  state.counters["fps"] = benchmark::Counter(n, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_WritePngRealTree)
    ->Args({512, 512})
    ->Args({1280, 720})
    ->ArgNames({"w", "h"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Both renderers on the same mesh, path and size, one after the other in this
// run; every 4th camera of the route (VTK draws the whole mesh, ~1 s a frame here).
void BM_TipView512VersusVtk(benchmark::State& state) {
  RealTree& t = tree();
  std::vector<Camera> path;
  for (std::size_t k = 0; k < t.path.size(); k += 4) path.push_back(t.path[k]);
  const fs::path dir =
      fs::temp_directory_path() / ("endoguide_bench_render" + std::to_string(getpid()));
  fs::create_directories(dir);
  writeSurfaceMesh(t.airway.surface, (dir / "airway.vtp").string());
  {
    std::ofstream cams(dir / "cameras.txt");
    for (const Camera& c : path) {
      const Eigen::Vector3d p = c.position(), f = p + c.forward(), u = c.up();
      const double vfov = 2 * std::atan(tanHalfExtents(c, kSize, kSize).y()) * 180 / M_PI;
      cams << p.transpose() << " " << f.transpose() << " " << u.transpose() << " " << vfov << "\n";
    }
  }
  const std::string peer = std::string(ENDOGUIDE_SOURCE_DIR) + "/tests/bench/vtk_render_peer.py";
  const std::string cmd = "xvfb-run -a -s '-screen 0 1280x1024x24' /usr/bin/python3 " + peer + " " +
                          (dir / "airway.vtp").string() + " " + (dir / "cameras.txt").string() +
                          " " + std::to_string(kSize) + " " + std::to_string(kSize) +
                          " 2>/dev/null";
  Renderer r(kSize, kSize);
  Scene s;
  s.airway = &t.render;
  for (auto _ : state) {
    double drawn = 0;
    const double ours = ourFps(r, s, path, &drawn);
    std::string out;
    char buf[512];
    std::unique_ptr<FILE, int (*)(FILE*)> p(popen(cmd.c_str(), "r"), pclose);
    while (p && fgets(buf, sizeof buf, p.get())) out += buf;
    const auto at = out.find("fps=");
    const double vtk = at == std::string::npos ? 0 : std::atof(out.c_str() + at + 4);
    if (vtk <= 0) state.SkipWithError(("VTK peer failed: " + out).c_str());
    state.counters["ours_fps"] = ours;
    state.counters["vtk_fps"] = vtk;
    state.counters["speedup"] = vtk > 0 ? ours / vtk : 0;
    state.counters["triangles_drawn"] = drawn;
    state.SetLabel(out.substr(0, out.find('\n')));
  }
  fs::remove_all(dir);
}
BENCHMARK(BM_TipView512VersusVtk)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

// Table 1.3 row 2: GIF-100 in the lung phantom, 140 -> 380 mm in 1 mm steps,
// filmed side by side (external | tip), 512x512 each, H.264.
void BM_InsertionMovie240(benchmark::State& state) {
  const Scenario sc = readScenario(std::string(ENDOGUIDE_SOURCE_DIR) +
                                   "/assets/scenarios/gif100-lung-phantom.json");
  const Airway airway = loadScenarioAnatomy(sc);
  const InstrumentScenario instrument = readInstrumentScenario(sc, airway);
  const fs::path dir =
      fs::temp_directory_path() / ("endoguide_bench_movie" + std::to_string(getpid()));
  fs::create_directories(dir);
  for (auto _ : state) {
    const auto t0 = Clock::now();
    const InsertionResult r =
        simulateInsertion(airway, instrument.spec, instrument.params, 140, 380, 1, instrument.start,
                          instrument.tube ? &*instrument.tube : nullptr);
    const double simMs = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    MovieOptions m;
    m.fovDeg = 120;
    const MovieStats st = writeInsertionMovie(airway, r, m, dir);
    state.counters["steps"] = double(r.steps.size());
    state.counters["frames"] = st.frames;
    state.counters["simulate_ms"] = simMs;
    state.counters["render_ms"] = st.renderMs;
    state.counters["encode_ms"] = st.encodeMs;
    state.counters["total_s"] = std::chrono::duration<double>(Clock::now() - t0).count();
  }
  fs::remove_all(dir);
}
BENCHMARK(BM_InsertionMovie240)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

}  // namespace
}  // namespace endoguide

BENCHMARK_MAIN();
