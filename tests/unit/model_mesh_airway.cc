// Airways from surface meshes: a mesh made from a known tree gives back its
// branch points and topology; files round-trip through every format.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "model/anatomy/branch_table.h"
#include "model/anatomy/mesh_airway.h"
#include "model/anatomy/phantoms.h"
#include "model/base/error.h"
#include "model/geometry/mesh_repair.h"
#include "model/geometry/mesh_sdf.h"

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
    if (internal && best > 1.5)
      std::printf("branch point of %d (generation %d) %.2f mm off\n", k.id, k.generation, best);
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
  // Branch points move by about +-1 mm with the SDF spacing (worst 1.7 mm at
  // 0.4 and 0.5 mm, 2.7 at 0.45, 3.5 at 0.6); the topology holds at all of them.
  AirwayOptions options;
  options.sdfSpacing = 0.5;
  const Airway airway = airwayFromMesh(readSurfaceMesh(file.string()), file.string(), options);
  const CenterlineGraph& found = airway.centerline;
  const Match m = compareTrees(tree, found, 2.0);
  std::printf(
      "spacing %.3f mm: worst branch point %.2f mm, unmatched %d, wrong parent %d, found %zu\n",
      airway.sdf.spacing, m.worstBranchPoint, m.unmatched, m.wrongParent, found.branches.size());
  EXPECT_LE(m.worstBranchPoint, 2.0);
  EXPECT_EQ(m.unmatched, 0);
  EXPECT_EQ(m.wrongParent, 0);
  EXPECT_EQ(found.branches.size(), tree.branches.size());
  EXPECT_EQ(found.generations(), 4);
  EXPECT_LT((airway.landmarks.carina - tree.branches[0].points.back()).norm(), 3.0);
  EXPECT_LT((airway.landmarks.entry - tree.branches[0].points.front()).norm(), 3.0);
}

TEST(MeshAirway, RealTreeToGeneration8) {
  const CenterlineGraph tree = realTree(8);
  const Airway airway = airwayFromMesh(meshOfTree(tree, 0.6), "tree8", {});
  std::printf("generation 8 tree: %zu of %zu branches, %d generations, carina off %.2f mm\n",
              airway.centerline.branches.size(), tree.branches.size(),
              airway.centerline.generations(),
              (airway.landmarks.carina - tree.branches[0].points.back()).norm());
  EXPECT_LT((airway.landmarks.carina - tree.branches[0].points.back()).norm(), 5.0);
  EXPECT_GE(airway.centerline.generations(), 6);
  EXPECT_GE(airway.centerline.branches.size(), 200u);
  EXPECT_LE(airway.centerline.branches.size(), tree.branches.size() * 11 / 10);
  ASSERT_TRUE(airway.landmarks.hasCarina);
}

// A tree's mesh with its trachea cut open at the top and one bronchus cut off.
TEST(MeshAirway, OpenEndsAreClosedAndTheEntryIsTheCutTrachea) {
  const CenterlineGraph tree = realTree(2);
  const TriangleMesh closedMesh = meshOfTree(tree, 0.5);
  const double cutZ = 300;  // the trachea runs from z = 321 down to 204
  TriangleMesh open = closedMesh;
  open.triangles.clear();
  for (const auto& t : closedMesh.triangles) {
    bool keep = true;
    for (int c = 0; c < 3; ++c) keep = keep && closedMesh.vertices[t[c]].z() < cutZ;
    if (keep) open.triangles.push_back(t);
  }
  const ClosedMesh closed = closeLumenMesh(open);
  ASSERT_GE(closed.loops.size(), 1u);
  EXPECT_NEAR(closed.loops[0].meanRadius, tree.branches[0].radii[0], 0.5);
  AirwayOptions options;
  options.sdfSpacing = 0.7;
  options.referenceAboveCarinaMm = 0;  // the entry at the cut, not r above it (issue 10)
  const Airway airway = airwayFromMesh(open, "open", options);
  const Branch& trachea = tree.branches[0];
  const Eigen::Vector3d axis = trachea.direction();
  const Eigen::Vector3d toEntry = airway.landmarks.entry - trachea.points.front();
  EXPECT_LT((toEntry - axis * axis.dot(toEntry)).norm(), 1.0);  // on the trachea's axis
  EXPECT_NEAR(airway.landmarks.entry.z(), cutZ, 2.5);           // just inside the cut
  EXPECT_LT((airway.landmarks.carina - trachea.points.back()).norm(), 3.0);
  EXPECT_EQ(airway.centerline.branches.size(), tree.branches.size());
  EXPECT_LT(airway.sdf.value(airway.landmarks.entry), 0.0f);
  // The render surface is the input, oriented out of the lumen.
  EXPECT_LE(airway.surface.triangles.size(), open.triangles.size());  // less degenerate ones
  EXPECT_GT(airway.surface.triangles.size(), open.triangles.size() * 99 / 100);
  const Eigen::Vector3d p = airway.surface.vertices[0].cast<double>();
  EXPECT_GT(airway.sdf.gradient(p).dot(airway.surface.normals[0].cast<double>()), 0.5);
  // The memory the build checked (every brick: a mesh gives no estimate),
  // kept for a cache hit to check the same: at least the grid's bricks.
  EXPECT_GE(airway.sdfBudgetBytes, double(airway.sdf.valueBricks()) * SdfGrid::kBrickVoxels * 4);
  EXPECT_GT(airway.sdfBudgetBytes, 0.5 * sdfBytesBound(airway.sdf.dims.cast<double>()));
}

TEST(MeshAirway, FilesRoundTripThroughEveryFormat) {
  const TriangleMesh mesh = meshOfTree(realTree(1), 1.0);
  const double volume = closeLumenMesh(mesh).volume;
  for (const char* ext : {".stl", ".ply", ".obj", ".vtp"}) {
    const fs::path file = tempDir() / (std::string("tree1") + ext);
    writeSurfaceMesh(mesh, file.string());
    const TriangleMesh back = readSurfaceMesh(file.string());
    EXPECT_EQ(back.triangles.size(), mesh.triangles.size()) << ext;
    EXPECT_TRUE(back.bounds().isApprox(mesh.bounds())) << ext;
    EXPECT_NEAR(closeLumenMesh(back).volume, volume, 1e-6 * volume) << ext;
    const TriangleMesh scaled = readSurfaceMesh(file.string(), 2.0);
    EXPECT_NEAR(closeLumenMesh(scaled).volume, 8 * volume, 1e-5 * volume) << ext;
  }
  EXPECT_THROW(writeSurfaceMesh(mesh, (tempDir() / "x.xyz").string()), InputError);
}

std::string base64(const std::string& bytes) {
  static const char* abc = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const unsigned n = (unsigned char)bytes[i] << 16 |
                       (i + 1 < bytes.size() ? (unsigned char)bytes[i + 1] << 8 : 0) |
                       (i + 2 < bytes.size() ? (unsigned char)bytes[i + 2] : 0);
    for (int k = 0; k < 4; ++k)
      out += i + k * 3 / 4 < bytes.size() + (k == 0) ? abc[(n >> (18 - 6 * k)) & 63] : '=';
  }
  return out;
}

// OFF and glTF (embedded buffer) written by hand: the library reads what other tools write.
void writeOffAndGltf(const TriangleMesh& m, const fs::path& off, const fs::path& gltf) {
  std::ofstream o(off);
  o << "OFF\n" << m.vertices.size() << ' ' << m.triangles.size() << " 0\n";
  for (const auto& v : m.vertices) o << v.x() << ' ' << v.y() << ' ' << v.z() << '\n';
  for (const auto& t : m.triangles) o << "3 " << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
  std::string buffer;
  for (const auto& v : m.vertices) buffer.append(reinterpret_cast<const char*>(v.data()), 12);
  const std::size_t indexOffset = buffer.size();
  for (const auto& t : m.triangles)
    for (int c = 0; c < 3; ++c) {
      const std::uint32_t i = std::uint32_t(t[c]);
      buffer.append(reinterpret_cast<const char*>(&i), 4);
    }
  const Eigen::AlignedBox3f box = m.bounds();
  char json[2048];
  std::snprintf(json, sizeof json,
                "{\"asset\":{\"version\":\"2.0\"},\"scene\":0,\"scenes\":[{\"nodes\":[0]}],"
                "\"nodes\":[{\"mesh\":0}],"
                "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0},\"indices\":1}]}],"
                "\"buffers\":[{\"byteLength\":%zu,\"uri\":\"data:application/octet-stream;base64,",
                buffer.size());
  std::ofstream g(gltf);
  g << json << base64(buffer);
  std::snprintf(
      json, sizeof json,
      "\"}],\"bufferViews\":[{\"buffer\":0,\"byteOffset\":0,\"byteLength\":%zu},"
      "{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu}],"
      "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":%zu,\"type\":\"VEC3\","
      "\"min\":[%.9g,%.9g,%.9g],\"max\":[%.9g,%.9g,%.9g]},"
      "{\"bufferView\":1,\"componentType\":5125,\"count\":%zu,\"type\":\"SCALAR\"}]}\n",
      indexOffset, indexOffset, buffer.size() - indexOffset, m.vertices.size(), box.min().x(),
      box.min().y(), box.min().z(), box.max().x(), box.max().y(), box.max().z(),
      3 * m.triangles.size());
  g << json;
}

TEST(MeshAirway, ReadsOffAndGltf) {
  const TriangleMesh mesh = meshOfTree(realTree(1), 1.0);
  const double volume = closeLumenMesh(mesh).volume;
  const fs::path off = tempDir() / "tree1.off", gltf = tempDir() / "tree1.gltf";
  writeOffAndGltf(mesh, off, gltf);
  for (const fs::path& file : {off, gltf}) {
    const TriangleMesh back = readSurfaceMesh(file.string());
    EXPECT_EQ(back.triangles.size(), mesh.triangles.size()) << file;
    EXPECT_NEAR(closeLumenMesh(back).volume, volume, 1e-4 * volume) << file;
  }
}

fs::path writeFile(const std::string& name, const std::string& content) {
  const fs::path file = tempDir() / name;
  std::ofstream(file, std::ios::binary) << content;
  return file;
}

// The error names the file (and the line where there is one).
void expectInputError(const fs::path& file, const std::string& fragment) {
  try {
    readSurfaceMesh(file.string());
    ADD_FAILURE() << file << " was accepted";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(file.string(), 0), 0u) << what;
    EXPECT_NE(what.find(fragment), std::string::npos) << what;
  }
}

TEST(MeshAirway, BadFilesAreInputErrors) {
  expectInputError(tempDir() / "missing.stl", "not found");
  expectInputError(writeFile("empty.stl", ""), "empty");
  expectInputError(
      writeFile("noend.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n"),
      "truncated");
  {
    const fs::path file = tempDir() / "truncated.stl";
    writeSurfaceMesh(meshOfTree(realTree(0), 1.0), file.string());
    fs::resize_file(file, fs::file_size(file) - 30);
    expectInputError(file, "truncated");
  }
  expectInputError(writeFile("zero.stl", std::string(80, ' ') + std::string(4, '\0')),
                   "no triangles");
  expectInputError(writeFile("badindex.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"),
                   ":4: face: vertex index 9");
  expectInputError(writeFile("zeroindex.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n"), ":4:");
  expectInputError(writeFile("nofaces.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n"), "");
  expectInputError(
      writeFile("nan.obj",
                "v 0 0 0\nv nan 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n"),
      "");
  expectInputError(
      writeFile("garbage.vtp", "<VTKFile type=\"PolyData\"><PolyData><Piece NumberOfPoints=\"3\""),
      "");
  expectInputError(writeFile("garbage.ply", "ply\nformat ascii 1.0\nelement vertex 3\n"), "PLY");
  expectInputError(
      writeFile("short.ply",
                "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                "end_header\n0 0 0\n1 0 0\n"),
      "truncated");
  expectInputError(writeFile("short.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n"), "truncated");
  expectInputError(tempDir(), "");
}

TEST(MeshAirway, MeshWithoutLumenAtTheEntryIsAnInputError) {
  TriangleMesh flat;  // a square: encloses nothing
  flat.vertices = {{0, 0, 0}, {10, 0, 0}, {10, 10, 0}, {0, 10, 0}};
  flat.triangles = {{0, 1, 2}, {0, 2, 3}};
  EXPECT_THROW(airwayFromMesh(flat, "flat", {}), InputError);
  AirwayOptions o;
  o.sdfSpacing = 1.0;
  o.entry = Eigen::Vector3d(0, 0, 1000);
  EXPECT_THROW(airwayFromMesh(meshOfTree(realTree(0), 1.0), "tube", o), InputError);
  TriangleMesh nan = meshOfTree(realTree(0), 1.0);
  nan.vertices[3].x() = std::nanf("");
  EXPECT_THROW(airwayFromMesh(nan, "nan", o), InputError);
}

}  // namespace
}  // namespace endoguide
