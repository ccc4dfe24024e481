// Bronchial names: from the Schmidt tree's own columns, and by matching
// turned, scaled, pruned and perturbed copies of it to the atlas.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <random>
#include <set>

#include "model/anatomy/airway_labels.h"
#include "model/anatomy/branch_table.h"
#include "model/anatomy/phantoms.h"
#include "model/base/asset_dir.h"
#include "model/scenario/scenario.h"

namespace endoguide {
namespace {

const CenterlineGraph& realTree() {
  static const CenterlineGraph g = readBranchTable(builtinTreePath());
  return g;
}

// `g` moved by `worldFromTree`, every point perturbed by N(0, sigma) mm,
// branches below `maxGeneration` dropped. `kept` maps new -> old indices.
CenterlineGraph transformed(const CenterlineGraph& g, const Eigen::Affine3d& worldFromTree,
                            double sigma, int maxGeneration, std::vector<int>& kept) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0, sigma > 0 ? sigma : 1);
  CenterlineGraph out;
  std::vector<int> newIndex(g.branches.size(), -1);
  kept.clear();
  for (std::size_t b = 0; b < g.branches.size(); ++b) {
    const Branch& src = g.branches[b];
    if (src.generation > maxGeneration) continue;
    Branch br = src;
    br.lobe = br.segment = -1;  // the matcher must not see the source's labels
    br.children.clear();
    br.parent = src.parent >= 0 ? newIndex[src.parent] : -1;
    for (auto& p : br.points) {
      p = worldFromTree * p;
      if (sigma > 0) p += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    }
    newIndex[b] = int(out.branches.size());
    kept.push_back(int(b));
    out.branches.push_back(br);
  }
  out.linkChildren();
  return out;
}

struct Score {
  int named = 0, correct = 0, wrong = 0;
  bool mainBronchiRight = false;
};

// Generations 1-3: how many of the source's names the atlas gives back.
Score score(const AirwayLabels& truth, const AirwayLabels& got, const CenterlineGraph& g,
            const std::vector<int>& kept) {
  Score s;
  for (std::size_t b = 0; b < kept.size(); ++b) {
    const int gen = g.branches[b].generation;
    if (gen < 1 || gen > 3) continue;
    const std::string& want = truth.branches[kept[b]].name;
    const std::string& have = got.branches[b].name;
    if (!want.empty()) ++s.named, s.correct += (have == want);
    if (!have.empty() && have != want) ++s.wrong;
  }
  s.mainBronchiRight = kept[got.rightMainBronchus] == truth.rightMainBronchus &&
                       kept[got.leftMainBronchus] == truth.leftMainBronchus;
  return s;
}

TEST(AirwayLabels, SourceColumnsNameEveryLobeAndSegmentOnce) {
  const AirwayLabels l = labelsFromSource(realTree());
  EXPECT_EQ(l.method, "source");
  for (const char* name :
       {"trachea", "RMB", "LMB", "RUL", "BI",  "RML",   "RLL", "LUL", "lingula", "LLL",
        "RB1",     "RB2", "RB3", "RB4", "RB5", "RB6",   "RB7", "RB8", "RB9",     "RB10",
        "LB1+2",   "LB3", "LB4", "LB5", "LB6", "LB7+8", "LB9", "LB10"}) {
    int count = 0;
    for (const BranchLabel& b : l.branches) count += b.name == name;
    EXPECT_EQ(count, 1) << name;
  }
  // LPS: the right main bronchus runs toward -x (the patient's right).
  const CenterlineGraph& g = realTree();
  EXPECT_LT(g.branches[l.rightMainBronchus].direction().x(), 0);
  EXPECT_GT(g.branches[l.leftMainBronchus].direction().x(), 0);
  // Every branch below a lobar bronchus lies within it; sides follow the main bronchi.
  const int rul = l.find("RUL");
  for (std::size_t b = 0; b < g.branches.size(); ++b)
    if (g.branches[b].lobe == 1) {
      EXPECT_EQ(l.branches[b].side, "right");
      EXPECT_TRUE(l.branches[b].within == "RUL" || l.branches[b].within.rfind("RB", 0) == 0)
          << b << " " << l.branches[b].within;
    }
  EXPECT_EQ(l.branches[rul].within, "RUL");
}

TEST(AirwayLabels, AtlasGivesItsOwnLabelsBack) {
  std::vector<int> kept;
  const CenterlineGraph g = transformed(realTree(), Eigen::Affine3d::Identity(), 0, 17, kept);
  const AirwayLabels truth = labelsFromSource(realTree());
  const AirwayLabels got = labelAirway(g);
  EXPECT_EQ(got.method, "atlas");
  for (std::size_t b = 0; b < g.branches.size(); ++b)
    if (g.branches[b].generation <= 6) {
      EXPECT_EQ(got.branches[b].name, truth.branches[b].name) << b;
    }
}

// The measurement: turned about the trachea, scaled, pruned to 5
// generations, points perturbed. Goal: >= 95 % of the named branches of
// generations 1-3 right, no wrong main bronchus.
TEST(AirwayLabels, TurnedScaledPrunedPerturbedCopiesKeepTheirNames) {
  const CenterlineGraph& tree = realTree();
  const AirwayLabels truth = labelsFromSource(tree);
  const Eigen::Vector3d top = tree.branches[0].points.front();
  const Eigen::Vector3d axis = (tree.branches[0].points.back() - top).normalized();
  int named = 0, correct = 0;
  for (double turnDeg : {0.0, 35.0, 120.0, 180.0, 250.0})
    for (double scale : {1.0, 1.5})
      for (double sigma : {0.0, 1.0}) {
        const Eigen::Affine3d worldFromTree = Eigen::Translation3d(top) *
                                              Eigen::AngleAxisd(turnDeg * M_PI / 180, axis) *
                                              Eigen::Scaling(scale) * Eigen::Translation3d(-top);
        std::vector<int> kept;
        const CenterlineGraph g = transformed(tree, worldFromTree, sigma, 5, kept);
        const Score s = score(truth, labelAirway(g), g, kept);
        SCOPED_TRACE(::testing::Message() << "turn " << turnDeg << " scale " << scale << " sigma "
                                          << sigma << ": " << s.correct << "/" << s.named);
        EXPECT_TRUE(s.mainBronchiRight);
        EXPECT_EQ(s.wrong, 0);
        named += s.named, correct += s.correct;
      }
  std::printf("generations 1-3: %d of %d named branches labelled right (%.1f %%)\n", correct, named,
              100.0 * correct / named);
  EXPECT_GE(correct, 0.95 * named) << correct << " of " << named;
}

// The real tree's generations 0-3 as a lumen mesh (PLY): its centerline is
// extracted from the mesh's SDF (other branch points, other lengths, no
// lobe columns), then matched to the atlas. Each named branch is compared
// with the source branch it lies on (nearest start and end points).
TEST(AirwayLabels, MeshOfTheRealTreeIsNamedLikeTheTree) {
  AirwayOptions options;
  options.buildSurface = false;
  const Airway airway = loadAnatomyFile(assetPath("anatomies/schmidt2004-gen3-lumen.ply"), options);
  const CenterlineGraph& g = airway.centerline;
  const AirwayLabels got = labelAirway(g);
  const AirwayLabels truth = labelsFromSource(realTree());
  int named = 0, correct = 0;
  for (std::size_t b = 0; b < g.branches.size(); ++b) {
    int nearest = -1;
    double best = 1e9;
    for (std::size_t s = 0; s < realTree().branches.size(); ++s) {
      const Branch& t = realTree().branches[s];
      if (t.generation > 4) continue;
      const double d = (t.points.front() - g.branches[b].points.front()).norm() +
                       (t.points.back() - g.branches[b].points.back()).norm();
      if (d < best) best = d, nearest = int(s);
    }
    const std::string& want = truth.branches[nearest].name;
    if (!got.branches[b].name.empty()) {
      EXPECT_EQ(got.branches[b].name, want) << "branch " << b;
    }
    if (!want.empty()) ++named, correct += got.branches[b].name == want;
  }
  EXPECT_GE(named, 10);
  EXPECT_GE(correct, 0.95 * named) << correct << " of " << named;
  EXPECT_NE(got.find("RMB"), -1);
  EXPECT_NE(got.find("BI"), -1);
}

TEST(AirwayLabels, NoMainCarinaNoNames) {
  CenterlineGraph g;
  Branch trachea;
  trachea.points = {{0, 0, 0}, {0, 0, -100}};
  trachea.radii = {8, 8};
  g.branches.push_back(trachea);
  g.linkChildren();
  const AirwayLabels l = labelAirway(g);
  EXPECT_EQ(l.branches[0].name, "trachea");
  EXPECT_EQ(l.rightMainBronchus, -1);
}

}  // namespace
}  // namespace endoguide
