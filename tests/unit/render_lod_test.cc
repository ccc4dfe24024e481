// Level of detail for far and wide airway walls (render/airway_lod.h):
// the coarse surface cut like the fine one, and the split into fine and
// coarse chunks that leaves no seam uncovered.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>

#include "model/geometry/surface_from_sdf.h"
#include "render/airway_lod.h"
#include "tests/unit/render_fixtures.h"

namespace endoguide {
namespace {

SdfGrid everySecond(const SdfGrid& sdf) {
  SdfGrid c = makeGridAt(sdf.origin, 2 * sdf.spacing, (sdf.dims.array() + 1) / 2, sdf.band);
  for (int k = 0; k < c.dims.z(); ++k)
    for (int j = 0; j < c.dims.y(); ++j)
      for (int i = 0; i < c.dims.x(); ++i) c.set(i, j, k, sdf.at(2 * i, 2 * j, 2 * k));
  return c;
}

struct Levels {
  const Airway& a = test::realTree();
  AirwayCells fine = partitionAirway(a.surface, a.centerline);
  TriangleMesh coarse = surfaceFromSdf(everySecond(a.sdf));
  AirwayCells lod = partitionLike(fine, a.surface, coarse, a.centerline);
};

const Levels& levels() {
  static const Levels l;
  return l;
}

// Every coarse triangle lands in exactly one chunk, and the chunk whose slot holds it: its
// centroid lies within the fine chunk's bounds, widened by a coarse voxel (all but a few).
TEST(RenderLod, CoarseSurfaceCutLikeTheFineOne) {
  const Levels& l = levels();
  ASSERT_EQ(l.lod.chunks.size(), l.fine.chunks.size());
  ASSERT_LT(l.coarse.triangles.size(), l.a.surface.triangles.size() / 2);
  std::multiset<std::array<int, 3>> want, got;
  for (const Eigen::Vector3i& t : l.coarse.triangles) want.insert({t[0], t[1], t[2]});
  std::size_t outside = 0;
  for (std::size_t k = 0; k < l.lod.chunks.size(); ++k) {
    const AirwayChunk& c = l.lod.chunks[k];
    EXPECT_EQ(c.cell, l.fine.chunks[k].cell);
    Eigen::AlignedBox3f box = l.fine.chunks[k].bounds;
    box.min().array() -= 2 * float(l.a.sdf.spacing),
        box.max().array() += 2 * float(l.a.sdf.spacing);
    for (std::uint32_t i = c.firstIndex; i < c.firstIndex + c.indexCount; i += 3) {
      const std::uint32_t* v = &l.lod.indices[i];
      got.insert({int(v[0]), int(v[1]), int(v[2])});
      const Eigen::Vector3f centroid =
          (l.coarse.vertices[v[0]] + l.coarse.vertices[v[1]] + l.coarse.vertices[v[2]]) / 3;
      outside += !box.contains(centroid);
    }
  }
  EXPECT_TRUE(got == want) << "the coarse triangles, each once";
  EXPECT_LT(outside, l.coarse.triangles.size() / 1000) << "coarse triangles far from their chunk";
}

// From random eyes: each chunk to draw is fine, coarse or both; far and wide ones are coarse;
// a fine-only chunk never touches one that is coarse by the rule, drawn or not (the seam is
// covered by both surfaces, whatever the culling).
TEST(RenderLod, SplitLeavesNoSeamUncovered) {
  const Levels& l = levels();
  const std::vector<std::vector<int>> touching = touchingChunks(l.fine, 0.5f);
  std::mt19937 rng(5);
  const Eigen::AlignedBox3f all = [&] {
    Eigen::AlignedBox3f b;
    for (const AirwayChunk& c : l.fine.chunks) b.extend(c.bounds);
    return b;
  }();
  std::uniform_real_distribution<float> u(0, 1);
  int seams = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const Eigen::Vector3f eye =
        all.min() + (all.max() - all.min()).cwiseProduct(Eigen::Vector3f(u(rng), u(rng), u(rng)));
    std::vector<int> chunks;
    for (int k = 0; k < int(l.fine.chunks.size()); ++k)
      if (u(rng) < 0.7) chunks.push_back(k);
    std::vector<int> fine, coarse;
    const float fineMm = 20 + 60 * u(rng);
    splitByDetail(l.fine, touching, chunks, eye, fineMm, 3.f, fine, coarse);
    auto coarseByRule = [&](int k) {
      const Branch& b = l.a.centerline.branches[l.fine.chunks[k].cell];
      return *std::min_element(b.radii.begin(), b.radii.end()) >= 3 ||
             l.fine.chunks[k].bounds.squaredExteriorDistance(eye) >= fineMm * fineMm;
    };
    std::vector<char> state(l.fine.chunks.size(), 0);
    for (int k : fine) state[k] |= 1;
    for (int k : coarse) state[k] |= 2;
    for (int k = 0; k < int(state.size()); ++k) {
      const bool drawn = std::binary_search(chunks.begin(), chunks.end(), k);
      ASSERT_EQ(drawn, state[k] != 0) << "chunk " << k;
      if (!drawn) continue;
      if (coarseByRule(k)) EXPECT_EQ(state[k], 2) << "far or wide: coarse only";
      if (state[k] == 1)  // drawn or not, no neighbour is coarse (the culling changes nothing)
        for (int j : touching[k]) EXPECT_FALSE(coarseByRule(j)) << "a seam " << k << "|" << j;
      seams += state[k] == 3;
    }
  }
  EXPECT_GT(seams, 100) << "the trials crossed few seams";
}

// Touching is symmetric and holds for chunks that share a vertex.
TEST(RenderLod, ChunksSharingAVertexTouch) {
  const Levels& l = levels();
  const std::vector<std::vector<int>> touching = touchingChunks(l.fine, 0.5f);
  std::vector<std::vector<int>> chunksOfVertex(l.a.surface.vertices.size());
  for (int k = 0; k < int(l.fine.chunks.size()); ++k) {
    const AirwayChunk& c = l.fine.chunks[k];
    for (std::uint32_t i = c.firstIndex; i < c.firstIndex + c.indexCount; ++i) {
      std::vector<int>& v = chunksOfVertex[l.fine.indices[i]];
      if (v.empty() || v.back() != k) v.push_back(k);
    }
  }
  for (const std::vector<int>& v : chunksOfVertex)
    for (std::size_t i = 0; i < v.size(); ++i)
      for (std::size_t j = i + 1; j < v.size(); ++j) {
        const std::vector<int>& t = touching[v[i]];
        ASSERT_TRUE(std::find(t.begin(), t.end(), v[j]) != t.end()) << v[i] << " " << v[j];
      }
  for (int k = 0; k < int(touching.size()); ++k)
    for (int j : touching[k])
      ASSERT_TRUE(std::find(touching[j].begin(), touching[j].end(), k) != touching[j].end());
}

}  // namespace
}  // namespace endoguide
