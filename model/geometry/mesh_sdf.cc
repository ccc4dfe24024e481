#include "model/geometry/mesh_sdf.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "model/base/parallel_tasks.h"
#include "model/geometry/brick_map.h"
#include "model/geometry/mesh_repair.h"

namespace endoguide {

namespace {

using V3 = Eigen::Vector3d;

V3 pos(const TriangleMesh& m, int v) {
  return m.vertices[v].cast<double>();
}

// Features of a triangle's closest point: 0..2 vertex t[f]; 3..5 edge slot
// f - 3 (t[f-3] -> t[f-2]); 6 the face.
template <class S>
struct ClosestT {
  Eigen::Matrix<S, 3, 1> point;
  int feature;
};
using Closest = ClosestT<double>;

// Ericson, Real-Time Collision Detection, 5.1.5.
template <class S, class V = Eigen::Matrix<S, 3, 1>>
ClosestT<S> closestOnTriangle(const V& p, const V& a, const V& b, const V& c) {
  const V ab = b - a, ac = c - a, ap = p - a;
  const S d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return {a, 0};
  const V bp = p - b;
  const S d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return {b, 1};
  const S vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return {a + d1 / (d1 - d3) * ab, 3};
  const V cp = p - c;
  const S d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return {c, 2};
  const S vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return {a + d2 / (d2 - d6) * ac, 5};
  const S va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0)
    return {b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b), 4};
  const S denom = 1 / (va + vb + vc);
  return {a + ab * (vb * denom) + ac * (vc * denom), 6};
}

// Angle-weighted pseudo-normals of every face, edge and vertex.
struct PseudoNormals {
  std::vector<V3> face, vertex, edge;   // unit or zero (degenerate faces)
  std::vector<Eigen::Vector3i> edgeOf;  // (triangles) edge index of each slot

  V3 of(int t, int feature, const std::vector<Eigen::Vector3i>& tris) const {
    if (feature < 3) return vertex[tris[t][feature]];
    if (feature < 6) return edge[edgeOf[t][feature - 3]];
    return face[t];
  }
};

PseudoNormals pseudoNormals(const TriangleMesh& m) {
  PseudoNormals pn;
  const std::size_t nt = m.triangles.size();
  pn.face.resize(nt);
  pn.vertex.assign(m.vertices.size(), V3::Zero());
  pn.edgeOf.resize(nt);
  for (std::size_t t = 0; t < nt; ++t) {
    const auto& tri = m.triangles[t];
    const V3 n = (pos(m, tri[1]) - pos(m, tri[0])).cross(pos(m, tri[2]) - pos(m, tri[0]));
    pn.face[t] = n.norm() > 0 ? V3(n.normalized()) : V3::Zero();
    for (int c = 0; c < 3; ++c) {
      const V3 u = pos(m, tri[(c + 1) % 3]) - pos(m, tri[c]),
               w = pos(m, tri[(c + 2) % 3]) - pos(m, tri[c]);
      const double angle = std::atan2(u.cross(w).norm(), u.dot(w));
      pn.vertex[tri[c]] += angle * pn.face[t];
    }
  }
  const std::vector<EdgeUse> uses = edgeUses(m.triangles);
  for (std::size_t g = 0; g < uses.size();) {
    V3 sum = V3::Zero();
    std::size_t h = g;
    for (; h < uses.size() && uses[h].key == uses[g].key; ++h) {
      sum += pn.face[uses[h].tri];
      pn.edgeOf[uses[h].tri][uses[h].slot] = int(pn.edge.size());
    }
    pn.edge.push_back(sum);
    g = h;
  }
  return pn;
}

// Per voxel while building: the nearest triangle found so far. Bricks keep
// neighbours close in memory.
struct Cell {
  float distance;  // mm (squared in nearSurface)
  int triangle;    // -1: none yet
};
using Cells = BrickMap<Cell>;
constexpr Cell kNoCell{std::numeric_limits<float>::infinity(), -1};

// The voxel index box within `reach` of a triangle's bounding box, clipped
// to the grid (empty when lo > hi on an axis).
struct VoxelBox {
  Eigen::Vector3i lo, hi;
};
VoxelBox voxelBox(const V3& a, const V3& b, const V3& c, double reach, const SdfGrid& grid) {
  const double h = grid.spacing;
  const V3 lo = (a.cwiseMin(b).cwiseMin(c) - grid.origin).array() - reach;
  const V3 hi = (a.cwiseMax(b).cwiseMax(c) - grid.origin).array() + reach;
  return {(lo / h).array().ceil().cast<int>().max(0),
          (hi / h).array().floor().cast<int>().min(grid.dims.array() - 1)};
}

// Squared distance of every voxel within `reach` of a triangle's bounding
// box to its closest triangle (lowest index on ties), for the z-slab [k0, k1);
// `triangles` ascending.
void nearSurfaceSlab(const TriangleMesh& m, const std::vector<int>& triangles, double reach,
                     const SdfGrid& grid, Cells& cells, int k0, int k1) {
  for (const int t : triangles) {
    const auto& tri = m.triangles[t];
    const V3 a = pos(m, tri[0]), b = pos(m, tri[1]), c = pos(m, tri[2]);
    const VoxelBox box = voxelBox(a, b, c, reach, grid);
    for (int k = std::max(box.lo.z(), k0); k <= std::min(box.hi.z(), k1 - 1); ++k)
      for (int j = box.lo.y(); j <= box.hi.y(); ++j)
        for (int i = box.lo.x(); i <= box.hi.x(); ++i) {
          const V3 p = grid.voxelCenter(i, j, k);
          const double d2 = (closestOnTriangle<double>(p, a, b, c).point - p).squaredNorm();
          Cell& cell = cells.at(i, j, k);
          if (d2 < cell.distance) cell = {float(d2), t};
        }
  }
}

void nearSurface(const TriangleMesh& m, double reach, const SdfGrid& grid, Cells& cells,
                 int threads) {
  // One task per brick layer (z / kSize), so tasks never share a brick; each
  // sees the non-degenerate triangles that reach it, in index order.
  std::vector<std::vector<int>> byLayer(cells.layers());
  for (int t = 0; t < int(m.triangles.size()); ++t) {
    const auto& tri = m.triangles[t];
    const V3 a = pos(m, tri[0]), b = pos(m, tri[1]), c = pos(m, tri[2]);
    if (!((b - a).cross(c - a).squaredNorm() > 0)) continue;
    const VoxelBox box = voxelBox(a, b, c, reach, grid);
    if ((box.lo.array() > box.hi.array()).any()) continue;
    for (int l = box.lo.z() / Cells::kSize; l <= box.hi.z() / Cells::kSize; ++l)
      byLayer[l].push_back(t);
  }
  parallelTasks(cells.layers(), threads, [&](int layer, int) {
    nearSurfaceSlab(m, byLayer[layer], reach, grid, cells, Cells::kSize * layer,
                    std::min(grid.dims.z(), Cells::kSize * (layer + 1)));
  });
  cells.forEach([](int, int, int, Cell& c) {
    if (c.triangle >= 0) c.distance = std::sqrt(c.distance);
  });
}

struct FloatTriangle {
  Eigen::Vector3f a, b, c;  // corners, mm
};

// Carries each voxel's closest triangle to its 6 neighbours in order of
// distance (a bucket queue of half-voxel buckets) until `limit`.
void propagate(const TriangleMesh& m, double limit, const SdfGrid& grid, Cells& cells) {
  std::vector<FloatTriangle> tris(m.triangles.size());
  for (std::size_t t = 0; t < tris.size(); ++t)
    tris[t] = {m.vertices[m.triangles[t][0]], m.vertices[m.triangles[t][1]],
               m.vertices[m.triangles[t][2]]};
  struct Item {
    std::int64_t ijk;  // i | j << 21 | k << 42
    float distance;
  };
  constexpr std::int64_t kMask = (1 << 21) - 1;
  const double bucketWidth = grid.spacing / 2;
  std::vector<std::vector<Item>> buckets(std::size_t(limit / bucketWidth) + 2);
  auto bucketOf = [&](float d) {
    return std::min(buckets.size() - 1, std::size_t(d / bucketWidth));
  };
  cells.forEach([&](int i, int j, int k, Cell& c) {
    if (c.triangle >= 0)
      buckets[bucketOf(c.distance)].push_back(
          {i | std::int64_t(j) << 21 | std::int64_t(k) << 42, c.distance});
  });
  const Eigen::Vector3i& n = grid.dims;
  static const int kSteps[6][3] = {{-1, 0, 0}, {1, 0, 0},  {0, -1, 0},
                                   {0, 1, 0},  {0, 0, -1}, {0, 0, 1}};
  const float h = float(grid.spacing);
  const Eigen::Vector3f origin = grid.origin.cast<float>();
  // Brick by brick within a bucket: neighbours and their triangles stay in cache.
  auto brickOrder = [](std::int64_t ijk) {
    const std::int64_t i = ijk & kMask, j = (ijk >> 21) & kMask, k = ijk >> 42;
    return (k >> 3) << 45 | (j >> 3) << 30 | (i >> 3) << 15 | (k & 7) << 6 | (j & 7) << 3 | (i & 7);
  };
  for (std::size_t b = 0; b < buckets.size(); ++b) {
    std::sort(buckets[b].begin(), buckets[b].end(), [&](const Item& x, const Item& y) {
      const std::int64_t a = brickOrder(x.ijk), c = brickOrder(y.ijk);
      return a != c ? a < c : x.distance < y.distance;
    });
    for (std::size_t q = 0; q < buckets[b].size(); ++q) {
      const Item item = buckets[b][q];
      const int i = int(item.ijk & kMask), j = int((item.ijk >> 21) & kMask),
                k = int(item.ijk >> 42);
      const Cell self = cells.get(i, j, k);
      if (self.distance < item.distance) continue;  // improved since
      const FloatTriangle& tri = tris[self.triangle];
      // A neighbour already nearer than distance - spacing cannot improve.
      const float bound = item.distance - 1.0001f * h;
      for (const auto& step : kSteps) {
        const int u = i + step[0], v = j + step[1], w = k + step[2];
        if (u < 0 || v < 0 || w < 0 || u >= n.x() || v >= n.y() || w >= n.z()) continue;
        Cell& cell = cells.at(u, v, w);
        if (cell.distance <= bound || cell.triangle == self.triangle) continue;
        const Eigen::Vector3f x = origin + h * Eigen::Vector3f(float(u), float(v), float(w));
        const float d = (closestOnTriangle<float>(x, tri.a, tri.b, tri.c).point - x).norm();
        if (d >= limit || d >= cell.distance) continue;
        cell = {d, self.triangle};
        buckets[std::max(b, bucketOf(d))].push_back(
            {u | std::int64_t(v) << 21 | std::int64_t(w) << 42, d});
      }
    }
    std::vector<Item>().swap(buckets[b]);
  }
}

// Beyond the band (the voxels without a closest triangle, still +band) each
// x-row takes the sign of the band's edge it meets.
void fillBeyondBand(SdfGrid& grid, const Cells& cells, int threads) {
  const int nx = grid.dims.x(), ny = grid.dims.y();
  parallelTasks(grid.dims.z(), threads, [&](int k, int) {  // one z-slice of rows per task
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx;) {
        if (cells.get(i, j, k).triangle >= 0) {
          ++i;
          continue;
        }
        int e = i;
        while (e < nx && cells.get(e, j, k).triangle < 0) ++e;
        const float edge = i > 0 ? grid.at(i - 1, j, k) : (e < nx ? grid.at(e, j, k) : grid.band);
        if (edge < 0)
          for (int x = i; x < e; ++x) grid.set(x, j, k, -grid.band);
        i = e;
      }
  });
}

}  // namespace

void rasterizeMesh(const TriangleMesh& m, SdfGrid& grid, int threads) {
  const double h = grid.spacing;
  grid.reset();  // every voxel +band: beyond the band outside, where nothing is written
  Cells cells(grid.dims, kNoCell);
  nearSurface(m, 1.0 * h, grid, cells, threads);
  propagate(m, grid.band + 1.5 * h, grid, cells);

  // Sign by the pseudo-normal of the closest feature (Baerentzen & Aanaes).
  const PseudoNormals pn = pseudoNormals(m);
  auto sign = [&](int layer0, int layer1) {
    cells.forEach(
        [&](int i, int j, int k, Cell& cell) {
          if (cell.triangle < 0) return;
          const V3 x = grid.voxelCenter(i, j, k);
          const auto& tri = m.triangles[cell.triangle];
          const Closest c =
              closestOnTriangle<double>(x, pos(m, tri[0]), pos(m, tri[1]), pos(m, tri[2]));
          const float v = std::min(cell.distance, grid.band);
          grid.set(i, j, k,
                   (x - c.point).dot(pn.of(cell.triangle, c.feature, m.triangles)) < 0 ? -v : v);
        },
        layer0, layer1);
  };
  parallelTasks(cells.layers(), threads, [&](int layer, int) { sign(layer, layer + 1); });
  fillBeyondBand(grid, cells, threads);
  grid.prune();
}

}  // namespace endoguide
