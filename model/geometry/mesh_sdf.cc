#include "model/geometry/mesh_sdf.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>

#include "model/base/parallel_tasks.h"
#include "model/geometry/brick_map.h"

namespace endoguide {

namespace {

using V3 = Eigen::Vector3d;

V3 pos(const TriangleMesh& m, int v) {
  return m.vertices[v].cast<double>();
}

// Vertices at identical positions become one; triangles repeating a vertex
// and vertices no triangle uses go.
TriangleMesh weld(const TriangleMesh& in) {
  std::vector<int> order(in.vertices.size());
  std::iota(order.begin(), order.end(), 0);
  auto less = [&](int a, int b) {
    const auto &p = in.vertices[a], &q = in.vertices[b];
    if (p.x() != q.x()) return p.x() < q.x();
    if (p.y() != q.y()) return p.y() < q.y();
    if (p.z() != q.z()) return p.z() < q.z();
    return a < b;
  };
  std::sort(order.begin(), order.end(), less);
  // Unique positions, then only those some triangle still uses.
  std::vector<int> unique(in.vertices.size());
  for (std::size_t n = 0; n < order.size(); ++n)
    unique[order[n]] = n > 0 && in.vertices[order[n]] == in.vertices[order[n - 1]]
                           ? unique[order[n - 1]]
                           : order[n];
  TriangleMesh out;
  std::vector<int> remap(in.vertices.size(), -1);
  for (const auto& t : in.triangles) {
    const Eigen::Vector3i u(unique[t[0]], unique[t[1]], unique[t[2]]);
    if (u[0] == u[1] || u[1] == u[2] || u[2] == u[0]) continue;
    for (int c = 0; c < 3; ++c)
      if (remap[u[c]] < 0)
        remap[u[c]] = int(out.vertices.size()), out.vertices.push_back(in.vertices[u[c]]);
    out.triangles.emplace_back(remap[u[0]], remap[u[1]], remap[u[2]]);
  }
  return out;
}

// Each triangle's edge `slot` runs from t[slot] to t[(slot + 1) % 3].
struct EdgeUse {
  std::uint64_t key;  // (min vertex << 32) | max vertex
  int tri, slot;
};

std::vector<EdgeUse> edgeUses(const std::vector<Eigen::Vector3i>& tris) {
  std::vector<EdgeUse> uses;
  uses.reserve(3 * tris.size());
  for (int t = 0; t < int(tris.size()); ++t)
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t a = tris[t][e], b = tris[t][(e + 1) % 3];
      uses.push_back({(std::uint64_t(std::min(a, b)) << 32) | std::max(a, b), t, e});
    }
  std::sort(uses.begin(), uses.end(), [](const EdgeUse& x, const EdgeUse& y) {
    return x.key != y.key ? x.key < y.key : (x.tri != y.tri ? x.tri < y.tri : x.slot < y.slot);
  });
  return uses;
}

// Consistent winding per connected component (over edges shared by exactly
// two triangles); returns each triangle's component.
std::vector<int> orientComponents(std::vector<Eigen::Vector3i>& tris) {
  const std::vector<EdgeUse> uses = edgeUses(tris);
  std::vector<int> neighbor(3 * tris.size(), -1);
  std::vector<char> sameDirection(3 * tris.size(), 0);
  for (std::size_t g = 0; g < uses.size();) {
    std::size_t h = g;
    while (h < uses.size() && uses[h].key == uses[g].key) ++h;
    if (h - g == 2) {
      const EdgeUse &a = uses[g], &b = uses[g + 1];
      const bool same = tris[a.tri][a.slot] == tris[b.tri][b.slot];
      neighbor[3 * a.tri + a.slot] = b.tri, sameDirection[3 * a.tri + a.slot] = same;
      neighbor[3 * b.tri + b.slot] = a.tri, sameDirection[3 * b.tri + b.slot] = same;
    }
    g = h;
  }
  std::vector<int> component(tris.size(), -1);
  std::vector<char> flip(tris.size(), 0);
  std::vector<int> queue;
  int components = 0;
  for (int seed = 0; seed < int(tris.size()); ++seed) {
    if (component[seed] >= 0) continue;
    component[seed] = components;
    queue.assign(1, seed);
    for (std::size_t q = 0; q < queue.size(); ++q) {
      const int t = queue[q];
      for (int e = 0; e < 3; ++e) {
        const int u = neighbor[3 * t + e];
        if (u < 0 || component[u] >= 0) continue;
        component[u] = components;
        flip[u] = flip[t] ^ sameDirection[3 * t + e];
        queue.push_back(u);
      }
    }
    ++components;
  }
  for (std::size_t t = 0; t < tris.size(); ++t)
    if (flip[t]) std::swap(tris[t][1], tris[t][2]);
  return component;
}

struct DirectedEdge {
  int from, to, tri;
};

// Closed loops of boundary edges (edges used by one triangle), each in the
// direction its triangle runs it.
std::vector<std::vector<DirectedEdge>> boundaryLoops(const std::vector<Eigen::Vector3i>& tris) {
  const std::vector<EdgeUse> uses = edgeUses(tris);
  std::vector<DirectedEdge> edges;
  for (std::size_t g = 0; g < uses.size();) {
    std::size_t h = g;
    while (h < uses.size() && uses[h].key == uses[g].key) ++h;
    if (h - g == 1) {
      const auto& t = tris[uses[g].tri];
      edges.push_back({t[uses[g].slot], t[(uses[g].slot + 1) % 3], uses[g].tri});
    }
    g = h;
  }
  std::sort(edges.begin(), edges.end(), [](const DirectedEdge& a, const DirectedEdge& b) {
    return a.from != b.from ? a.from < b.from : a.to < b.to;
  });
  std::vector<char> used(edges.size(), 0);
  auto nextFrom = [&](int v) -> int {
    auto it = std::lower_bound(edges.begin(), edges.end(), v,
                               [](const DirectedEdge& e, int x) { return e.from < x; });
    for (; it != edges.end() && it->from == v; ++it)
      if (!used[it - edges.begin()]) return int(it - edges.begin());
    return -1;
  };
  std::vector<std::vector<DirectedEdge>> loops;
  for (std::size_t s = 0; s < edges.size(); ++s) {
    if (used[s]) continue;
    std::vector<DirectedEdge> loop{edges[s]};
    used[s] = 1;
    bool closed = false;
    for (int e; (e = nextFrom(loop.back().to)) >= 0;) {
      used[e] = 1;
      loop.push_back(edges[e]);
      if (loop.back().to == loop.front().from) {
        closed = true;
        break;
      }
    }
    if (closed || loop.back().to == loop.front().from) loops.push_back(std::move(loop));
  }
  return loops;
}

double signedVolume(const TriangleMesh& m, const Eigen::Vector3i& t, const V3& ref) {
  return (pos(m, t[0]) - ref).dot((pos(m, t[1]) - ref).cross(pos(m, t[2]) - ref)) / 6;
}

}  // namespace

ClosedMesh closeLumenMesh(const TriangleMesh& input) {
  ClosedMesh closed;
  TriangleMesh& m = closed.mesh;
  m = weld(input);
  std::vector<int> component = orientComponents(m.triangles);
  closed.surfaceVertices = int(m.vertices.size());
  closed.surfaceTriangles = int(m.triangles.size());
  // Cap every hole with a fan from its centroid: triangle (b, a, c) for each
  // boundary edge a -> b runs the edge the other way, as a closed surface must.
  std::vector<std::pair<int, int>> capRanges;  // [first, last) triangles of each loop's cap
  for (const auto& loop : boundaryLoops(m.triangles)) {
    BoundaryLoop info;
    V3 c = V3::Zero();
    for (const auto& e : loop) c += pos(m, e.from), info.vertices.push_back(e.from);
    c /= double(loop.size());
    info.centroid = c;
    for (const auto& e : loop) info.meanRadius += (pos(m, e.from) - c).norm() / double(loop.size());
    const int center = int(m.vertices.size());
    m.vertices.push_back(c.cast<float>());
    capRanges.emplace_back(int(m.triangles.size()), int(m.triangles.size() + loop.size()));
    for (const auto& e : loop) {
      m.triangles.emplace_back(e.to, e.from, center);
      component.push_back(component[e.tri]);
    }
    closed.loops.push_back(std::move(info));
  }
  // Outward normals: each component must enclose a positive volume.
  const V3 ref = m.bounds().center().cast<double>();
  const int components =
      component.empty() ? 0 : *std::max_element(component.begin(), component.end()) + 1;
  std::vector<double> volume(components, 0.0);
  for (std::size_t t = 0; t < m.triangles.size(); ++t)
    volume[component[t]] += signedVolume(m, m.triangles[t], ref);
  for (std::size_t t = 0; t < m.triangles.size(); ++t)
    if (volume[component[t]] < 0) std::swap(m.triangles[t][1], m.triangles[t][2]);
  for (double v : volume) closed.volume += std::abs(v);
  for (std::size_t l = 0; l < closed.loops.size(); ++l) {
    V3 sum = V3::Zero();
    for (int t = capRanges[l].first; t < capRanges[l].second; ++t) {
      const auto& tri = m.triangles[t];
      const V3 n = (pos(m, tri[1]) - pos(m, tri[0])).cross(pos(m, tri[2]) - pos(m, tri[0]));
      sum += n, closed.loops[l].area += n.norm() / 2;
    }
    closed.loops[l].normal = sum.norm() > 0 ? V3(sum.normalized()) : V3::UnitZ();
  }
  std::stable_sort(closed.loops.begin(), closed.loops.end(),
                   [](const BoundaryLoop& a, const BoundaryLoop& b) { return a.area > b.area; });
  return closed;
}

TriangleMesh surfaceOf(const ClosedMesh& closed) {
  TriangleMesh s;
  s.vertices.assign(closed.mesh.vertices.begin(),
                    closed.mesh.vertices.begin() + closed.surfaceVertices);
  s.triangles.assign(closed.mesh.triangles.begin(),
                     closed.mesh.triangles.begin() + closed.surfaceTriangles);
  computeVertexNormals(s);
  return s;
}

namespace {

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

// Beyond the band each x-row takes the sign of the band's edge it meets.
void fillBeyondBand(SdfGrid& grid, int threads) {
  const int nx = grid.dims.x(), ny = grid.dims.y();
  parallelTasks(grid.dims.z(), threads, [&](int k, int) {  // one z-slice of rows per task
    for (int r = k * ny; r < (k + 1) * ny; ++r) {
      float* row = grid.values.data() + std::int64_t(r) * nx;
      for (int i = 0; i < nx;) {
        if (std::isfinite(row[i])) {
          ++i;
          continue;
        }
        int e = i;
        while (e < nx && !std::isfinite(row[e])) ++e;
        const float edge = i > 0 ? row[i - 1] : (e < nx ? row[e] : grid.band);
        std::fill(row + i, row + e, edge < 0 ? -grid.band : grid.band);
        i = e;
      }
    }
  });
}

}  // namespace

void rasterizeMesh(const TriangleMesh& m, SdfGrid& grid, int threads) {
  const double h = grid.spacing;
  std::fill(grid.values.begin(), grid.values.end(), std::numeric_limits<float>::infinity());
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
          grid.values[grid.index(i, j, k)] =
              (x - c.point).dot(pn.of(cell.triangle, c.feature, m.triangles)) < 0 ? -v : v;
        },
        layer0, layer1);
  };
  parallelTasks(cells.layers(), threads, [&](int layer, int) { sign(layer, layer + 1); });
  fillBeyondBand(grid, threads);
}

}  // namespace endoguide
