// A sparse distance field (issue 17): today's dense SdfGrid against OpenVDB
// (Debian's libopenvdb-dev, a narrow-band FloatGrid) and the brick map
// (model/geometry/brick_map.h, 8^3 bricks), on the real tree's SDF. Build
// (the dense build, then each conversion), memory, the trilinear value
// query at points along the trachea and main bronchi (bench_airway's), and
// agreement with the dense grid (max |difference| over every query point).
// --benchmark_filter=:25 runs the 0.25 mm grid (about 5 GB while built);
// spacing_cmm:0 is a CT airway.
#include <benchmark/benchmark.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/Prune.h>

#include <chrono>
#include <map>
#include <random>

#include "model/anatomy/airway.h"
#include "model/anatomy/branch_table.h"
#include "model/anatomy/phantoms.h"
#include "model/ct/ct_airway.h"
#include "model/ct/synthetic_ct.h"
#include "model/geometry/brick_map.h"
#include "tests/bench/peak_rss.h"

namespace endoguide {
namespace {

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// Trilinear value from a brick map, the same arithmetic as SdfGrid::value.
struct BrickSdf {
  Eigen::Vector3d origin;
  double spacing;
  Eigen::Vector3i dims;
  float band;
  BrickMap<float> map;
  std::size_t bricks = 0;

  explicit BrickSdf(const SdfGrid& g)
      : origin(g.origin), spacing(g.spacing), dims(g.dims), band(g.band), map(g.dims, g.band) {
    for (int k = 0; k < dims.z(); ++k)
      for (int j = 0; j < dims.y(); ++j)
        for (int i = 0; i < dims.x(); ++i) {
          const float v = g.at(i, j, k);
          if (v != g.band) map.at(i, j, k) = v;
        }
    map.forEach([&](int i, int j, int k, float&) {
      if ((i & 7) == 0 && (j & 7) == 0 && (k & 7) == 0) ++bricks;
    });
  }
  double bytes() const {
    const Eigen::Vector3i b = (dims.array() + 7) / 8;
    return double(bricks) * 512 * 4 + double(b.cast<double>().prod()) * 8;
  }
  float value(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d g = (p - origin) / spacing;
    const int i = int(std::floor(g.x())), j = int(std::floor(g.y())), k = int(std::floor(g.z()));
    if (i < 0 || j < 0 || k < 0 || i + 1 >= dims.x() || j + 1 >= dims.y() || k + 1 >= dims.z())
      return band;
    const float fx = float(g.x() - i), fy = float(g.y() - j), fz = float(g.z() - k);
    auto c = [&](int a, int b, int d) { return map.get(i + a, j + b, k + d); };
    const float c00 = c(0, 0, 0) + fx * (c(1, 0, 0) - c(0, 0, 0));
    const float c10 = c(0, 1, 0) + fx * (c(1, 1, 0) - c(0, 1, 0));
    const float c01 = c(0, 0, 1) + fx * (c(1, 0, 1) - c(0, 0, 1));
    const float c11 = c(0, 1, 1) + fx * (c(1, 1, 1) - c(0, 1, 1));
    const float c0 = c00 + fy * (c10 - c00), c1 = c01 + fy * (c11 - c01);
    return c0 + fz * (c1 - c0);
  }
};

// The narrow band as an OpenVDB level set: voxels within the band active,
// +band outside (the background), -band deep inside (pruned to tiles).
openvdb::FloatGrid::Ptr toVdb(const SdfGrid& g) {
  openvdb::initialize();
  auto grid = openvdb::FloatGrid::create(g.band);
  auto xf = openvdb::math::Transform::createLinearTransform(g.spacing);
  xf->postTranslate(openvdb::Vec3d(g.origin.x(), g.origin.y(), g.origin.z()));
  grid->setTransform(xf);
  grid->setGridClass(openvdb::GRID_LEVEL_SET);
  auto acc = grid->getAccessor();
  for (int k = 0; k < g.dims.z(); ++k)
    for (int j = 0; j < g.dims.y(); ++j)
      for (int i = 0; i < g.dims.x(); ++i) {
        const float v = g.at(i, j, k);
        if (v != g.band) acc.setValue(openvdb::Coord(i, j, k), v);
      }
  openvdb::tools::prune(grid->tree());  // constant leaves (-band inside) become tiles
  return grid;
}

struct Case {
  SdfGrid sdf;
  double buildMs = 0, rssAfterBuildMb = 0;
  std::vector<Eigen::Vector3d> points;  // (4096) along the trachea and main bronchi
};

// spacingCentiMm 0: a CT airway instead (a synthetic chest CT of the real
// tree, 0.78 mm voxels, bench_ct's; the SDF at the CT's spacing from the
// mask's exact EDT, model/ct/ct_airway.h); build_ms is airwayFromCt's.
const Case& realTree(int spacingCentiMm) {
  static std::map<int, Case> cases;
  auto it = cases.find(spacingCentiMm);
  if (it != cases.end()) return it->second;
  Case& c = cases[spacingCentiMm];
  AirwayOptions o;
  o.sdfSpacing = spacingCentiMm / 100.0;
  o.buildSurface = false;
  o.maxVoxels = 2'000'000'000;
  Airway airway;
  if (spacingCentiMm == 0) {
    SyntheticCtOptions so;
    so.spacing = 0.78;
    const CtVolume ct = makeSyntheticCt(readBranchTable(builtinTreePath()), so).ct;
    CtAirwayOptions co;
    co.airway.buildSurface = false;
    const auto t0 = std::chrono::steady_clock::now();
    airway = airwayFromCt(ct, co).airway;
    c.buildMs = msSince(t0);
  } else {
    const auto t0 = std::chrono::steady_clock::now();
    airway = airwayFromCenterline(readBranchTable(builtinTreePath()), "tree", o);
    c.buildMs = msSince(t0);
  }
  c.rssAfterBuildMb = peakRssMb();
  std::mt19937 rng(7);
  std::normal_distribution<double> jitter(0, 4);
  const auto& g = airway.centerline;
  for (int i = 0; i < 4096; ++i) {
    const Branch& b = g.branches[std::size_t(i) % 3];
    const double t = double(i % 97) / 96;
    c.points.push_back(b.points.front() + t * (b.points.back() - b.points.front()) +
                       Eigen::Vector3d(jitter(rng), jitter(rng), jitter(rng)));
  }
  c.sdf = std::move(airway.sdf);
  return c;
}

void BM_Dense(benchmark::State& state) {
  const Case& c = realTree(int(state.range(0)));
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(c.sdf.value(c.points[i++ & 4095]));
  state.counters["build_ms"] = c.buildMs;
  state.counters["MB"] = double(c.sdf.memoryBytes()) / 1e6;  // bricks (the grid's own storage)
  state.counters["dense_MB"] = double(c.sdf.voxels()) * 4 / 1e6;
  state.counters["voxels_M"] = double(c.sdf.voxels()) / 1e6;
  state.counters["peak_rss_MB"] = c.rssAfterBuildMb;
}

void BM_OpenVdb(benchmark::State& state) {
  const Case& c = realTree(int(state.range(0)));
  const auto t0 = std::chrono::steady_clock::now();
  const auto grid = toVdb(c.sdf);
  const double convertMs = msSince(t0);
  auto acc = grid->getConstAccessor();
  const Eigen::Vector3d o = c.sdf.origin;
  const double inv = 1 / c.sdf.spacing;
  auto sample = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d g = (p - o) * inv;  // index space, as the transform maps it
    float v;
    openvdb::tools::BoxSampler::sample(acc, openvdb::Vec3R(g.x(), g.y(), g.z()), v);
    return v;
  };
  double maxDiff = 0;
  for (const auto& p : c.points)
    maxDiff = std::max(maxDiff, double(std::abs(sample(p) - c.sdf.value(p))));
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(sample(c.points[i++ & 4095]));
  state.counters["convert_ms"] = convertMs;
  state.counters["MB"] = double(grid->memUsage()) / 1e6;
  state.counters["active_M"] = double(grid->activeVoxelCount()) / 1e6;
  state.counters["max_diff_mm"] = maxDiff;
}

void BM_BrickMap(benchmark::State& state) {
  const Case& c = realTree(int(state.range(0)));
  const auto t0 = std::chrono::steady_clock::now();
  const BrickSdf bricks(c.sdf);
  const double convertMs = msSince(t0);
  double maxDiff = 0;
  for (const auto& p : c.points)
    maxDiff = std::max(maxDiff, double(std::abs(bricks.value(p) - c.sdf.value(p))));
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(bricks.value(c.points[i++ & 4095]));
  state.counters["convert_ms"] = convertMs;
  state.counters["MB"] = bricks.bytes() / 1e6;
  state.counters["max_diff_mm"] = maxDiff;
}

// A narrow band built sparse from the start: OpenVDB's meshToLevelSet
// (threaded, exact distance to the triangles) from the real tree's wall
// mesh (the 0.5 mm Airway's), half width = the band. Its values differ from
// the capsule union's by the mesh's own error; reported against the 0.5 mm
// dense grid.
void BM_OpenVdbFromMesh(benchmark::State& state) {
  static const Airway airway = [] {
    AirwayOptions o;
    o.sdfSpacing = 0.5;
    return airwayFromCenterline(readBranchTable(builtinTreePath()), "tree", o);
  }();
  const double spacing = double(state.range(0)) / 100;
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> triangles;
  for (const auto& v : airway.surface.vertices) points.emplace_back(v.x(), v.y(), v.z());
  for (const auto& t : airway.surface.triangles)
    triangles.emplace_back(unsigned(t.x()), unsigned(t.y()), unsigned(t.z()));
  openvdb::initialize();
  auto xf = openvdb::math::Transform::createLinearTransform(spacing);
  xf->postTranslate(
      openvdb::Vec3d(airway.sdf.origin.x(), airway.sdf.origin.y(), airway.sdf.origin.z()));
  openvdb::FloatGrid::Ptr grid;
  const double rssBefore = peakRssMb();
  const auto t0 = std::chrono::steady_clock::now();
  grid = openvdb::tools::meshToLevelSet<openvdb::FloatGrid>(*xf, points, triangles,
                                                            float(airway.sdf.band / spacing));
  const double buildMs = msSince(t0);
  auto acc = grid->getConstAccessor();
  const Eigen::Vector3d o = airway.sdf.origin;
  auto sample = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d g = (p - o) / spacing;
    float v;
    openvdb::tools::BoxSampler::sample(acc, openvdb::Vec3R(g.x(), g.y(), g.z()), v);
    return v;
  };
  const Case& c = realTree(50);
  double maxDiff = 0, sumDiff = 0;
  for (const auto& p : c.points) {
    const double d = std::abs(sample(p) - c.sdf.value(p));
    maxDiff = std::max(maxDiff, d);
    sumDiff += d;
  }
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(sample(c.points[i++ & 4095]));
  state.counters["build_ms"] = buildMs;
  state.counters["MB"] = double(grid->memUsage()) / 1e6;
  state.counters["active_M"] = double(grid->activeVoxelCount()) / 1e6;
  state.counters["triangles_M"] = double(triangles.size()) / 1e6;
  state.counters["max_diff_mm"] = maxDiff;
  state.counters["mean_diff_mm"] = sumDiff / double(c.points.size());
  state.counters["rss_growth_MB"] = peakRssMb() - rssBefore;
}
BENCHMARK(BM_OpenVdbFromMesh)
    ->Arg(50)
    ->Arg(25)
    ->ArgName("spacing_cmm")
    ->Iterations(2000000)
    ->Unit(benchmark::kNanosecond);

BENCHMARK(BM_Dense)
    ->Arg(50)
    ->Arg(25)
    ->Arg(0)
    ->ArgName("spacing_cmm")
    ->Repetitions(3)
    ->ReportAggregatesOnly(true);
BENCHMARK(BM_OpenVdb)
    ->Arg(50)
    ->Arg(25)
    ->Arg(0)
    ->ArgName("spacing_cmm")
    ->Repetitions(3)
    ->ReportAggregatesOnly(true);
BENCHMARK(BM_BrickMap)
    ->Arg(50)
    ->Arg(25)
    ->Arg(0)
    ->ArgName("spacing_cmm")
    ->Repetitions(3)
    ->ReportAggregatesOnly(true);

}  // namespace
}  // namespace endoguide

BENCHMARK_MAIN();
