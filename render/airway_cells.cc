#include "render/airway_cells.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <tuple>

#include "model/base/parallel_tasks.h"
#include "render/airway_lod.h"

namespace endoguide {

namespace {

constexpr double kNarrowingRadiusMm = 1.5;  // portals of smaller branches do not narrow the view

struct Segment {
  Eigen::Vector3d a, b;  // mm
  double ra, rb;         // radii at a and b, mm
  double arc0;           // arc length of a along its branch, mm
  int branch;
};

// Uniform grid of segment candidates for the nearest-capsule query.
struct SegmentGrid {
  Eigen::Vector3d origin;
  double cell = 8;
  Eigen::Vector3i dims;
  std::vector<std::vector<int>> bins;

  int binOf(const Eigen::Vector3d& p) const {
    const Eigen::Vector3i g = ((p - origin) / cell).array().floor().cast<int>();
    if ((g.array() < 0).any() || (g.array() >= dims.array()).any()) return -1;
    return g.x() + dims.x() * (g.y() + dims.y() * g.z());
  }
};

std::vector<Segment> segmentsOf(const CenterlineGraph& graph) {
  std::vector<Segment> segs;
  for (int b = 0; b < int(graph.branches.size()); ++b) {
    const Branch& br = graph.branches[b];
    double arc = 0;
    for (std::size_t i = 0; i + 1 < br.points.size(); ++i) {
      segs.push_back({br.points[i], br.points[i + 1], br.radii[i], br.radii[i + 1], arc, b});
      arc += (br.points[i + 1] - br.points[i]).norm();
    }
  }
  return segs;
}

SegmentGrid buildGrid(const std::vector<Segment>& segs) {
  Eigen::AlignedBox3d box;
  double rmax = 0;
  for (const Segment& s : segs) {
    box.extend(s.a);
    box.extend(s.b);
    rmax = std::max({rmax, s.ra, s.rb});
  }
  SegmentGrid g;
  g.origin = box.min() - Eigen::Vector3d::Constant(2 * rmax + 10);
  const Eigen::Vector3d extent = box.diagonal() + Eigen::Vector3d::Constant(4 * rmax + 20);
  g.cell = std::max(4.0, std::cbrt(extent.prod() / 2e6));
  g.dims = (extent / g.cell).array().ceil().cast<int>().max(1);
  g.bins.resize(std::size_t(g.dims.prod()));
  for (int i = 0; i < int(segs.size()); ++i) {
    const Segment& s = segs[i];
    const double pad = 1.5 * std::max(s.ra, s.rb) + 3;
    const Eigen::Vector3d lo = s.a.cwiseMin(s.b).array() - pad,
                          hi = s.a.cwiseMax(s.b).array() + pad;
    const Eigen::Vector3i l = ((lo - g.origin) / g.cell).array().floor().cast<int>().max(0);
    const Eigen::Vector3i h =
        ((hi - g.origin) / g.cell).array().floor().cast<int>().min(g.dims.array() - 1);
    for (int z = l.z(); z <= h.z(); ++z)
      for (int y = l.y(); y <= h.y(); ++y)
        for (int x = l.x(); x <= h.x(); ++x)
          g.bins[x + g.dims.x() * (y + g.dims.y() * z)].push_back(i);
  }
  return g;
}

// Signed distance from p to the segment's (tapered) capsule surface, and
// the arc length of p's projection along the branch.
double capsuleGap(const Segment& s, const Eigen::Vector3d& p, double* arc) {
  const Eigen::Vector3d ab = s.b - s.a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - s.a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  *arc = s.arc0 + t * std::sqrt(len2);
  return (p - (s.a + t * ab)).norm() - (s.ra + t * (s.rb - s.ra));
}

int nearestSegment(const std::vector<Segment>& segs, const std::vector<int>& candidates,
                   const Eigen::Vector3d& p, double* arc) {
  int best = -1;
  double bestGap = std::numeric_limits<double>::infinity(), a;
  for (int i : candidates) {
    const double g = capsuleGap(segs[i], p, &a);
    if (g < bestGap) bestGap = g, best = i, *arc = a;
  }
  return best;
}

// Screen rectangle in normalized device coordinates.
struct Rect {
  double x0 = 1, y0 = 1, x1 = -1, y1 = -1;  // empty by default
  bool empty() const { return x0 >= x1 || y0 >= y1; }
  static Rect full() { return {-1, -1, 1, 1}; }
  Rect operator&(const Rect& o) const {
    return {std::max(x0, o.x0), std::max(y0, o.y0), std::min(x1, o.x1), std::min(y1, o.y1)};
  }
  Rect operator|(const Rect& o) const {
    if (empty()) return o;
    if (o.empty()) return *this;
    return {std::min(x0, o.x0), std::min(y0, o.y0), std::max(x1, o.x1), std::max(y1, o.y1)};
  }
};

struct Projector {
  Eigen::Isometry3d cameraFromWorld;
  Eigen::Vector2d tanHalf;
  double nearMm, farMm;
  bool ortho;
  double orthoW, orthoH;

  // Conservative screen bounds of a point set: full if it straddles the near plane.
  template <class Points>
  Rect bounds(const Points& pts, int n) const {
    Rect r{1e30, 1e30, -1e30, -1e30};
    int behind = 0, beyond = 0;
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d c = cameraFromWorld * pts[i];
      if (c.z() < nearMm) {
        ++behind;
        continue;
      }
      if (c.z() > farMm) ++beyond;
      const double x = ortho ? c.y() / orthoW : c.y() / c.z() / tanHalf.x();
      const double y = ortho ? c.x() / orthoH : c.x() / c.z() / tanHalf.y();
      r.x0 = std::min(r.x0, x), r.x1 = std::max(r.x1, x);
      r.y0 = std::min(r.y0, y), r.y1 = std::max(r.y1, y);
    }
    if (behind == n || beyond == n) return Rect{};
    if (behind > 0) return Rect::full();
    return r & Rect::full();
  }

  Rect box(const Eigen::AlignedBox3f& b) const {
    std::array<Eigen::Vector3d, 8> c;
    for (int i = 0; i < 8; ++i) c[i] = b.corner(Eigen::AlignedBox3f::CornerType(i)).cast<double>();
    return bounds(c, 8);
  }

  Rect disk(const Portal& p) const {
    constexpr int kN = 12;
    const double r = p.radius / std::cos(M_PI / kN);  // the polygon encloses the circle
    Eigen::Vector3d u = p.normal.unitOrthogonal(), v = p.normal.cross(u);
    std::array<Eigen::Vector3d, kN> pts;
    for (int i = 0; i < kN; ++i) {
      const double a = 2 * M_PI * i / kN;
      pts[i] = p.center + r * (std::cos(a) * u + std::sin(a) * v);
    }
    return bounds(pts, kN);
  }
};

Projector projectorFor(const Camera& camera, int width, int height) {
  Projector p;
  p.cameraFromWorld = camera.worldFromCamera.inverse();
  p.tanHalf = tanHalfExtents(camera, width, height);
  p.nearMm = camera.nearMm;
  p.farMm = camera.farMm;
  p.ortho = camera.orthoHeight > 0;
  p.orthoH = 0.5 * camera.orthoHeight;
  p.orthoW = p.orthoH * width / height;
  return p;
}

// Chunk numbering: branch b owns slots [offset[b], offset[b + 1]); each
// triangle's slot: its nearest capsule's branch and the arc bin along it.
std::vector<int> slotOffsets(const CenterlineGraph& graph, double chunkLength) {
  const int nb = int(graph.branches.size());
  std::vector<int> offset(nb + 1, 0);
  for (int b = 0; b < nb; ++b)
    offset[b + 1] = offset[b] + 1 + int(graph.branches[b].length() / chunkLength);
  return offset;
}

std::vector<int> triangleSlots(const TriangleMesh& mesh, const CenterlineGraph& graph,
                               double chunkLength, const std::vector<int>& offset) {
  const std::vector<Segment> segs = segmentsOf(graph);
  std::vector<int> all(segs.size());
  for (int i = 0; i < int(all.size()); ++i) all[i] = i;
  const SegmentGrid grid = buildGrid(segs);
  const int m = int(mesh.triangles.size());
  std::vector<int> chunkOf(m);
  // Blocks of triangles on the model's worker pool: each slot depends on its triangle only,
  // so the slots do not depend on the thread count.
  constexpr int kBlock = 8192;
  parallelTasks((m + kBlock - 1) / kBlock, 0, [&](int block, int) {
    for (int t = block * kBlock; t < std::min(m, (block + 1) * kBlock); ++t) {
      const Eigen::Vector3i& tri = mesh.triangles[t];
      const Eigen::Vector3d c =
          ((mesh.vertices[tri[0]] + mesh.vertices[tri[1]] + mesh.vertices[tri[2]]) / 3)
              .cast<double>();
      const int bin = grid.binOf(c);
      double arc = 0;
      int s =
          bin >= 0 && !grid.bins[bin].empty() ? nearestSegment(segs, grid.bins[bin], c, &arc) : -1;
      if (s < 0) s = nearestSegment(segs, all, c, &arc);
      const int b = segs[s].branch;
      chunkOf[t] = std::min(offset[b] + int(arc / chunkLength), offset[b + 1] - 1);
    }
  });
  return chunkOf;
}

// Seams: where two cells' triangles share a vertex. The chunks at the seam of
// a parent and child widen their portal's junction, those at the seam of two
// siblings both their portals' junctions (the walk between them goes through
// both), and any other two cells get a contact: a portal without a disk whose
// junction is every chunk at their seam.
void addSeams(AirwayCells& cells, const TriangleMesh& mesh, const std::vector<int>& slotOf,
              const std::vector<int>& chunkOfSlot, const std::vector<int>& portalOf) {
  const int nv = int(mesh.vertices.size()), m = int(mesh.triangles.size());
  std::vector<int> first(nv + 1, 0), tris(3 * std::size_t(m));  // vertex -> its triangles
  for (const Eigen::Vector3i& t : mesh.triangles)
    for (int j = 0; j < 3; ++j) ++first[t[j] + 1];
  for (int v = 0; v < nv; ++v) first[v + 1] += first[v];
  std::vector<int> fill(first.begin(), first.end() - 1);
  for (int t = 0; t < m; ++t)
    for (int j = 0; j < 3; ++j) tris[fill[mesh.triangles[t][j]]++] = t;
  struct Seam {
    int a, b, chunk;  // cells a < b; a chunk of a or b with a triangle at their seam
    bool operator<(const Seam& o) const {
      return std::tie(a, b, chunk) < std::tie(o.a, o.b, o.chunk);
    }
    bool operator==(const Seam& o) const { return a == o.a && b == o.b && chunk == o.chunk; }
  };
  std::vector<Seam> seams;
  std::vector<int> around;  // the chunks at a vertex
  for (int v = 0; v < nv; ++v) {
    around.clear();
    for (int i = first[v]; i < first[v + 1]; ++i) around.push_back(chunkOfSlot[slotOf[tris[i]]]);
    std::sort(around.begin(), around.end());
    around.erase(std::unique(around.begin(), around.end()), around.end());
    for (std::size_t i = 0; i < around.size(); ++i)
      for (std::size_t j = i + 1; j < around.size(); ++j) {
        int a = cells.chunks[around[i]].cell, b = cells.chunks[around[j]].cell;
        if (a == b) continue;
        if (a > b) std::swap(a, b);
        seams.push_back({a, b, around[i]});
        seams.push_back({a, b, around[j]});
      }
  }
  std::sort(seams.begin(), seams.end());
  seams.erase(std::unique(seams.begin(), seams.end()), seams.end());
  const std::vector<Branch>& br = cells.graph->branches;
  for (std::size_t i = 0; i < seams.size();) {
    const int a = seams[i].a, b = seams[i].b;
    Eigen::AlignedBox3f box;
    for (; i < seams.size() && seams[i].a == a && seams[i].b == b; ++i)
      box.extend(cells.chunks[seams[i].chunk].bounds);
    if (br[b].parent == a) {
      cells.portals[portalOf[b]].junction.extend(box);
    } else if (br[b].parent == br[a].parent) {
      cells.portals[portalOf[a]].junction.extend(box);
      cells.portals[portalOf[b]].junction.extend(box);
    } else {
      Portal p;
      p.parent = a;
      p.child = b;
      p.center = p.normal = Eigen::Vector3d::Zero();
      p.junction = box;
      cells.cellPortals[a].push_back(int(cells.portals.size()));
      cells.cellPortals[b].push_back(int(cells.portals.size()));
      cells.portals.push_back(p);
    }
  }
}

}  // namespace

int deepestBranch(const CenterlineGraph& graph, const Eigen::Vector3d& p, double* gap) {
  int best = -1;
  double bestGap = std::numeric_limits<double>::infinity(), arc;
  for (int b = 0; b < int(graph.branches.size()); ++b) {
    const Branch& br = graph.branches[b];
    for (std::size_t i = 0; i + 1 < br.points.size(); ++i) {
      const double g =
          capsuleGap({br.points[i], br.points[i + 1], br.radii[i], br.radii[i + 1], 0, b}, p, &arc);
      if (g < bestGap) bestGap = g, best = b;
    }
  }
  if (gap) *gap = bestGap;
  return best;
}

AirwayCells partitionAirway(const TriangleMesh& mesh, const CenterlineGraph& graph,
                            double chunkLength) {
  AirwayCells cells;
  cells.graph = &graph;
  const int nb = int(graph.branches.size());
  const std::vector<int> offset = slotOffsets(graph, chunkLength);
  const int m = int(mesh.triangles.size());
  const std::vector<int> chunkOf = triangleSlots(mesh, graph, chunkLength, offset);
  // Counting sort of the triangles by chunk.
  std::vector<std::uint32_t> start(offset[nb] + 1, 0);
  for (int t = 0; t < m; ++t) ++start[chunkOf[t] + 1];
  for (int k = 0; k < offset[nb]; ++k) start[k + 1] += start[k];
  cells.indices.resize(3 * std::size_t(m));
  std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
  for (int t = 0; t < m; ++t) {
    const std::uint32_t slot = fill[chunkOf[t]]++;
    for (int j = 0; j < 3; ++j) cells.indices[3 * std::size_t(slot) + j] = mesh.triangles[t][j];
  }
  cells.cellFirstChunk.assign(nb + 1, 0);
  std::vector<int> chunkOfSlot(offset[nb], -1);
  for (int b = 0; b < nb; ++b) {
    cells.cellFirstChunk[b] = int(cells.chunks.size());
    for (int k = offset[b]; k < offset[b + 1]; ++k) {
      if (start[k + 1] == start[k]) continue;
      chunkOfSlot[k] = int(cells.chunks.size());
      AirwayChunk ch;
      ch.cell = b;
      ch.firstIndex = 3 * start[k];
      ch.indexCount = 3 * (start[k + 1] - start[k]);
      for (std::uint32_t i = ch.firstIndex; i < ch.firstIndex + ch.indexCount; ++i)
        ch.bounds.extend(mesh.vertices[cells.indices[i]]);
      cells.chunks.push_back(ch);
    }
  }
  cells.cellFirstChunk[nb] = int(cells.chunks.size());

  cells.cellPortals.assign(nb, {});
  std::vector<int> portalOf(nb, -1);
  for (int b = 0; b < nb; ++b) {
    const Branch& br = graph.branches[b];
    if (br.parent < 0) continue;
    const Branch& parent = graph.branches[br.parent];
    Portal p;
    p.parent = br.parent;
    p.child = b;
    p.center = br.points.front();
    p.normal = (br.points[1] - br.points[0]).normalized();
    // The junction's rounded joints bulge beyond the child's radius.
    p.radius = 1.25 * std::max(br.radii.front(), 0.5 * parent.radii.back()) + 1.0;
    // The chunks on either side: the child's first, the parent's last.
    if (cells.cellFirstChunk[b] < cells.cellFirstChunk[b + 1])
      p.junction.extend(cells.chunks[cells.cellFirstChunk[b]].bounds);
    if (cells.cellFirstChunk[br.parent] < cells.cellFirstChunk[br.parent + 1])
      p.junction.extend(cells.chunks[cells.cellFirstChunk[br.parent + 1] - 1].bounds);
    portalOf[b] = int(cells.portals.size());
    cells.cellPortals[b].push_back(int(cells.portals.size()));
    cells.cellPortals[br.parent].push_back(int(cells.portals.size()));
    cells.portals.push_back(p);
  }
  addSeams(cells, mesh, chunkOf, chunkOfSlot, portalOf);
  return cells;
}

void frustumChunks(const AirwayCells& cells, const Camera& camera, int width, int height,
                   std::vector<int>& chunks, const std::vector<Eigen::AlignedBox2d>& windows) {
  const Projector proj = projectorFor(camera, width, height);
  for (int k = 0; k < int(cells.chunks.size()); ++k) {
    const Rect r = proj.box(cells.chunks[k].bounds);
    if (r.empty()) continue;
    bool hit = windows.empty();
    for (std::size_t i = 0; i < windows.size() && !hit; ++i)
      hit = !(r & Rect{windows[i].min().x(), windows[i].min().y(), windows[i].max().x(),
                       windows[i].max().y()})
                 .empty();
    if (hit) chunks.push_back(k);
  }
}

void visibleChunks(const AirwayCells& cells, const Camera& camera, int width, int height,
                   std::vector<int>& chunks) {
  // The cell whose capsule holds the camera: its walls surround it (the
  // nearest centerline may be a thin bronchus passing by outside the wall).
  double gap = 0;
  const int start = deepestBranch(*cells.graph, camera.position(), &gap);
  if (start < 0 || camera.orthoHeight > 0)
    return frustumChunks(cells, camera, width, height, chunks);
  const Branch& b = cells.graph->branches[start];
  const double rmax = *std::max_element(b.radii.begin(), b.radii.end());
  if (gap > 0.5 * rmax + 2) return frustumChunks(cells, camera, width, height, chunks);

  const Projector proj = projectorFor(camera, width, height);
  struct Item {
    int cell, from;
    Rect rect;
  };
  // Contacts make the cell graph cyclic: a cell is walked again only with a
  // rectangle it has not yet been walked with (each such walk grows `seen`).
  std::vector<Rect> seen(cells.cells());
  std::vector<Item> stack{{start, -1, Rect::full()}};
  while (!stack.empty()) {
    const Item it = stack.back();
    stack.pop_back();
    Rect& s = seen[it.cell];
    if (!s.empty() && s.x0 <= it.rect.x0 && s.y0 <= it.rect.y0 && s.x1 >= it.rect.x1 &&
        s.y1 >= it.rect.y1)
      continue;
    s = s | it.rect;
    for (int k = cells.cellFirstChunk[it.cell]; k < cells.cellFirstChunk[it.cell + 1]; ++k)
      if (!(proj.box(cells.chunks[k].bounds) & it.rect).empty()) chunks.push_back(k);
    for (int pi : cells.cellPortals[it.cell]) {
      const Portal& p = cells.portals[pi];
      const int next = p.parent == it.cell ? p.child : p.parent;
      if (next == it.from) continue;
      // Through the disk, or beside it: the junction's triangles are given to
      // the nearest capsule, so some of a cell lie outside its portal's disk.
      // Small bronchi (on a coarse mesh, blobs whose triangles may go to a
      // neighbour's capsule) are not narrowed: they see what their parent sees.
      // A contact: through the hole its seam bounds, within the chunks around it.
      const bool small =
          !p.contact() && cells.graph->branches[p.child].radii.front() < kNarrowingRadiusMm;
      const Rect r = small         ? it.rect
                     : p.contact() ? proj.box(p.junction) & it.rect
                                   : (proj.disk(p) | proj.box(p.junction)) & it.rect;
      if (!r.empty()) stack.push_back({next, it.cell, r});
    }
  }
}

AirwayCells partitionLike(const AirwayCells& fine, const TriangleMesh& fineMesh,
                          const TriangleMesh& coarse, const CenterlineGraph& graph,
                          double chunkLength) {
  const int nb = int(graph.branches.size());
  const std::vector<int> offset = slotOffsets(graph, chunkLength);
  // Each fine chunk's slot, from its first triangle (as partitionAirway placed it).
  TriangleMesh firsts;
  for (const AirwayChunk& c : fine.chunks) {
    const int v = int(firsts.vertices.size());
    for (int j = 0; j < 3; ++j)
      firsts.vertices.push_back(fineMesh.vertices[fine.indices[c.firstIndex + j]]);
    firsts.triangles.emplace_back(v, v + 1, v + 2);
  }
  const std::vector<int> fineSlot = triangleSlots(firsts, graph, chunkLength, offset);
  std::vector<int> chunkOfSlot(offset[nb], -1);
  for (int k = 0; k < int(fine.chunks.size()); ++k) chunkOfSlot[fineSlot[k]] = k;
  for (int b = 0; b < nb; ++b) {        // empty slots: the nearest chunk of the branch
    int nearest = -1, nearestSlot = 0;  // the last slot with a chunk before q
    for (int q = offset[b]; q < offset[b + 1]; ++q) {
      if (chunkOfSlot[q] >= 0) {
        nearest = chunkOfSlot[q], nearestSlot = q;
        continue;
      }
      int after = -1;
      for (int r = q + 1; r < offset[b + 1] && after < 0; ++r)
        if (chunkOfSlot[r] >= 0) after = r;
      if (after >= 0 && (nearest < 0 || after - q < q - nearestSlot)) {
        chunkOfSlot[q] = chunkOfSlot[after];
      } else {
        chunkOfSlot[q] = nearest;  // -1 if the branch has no chunk: below
      }
    }
  }
  for (int b = 0; b < nb; ++b)  // a branch without chunks: its nearest ancestor's last one
    for (int q = offset[b]; q < offset[b + 1]; ++q) {
      for (int a = graph.branches[b].parent; chunkOfSlot[q] < 0 && a >= 0;
           a = graph.branches[a].parent)
        chunkOfSlot[q] = chunkOfSlot[offset[a + 1] - 1];
      if (chunkOfSlot[q] < 0) chunkOfSlot[q] = 0;
    }
  const std::vector<int> slot = triangleSlots(coarse, graph, chunkLength, offset);
  const int n = int(fine.chunks.size()), m = int(coarse.triangles.size());
  std::vector<std::uint32_t> start(n + 1, 0);
  for (int t = 0; t < m; ++t) ++start[chunkOfSlot[slot[t]] + 1];
  for (int k = 0; k < n; ++k) start[k + 1] += start[k];
  AirwayCells cells;
  cells.graph = &graph;
  cells.indices.resize(3 * std::size_t(m));
  std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
  for (int t = 0; t < m; ++t) {
    const std::uint32_t at = fill[chunkOfSlot[slot[t]]]++;
    for (int j = 0; j < 3; ++j) cells.indices[3 * std::size_t(at) + j] = coarse.triangles[t][j];
  }
  cells.chunks.resize(n);
  for (int k = 0; k < n; ++k) {
    AirwayChunk& ch = cells.chunks[k];
    ch.cell = fine.chunks[k].cell;
    ch.firstIndex = 3 * start[k];
    ch.indexCount = 3 * (start[k + 1] - start[k]);
    for (std::uint32_t i = ch.firstIndex; i < ch.firstIndex + ch.indexCount; ++i)
      ch.bounds.extend(coarse.vertices[cells.indices[i]]);
  }
  cells.cellFirstChunk = fine.cellFirstChunk;
  return cells;
}

std::vector<std::vector<int>> touchingChunks(const AirwayCells& cells, float slackMm) {
  const int n = int(cells.chunks.size());
  std::vector<Eigen::AlignedBox3f> box(n);
  std::vector<int> order(n);
  for (int k = 0; k < n; ++k) {
    box[k] = cells.chunks[k].bounds;
    if (!box[k].isEmpty()) box[k].min().array() -= slackMm, box[k].max().array() += slackMm;
    order[k] = k;
  }
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return box[a].min().x() < box[b].min().x(); });
  std::vector<std::vector<int>> touching(n);
  for (int i = 0; i < n; ++i) {  // sweep along x
    const int a = order[i];
    if (box[a].isEmpty()) continue;
    for (int j = i + 1; j < n && box[order[j]].min().x() <= box[a].max().x(); ++j) {
      const int b = order[j];
      if (box[b].isEmpty() || !box[a].intersects(box[b])) continue;
      touching[a].push_back(b), touching[b].push_back(a);
    }
  }
  return touching;
}

void splitByDetail(const AirwayCells& cells, const std::vector<std::vector<int>>& touching,
                   const std::vector<int>& chunks, const Eigen::Vector3f& eye, float fineMm,
                   float coarseRadiusMm, std::vector<int>& fine, std::vector<int>& coarse) {
  fine.clear(), coarse.clear();
  auto isCoarse = [&](int k) {
    const Branch& b = cells.graph->branches[cells.chunks[k].cell];
    const double radius = b.radii.empty() ? 0.0 : *std::min_element(b.radii.begin(), b.radii.end());
    return radius >= coarseRadiusMm ||
           cells.chunks[k].bounds.squaredExteriorDistance(eye) >= fineMm * fineMm;
  };
  for (int k : chunks) {
    if (isCoarse(k)) {
      coarse.push_back(k);
      continue;
    }
    fine.push_back(k);
    // The seam, whether or not the neighbour is drawn (so that what a chunk looks like does
    // not depend on the culling): the coarse surface runs on under the fine one.
    for (int j : touching[k])
      if (isCoarse(j)) {
        coarse.push_back(k);
        break;
      }
  }
}

}  // namespace endoguide
