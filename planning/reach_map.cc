#include "planning/reach_map.h"

#include <cstdio>
#include <map>
#include <tuple>

#include "model/anatomy/airway_labels.h"
#include "model/base/atomic_file.h"
#include "model/base/json_fields.h"
#include "planning/plot.h"

namespace endoguide {

namespace {

const PlotColour kReachColour[3] = {{0.10, 0.62, 0.22}, {0.96, 0.64, 0.05}, {0.84, 0.14, 0.10}};

std::string segmentName(const Branch& b) {
  const std::string lobe = lobeName(b.lobe);
  if (lobe.empty() || b.segment < 0) return "";
  return lobe + " segment " + std::to_string(b.segment);
}

std::string csvText(const std::string& s) {
  return s.find(',') == std::string::npos ? s : '"' + s + '"';
}

std::string branchesCsv(const ReachMap& map, const Airway& airway, const AirwayLabels& labels) {
  std::string out =
      "branch,id,generation,lobe,segment,lobe_name,name,within,reach,reason,reached_fraction,"
      "deepest_depth_mm,"
      "deepest_arc_mm,branch_start_arc_mm,branch_end_arc_mm,tip_x_mm,tip_y_mm,tip_z_mm,stop_branch,"
      "lumen_radius_ahead_mm,turn_ahead_deg,simulated,from_mm,recursive_calls\n";
  char row[512];
  for (const BranchReach& r : map.branches) {
    const Branch& b = airway.centerline.branches[r.branch];
    std::snprintf(
        row, sizeof row,
        "%d,%d,%d,%d,%d,%s,%s,%s,%s,%s,%.3f,%.1f,%.2f,%.2f,%.2f,%.2f,%.2f,%.2f,%d,%.3f,%.1f,%d,"
        "%.1f,%ld\n",
        r.branch, b.id, b.generation, b.lobe, b.segment, lobeName(b.lobe).c_str(),
        csvText(labels.branches[r.branch].name).c_str(),
        csvText(labels.branches[r.branch].within).c_str(), reachName(r.reach),
        csvText(stopReasonName(r.reason)).c_str(), r.reachedFraction, r.deepestDepthMm,
        r.deepestArcMm, r.routeStartMm, r.routeEndMm, r.deepestTip.x(), r.deepestTip.y(),
        r.deepestTip.z(), r.stopBranch, r.lumenRadiusAheadMm, r.turnAheadDeg, int(r.simulated),
        r.fromMm, r.recursiveCalls);
    out += row;
  }
  return out;
}

struct Tally {
  int branches = 0, reached = 0, partial = 0, never = 0, deepestGeneration = -1;
};

// Per lobe and segment (the trachea and main bronchi have lobe -1).
std::map<std::pair<int, int>, Tally> tallies(const ReachMap& map, const Airway& airway) {
  std::map<std::pair<int, int>, Tally> t;
  for (const BranchReach& r : map.branches) {
    const Branch& b = airway.centerline.branches[r.branch];
    Tally& x = t[{b.lobe, b.segment}];
    ++x.branches;
    x.reached += r.reach == Reach::Reached;
    x.partial += r.reach == Reach::Partial;
    x.never += r.reach == Reach::Never;
    if (r.reach == Reach::Reached)
      x.deepestGeneration = std::max(x.deepestGeneration, b.generation);
  }
  return t;
}

std::string summaryCsv(const ReachMap& map, const Airway& airway) {
  std::string out = "lobe,segment,name,branches,reached,partial,never,deepest_generation_reached\n";
  char row[256];
  for (const auto& [key, x] : tallies(map, airway)) {
    Branch b;
    b.lobe = key.first, b.segment = key.second;
    const std::string name = key.first < 0    ? "trachea and main bronchi"
                             : key.second < 0 ? lobeName(key.first)
                                              : segmentName(b);
    std::snprintf(row, sizeof row, "%d,%d,%s,%d,%d,%d,%d,%d\n", key.first, key.second, name.c_str(),
                  x.branches, x.reached, x.partial, x.never, x.deepestGeneration);
    out += row;
  }
  return out;
}

// The tree's own frame: up the trachea, right -> left, and front -> back.
// Returns true when right and left are the patient's (the named main bronchi).
bool treeAxes(const Airway& airway, Eigen::Vector3d& lr, Eigen::Vector3d& up, Eigen::Vector3d& ap) {
  const Landmarks& l = airway.landmarks;
  up = -l.tracheaAxis.normalized();
  lr = l.hasCarina ? Eigen::Vector3d(l.mainBronchusDirection[1] - l.mainBronchusDirection[0])
                   : up.unitOrthogonal();
  const AirwayLabels labels = labelAirway(airway.centerline);
  const bool named = labels.rightMainBronchus >= 0 && labels.leftMainBronchus >= 0;
  if (named)
    lr = airway.centerline.branches[labels.leftMainBronchus].points.back() -
         airway.centerline.branches[labels.rightMainBronchus].points.back();
  lr -= lr.dot(up) * up;
  lr = lr.norm() > 1e-9 ? lr.normalized() : up.unitOrthogonal();
  ap = up.cross(lr);
  return named;
}

PlotFigure reachFigure(const ReachMap& map, const Airway& airway, const std::string& title,
                       bool side) {
  Eigen::Vector3d lr, up, ap;
  const bool named = treeAxes(airway, lr, up, ap);
  const Eigen::Vector3d across = side ? ap : lr;
  PlotPanel p;
  p.title = side ? (named ? "from the patient's left" : "from the side") : "from the front";
  if (named)  // the patient's right on the viewer's left, as facing the patient
    p.xLabel = side ? "anterior -> posterior (mm)" : "patient's right (RMB) -> left (LMB) (mm)";
  else
    p.xLabel = side ? "along main-bronchus normal (mm)" : "main bronchus 1 -> 2 (mm)";
  p.yLabel = "up the trachea (mm)";
  p.equalAspect = true;
  auto project = [&](const Eigen::Vector3d& q) {
    return Eigen::Vector2d(q.dot(across), q.dot(up));
  };
  int counts[3] = {map.reached, map.partial, map.never};
  const char* names[3] = {"reached", "partial", "never"};
  PlotSeries series[3];
  for (int k = 0; k < 3; ++k) {
    series[k].label = std::string(names[k]) + " (" + std::to_string(counts[k]) + ")";
    series[k].style = PlotStyle::Segments;
    series[k].colour = kReachColour[k];
  }
  PlotSeries tips = plotSeries("deepest tip", PlotStyle::Points, {0.05, 0.05, 0.05, 1}, 5);
  // Deeper branches last, so they stay visible over the trachea; far side first by depth.
  for (const BranchReach& r : map.branches) {
    const Branch& b = airway.centerline.branches[r.branch];
    PlotSeries& s = series[int(r.reach)];
    for (size_t i = 0; i + 1 < b.points.size(); ++i) {
      s.xy.push_back(project(b.points[i]));
      s.xy.push_back(project(b.points[i + 1]));
      s.segmentWidth.push_back(b.radii[i] + b.radii[i + 1]);
    }
    if (r.reach == Reach::Partial) tips.xy.push_back(project(r.deepestTip));
  }
  for (PlotSeries& s : series) p.series.push_back(s);
  p.series.push_back(tips);
  char note[160];
  std::snprintf(note, sizeof note, "%zu branches, %d simulated, %.1f s", map.branches.size(),
                map.simulatedBranches, map.totalMs / 1000);
  p.notes.push_back(note);
  PlotFigure f;
  f.widthPx = 900;
  f.heightPx = 900;
  f.title = title;
  f.panels.push_back(p);
  return f;
}

}  // namespace

std::string lobeName(int lobe) {
  static const char* names[] = {"RUL", "RML", "RLL", "LUL", "LLL"};
  return lobe >= 1 && lobe <= 5 ? names[lobe - 1] : "";
}

nlohmann::json reachJson(const ReachMap& map, const Airway& airway, const std::string& endoscope,
                         const ReachOptions& options) {
  // Bronchial names (model/anatomy/airway_labels): the source's, else matched to the atlas.
  const AirwayLabels labels = labelAirway(airway.centerline);
  nlohmann::json branches = nlohmann::json::array();
  for (const BranchReach& r : map.branches) {
    const Branch& b = airway.centerline.branches[r.branch];
    const BranchLabel& label = labels.branches[r.branch];
    branches.push_back({{"branch", r.branch},
                        {"name", label.name},
                        {"within", label.within},
                        {"id", b.id},
                        {"generation", b.generation},
                        {"lobe", b.lobe},
                        {"segment", b.segment},
                        {"lobe_name", lobeName(b.lobe)},
                        {"reach", reachName(r.reach)},
                        {"reason", stopReasonName(r.reason)},
                        {"reached_fraction", r.reachedFraction},
                        {"deepest_depth_mm", r.deepestDepthMm},
                        {"deepest_arc_mm", r.deepestArcMm},
                        {"branch_start_arc_mm", r.routeStartMm},
                        {"branch_end_arc_mm", r.routeEndMm},
                        {"end_depth_mm", r.endDepthMm},
                        {"deepest_tip_mm", toJson(r.deepestTip)},
                        {"stop_branch", r.stopBranch},
                        {"lumen_radius_ahead_mm", r.lumenRadiusAheadMm},
                        {"turn_ahead_deg", r.turnAheadDeg},
                        {"simulated", r.simulated},
                        {"from_mm", r.fromMm},
                        {"recursive_calls", r.recursiveCalls}});
  }
  nlohmann::json summary = nlohmann::json::array();
  for (const auto& [key, x] : tallies(map, airway))
    summary.push_back({{"lobe", key.first},
                       {"segment", key.second},
                       {"lobe_name", lobeName(key.first)},
                       {"branches", x.branches},
                       {"reached", x.reached},
                       {"partial", x.partial},
                       {"never", x.never},
                       {"deepest_generation_reached", x.deepestGeneration}});
  return {{"anatomy", airway.source},
          {"labels", labels.method},
          {"endoscope", endoscope},
          {"generations", options.generations},
          {"step_mm", options.stepMm},
          {"tube_margin_mm", options.tubeMarginMm},
          {"end_tolerance_mm", options.endToleranceMm},
          {"tip_diameter_mm", map.tipDiameterMm},
          {"rigid_tip_mm", map.rigidTipMm},
          {"branch_count", map.branches.size()},
          {"reached", map.reached},
          {"partial", map.partial},
          {"never", map.never},
          {"simulated_branches", map.simulatedBranches},
          {"recursive_calls", map.recursiveCalls},
          {"summary", summary},
          {"branches", branches}};
}

std::vector<std::filesystem::path> writeReachOutputs(const ReachMap& map, const Airway& airway,
                                                     const nlohmann::json& json,
                                                     const std::string& title,
                                                     const std::filesystem::path& dir) {
  makeOutputDirectories(dir);
  std::vector<std::filesystem::path> paths = {dir / "reach.json", dir / "branches.csv",
                                              dir / "summary.csv"};
  writeTextAtomically(paths[0], json.dump(1) + "\n");
  writeTextAtomically(paths[1], branchesCsv(map, airway, labelAirway(airway.centerline)));
  writeTextAtomically(paths[2], summaryCsv(map, airway));
  for (bool side : {false, true}) {
    const PlotFigure f = reachFigure(map, airway, title, side);
    const std::string stem = side ? "reach-side" : "reach-front";
    paths.push_back(dir / (stem + ".png"));
    writePlotPng(f, paths.back().string());
    paths.push_back(dir / (stem + ".svg"));
    writePlotSvg(f, paths.back().string());
  }
  return paths;
}

}  // namespace endoguide
