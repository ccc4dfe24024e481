// CT -> Airway speed target (issue 10; issue 6 had 30 s): a 512 x 512 x 400
// chest CT (the real tree voxelized at 0.78 mm, all 17 generations) read
// from NIfTI and turned into a full Airway (segmentation, SDF, surface,
// centerline, checks, landmarks) in <= 5 s with <= 2 GB peak RSS. The CT is made in a child
// process, so the parent's peak RSS (getrusage) is the pipeline's alone (ENDOGUIDE_BENCH_CT=FILE
// keeps it: made there once, reused after). The machine is shared: cpu_s is the process's CPU
// time, and `fingerprint` (a hash of the SDF, surface and centerline) shows that an
// optimisation left the result bit for bit the same.
#include <benchmark/benchmark.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <ctime>
#include <filesystem>

#include "model/anatomy/branch_table.h"
#include "model/anatomy/phantoms.h"
#include "model/ct/ct_airway.h"
#include "model/ct/ct_dicom.h"
#include "model/ct/ct_dicom_write.h"
#include "model/ct/ct_io.h"
#include "model/ct/synthetic_ct.h"
#include "tests/bench/peak_rss.h"

namespace endoguide {
namespace {

double processCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

// FNV-1a over the bytes of `v`, continued from `h`.
template <typename T>
std::uint64_t fnv(const std::vector<T>& v, std::uint64_t h) {
  const auto* b = reinterpret_cast<const unsigned char*>(v.data());
  for (std::size_t i = 0; i < v.size() * sizeof(T); ++i) h = (h ^ b[i]) * 1099511628211ull;
  return h;
}

// The result bit for bit, folded to 52 bits (a benchmark counter is a double).
double fingerprint(const Airway& a) {
  std::uint64_t h = fnv(denseValues(a.sdf), 1469598103934665603ull);
  h = fnv(a.surface.vertices, h);
  h = fnv(a.surface.triangles, h);
  for (const Branch& b : a.centerline.branches) h = fnv(b.radii, fnv(b.points, h));
  return double(h & ((std::uint64_t(1) << 52) - 1));
}

// The benchmark CT, written once per run by a child process (or kept in
// ENDOGUIDE_BENCH_CT).
const std::string& benchmarkCt() {
  static const std::string path = [] {
    const char* keep = std::getenv("ENDOGUIDE_BENCH_CT");
    if (keep && std::filesystem::exists(keep)) return std::string(keep);
    const std::string p = keep ? std::string(keep)
                               : (std::filesystem::temp_directory_path() /
                                  ("endoguide-bench-ct-" + std::to_string(getpid()) + ".nii"))
                                     .string();
    const pid_t child = fork();
    if (child == 0) {
      SyntheticCtOptions o;
      o.spacing = 0.78;
      o.dims = Eigen::Vector3i(512, 512, 400);
      writeNifti(makeSyntheticCt(readBranchTable(builtinTreePath()), o).ct, p);
      _exit(0);
    }
    int status = 0;
    waitpid(child, &status, 0);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) std::abort();
    if (!keep) std::atexit([] { std::filesystem::remove(benchmarkCt()); });
    return p;
  }();
  return path;
}

void BM_CtToAirway(benchmark::State& state) {
  const std::string& path = benchmarkCt();
  CtAirway result;
  double readMs = 0, cpu = 0;
  for (auto _ : state) {
    const double cpu0 = processCpuSeconds();
    const auto t0 = std::chrono::steady_clock::now();
    const CtVolume ct = readCtVolume(path);
    readMs =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    result = airwayFromCt(ct);
    cpu = processCpuSeconds() - cpu0;
    benchmark::DoNotOptimize(result.airway.sdf.at(0, 0, 0));
  }
  const Airway& a = result.airway;
  state.counters["cpu_s"] = cpu;
  state.counters["read_ms"] = readMs;
  state.counters["fingerprint"] = fingerprint(a);
  state.counters["peak_rss_MB"] = peakRssMb();
  state.counters["threshold_HU"] = result.thresholdHu;
  state.counters["voxels"] = double(result.voxels);
  state.counters["branches"] = double(a.centerline.branches.size());
  state.counters["generations"] = a.centerline.generations();
  state.counters["triangles"] = double(a.surface.triangles.size());
  state.counters["segment_ms"] = result.segmentMs;
  state.counters["sdf_ms"] = result.sdfMs;
  state.counters["surface_ms"] = result.surfaceMs;
  state.counters["centerline_ms"] = result.centerlineMs;
}
BENCHMARK(BM_CtToAirway)->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime();

// A 20-slice 512 x 512 DICOM series read (<= 0.5 s, issue 10), as written
// by the scanner (raw) and compressed (JPEG 2000 lossless, the slowest codec).
void BM_DicomRead20(benchmark::State& state) {
  const DicomCodec codec = DicomCodec(state.range(0));
  const auto dir =
      std::filesystem::temp_directory_path() /
      ("endoguide-bench-dicom-" + std::to_string(getpid()) + "-" + std::to_string(state.range(0)));
  std::filesystem::remove_all(dir);
  {
    SyntheticCtOptions o;
    o.spacing = 0.78;
    o.maxGeneration = 3;
    o.dims = Eigen::Vector3i(512, 512, 20);
    DicomWriteOptions w;
    w.codec = codec;
    writeDicomSeries(makeSyntheticCt(readBranchTable(builtinTreePath()), o).ct, dir.string(), w);
  }
  double cpu = 0;
  for (auto _ : state) {
    const double cpu0 = processCpuSeconds();
    const CtVolume ct = readDicomSeries(dir.string());
    cpu += processCpuSeconds() - cpu0;
    benchmark::DoNotOptimize(ct.hu.data());
  }
  state.counters["cpu_s"] = cpu / double(state.iterations());  // all threads (codecs use their own)
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_DicomRead20)
    ->Arg(int(DicomCodec::Raw))
    ->Arg(int(DicomCodec::Jpeg2000))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace endoguide

BENCHMARK_MAIN();
