#include "model/anatomy/lumen_centerline.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <queue>

#include "model/base/error.h"
#include "model/geometry/brick_map.h"

namespace endoguide {

namespace {

using V3 = Eigen::Vector3d;

// The lumen voxels reachable from the entry, with their geodesic distance.
struct Wave {
  std::vector<Eigen::Vector3i> cell;  // (n) voxel (i, j, k), in order of discovery
  std::vector<float> distance;        // (n) geodesic distance from the entry, mm
  BrickMap<int> id;                   // voxel -> index into cell, -1 outside the lumen
  explicit Wave(const Eigen::Vector3i& dims) : id(dims, -1) {}
};

template <class F>
void forNeighbors(const SdfGrid& sdf, const Eigen::Vector3i& c, F&& f) {
  for (int dk = -1; dk <= 1; ++dk)
    for (int dj = -1; dj <= 1; ++dj)
      for (int di = -1; di <= 1; ++di) {
        if (!di && !dj && !dk) continue;
        const Eigen::Vector3i n = c + Eigen::Vector3i(di, dj, dk);
        if ((n.array() < 0).any() || (n.array() >= sdf.dims.array()).any()) continue;
        f(n, std::abs(di) + std::abs(dj) + std::abs(dk));
      }
}

// Dijkstra over the 26-neighbourhood of the voxels with sdf < 0.
Wave geodesicWave(const SdfGrid& sdf, const Eigen::Vector3i& start) {
  Wave w(sdf.dims);
  const double step[4] = {0, sdf.spacing, std::sqrt(2.0) * sdf.spacing,
                          std::sqrt(3.0) * sdf.spacing};
  using Item = std::pair<float, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> heap;
  w.id.at(start.x(), start.y(), start.z()) = 0;
  w.cell.push_back(start);
  w.distance.push_back(0);
  heap.push({0.0f, 0});
  while (!heap.empty()) {
    // Not a structured binding: clang 14 (the fuzz build) cannot capture one in a lambda.
    const float d = heap.top().first;
    const int v = heap.top().second;
    heap.pop();
    if (d > w.distance[v]) continue;
    const Eigen::Vector3i c = w.cell[v];
    forNeighbors(sdf, c, [&](const Eigen::Vector3i& n, int axes) {
      if (sdf.at(n.x(), n.y(), n.z()) >= 0) return;
      int& u = w.id.at(n.x(), n.y(), n.z());
      if (u < 0) {
        u = int(w.cell.size());
        w.cell.push_back(n);
        w.distance.push_back(std::numeric_limits<float>::infinity());
      }
      const float nd = float(d + step[axes]);
      if (nd < w.distance[u]) w.distance[u] = nd, heap.push({nd, u});
    });
  }
  return w;
}

int findRoot(std::vector<int>& parent, int v) {
  while (parent[v] != v) v = parent[v] = parent[parent[v]];
  return v;
}

// A connected piece of one wave band.
struct Node {
  int band = 0;
  int count = 0;            // voxels
  V3 sum = V3::Zero();      // sum of voxel centres, mm
  float deepest = 0;        // min sdf over the voxels, mm
  V3 deepSum = V3::Zero();  // sum of the centres of voxels within half a voxel of `deepest`, mm
  int deepCount = 0;
  int parent = -1;                           // node in band - 1 it touches most
  std::vector<int> children;                 // kept children, by node index
  std::vector<std::pair<int, int>> touches;  // (node in band - 1, voxel contacts)
  double height = 0;                         // mm from this band to the deepest band below it
  double radius = 0;                         // lumen radius here, mm
  double subtreeRadius = 0;                  // max radius in its subtree, mm
  // The piece's point on the medial axis: in a tube the deepest voxels lie on
  // its axis however obliquely the wave front cuts it.
  V3 centroid() const { return deepSum / deepCount; }
};

// Bands of width `width` split into 26-connected pieces; each piece's
// parent is the piece of the previous band it touches most.
std::vector<Node> waveNodes(const SdfGrid& sdf, const Wave& w, double width) {
  const int n = int(w.cell.size());
  auto bandOf = [&](int v) { return int(w.distance[v] / width); };
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  for (int v = 0; v < n; ++v)
    forNeighbors(sdf, w.cell[v], [&](const Eigen::Vector3i& c, int) {
      const int u = w.id.get(c.x(), c.y(), c.z());
      if (u > v && bandOf(u) == bandOf(v)) {
        const int a = findRoot(parent, u), b = findRoot(parent, v);
        if (a != b) parent[std::max(a, b)] = std::min(a, b);
      }
    });
  std::vector<int> nodeOf(n, -1);
  std::vector<Node> nodes;
  for (int v = 0; v < n; ++v) {
    const int r = findRoot(parent, v);
    if (nodeOf[r] < 0)
      nodeOf[r] = int(nodes.size()), nodes.emplace_back(), nodes.back().band = bandOf(v);
    nodeOf[v] = nodeOf[r];
    Node& node = nodes[nodeOf[v]];
    const Eigen::Vector3i& c = w.cell[v];
    ++node.count;
    node.sum += sdf.voxelCenter(c.x(), c.y(), c.z());
    node.deepest = std::min(node.deepest, sdf.at(c.x(), c.y(), c.z()));
  }
  for (int v = 0; v < n; ++v) {
    Node& node = nodes[nodeOf[v]];
    const Eigen::Vector3i& c = w.cell[v];
    if (sdf.at(c.x(), c.y(), c.z()) > node.deepest + 0.5 * sdf.spacing) continue;
    node.deepSum += sdf.voxelCenter(c.x(), c.y(), c.z());
    ++node.deepCount;
  }
  for (int v = 0; v < n; ++v)
    forNeighbors(sdf, w.cell[v], [&](const Eigen::Vector3i& c, int) {
      const int u = w.id.get(c.x(), c.y(), c.z());
      if (u < 0 || bandOf(u) != bandOf(v) - 1) return;
      auto& touches = nodes[nodeOf[v]].touches;
      auto it = std::find_if(touches.begin(), touches.end(),
                             [&](auto& t) { return t.first == nodeOf[u]; });
      if (it == touches.end())
        touches.emplace_back(nodeOf[u], 1);
      else
        ++it->second;
    });
  for (Node& node : nodes) {
    int best = 0;
    for (auto [p, count] : node.touches)
      if (count > best || (count == best && p < node.parent)) best = count, node.parent = p;
    // A band clamped at the SDF's band: its radius from the cross-section area.
    node.radius = -node.deepest;
    if (node.deepest <= -sdf.band + 0.5 * sdf.spacing)
      node.radius =
          std::max(node.radius, std::sqrt(node.count * std::pow(sdf.spacing, 3) / width / M_PI));
  }
  return nodes;
}

// Bottom-up: drops child subtrees shorter than their threshold (noise),
// keeping at least the tallest child.
void pruneNodes(std::vector<Node>& nodes, double width, double minLength) {
  std::vector<int> order(nodes.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return nodes[a].band > nodes[b].band; });
  std::vector<std::vector<int>> candidates(nodes.size());
  for (int v = 0; v < int(nodes.size()); ++v)
    if (nodes[v].parent >= 0) candidates[nodes[v].parent].push_back(v);
  for (int v : order) {
    Node& node = nodes[v];
    std::vector<int>& kids = candidates[v];
    auto threshold = [&](int c) {
      return minLength > 0 ? minLength : std::max(2 * width, nodes[c].subtreeRadius);
    };
    int tallest = -1;
    for (int c : kids)
      if (tallest < 0 || nodes[c].height > nodes[tallest].height) tallest = c;
    node.subtreeRadius = node.radius;
    for (int c : kids) {
      if (c != tallest && nodes[c].height + width < threshold(c)) continue;
      node.children.push_back(c);
      node.height = std::max(node.height, nodes[c].height + width);
      node.subtreeRadius = std::max(node.subtreeRadius, nodes[c].subtreeRadius);
    }
  }
}

// The wave also runs backwards from an entry inside the lumen (toward the
// top of the trachea). Along the root, before its first real split, drop
// unbranched pieces whose end lies behind the entry, opposite to the end of
// the tallest sibling.
void dropBackWave(std::vector<Node>& nodes) {
  auto end = [&](int v) {
    while (nodes[v].children.size() == 1) v = nodes[v].children[0];
    return v;
  };
  const V3 entry = nodes[0].centroid();
  for (int v = 0;;) {
    std::vector<int>& kids = nodes[v].children;
    if (kids.size() >= 2) {
      const int tallest = *std::max_element(kids.begin(), kids.end(), [&](int a, int b) {
        return nodes[a].height < nodes[b].height;
      });
      const V3 ahead = nodes[end(tallest)].centroid() - entry;
      std::erase_if(kids, [&](int c) {
        const int e = end(c);
        return c != tallest && nodes[e].children.empty() &&
               (nodes[e].centroid() - entry).dot(ahead) < 0;
      });
    }
    if (kids.size() != 1) return;
    v = kids[0];
  }
}

struct Chain {
  std::vector<int> nodes;  // proximal to distal
  int parent = -1;         // chain index
  std::vector<int> children;
};

std::vector<Chain> chainsFrom(const std::vector<Node>& nodes, int root) {
  std::vector<Chain> chains;
  std::vector<std::pair<int, int>> todo{{root, -1}};  // (first node, parent chain)
  for (std::size_t q = 0; q < todo.size(); ++q) {
    Chain chain;
    chain.parent = todo[q].second;
    int v = todo[q].first;
    chain.nodes.push_back(v);
    while (nodes[v].children.size() == 1) chain.nodes.push_back(v = nodes[v].children[0]);
    const int index = int(chains.size());
    if (chain.parent >= 0) chains[chain.parent].children.push_back(index);
    for (int c : nodes[v].children) todo.emplace_back(c, index);
    chains.push_back(std::move(chain));
  }
  return chains;
}

double medianRadius(const std::vector<Node>& nodes, const std::vector<int>& ids) {
  std::vector<double> r;
  for (int v : ids) r.push_back(nodes[v].radius);
  std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
  return r[r.size() / 2];
}

struct Line {
  V3 point, direction;  // direction unit
};

// Line through node centroids [first, last) of a chain: mean point, first->last direction.
bool fitLine(const std::vector<Node>& nodes, const std::vector<int>& ids, int first, int last,
             Line& line) {
  first = std::max(first, 0), last = std::min(last, int(ids.size()));
  if (last - first < 2) return false;
  V3 mean = V3::Zero();
  for (int i = first; i < last; ++i) mean += nodes[ids[i]].centroid();
  const V3 d = nodes[ids[last - 1]].centroid() - nodes[ids[first]].centroid();
  if (d.norm() < 1e-9) return false;
  line = {mean / (last - first), d.normalized()};
  return true;
}

// The branch point: least-squares closest point to the parent's axis and the
// children's axes, which meet where the centerlines join (the wave front
// splits later, at the carina's ridge).
V3 branchPoint(const std::vector<Node>& nodes, const std::vector<Chain>& chains, const Chain& p,
               double width) {
  const V3 split = nodes[p.nodes.back()].centroid();
  std::vector<Line> lines;
  Line line;
  const double rp = medianRadius(nodes, p.nodes);
  const int n = int(p.nodes.size());
  // Skip the junction's widening: the last 2.5 radii before the split.
  const int skip = int(std::ceil(2.5 * rp / width)),
            span = std::max(2, int(std::ceil(2 * rp / width)));
  if (fitLine(nodes, p.nodes, n - skip - span, n - skip, line)) lines.push_back(line);
  for (int c : p.children) {
    const Chain& child = chains[c];
    const double rc = medianRadius(nodes, child.nodes);
    const int cs = std::max(2, int(std::ceil(2 * rc / width)));
    if (fitLine(nodes, child.nodes, 0, std::min(cs, std::max(2, int(child.nodes.size()) / 2)),
                line))
      lines.push_back(line);
  }
  if (lines.size() < 2) return split;
  const double eps = 1e-3;
  Eigen::Matrix3d a = eps * Eigen::Matrix3d::Identity();
  V3 b = eps * split;
  for (const Line& l : lines) {
    const Eigen::Matrix3d q = Eigen::Matrix3d::Identity() - l.direction * l.direction.transpose();
    a += q, b += q * l.point;
  }
  const V3 j = a.ldlt().solve(b);
  return (j - split).norm() <= 3 * rp + width ? j : split;
}

}  // namespace

CenterlineGraph extractCenterline(const SdfGrid& sdf, const Eigen::Vector3d& entry,
                                  const CenterlineOptions& options) {
  if (!(sdf.value(entry) < 0))
    throw InputError("entry point (" + std::to_string(entry.x()) + ", " +
                     std::to_string(entry.y()) + ", " + std::to_string(entry.z()) +
                     ") mm is not inside the lumen");
  // The entry's voxel: the deepest of the 8 around it.
  const Eigen::Vector3i base = ((entry - sdf.origin) / sdf.spacing).array().floor().cast<int>();
  Eigen::Vector3i start = base;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3i v = base + Eigen::Vector3i(c & 1, (c >> 1) & 1, c >> 2);
    if (sdf.at(v.x(), v.y(), v.z()) < sdf.at(start.x(), start.y(), start.z())) start = v;
  }
  if (!(sdf.at(start.x(), start.y(), start.z()) < 0))
    throw InputError("entry point: no lumen voxel at the entry");
  const double width = options.bandWidth > 0 ? options.bandWidth : 2 * sdf.spacing;

  const Wave wave = geodesicWave(sdf, start);
  std::vector<Node> nodes = waveNodes(sdf, wave, width);
  pruneNodes(nodes, width, options.minBranchLength);
  dropBackWave(nodes);
  const std::vector<Chain> chains = chainsFrom(nodes, 0);  // node 0 holds the entry voxel

  // Branch points first (each is the end of its chain and the start of its children).
  std::vector<V3> end(chains.size());
  for (std::size_t c = 0; c < chains.size(); ++c)
    end[c] = chains[c].children.empty() ? nodes[chains[c].nodes.back()].centroid()
                                        : branchPoint(nodes, chains, chains[c], width);
  CenterlineGraph graph;
  for (std::size_t c = 0; c < chains.size(); ++c) {
    const Chain& chain = chains[c];
    Branch b;
    b.id = int(c);
    b.parent = chain.parent;
    b.generation = chain.parent < 0 ? 0 : graph.branches[chain.parent].generation + 1;
    const V3 start = chain.parent < 0 ? entry : end[chain.parent];
    const double startRadius = chain.parent < 0 ? nodes[chain.nodes.front()].radius
                                                : graph.branches[chain.parent].radii.back();
    b.points.push_back(start), b.radii.push_back(startRadius);
    const V3 axis = end[c] - start;
    // Keep the centroids strictly between the two branch points along the axis.
    for (std::size_t i = chain.parent < 0 ? 1 : 0; i < chain.nodes.size(); ++i) {
      const Node& node = nodes[chain.nodes[i]];
      const double t =
          axis.squaredNorm() > 0 ? (node.centroid() - start).dot(axis) / axis.squaredNorm() : 1;
      if (t <= 0 || (t >= 1 && !chain.children.empty())) continue;
      b.points.push_back(node.centroid()), b.radii.push_back(node.radius);
    }
    if (!chain.children.empty() || b.points.size() < 2) {
      b.points.push_back(end[c]);
      b.radii.push_back(b.radii.back());
    }
    if (b.points.size() < 2) b.points.push_back(end[c]), b.radii.push_back(b.radii.back());
    graph.branches.push_back(std::move(b));
  }
  graph.linkChildren();
  return graph;
}

}  // namespace endoguide
