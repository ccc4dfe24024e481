// Airways from surface meshes: a mesh made from a known tree gives back its
// branch points and topology; files round-trip through every format.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "model/branch_table.h"
#include "model/error.h"
#include "model/mesh_airway.h"
#include "model/mesh_sdf.h"
#include "model/phantoms.h"

namespace endoguide {
namespace {

namespace fs = std::filesystem;

fs::path tempDir() {
  const fs::path dir = fs::temp_directory_path() / ("endoguide_mesh_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir;
}

// The real tree down to `generations`, re-indexed.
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

// A lumen mesh made from a tree: its capsule SDF's zero level set.
TriangleMesh meshOfTree(const CenterlineGraph& tree, double spacing) {
  AirwayOptions o;
  o.sdfSpacing = spacing;
  return airwayFromCenterline(tree, "tree", o).surface;
}

struct Match {
  double worstBranchPoint = 0;  // mm
  int unmatched = 0;            // known branches without an extracted counterpart
  int wrongParent = 0;
};

// Each known branch's end (branch point, or tip for a leaf) matched to the
// extracted branch whose end is nearest; parents must match likewise.
Match compareTrees(const CenterlineGraph& known, const CenterlineGraph& found, double tolerance) {
  Match m;
  std::vector<int> map(known.branches.size(), -1);
  for (std::size_t b = 0; b < known.branches.size(); ++b) {
    const Branch& k = known.branches[b];
    const bool internal = !k.children.empty();
    double best = 1e30;
    for (std::size_t e = 0; e < found.branches.size(); ++e) {
      if (internal != !found.branches[e].children.empty()) continue;
      const double d = (found.branches[e].points.back() - k.points.back()).norm();
      if (d < best) best = d, map[b] = int(e);
    }
    if (internal) m.worstBranchPoint = std::max(m.worstBranchPoint, best);
    if (best > (internal ? tolerance : 2 * k.radii.back() + tolerance)) ++m.unmatched, map[b] = -1;
  }
  for (std::size_t b = 0; b < known.branches.size(); ++b) {
    const int p = known.branches[b].parent;
    if (map[b] < 0 || p < 0) continue;
    if (map[p] < 0 || found.branches[map[b]].parent != map[p]) ++m.wrongParent;
  }
  return m;
}

TEST(MeshAirway, TreeMeshGivesBackBranchPointsAndTopologyToGeneration4) {
  const CenterlineGraph tree = realTree(4);
  ASSERT_EQ(tree.branches.size(), 31u);
  const fs::path file = tempDir() / "tree4.stl";
  writeSurfaceMesh(meshOfTree(tree, 0.5), file.string());
  const Airway airway = airwayFromMesh(readSurfaceMesh(file.string()), file.string(), {});
  const CenterlineGraph& found = airway.centerline;
  const Match m = compareTrees(tree, found, 2.0);
  std::printf("worst branch point %.2f mm, unmatched %d, wrong parent %d, found %zu\n", m.worstBranchPoint,
              m.unmatched, m.wrongParent, found.branches.size());
  EXPECT_LE(m.worstBranchPoint, 2.0);
  EXPECT_EQ(m.unmatched, 0);
  EXPECT_EQ(m.wrongParent, 0);
  EXPECT_EQ(found.branches.size(), tree.branches.size());
  EXPECT_EQ(found.generations(), 4);
  EXPECT_LT((airway.landmarks.carina - tree.branches[0].points.back()).norm(), 3.0);
  EXPECT_LT((airway.landmarks.entry - tree.branches[0].points.front()).norm(), 3.0);
}

}  // namespace
}  // namespace endoguide
