#pragma once
// Culling the airway surface for views from inside it. The mesh is cut into
// cells, one per centerline branch (each triangle goes to the branch whose
// capsule surface it lies on), and each cell into chunks along the branch.
// Cells meet at portals: a disk at the start of every non-root branch. From
// a camera inside the lumen a cell can be visible only through the chain of
// portals that leads to it, so a walk over the tree that narrows the screen
// rectangle portal by portal finds the chunks to draw (portal culling). As
// triangles go to the nearest capsule, a cell's walls near a junction can
// lie beside its portal's disk: a portal's rectangle is the disk's and the
// junction chunks' together (conservative; tested against the whole mesh and
// against rays). The junction: the child's first chunk, the parent's last,
// and every chunk where their triangles meet (or where the child's meet a
// sibling's: the walk between siblings goes through both their portals).
// Branches that are not parent, child or siblings can share lumen too: in
// the real tree a generation-8 bronchus runs into the wall of a generation-3
// one (their capsules overlap). Wherever two such cells' triangles share a
// vertex, a contact joins them: a portal without a disk, its rectangle the
// chunks at their seam (the hole in the one wall is bounded by the seam).
// The walk starts in the cell whose capsule holds the camera deepest (the
// rule that gave the triangles to cells), not at the nearest centerline.
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "model/anatomy/centerline.h"
#include "model/geometry/triangle_mesh.h"
#include "render/camera.h"

namespace endoguide {

struct AirwayChunk {
  int cell = 0;                  // branch index
  std::uint32_t firstIndex = 0;  // offset into AirwayCells::indices
  std::uint32_t indexCount = 0;  // 3 x triangles
  Eigen::AlignedBox3f bounds;    // mm
};

struct Portal {
  int parent = 0, child = 0;       // the two cells it joins (branch indices)
  Eigen::Vector3d center, normal;  // mm; unit, into the child (not for contacts)
  double radius = 0;               // mm, generous: the lumen cross-section fits inside; 0: contact
  Eigen::AlignedBox3f junction;    // mm: the chunks on both sides (above; for a contact,
                                   // every chunk with a triangle at the seam)
  bool contact() const { return radius <= 0; }
};

struct AirwayCells {
  std::vector<std::uint32_t> indices;  // (3 m) triangle vertex indices, grouped by chunk
  std::vector<AirwayChunk> chunks;     // grouped by cell
  std::vector<int> cellFirstChunk;     // (cells + 1) chunks of cell c: [first[c], first[c + 1])
  std::vector<Portal> portals;         // one per non-root branch, then the contacts
  std::vector<std::vector<int>> cellPortals;  // (cells) portals touching each cell
  const CenterlineGraph* graph = nullptr;     // not owned

  int cells() const { return int(cellFirstChunk.size()) - 1; }
};

// Partitions the mesh; `chunkLength` mm of centerline per chunk.
AirwayCells partitionAirway(const TriangleMesh& mesh, const CenterlineGraph& graph,
                            double chunkLength = 15);

// Chunks that may be visible from the camera (portal culling for cameras
// inside the lumen; frustum culling only if the camera is outside every
// cell's reach). Appends to `chunks`.
void visibleChunks(const AirwayCells& cells, const Camera& camera, int width, int height,
                   std::vector<int>& chunks);

// The branch whose (tapered) capsule holds `p` deepest: the least signed
// distance to a capsule surface (negative inside), as partitionAirway gives
// triangles to cells; -1 for an empty graph.
int deepestBranch(const CenterlineGraph& graph, const Eigen::Vector3d& p, double* gap = nullptr);

// Every chunk whose bounds intersect the view frustum (for external views),
// and, if `windows` is not empty, one of the windows (normalized device
// coordinates, x right, y up).
void frustumChunks(const AirwayCells& cells, const Camera& camera, int width, int height,
                   std::vector<int>& chunks, const std::vector<Eigen::AlignedBox2d>& windows = {});

}  // namespace endoguide
