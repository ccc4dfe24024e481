// The anatomy model: SDF against analytic shapes, the real tree's landmarks,
// routes and the bounding tube, phantoms, bad branch tables.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "model/anatomy/airway.h"
#include "model/anatomy/branch_table.h"
#include "model/anatomy/phantoms.h"
#include "model/base/atomic_file.h"
#include "model/base/error.h"
#include "model/base/resource_limits.h"
#include "model/geometry/capsule_sdf.h"
#include "model/instrument/bounding_tube.h"
#include "model/scenario/scenario.h"
#include "tests/unit/model_test_util.h"

namespace endoguide {
namespace {

AirwayOptions noSurface(double spacing = 0) {
  AirwayOptions o;
  o.buildSurface = false;
  o.sdfSpacing = spacing;
  return o;
}

const Airway& realTree() {
  static const Airway airway =
      airwayFromCenterline(readBranchTable(builtinTreePath()), "tree", noSurface(0.75));
  return airway;
}

TEST(Sdf, MatchesAnalyticCylinderWithinATenthOfTheSpacing) {
  TubeParameters p;
  p.length = 80;
  p.radius = 6;
  const Airway tube = straightTube(p, noSurface(0.5));
  const Capsule exact{{0, 0, 0}, {0, 0, -p.length}, p.radius};
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-12, 12), z(-p.length - 12, 12);
  int checked = 0;
  for (int i = 0; i < 20000; ++i) {
    const Eigen::Vector3d q(u(rng), u(rng), z(rng));
    const double d = capsuleDistance(exact, q);
    if (std::abs(d) > tube.sdf.band - 2 * tube.sdf.spacing) continue;
    // On the medial axis (the segment) the distance has a kink that
    // trilinear interpolation rounds off; the wall is far from it.
    if (d + p.radius < 2 * tube.sdf.spacing) continue;
    ++checked;
    ASSERT_NEAR(tube.sdf.value(q), d, 0.1 * tube.sdf.spacing) << q.transpose();
    if (std::abs(d) > 0.1 * tube.sdf.spacing) EXPECT_EQ(tube.sdf.value(q) < 0, d < 0);
  }
  EXPECT_GT(checked, 5000);
}

TEST(Sdf, GradientPointsOutOfTheLumen) {
  TubeParameters p;
  p.radius = 6;
  const Airway tube = straightTube(p, noSurface(0.5));
  for (double a = 0; a < 2 * M_PI; a += 0.3) {
    const Eigen::Vector3d radial(std::cos(a), std::sin(a), 0);
    const Eigen::Vector3d g = tube.sdf.gradient(radial * 5.0 + Eigen::Vector3d(0, 0, -40));
    EXPECT_NEAR(g.norm(), 1.0, 0.05);
    EXPECT_GT(g.normalized().dot(radial), 0.99);
  }
}

TEST(Sdf, OutsideTheGridIsOutsideTheLumen) {
  const Airway tube = straightTube({}, noSurface(1.0));
  EXPECT_GT(tube.sdf.value({1000, 0, 0}), 0);
  EXPECT_EQ(tube.sdf.gradient({1000, 0, 0}), Eigen::Vector3d::Zero());
}

TEST(RealTree, HasItsBranchesGenerationsAndCarinaAtNodeOne) {
  const Airway& a = realTree();
  EXPECT_EQ(a.centerline.branches.size(), 3597u);
  EXPECT_EQ(a.centerline.generations(), 17);
  // Node 1 (the main carina) is the trachea's end: 150.057, 109.387, 203.7.
  EXPECT_LT((a.landmarks.carina - Eigen::Vector3d(150.057, 109.387, 203.7)).norm(), 3.0);
  EXPECT_LT((a.landmarks.entry - Eigen::Vector3d(151.459, 70.12, 321.3)).norm(), 1e-9);
  ASSERT_TRUE(a.landmarks.hasCarina);
  EXPECT_EQ(a.centerline.branches[a.landmarks.mainBronchi[0]].id, 1);
  EXPECT_EQ(a.centerline.branches[a.landmarks.mainBronchi[1]].id, 1686);
  // The ridge is on the wall, distal of the carina, within a trachea radius.
  EXPECT_NEAR(a.sdf.value(a.landmarks.carinaRidge), 0.0, a.sdf.spacing);
  EXPECT_GT((a.landmarks.carinaRidge - a.landmarks.carina).dot(a.landmarks.tracheaAxis), 0);
  EXPECT_LT((a.landmarks.carinaRidge - a.landmarks.carina).norm(), 16.0);
  EXPECT_LT(a.sdf.value(a.landmarks.entry), 0);
}

TEST(RealTree, LandmarksTurnWithTheAnatomy) {
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.2, 1, 0.3).normalized()).toRotationMatrix();
  const Eigen::Vector3d shift(10, -20, 5);
  CenterlineGraph g = readBranchTable(builtinTreePath());
  for (Branch& b : g.branches)
    for (auto& p : b.points) p = R * p + shift;
  const Airway turned = airwayFromCenterline(g, "turned", noSurface(0.75));
  const Landmarks& a = realTree().landmarks;
  const Landmarks& b = turned.landmarks;
  EXPECT_LT((R * a.carina + shift - b.carina).norm(), 1e-6);
  EXPECT_LT((R * a.tracheaAxis - b.tracheaAxis).norm(), 1e-9);
  for (int i = 0; i < 2; ++i)
    EXPECT_LT((R * a.mainBronchusDirection[i] - b.mainBronchusDirection[i]).norm(), 1e-9);
  EXPECT_LT((R * a.carinaRidge + shift - b.carinaRidge).norm(), 1.0);
}

TEST(RealTree, ScaleScalesEverything) {
  const CenterlineGraph g1 = readBranchTable(builtinTreePath());
  const CenterlineGraph g2 = readBranchTable(builtinTreePath(), 1.5);
  for (std::size_t i = 0; i < g1.branches.size(); i += 97) {
    EXPECT_NEAR(g2.branches[i].length(), 1.5 * g1.branches[i].length(), 1e-9);
    EXPECT_NEAR(g2.branches[i].radii[0], 1.5 * g1.branches[i].radii[0], 1e-9);
  }
}

TEST(Route, FollowsTheTreeFromTheEntryToTheBranch) {
  const CenterlineGraph& g = realTree().centerline;
  const int target = g.indexOfId(5);
  const Route r = routeToBranch(g, target);
  EXPECT_EQ(r.branches.front(), 0);
  EXPECT_EQ(r.branches.back(), target);
  EXPECT_LT((r.points.front() - g.branches[0].points.front()).norm(), 1e-12);
  EXPECT_LT((r.points.back() - g.branches[target].points.back()).norm(), 1e-12);
  for (std::size_t i = 1; i < r.branches.size(); ++i)
    EXPECT_EQ(g.branches[r.branches[i]].parent, r.branches[i - 1]);
  // A point beside the branch's middle ends the route at its projection.
  const Branch& b = g.branches[target];
  const Eigen::Vector3d mid = 0.5 * (b.points.front() + b.points.back());
  const Route half = routeToPoint(g, mid);
  EXPECT_LT((half.points.back() - mid).norm(), 1e-9);
  EXPECT_NEAR(half.length(), r.length() - 0.5 * b.length(), 1e-6);
}

TEST(BoundingTube, ContainsItsRouteAndCutsOffSideBranches) {
  const CenterlineGraph& g = realTree().centerline;
  const Route route = routeToBranch(g, g.indexOfId(5));
  const BoundingTube tube(route, 2.0);
  for (std::size_t i = 0; i + 1 < route.points.size(); ++i)
    for (double t = 0; t <= 1; t += 0.1)
      EXPECT_TRUE(tube.contains(route.points[i] + t * (route.points[i + 1] - route.points[i])));
  for (const TubeRing& ring : tube.rings()) EXPECT_TRUE(tube.contains(ring.center));
  // The other main bronchus's far end is outside.
  EXPECT_FALSE(tube.contains(g.branches[g.indexOfId(1686)].points.back()));
  EXPECT_GT(tube.rings().size(), std::size_t(route.length() / 5.0));
}

TEST(Phantoms, HaveTheirDocumentedLengths) {
  const auto corners = mPathCorners();
  ASSERT_EQ(corners.size(), 8u);
  Route m;
  m.points = corners;
  EXPECT_NEAR(m.length(), 1050.0, 1e-9);
  const Airway path = mPath(noSurface(2.0));
  EXPECT_LT(path.sdf.value(corners[3]), -8.0 + 1e-3);  // deep inside (clamped band)
  EXPECT_GT(path.sdf.value(corners[3] + Eigen::Vector3d(0, 0, 26)), 0);  // above the box
  TubeParameters p;
  const Airway bent = bentTube(p, noSurface(1.0));
  EXPECT_NEAR(bent.centerline.branches[0].length(), 2 * p.length + p.bendRadius * M_PI / 2, 0.1);
  const Airway straight = straightTube(p, noSurface(1.0));
  EXPECT_NEAR(straight.centerline.branches[0].length(), p.length, 1e-9);
  EXPECT_FALSE(straight.landmarks.hasCarina);
  const CenterlineGraph lung = readBranchTable(builtinTreePath(), lungPhantomScale());
  EXPECT_NEAR(2 * lung.branches[0].radii[0], 30.0, 1e-9);
}

// The memory budget is checked against the bricks the capsules can give
// values (issue 17), not every brick: at least the grid's own bytes, far
// below the bound of every brick; a budget just above it builds, just below
// refuses (naming the key).
TEST(SdfMemory, TheBudgetEstimateIsTheBrickedGrid) {
  const Airway& tree = realTree();
  const double grid = double(tree.sdf.valueBricks()) * SdfGrid::kBrickVoxels * 4 +
                      double(tree.sdf.bricks()) * sizeof(float*);
  EXPECT_GE(tree.sdfBudgetBytes, grid);
  EXPECT_LE(tree.sdfBudgetBytes, 2.5 * grid);
  EXPECT_LT(tree.sdfBudgetBytes, 0.5 * sdfBytesBound(tree.sdf.dims.cast<double>()));
  const std::int64_t budget = memoryBudget();
  setMemoryBudget(std::int64_t(tree.sdfBudgetBytes * 1.01));
  const CenterlineGraph graph = readBranchTable(builtinTreePath());
  EXPECT_NO_THROW(airwayFromCenterline(graph, "tree", noSurface(0.75)));
  setMemoryBudget(std::int64_t(tree.sdfBudgetBytes * 0.99));
  try {
    airwayFromCenterline(graph, "tree", noSurface(0.75));
    ADD_FAILURE() << "no error below the estimate";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("sdf_spacing_mm"), std::string::npos) << e.what();
  }
  setMemoryBudget(budget);
  // Without an estimate: every brick and the table.
  EXPECT_EQ(sdfBytesBound(Eigen::Vector3d(16, 9, 8)),
            4.0 * (SdfGrid::kBrickVoxels * 4 + sizeof(float*)));  // 2 x 2 x 1 bricks
}

using testing::TempDir;

void expectInputError(const std::string& path, const std::string& fragment) {
  try {
    readBranchTable(path);
    FAIL() << "no error for " << path;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind(path, 0), 0u) << "names the file first: " << e.what();
  }
}

TEST(BranchTable, RejectsBadRowsNamingFileAndLine) {
  TempDir dir;
  const std::string h = "id,parent,radius_mm,x1,y1,z1,x2,y2,z2\n";
  expectInputError(dir.file("nan.csv", h + "0,-1,5,0,0,0,0,0,-10\n1,0,nan,0,0,-10,0,5,-20\n"),
                   ":3: field 'radius_mm'");
  expectInputError(dir.file("neg.csv", h + "0,-1,-5,0,0,0,0,0,-10\n"), ":2: field 'radius_mm'");
  expectInputError(dir.file("dangling.csv", h + "0,-1,5,0,0,0,0,0,-10\n1,7,3,0,0,-10,0,5,-20\n"),
                   ":3: field 'parent'");
  expectInputError(
      dir.file("cycle.csv",
               h + "0,-1,5,0,0,0,0,0,-10\n1,2,3,0,0,-10,0,5,-20\n2,1,3,0,0,-10,0,5,-20\n"),
      "cycle");
  expectInputError(dir.file("header.csv", h), "no branches");
  expectInputError(dir.file("short.csv", h + "0,-1,5,0,0,0\n"), ":2: expected 9 fields");
  expectInputError(dir.file("unknown.csv", "a,b,c\n1,2,3\n"), ":1: unknown branch table header");
  expectInputError(dir.file("dup.csv", h + "0,-1,5,0,0,0,0,0,-10\n0,0,3,0,0,-10,0,5,-20\n"),
                   "duplicate");
  EXPECT_THROW(readBranchTable(dir.file("ok.csv", h + "0,-1,5,0,0,0,0,0,-10\n"), 0.0), InputError);
  EXPECT_THROW(readBranchTable((dir.path / "missing.csv").string()), InputError);
}

// Branches packed on top of one another are not an airway tree: a knot of
// them once took the distance field minutes (held-out campaign, session 8).
// A branch meets its parent, siblings and children; the real tree (read by
// the RealTree tests) overlaps at most 7 others a branch.
TEST(BranchTable, RefusesBranchesPackedOnTopOfOneAnother) {
  TempDir dir;
  const std::string h = "id,parent,radius_mm,x1,y1,z1,x2,y2,z2\n";
  std::string fan = h + "0,-1,5,0,0,0,0,0,-10\n", stack = fan;
  for (int i = 1; i <= 40; ++i)  // 40 children leaving the carina nearly together
    fan += std::to_string(i) + ",0,2,0,0,-10," + std::to_string(0.01 * i) + ",0,-30\n";
  for (int i = 1; i <= 300; ++i)  // 300 copies of one branch
    stack += std::to_string(i) + "," + std::to_string(i - 1) + ",2,0,0,-10,0,0,-30\n";
  expectInputError(dir.file("fan.csv", fan), "overlaps more than 32 other branches");
  expectInputError(dir.file("stack.csv", stack), "more than 256 branches within one");
  // A symmetric tree of 8 generations (each child 0.8 as long) is one.
  std::string tree = h;
  int next = 0;
  const auto grow = [&](auto&& self, int parent, Eigen::Vector3d a, Eigen::Vector3d d, double len,
                        double r, int gen) -> void {
    const int id = next++;
    const Eigen::Vector3d b = a + len * d;
    tree += std::to_string(id) + "," + std::to_string(parent) + "," + std::to_string(r) + "," +
            std::to_string(a.x()) + "," + std::to_string(a.y()) + "," + std::to_string(a.z()) +
            "," + std::to_string(b.x()) + "," + std::to_string(b.y()) + "," +
            std::to_string(b.z()) + "\n";
    if (gen == 8) return;
    const Eigen::Vector3d side = d.unitOrthogonal();
    for (double s : {0.6, -0.6})
      self(self, id, b, Eigen::AngleAxisd(s, gen % 2 ? side : d.cross(side)) * d, 0.8 * len,
           0.79 * r, gen + 1);
  };
  grow(grow, -1, Eigen::Vector3d::Zero(), -Eigen::Vector3d::UnitZ(), 100, 9, 0);
  EXPECT_EQ(readBranchTable(dir.file("tree.csv", tree)).branches.size(), 511u);
}

TEST(BranchTable, ReadsTheSimpleFormat) {
  TempDir dir;
  const auto g = readBranchTable(dir.file(
      "t.csv",
      "id,parent,radius_mm,x1,y1,z1,x2,y2,z2\n10,-1,8,0,0,0,0,0,-100\n"
      "12,10,5,0,0,-100,30,0,-140\n11,10,5,0,0,-100,-30,0,-140\n13,12,3,30,0,-140,40,0,-170\n"));
  ASSERT_EQ(g.branches.size(), 4u);
  EXPECT_EQ(g.branches[0].id, 10);
  EXPECT_EQ(g.generations(), 2);
  EXPECT_EQ(g.branches[g.indexOfId(13)].generation, 2);
  EXPECT_EQ(g.branches[g.indexOfId(13)].parent, g.indexOfId(12));
  const Airway a = airwayFromCenterline(g, "t", noSurface(0.5));
  EXPECT_LT((a.landmarks.carina - Eigen::Vector3d(0, 0, -100)).norm(), 1e-9);
  // The ridge lies between the bronchi, where the two 5 mm cylinders part.
  EXPECT_NEAR(a.landmarks.carinaRidge.x(), 0.0, 1e-6);
  EXPECT_LT(a.landmarks.carinaRidge.z(), -100.0);
}

TEST(Scenario, NamesTheFieldPathOfBadKeys) {
  TempDir dir;
  auto message = [&](const std::string& json) {
    try {
      loadScenarioAnatomy(readScenario(dir.file("s.json", json)), noSurface(1.0));
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(R"({"anatomy": {"phantom": "straight", "colour": 1}})")
                .find("'anatomy.colour': unknown key"),
            std::string::npos);
  EXPECT_NE(message(R"({"anatomy": {"phantom": "straight", "radius_mm": "big"}})")
                .find("'anatomy.radius_mm': expected a number"),
            std::string::npos);
  EXPECT_NE(message(R"({"anatomy": {"tree": "x.csv", "scale": -1}})")
                .find("'anatomy.scale': must be > 0"),
            std::string::npos);
  EXPECT_NE(
      message(R"({"anatomy": {"phantom": "straight"}, "extra": 2})").find("'extra': unknown key"),
      std::string::npos);
  EXPECT_NE(message(R"({"anatomy": {"phantom": "straight", "entry_mm": [100, 0, 0]}})")
                .find("no lumen at the entry"),
            std::string::npos);
  EXPECT_NE(message("{\"anatomy\": \n{\"phantom\": }").find(":2: invalid JSON"), std::string::npos);
  EXPECT_EQ(message(R"({"anatomy": {"phantom": "bent", "radius_mm": 8}})"), "no error");
}

TEST(AtomicFile, AFailedWriteLeavesNoFile) {
  TempDir dir;
  const auto target = dir.path / "out.json";
  EXPECT_THROW(writeAtomically(target,
                               [](const std::filesystem::path& tmp) {
                                 std::ofstream(tmp) << "half";
                                 throw std::runtime_error("killed");
                               }),
               std::runtime_error);
  EXPECT_TRUE(std::filesystem::is_empty(dir.path));
  writeTextAtomically(target, "{}");
  EXPECT_TRUE(std::filesystem::exists(target));
}

// A Y: trachea (radius 8) 60 mm long, carina at the origin, main bronchi
// 70 deg apart; turned by `turn`.
CenterlineGraph shortY(const Eigen::Matrix3d& turn = Eigen::Matrix3d::Identity()) {
  CenterlineGraph g;
  auto branch = [&](int parent, Eigen::Vector3d a, Eigen::Vector3d b, double r) {
    Branch x;
    x.id = int(g.branches.size());
    x.parent = parent;
    x.generation = parent < 0 ? 0 : 1;
    x.points = {turn * a, turn * b};
    x.radii = {r, r};
    g.branches.push_back(x);
  };
  const double s = std::sin(35 * M_PI / 180), c = std::cos(35 * M_PI / 180);
  branch(-1, {0, 0, 60}, {0, 0, 0}, 8);
  branch(0, {0, 0, 0}, 40 * Eigen::Vector3d(s, 0, -c), 5);
  branch(0, {0, 0, 0}, 40 * Eigen::Vector3d(-s, 0, -c), 5);
  g.linkChildren();
  return g;
}

TEST(ProximalExtension, ContinuesAShortTracheaToTheReferencePoint) {
  AirwayOptions o;
  o.sdfSpacing = 0.5;
  const Airway a = airwayFromCenterline(shortY(), "y", o);
  const ProximalExtension& e = a.proximal;
  EXPECT_NEAR(e.lengthMm, 60, 1e-9);
  EXPECT_NEAR(e.sourceTracheaMm, 60, 1e-9);
  EXPECT_TRUE(e.reference.isApprox(Eigen::Vector3d(0, 0, 120), 1e-9)) << e.reference.transpose();
  EXPECT_TRUE(a.landmarks.entry.isApprox(e.reference, 1e-9));
  EXPECT_NEAR(a.centerline.branches[0].length(), kReferenceAboveCarinaMm, 1e-9);
  // Open from the carina to r: no wall at the cut, lumen of the trachea's radius.
  for (double z = 0; z <= 117; z += 0.25) {
    ASSERT_LT(a.sdf.value({0, 0, z}), -4) << z;
    ASSERT_NEAR(a.sdf.value({7.5, 0, z}), -0.5, 0.1) << z;
  }
  // r as deep as the trachea is wide: the tube ends its radius + 2 mm beyond r.
  EXPECT_LT(a.sdf.value(e.reference), -7.5);
  // Capped just beyond r.
  EXPECT_GT(a.sdf.value({0, 0, 120 + 8 + 2 + 1}), 0.5);  // radius + 2 mm beyond r
  EXPECT_NEAR(a.surface.bounds().max().z(), 120 + 8 + 2, 0.3);
  EXPECT_NE(a.proximalNote.find("trachea extended 60 mm above the"), std::string::npos)
      << a.proximalNote;
}

TEST(ProximalExtension, TurnsWithTheAnatomy) {
  const Eigen::Matrix3d turn = (Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX()) *
                                Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()))
                                   .toRotationMatrix();
  const ProximalExtension e = planProximalExtension(shortY(turn), 100);
  EXPECT_NEAR(e.lengthMm, 40, 1e-9);
  EXPECT_TRUE(e.reference.isApprox(turn * Eigen::Vector3d(0, 0, 100), 1e-9));
  EXPECT_NEAR(e.radius, 8, 1e-12);
}

TEST(ProximalExtension, NothingWhereTheSourceReachesR) {
  EXPECT_EQ(realTree().proximal.lengthMm, 0);  // the Schmidt trachea is 124 mm long
  EXPECT_TRUE(realTree().landmarks.entry.isApprox(realTree().centerline.branches[0].points[0]));
  EXPECT_TRUE(realTree().proximalNote.empty());
  AirwayOptions o = noSurface(0.5);
  o.entry = Eigen::Vector3d(0, 0, 50);  // an entry given is r as the user states it
  EXPECT_EQ(airwayFromCenterline(shortY(), "y", o).proximal.lengthMm, 0);
  o.entry.reset();
  o.referenceAboveCarinaMm = 0;  // switched off
  EXPECT_EQ(airwayFromCenterline(shortY(), "y", o).proximal.lengthMm, 0);
}

TEST(ProximalExtension, MeshCapOverTheCutIsRemoved) {
  // The Y's surface, cut flat at the trachea's top like a segmented mesh.
  AirwayOptions o;
  o.sdfSpacing = 0.5;
  o.referenceAboveCarinaMm = 0;
  TriangleMesh mesh = airwayFromCenterline(shortY(), "y", o).surface;
  ProximalExtension e = planProximalExtension(shortY(), kReferenceAboveCarinaMm);
  extendSurface(e, mesh);
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d c =
        (mesh.vertices[t[0]] + mesh.vertices[t[1]] + mesh.vertices[t[2]]).cast<double>() / 3;
    if (c.z() > 60 - kOverlapMm && c.z() < 120) ASSERT_GT(c.head<2>().norm(), 7.7) << c.transpose();
  }
}

}  // namespace
}  // namespace endoguide
