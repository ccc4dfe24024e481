#include "model/geometry/mesh_repair.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>

namespace endoguide {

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

}  // namespace endoguide
