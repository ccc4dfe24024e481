#include "model/anatomy/airway_labels.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <set>

#include "model/anatomy/branch_table.h"
#include "model/anatomy/phantoms.h"

namespace endoguide {

namespace {

constexpr double kDeg = 180.0 / M_PI;
constexpr double kUnmatchedCostDeg = 60;  // an atlas child left without a partner costs this

const char* lobeName(int lobe) {
  static const char* names[] = {"", "RUL", "RML", "RLL", "LUL", "LLL"};
  return lobe >= 1 && lobe <= 5 ? names[lobe] : "";
}

// Segmental bronchus names. The Schmidt tree codes the left apicoposterior
// segment as 1 (LB1+2) and the left anteromedial basal one as 7 (LB7+8).
std::string segmentName(int lobe, int segment) {
  if (lobe == 4 && segment == 1) return "LB1+2";
  if (lobe == 5 && segment == 7) return "LB7+8";
  return std::string(lobe <= 3 ? "RB" : "LB") + std::to_string(segment);
}

// Bit sets of the lobes (bits 1-5) and segments (bits 1-10) in each subtree.
struct SubtreeCodes {
  std::vector<unsigned> lobes, segments;
};

SubtreeCodes subtreeCodes(const CenterlineGraph& g) {
  SubtreeCodes c{std::vector<unsigned>(g.branches.size(), 0),
                 std::vector<unsigned>(g.branches.size(), 0)};
  for (int b = int(g.branches.size()) - 1; b >= 0; --b) {  // children after parents
    const Branch& br = g.branches[b];
    if (br.lobe >= 1 && br.lobe <= 5) c.lobes[b] |= 1u << br.lobe;
    if (br.segment >= 1 && br.segment <= 10) c.segments[b] |= 1u << br.segment;
    if (br.parent >= 0) c.lobes[br.parent] |= c.lobes[b], c.segments[br.parent] |= c.segments[b];
  }
  return c;
}

constexpr unsigned kRightLobes = (1u << 1) | (1u << 2) | (1u << 3);
constexpr unsigned kLingula = (1u << 4) | (1u << 5);

std::string sourceName(const CenterlineGraph& g, const SubtreeCodes& c, int b, int rmb) {
  const Branch& br = g.branches[b];
  if (br.parent < 0) return "trachea";
  const Branch& parent = g.branches[br.parent];
  if (br.parent == 0) return b == rmb ? "RMB" : "LMB";
  if (br.lobe >= 1 && parent.lobe != br.lobe) return lobeName(br.lobe);
  if (br.lobe < 1 && br.parent == rmb && c.lobes[b] == ((1u << 2) | (1u << 3))) return "BI";
  if (br.segment >= 1 && (parent.segment != br.segment || parent.lobe != br.lobe))
    return segmentName(br.lobe, br.segment);
  if (br.lobe == 4 && br.segment < 1 && c.segments[b] == kLingula &&
      c.segments[br.parent] != kLingula)
    return "lingula";
  return "";
}

int subtreeSize(const CenterlineGraph& g, int b) {
  int n = 1;
  for (int c : g.branches[b].children) n += subtreeSize(g, c);
  return n;
}

// `within` from the names, top down; `alias` (if given) names branches
// that carry no name of their own but lie in a named bronchus.
void fillWithin(const CenterlineGraph& g, AirwayLabels& labels,
                const std::vector<std::string>* alias = nullptr) {
  for (std::size_t b = 0; b < g.branches.size(); ++b) {
    BranchLabel& l = labels.branches[b];
    const int parent = g.branches[b].parent;
    l.within = !l.name.empty()                 ? l.name
               : alias && !(*alias)[b].empty() ? (*alias)[b]
               : parent >= 0                   ? labels.branches[parent].within
                                               : "";
  }
}

// A segment the source codes at two places (RB7 of the Schmidt tree enters
// at generations 6 and 7): the most proximal entry (then the larger subtree)
// carries the name, the others lie within it. Returns the demoted names.
std::vector<std::string> keepOneOfEachName(const CenterlineGraph& g, AirwayLabels& labels) {
  std::vector<std::string> alias(g.branches.size());
  std::map<std::string, int> keeper;
  auto better = [&](int a, int b) {
    const int ga = g.branches[a].generation, gb = g.branches[b].generation;
    return ga != gb ? ga < gb : subtreeSize(g, a) > subtreeSize(g, b);
  };
  for (std::size_t b = 0; b < g.branches.size(); ++b) {
    const std::string& name = labels.branches[b].name;
    if (name.empty()) continue;
    auto [it, inserted] = keeper.emplace(name, int(b));
    if (!inserted && better(int(b), it->second)) it->second = int(b);
  }
  for (std::size_t b = 0; b < g.branches.size(); ++b) {
    BranchLabel& l = labels.branches[b];
    if (!l.name.empty() && keeper[l.name] != int(b)) alias[b] = l.name, l.name.clear();
  }
  return alias;
}

// The tree's own frame (see the header): columns x (right -> left), y, z (up).
struct TreeFrame {
  Eigen::Matrix3d axes;  // world directions of the frame's x, y, z
  Eigen::Vector3d local(const Eigen::Vector3d& worldDirection) const {
    return axes.transpose() * worldDirection;
  }
};

// The trachea's distal direction over its last 30 mm.
Eigen::Vector3d tracheaDirection(const Branch& trachea) {
  const auto& p = trachea.points;
  Eigen::Vector3d from = p.front();
  for (int i = int(p.size()) - 2; i >= 0; --i) {
    from = p[i];
    if ((p.back() - p[i]).norm() >= 30) break;
  }
  return (p.back() - from).normalized();
}

// The two main bronchi: the root's two children with the largest subtrees.
std::pair<int, int> mainBronchi(const CenterlineGraph& g) {
  std::vector<int> kids = g.branches[0].children;
  if (kids.size() < 2) return {-1, -1};
  std::sort(kids.begin(), kids.end(), [&](int a, int b) {
    const int sa = subtreeSize(g, a), sb = subtreeSize(g, b);
    return sa != sb ? sa > sb : a < b;
  });
  return {std::min(kids[0], kids[1]), std::max(kids[0], kids[1])};
}

// Decides which of the main bronchi a, b is the right one; returns it and
// writes the cue and a confidence in [0.5, 1].
int rightMainBronchus(const CenterlineGraph& g, int a, int b, std::string& cue,
                      double& confidence) {
  const Eigen::Vector3d t = tracheaDirection(g.branches[0]);
  const Branch &A = g.branches[a], &B = g.branches[b];
  // Votes for "a is right": + for a, - for b.
  const double la = A.length(), lb = B.length();
  const int length = std::max(la, lb) > 1.25 * std::min(la, lb) ? (la < lb ? 2 : -2) : 0;
  const double aa = std::acos(std::clamp(A.direction().dot(t), -1.0, 1.0)) * kDeg;
  const double ab = std::acos(std::clamp(B.direction().dot(t), -1.0, 1.0)) * kDeg;
  const int angle = std::abs(aa - ab) > 8 ? (aa < ab ? 1 : -1) : 0;
  const int lps = A.direction().x() < B.direction().x() ? 1 : -1;  // LPS: +x is patient left
  const int sum = length + angle + lps;
  confidence = 0.5 + 0.5 * std::abs(sum) / 4.0;
  cue = std::string(length ? "the right main bronchus is the shorter" : "") +
        (angle ? std::string(length ? ", " : "") + "the steeper" : "") +
        ((length || angle) ? "; " : "") + (lps * sum > 0 ? "agrees with" : "against") +
        " LPS (patient left = +x)";
  return sum > 0 ? a : b;
}

std::optional<TreeFrame> treeFrame(const CenterlineGraph& g, int rmb, int lmb) {
  if (rmb < 0 || lmb < 0) return std::nullopt;
  const Eigen::Vector3d z = -tracheaDirection(g.branches[0]);
  Eigen::Vector3d x = g.branches[lmb].direction() - g.branches[rmb].direction();
  x -= x.dot(z) * z;
  if (x.norm() < 1e-6) return std::nullopt;
  x.normalize();
  TreeFrame f;
  f.axes << x, z.cross(x), z;
  return f;
}

// A branch as the matcher sees it: its own direction and that of its
// subtree (start -> mean end point of up to three generations below), both
// in the tree's frame. The subtree direction is what a lobe looks like;
// the own direction tells siblings of one lobe apart.
struct Descriptor {
  Eigen::Vector3d own, subtree;
};

void collectEnds(const CenterlineGraph& g, int b, int depth, Eigen::Vector3d& sum, int& n) {
  sum += g.branches[b].points.back(), ++n;
  if (depth > 0)
    for (int c : g.branches[b].children) collectEnds(g, c, depth - 1, sum, n);
}

Descriptor describe(const CenterlineGraph& g, const TreeFrame& f, int b) {
  const Branch& br = g.branches[b];
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  collectEnds(g, b, 3, sum, n);
  const Eigen::Vector3d toEnds = sum / n - br.points.front();
  return {f.local(br.direction()),
          f.local(toEnds.norm() > 1e-9 ? toEnds.normalized() : br.direction())};
}

double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.dot(b), -1.0, 1.0)) * kDeg;
}

double pairCost(const Descriptor& a, const Descriptor& s) {
  return 0.5 * angleDeg(a.own, s.own) + 0.5 * angleDeg(a.subtree, s.subtree);
}

// Best injective assignment of anatomy children to atlas children (or to
// none) by total cost; small sets, so exhaustive. Fills `assign` and
// returns the best and second-best totals.
void bestAssignment(const std::vector<std::vector<double>>& cost, std::vector<int>& assign,
                    double& best, double& second) {
  const int n = int(cost.size()), m = n ? int(cost[0].size()) : 0;
  std::vector<int> cur(n, -1);
  std::vector<bool> used(m, false);
  best = second = std::numeric_limits<double>::infinity();
  auto rec = [&](auto&& self, int i, double total) -> void {
    if (total >= second) return;
    if (i == n) {
      const int matched = int(std::count_if(cur.begin(), cur.end(), [](int j) { return j >= 0; }));
      total += (m - matched) * kUnmatchedCostDeg;
      if (total < best)
        second = best, best = total, assign = cur;
      else if (total < second)
        second = total;
      return;
    }
    for (int j = 0; j < m; ++j)
      if (!used[j]) {
        used[j] = true, cur[i] = j;
        self(self, i + 1, total + cost[i][j]);
        used[j] = false, cur[i] = -1;
      }
    self(self, i + 1, total + kUnmatchedCostDeg);  // this anatomy branch has no atlas partner
  };
  rec(rec, 0, 0);
}

struct Matcher {
  const CenterlineGraph& g;
  const CenterlineGraph& atlas;
  const AirwayLabels& atlasLabels;
  TreeFrame gFrame, atlasFrame;
  AirwayLabels& out;
  std::vector<std::string> alias;  // (g.branches.size()) the atlas branch's `within`

  void take(int a, int s, double confidence) {
    BranchLabel& l = out.branches[a];
    l.name = atlasLabels.branches[s].name;
    alias[a] = atlasLabels.branches[s].within;
    l.side = atlasLabels.branches[s].side;
    l.confidence = confidence;
    l.atlasBranch = s;
  }

  void matchChildren(int a, int s) {
    const auto& ca = g.branches[a].children;
    const auto& cs = atlas.branches[s].children;
    if (ca.empty() || cs.empty()) return;
    std::vector<std::vector<double>> cost(ca.size(), std::vector<double>(cs.size()));
    for (std::size_t i = 0; i < ca.size(); ++i)
      for (std::size_t j = 0; j < cs.size(); ++j)
        cost[i][j] = pairCost(describe(g, gFrame, ca[i]), describe(atlas, atlasFrame, cs[j]));
    std::vector<int> assign;
    double best = 0, second = 0;
    bestAssignment(cost, assign, best, second);
    // A clear winner keeps the parent's confidence; a near tie halves it.
    const double margin = std::isfinite(second) ? second - best : kUnmatchedCostDeg;
    const double decisiveness = 0.5 + 0.5 * std::min(1.0, margin / 20.0);
    for (std::size_t i = 0; i < ca.size(); ++i) {
      if (assign[i] < 0) continue;
      const double fit = std::clamp((60.0 - cost[i][assign[i]]) / 45.0, 0.0, 1.0);
      const double confidence = out.branches[a].confidence * fit * decisiveness;
      take(ca[i], cs[assign[i]], confidence);
      matchChildren(ca[i], cs[assign[i]]);
    }
  }
};

}  // namespace

int AirwayLabels::find(const std::string& name) const {
  for (std::size_t b = 0; b < branches.size(); ++b)
    if (branches[b].name == name) return int(b);
  return -1;
}

bool hasSourceLabels(const CenterlineGraph& graph) {
  return std::any_of(graph.branches.begin(), graph.branches.end(),
                     [](const Branch& b) { return b.lobe >= 1 && b.lobe <= 5; });
}

AirwayLabels labelsFromSource(const CenterlineGraph& g) {
  AirwayLabels labels;
  labels.method = "source";
  labels.branches.resize(g.branches.size());
  if (g.branches.empty()) return labels;
  const SubtreeCodes codes = subtreeCodes(g);
  const auto [a, b] = mainBronchi(g);
  if (a >= 0) {
    const bool aRight = (codes.lobes[a] & kRightLobes) != 0;
    labels.rightMainBronchus = aRight ? a : b;
    labels.leftMainBronchus = aRight ? b : a;
    labels.sideCue = "the source's lobe column (lobes 1-3 right)";
  }
  for (std::size_t i = 0; i < g.branches.size(); ++i) {
    BranchLabel& l = labels.branches[i];
    l.name = sourceName(g, codes, int(i), labels.rightMainBronchus);
    l.confidence = 1;
    l.atlasBranch = int(i);
    const int parent = g.branches[i].parent;
    l.side = int(i) == labels.rightMainBronchus  ? "right"
             : int(i) == labels.leftMainBronchus ? "left"
             : parent >= 0                       ? labels.branches[parent].side
                                                 : "";
  }
  const std::vector<std::string> alias = keepOneOfEachName(g, labels);
  fillWithin(g, labels, &alias);
  return labels;
}

AirwayLabels labelsByAtlas(const CenterlineGraph& g, const CenterlineGraph& atlas,
                           const AirwayLabels& atlasLabels, double minConfidence) {
  AirwayLabels labels;
  labels.method = "atlas";
  labels.branches.resize(g.branches.size());
  if (g.branches.empty()) return labels;
  labels.branches[0] = {"trachea", "", "", 1.0, 0};
  std::vector<std::string> alias(g.branches.size());
  const auto [a, b] = mainBronchi(g);
  const auto atlasFrame =
      treeFrame(atlas, atlasLabels.rightMainBronchus, atlasLabels.leftMainBronchus);
  if (a >= 0 && atlasFrame) {
    double confidence = 0;
    const int rmb = rightMainBronchus(g, a, b, labels.sideCue, confidence);
    const int lmb = rmb == a ? b : a;
    if (const auto frame = treeFrame(g, rmb, lmb)) {
      labels.rightMainBronchus = rmb, labels.leftMainBronchus = lmb;
      Matcher m{g,
                atlas,
                atlasLabels,
                *frame,
                *atlasFrame,
                labels,
                std::vector<std::string>(g.branches.size())};
      m.take(rmb, atlasLabels.rightMainBronchus, confidence);
      m.take(lmb, atlasLabels.leftMainBronchus, confidence);
      m.matchChildren(rmb, atlasLabels.rightMainBronchus);
      m.matchChildren(lmb, atlasLabels.leftMainBronchus);
      alias = m.alias;
    }
  }
  for (std::size_t b = 0; b < labels.branches.size(); ++b)
    if (labels.branches[b].confidence < minConfidence)
      labels.branches[b].name.clear(), alias[b].clear();
  fillWithin(g, labels, &alias);
  return labels;
}

AirwayLabels labelAirway(const CenterlineGraph& graph) {
  if (hasSourceLabels(graph)) return labelsFromSource(graph);
  static const CenterlineGraph atlas = readBranchTable(builtinTreePath());
  static const AirwayLabels atlasLabels = labelsFromSource(atlas);
  return labelsByAtlas(graph, atlas, atlasLabels);
}

nlohmann::json labelsToJson(const CenterlineGraph& graph, const AirwayLabels& labels) {
  nlohmann::json branches = nlohmann::json::array();
  for (std::size_t b = 0; b < graph.branches.size(); ++b) {
    const BranchLabel& l = labels.branches[b];
    if (l.name.empty() && (graph.branches[b].generation < 1 || graph.branches[b].generation > 3))
      continue;
    branches.push_back({{"branch", graph.branches[b].id},
                        {"name", l.name},
                        {"within", l.within},
                        {"side", l.side},
                        {"confidence", l.confidence}});
  }
  return {{"method", labels.method}, {"side_cue", labels.sideCue}, {"branches", branches}};
}

}  // namespace endoguide
