// Airway from a ~400k-triangle lumen mesh (target <= 15 s), and its stages.
// The mesh: the real tree down to generation 8, its capsule lumen's surface.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>

#include "model/anatomy/branch_table.h"
#include "model/anatomy/lumen_centerline.h"
#include "model/anatomy/mesh_airway.h"
#include "model/anatomy/phantoms.h"
#include "model/geometry/mesh_repair.h"
#include "model/geometry/mesh_sdf.h"

namespace endoguide {
namespace {

CenterlineGraph realTree(int generations) {
  const CenterlineGraph full = readBranchTable(builtinTreePath());
  CenterlineGraph g;
  std::vector<int> index(full.branches.size(), -1);
  for (std::size_t b = 0; b < full.branches.size(); ++b) {
    if (full.branches[b].generation > generations) continue;
    Branch branch = full.branches[b];
    branch.parent = branch.parent < 0 ? -1 : index[branch.parent];
    branch.children.clear();
    index[b] = int(g.branches.size());
    g.branches.push_back(branch);
  }
  g.linkChildren();
  return g;
}

const TriangleMesh& lumenMesh() {
  static const TriangleMesh mesh = [] {
    AirwayOptions o;
    o.sdfSpacing = 0.52;  // about 400k triangles
    TriangleMesh m = airwayFromCenterline(realTree(8), "tree", o).surface;
    std::fprintf(stderr, "mesh: %zu vertices, %zu triangles\n", m.vertices.size(),
                 m.triangles.size());
    return m;
  }();
  return mesh;
}

void BM_AirwayFromMesh(benchmark::State& state) {
  const TriangleMesh& mesh = lumenMesh();
  for (auto _ : state) {
    const Airway a = airwayFromMesh(mesh, "bench", {});
    state.counters["branches"] = double(a.centerline.branches.size());
    state.counters["generations"] = a.centerline.generations();
    state.counters["voxels"] = double(a.sdf.voxels());
    state.counters["triangles"] = double(mesh.triangles.size());
  }
}
BENCHMARK(BM_AirwayFromMesh)->Unit(benchmark::kMillisecond)->Iterations(1);

void BM_CloseLumenMesh(benchmark::State& state) {
  const TriangleMesh& mesh = lumenMesh();
  for (auto _ : state) benchmark::DoNotOptimize(closeLumenMesh(mesh));
}
BENCHMARK(BM_CloseLumenMesh)->Unit(benchmark::kMillisecond)->Iterations(2);

void BM_RasterizeMesh(benchmark::State& state) {
  const ClosedMesh closed = closeLumenMesh(lumenMesh());
  const Eigen::AlignedBox3f box = closed.mesh.bounds();
  for (auto _ : state) {
    SdfGrid grid = makeGrid(box.min().cast<double>(), box.max().cast<double>(), 0.5, 8.0f);
    rasterizeMesh(closed.mesh, grid);
    benchmark::DoNotOptimize(grid.at(0, 0, 0));
  }
}
BENCHMARK(BM_RasterizeMesh)->Unit(benchmark::kMillisecond)->Iterations(1);

void BM_ExtractCenterline(benchmark::State& state) {
  const ClosedMesh closed = closeLumenMesh(lumenMesh());
  const Eigen::AlignedBox3f box = closed.mesh.bounds();
  SdfGrid grid = makeGrid(box.min().cast<double>(), box.max().cast<double>(), 0.5, 8.0f);
  rasterizeMesh(closed.mesh, grid);
  const CenterlineGraph tree = realTree(0);
  for (auto _ : state)
    benchmark::DoNotOptimize(extractCenterline(grid, tree.branches[0].points.front()));
}
BENCHMARK(BM_ExtractCenterline)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
}  // namespace endoguide

BENCHMARK_MAIN();
