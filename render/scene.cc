#include "render/scene.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "model/base/parallel_tasks.h"
#include "model/geometry/surface_from_sdf.h"
#include "render/airway_lod.h"
#include "render/airway_normals.h"
#include "render/cartilage_rings.h"
#include "render/gl_context.h"
#include "render/gl_resources.h"
#include "render/render_cache.h"

namespace endoguide {

namespace {

// True if most triangles wind counter-clockwise seen from outside the lumen
// (their normals follow the SDF's gradient), as TriangleMesh promises; a
// vote over a sample, so a few odd triangles cannot flip the answer.
bool windsOutward(const TriangleMesh& mesh, const SdfGrid& sdf) {
  const std::size_t m = mesh.triangles.size(), step = std::max<std::size_t>(1, m / 2000);
  long votes = 0;
  for (std::size_t t = 0; t < m; t += step) {
    const Eigen::Vector3i& tri = mesh.triangles[t];
    const Eigen::Vector3f a = mesh.vertices[tri[0]], b = mesh.vertices[tri[1]],
                          c = mesh.vertices[tri[2]];
    const Eigen::Vector3d n = (b - a).cross(c - a).cast<double>();
    const double g = n.dot(sdf.gradient(((a + b + c) / 3).cast<double>()));
    votes += g > 0 ? 1 : g < 0 ? -1 : 0;
  }
  return votes >= 0;
}

}  // namespace

RenderAirway::RenderAirway(const Airway& airway, double contourStep)
    : airway_(airway), contourStep_(contourStep) {
  if (std::unique_ptr<RenderSetup> setup = loadRenderSetup(airway, contourStep)) {
    cells_ = std::move(setup->cells);
    cells_.graph = &airway.centerline;
    contours_ = std::move(setup->contours);
    levels_ = std::move(setup->levels);
    levels_->coarseCells.graph = &airway.centerline;
    fromCache_ = true;
    return;
  }
  cells_ = partitionAirway(airway.surface, airway.centerline);
  contours_ = sliceContours(airway.surface, contourStep);
  if (!airway.sdf.empty() && !windsOutward(airway.surface, airway.sdf))
    for (std::size_t i = 0; i + 2 < cells_.indices.size(); i += 3)
      std::swap(cells_.indices[i + 1], cells_.indices[i + 2]);
}

RenderAirway::~RenderAirway() = default;

namespace {

// Meshes above this many triangles get a coarse level of detail.
constexpr std::size_t kLodMinTriangles = 300000;

// Positions, normals (the SDF's where it has them, its differences `reachVoxels` voxels either
// side: render/airway_normals) and ring coordinates interleaved, kVertexFloats a vertex.
std::vector<float> interleavedVertices(const TriangleMesh& mesh, const AirwayCells& cells,
                                       const CenterlineGraph& graph, const SdfGrid& sdf,
                                       double reachVoxels) {
  TriangleMesh withNormals;
  const TriangleMesh* m = &mesh;
  if (mesh.normals.size() != mesh.vertices.size()) {
    withNormals = mesh;
    computeVertexNormals(withNormals);
    m = &withNormals;
  }
  const std::vector<Eigen::Vector4f> rings = cartilageRingCoordinates(*m, cells, graph);
  const std::vector<Eigen::Vector3f> normals = sdfVertexNormals(*m, sdf, m->normals, reachVoxels);
  std::vector<float> interleaved(kVertexFloats * m->vertices.size());
  for (std::size_t i = 0; i < m->vertices.size(); ++i) {
    float* v = &interleaved[kVertexFloats * i];
    for (int j = 0; j < 3; ++j) v[j] = m->vertices[i][j], v[3 + j] = normals[i][j];
    for (int j = 0; j < 4; ++j) v[6 + j] = rings[i][j];
  }
  return interleaved;
}

// The vertices into `vao`'s buffers, indices as `cells` has them.
void uploadSurface(GLuint vao, GLuint vbo, GLuint ibo, const VertexFloats& vertices,
                   const AirwayCells& cells) {
  glBindVertexArray(vao);
  glBindBuffer(GL_ARRAY_BUFFER, vbo);
  glBufferData(GL_ARRAY_BUFFER, vertices.vertices * kVertexFloats * sizeof(float), vertices.data,
               GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, kVertexFloats * sizeof(float), nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, kVertexFloats * sizeof(float),
                        reinterpret_cast<void*>(3 * sizeof(float)));
  glEnableVertexAttribArray(2);
  glVertexAttribPointer(2, 4, GL_FLOAT, GL_FALSE, kVertexFloats * sizeof(float),
                        reinterpret_cast<void*>(6 * sizeof(float)));
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, cells.indices.size() * sizeof(std::uint32_t),
               cells.indices.data(), GL_STATIC_DRAW);
}

// Every second voxel of the SDF (the values are distances: exact at the coarse voxels too).
// The same grid as setting each voxel in turn (a brick gets its own values once one of them
// is not +band), made brick by brick on the model's worker pool (a brick's values depend on
// the SDF only): the bricks whose voxels all come from +band tiles are left +band tiles.
SdfGrid everySecondVoxel(const SdfGrid& sdf) {
  SdfGrid c = makeGridAt(sdf.origin, 2 * sdf.spacing, (sdf.dims.array() + 1) / 2, sdf.band);
  constexpr int B = SdfGrid::kBrick;
  const Eigen::Vector3i n = c.brickDims(), sn = sdf.brickDims();
  std::uint32_t plus;
  std::memcpy(&plus, &c.band, 4);
  parallelTasks(n.z(), 0, [&](int bk, int) {
    float v[SdfGrid::kBrickVoxels];
    for (int bj = 0; bj < n.y(); ++bj)
      for (int bi = 0; bi < n.x(); ++bi) {
        bool tiles = true;  // every source brick it reads a +band tile
        for (int q = 0; q < 8 && tiles; ++q) {
          const int si = 2 * bi + (q & 1), sj = 2 * bj + (q >> 1 & 1), sk = 2 * bk + (q >> 2);
          if (si < sn.x() && sj < sn.y() && sk < sn.z())
            tiles = sdf.brickKind(sdf.brickNumber(si, sj, sk)) == SdfGrid::Brick::kPlus;
        }
        if (tiles) continue;
        const int i0 = B * bi, j0 = B * bj, k0 = B * bk;
        const int i1 = std::min(i0 + B, c.dims.x()), j1 = std::min(j0 + B, c.dims.y()),
                  k1 = std::min(k0 + B, c.dims.z());
        bool values = false;  // a voxel not +band
        for (int k = k0; k < k1; ++k)
          for (int j = j0; j < j1; ++j)
            for (int i = i0; i < i1; ++i) {
              const float x = sdf.at(2 * i, 2 * j, 2 * k);
              std::uint32_t bits;
              std::memcpy(&bits, &x, 4);
              values = values || bits != plus;
              v[(i - i0) + B * ((j - j0) + B * (k - k0))] = x;
            }
        if (!values) continue;
        float* out = c.brickForWrite(c.brickNumber(bi, bj, bk));  // +band everywhere
        for (int k = k0; k < k1; ++k)
          for (int j = j0; j < j1; ++j)
            for (int i = i0; i < i1; ++i) {
              const int l = (i - i0) + B * ((j - j0) + B * (k - k0));
              out[l] = v[l];
            }
      }
  });
  return c;
}

// What gpu() uploads: both levels' vertex arrays, the coarse level's cells.
std::unique_ptr<RenderAirway::Levels> buildLevels(const Airway& airway, const AirwayCells& cells) {
  auto levels = std::make_unique<RenderAirway::Levels>();
  const SdfGrid& sdf = airway.sdf;
  levels->fine.own(interleavedVertices(airway.surface, cells, airway.centerline, sdf, 0.5));
  if (airway.surface.triangles.size() >= kLodMinTriangles && !sdf.empty() &&
      (sdf.dims.array() >= 8).all()) {
    const TriangleMesh coarse = surfaceFromSdf(everySecondVoxel(sdf));
    if (!coarse.triangles.empty()) {
      levels->coarseCells = partitionLike(cells, airway.surface, coarse, airway.centerline);
      levels->touching = touchingChunks(cells, 0.5f);
      // One coarse voxel either side (render/airway_normals.h: the highlight's zigzag).
      levels->coarse.own(
          interleavedVertices(coarse, levels->coarseCells, airway.centerline, sdf, 2.0));
      levels->lod = true;
      levels->lodSpacingMm = float(2 * sdf.spacing);
    }
  }
  return levels;
}

}  // namespace

RenderAirway::Gpu& RenderAirway::gpu() const {
  if (gpu_) return *gpu_;
  GlContext::shared();
  std::unique_ptr<Levels> levels = std::move(levels_);
  const bool built = levels == nullptr;
  if (built) levels = buildLevels(airway_, cells_);
  auto gpu = std::make_unique<Gpu>();
  uploadSurface(gpu->vao.id, gpu->vertices.id, gpu->indices.id, levels->fine, cells_);
  if (levels->lod) {
    uploadSurface(gpu->coarseVao.id, gpu->coarseVertices.id, gpu->coarseIndices.id, levels->coarse,
                  levels->coarseCells);
    gpu->lod = true;
    gpu->lodSpacingMm = levels->lodSpacingMm;
  }
  glBindVertexArray(gpu->contourVao.id);
  glBindBuffer(GL_ARRAY_BUFFER, gpu->contourVertices.id);
  glBufferData(GL_ARRAY_BUFFER, contours_.size() * sizeof(Eigen::Vector3f), contours_.data(),
               GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(Eigen::Vector3f), nullptr);
  gpu->contourCount = int(contours_.size());
  glBindVertexArray(0);
  checkGl("uploading the airway");
  // Built here: kept for the next run (the anatomy cache on and the Airway from it).
  if (built) storeRenderSetup(airway_, contourStep_, cells_, contours_, *levels);
  gpu->coarseCells = std::move(levels->coarseCells);
  gpu->touching = std::move(levels->touching);
  gpu_ = std::move(gpu);
  return *gpu_;
}

std::vector<Eigen::Vector3f> sliceContours(const TriangleMesh& mesh, double step) {
  std::vector<Eigen::Vector3f> lines;
  if (!(step > 0)) return lines;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3f& a = mesh.vertices[t[0]];
    const Eigen::Vector3f& b = mesh.vertices[t[1]];
    const Eigen::Vector3f& c = mesh.vertices[t[2]];
    const double lo = std::min({a.z(), b.z(), c.z()}), hi = std::max({a.z(), b.z(), c.z()});
    for (double k = std::ceil(lo / step); k * step < hi; ++k) {
      const float z = float(k * step);
      Eigen::Vector3f hit[2];
      int n = 0;
      const Eigen::Vector3f* v[3] = {&a, &b, &c};
      for (int e = 0; e < 3 && n < 2; ++e) {
        const Eigen::Vector3f& p = *v[e];
        const Eigen::Vector3f& q = *v[(e + 1) % 3];
        if ((p.z() < z) == (q.z() < z)) continue;
        hit[n++] = p + (q - p) * ((z - p.z()) / (q.z() - p.z()));
      }
      if (n == 2) lines.push_back(hit[0]), lines.push_back(hit[1]);
    }
  }
  return lines;
}

// Anti-aliased by FXAA, not MSAA: with multisampling llvmpipe rasterizes and
// depth-tests every triangle per sample (2x cost what 4x did), ~44 ms more
// CPU for a 512 x 512 tip view of the real tree (~116k triangles drawn), ~36
// ms of it with an empty fragment shader; the FXAA pass costs ~5 ms
// (tests/bench/bench_render, LP_NUM_THREADS=0).
ViewStyle tipViewStyle() {
  ViewStyle s;
  s.look = TissueLook::Wet;
  s.fxaa = true;
  return s;
}

ViewStyle plainTipViewStyle() {
  return ViewStyle{};
}

ViewStyle externalViewStyle() {
  ViewStyle s;
  s.airway = AirwayStyle::Translucent;
  s.headlight = false;
  s.background = Eigen::Vector3f::Ones();
  s.samples = 4;
  s.fromLumen = false;
  return s;
}

Eigen::Vector3f partColor(LinkPart part) {
  switch (part) {
    case LinkPart::Shaft:
      return {0.15f, 0.35f, 0.95f};
    case LinkPart::Sleeve1:
      return {0.90f, 0.12f, 0.10f};
    case LinkPart::Bending:
      return {0.98f, 0.85f, 0.10f};
    case LinkPart::Sleeve2:
      return {0.10f, 0.75f, 0.20f};
  }
  return {1, 1, 1};
}

}  // namespace endoguide
