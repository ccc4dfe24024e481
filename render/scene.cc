#include "render/scene.h"

#include <algorithm>
#include <cmath>

#include "model/geometry/surface_from_sdf.h"
#include "render/airway_lod.h"
#include "render/airway_normals.h"
#include "render/cartilage_rings.h"
#include "render/gl_context.h"
#include "render/gl_resources.h"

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
    : airway_(airway),
      cells_(partitionAirway(airway.surface, airway.centerline)),
      contours_(sliceContours(airway.surface, contourStep)) {
  if (!airway.sdf.empty() && !windsOutward(airway.surface, airway.sdf))
    for (std::size_t i = 0; i + 2 < cells_.indices.size(); i += 3)
      std::swap(cells_.indices[i + 1], cells_.indices[i + 2]);
}

RenderAirway::~RenderAirway() = default;

namespace {

// Meshes above this many triangles get a coarse level of detail.
constexpr std::size_t kLodMinTriangles = 300000;

// Positions, normals (the SDF's where it has them: render/airway_normals) and ring coordinates
// interleaved into `vao`'s buffers, indices as `cells` has them.
void uploadSurface(GLuint vao, GLuint vbo, GLuint ibo, const TriangleMesh& mesh,
                   const AirwayCells& cells, const CenterlineGraph& graph, const SdfGrid& sdf) {
  TriangleMesh withNormals;
  const TriangleMesh* m = &mesh;
  if (mesh.normals.size() != mesh.vertices.size()) {
    withNormals = mesh;
    computeVertexNormals(withNormals);
    m = &withNormals;
  }
  const std::vector<Eigen::Vector4f> rings = cartilageRingCoordinates(*m, cells, graph);
  const std::vector<Eigen::Vector3f> normals = sdfVertexNormals(*m, sdf, m->normals);
  constexpr int kFloats = 10;  // position, normal, ring coordinates
  std::vector<float> interleaved(kFloats * m->vertices.size());
  for (std::size_t i = 0; i < m->vertices.size(); ++i) {
    float* v = &interleaved[kFloats * i];
    for (int j = 0; j < 3; ++j) v[j] = m->vertices[i][j], v[3 + j] = normals[i][j];
    for (int j = 0; j < 4; ++j) v[6 + j] = rings[i][j];
  }
  glBindVertexArray(vao);
  glBindBuffer(GL_ARRAY_BUFFER, vbo);
  glBufferData(GL_ARRAY_BUFFER, interleaved.size() * sizeof(float), interleaved.data(),
               GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, kFloats * sizeof(float), nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, kFloats * sizeof(float),
                        reinterpret_cast<void*>(3 * sizeof(float)));
  glEnableVertexAttribArray(2);
  glVertexAttribPointer(2, 4, GL_FLOAT, GL_FALSE, kFloats * sizeof(float),
                        reinterpret_cast<void*>(6 * sizeof(float)));
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, cells.indices.size() * sizeof(std::uint32_t),
               cells.indices.data(), GL_STATIC_DRAW);
}

// Every second voxel of the SDF (the values are distances: exact at the coarse voxels too).
SdfGrid everySecondVoxel(const SdfGrid& sdf) {
  SdfGrid c = makeGridAt(sdf.origin, 2 * sdf.spacing, (sdf.dims.array() + 1) / 2, sdf.band);
  for (int k = 0; k < c.dims.z(); ++k)
    for (int j = 0; j < c.dims.y(); ++j)
      for (int i = 0; i < c.dims.x(); ++i) c.set(i, j, k, sdf.at(2 * i, 2 * j, 2 * k));
  return c;
}

}  // namespace

RenderAirway::Gpu& RenderAirway::gpu() const {
  if (gpu_) return *gpu_;
  GlContext::shared();
  gpu_ = std::make_unique<Gpu>();
  const SdfGrid& sdf = airway_.sdf;
  uploadSurface(gpu_->vao.id, gpu_->vertices.id, gpu_->indices.id, airway_.surface, cells_,
                airway_.centerline, sdf);
  if (airway_.surface.triangles.size() >= kLodMinTriangles && !sdf.empty() &&
      (sdf.dims.array() >= 8).all()) {
    const TriangleMesh coarse = surfaceFromSdf(everySecondVoxel(sdf));
    if (!coarse.triangles.empty()) {
      gpu_->coarseCells = partitionLike(cells_, airway_.surface, coarse, airway_.centerline);
      gpu_->touching = touchingChunks(cells_, 0.5f);
      uploadSurface(gpu_->coarseVao.id, gpu_->coarseVertices.id, gpu_->coarseIndices.id, coarse,
                    gpu_->coarseCells, airway_.centerline, sdf);
      gpu_->lod = true;
      gpu_->lodSpacingMm = float(2 * sdf.spacing);
    }
  }
  glBindVertexArray(gpu_->contourVao.id);
  glBindBuffer(GL_ARRAY_BUFFER, gpu_->contourVertices.id);
  glBufferData(GL_ARRAY_BUFFER, contours_.size() * sizeof(Eigen::Vector3f), contours_.data(),
               GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(Eigen::Vector3f), nullptr);
  gpu_->contourCount = int(contours_.size());
  glBindVertexArray(0);
  checkGl("uploading the airway");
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
