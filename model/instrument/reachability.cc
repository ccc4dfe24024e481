#include "model/instrument/reachability.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <optional>

#include "model/base/error.h"
#include "model/base/parallel_tasks.h"
#include "model/geometry/rigid_registration.h"
#include "model/instrument/bounding_tube.h"

namespace endoguide {

namespace {

constexpr double kDegPerRad = 180.0 / M_PI;

double tipDiameter(const EndoscopeSpec& s) {
  return s.hasBendingSection ? s.bendingDiameter : s.shaftDiameter;
}
double rigidTip(const EndoscopeSpec& s) {
  return s.hasBendingSection ? s.sleeve2Length : s.shaftLinkLength;
}

// The lumen and the turn just beyond arc length `a` of the route, and what they say.
void explainStop(const Route& route, const Points3& points, const std::vector<double>& arc,
                 double a, const EndoscopeSpec& spec, BranchReach& r) {
  const double look = std::max(rigidTip(spec), spec.shaftLinkLength) + 5;
  double minRadius = INFINITY;
  for (size_t i = 0; i < points.size(); ++i)
    if (arc[i] >= a - 1 && arc[i] <= a + look) minRadius = std::min(minRadius, route.radii[i]);
  if (!std::isfinite(minRadius)) {  // no vertex in the window: the segment's ends
    const size_t i = size_t(std::lower_bound(arc.begin(), arc.end(), a) - arc.begin());
    minRadius = route.radii[std::min(i, route.radii.size() - 1)];
  }
  const Eigen::Vector3d p = pointAtArcLength(points, arc, a);
  const Eigen::Vector3d before = p - pointAtArcLength(points, arc, a - look);
  const Eigen::Vector3d after = pointAtArcLength(points, arc, a + look) - p;
  double turn = 0;
  if (before.norm() > 1e-9 && after.norm() > 1e-9)
    turn = std::acos(std::clamp(before.normalized().dot(after.normalized()), -1.0, 1.0));
  r.lumenRadiusAheadMm = minRadius;
  r.turnAheadDeg = turn * kDegPerRad;
  const double d = tipDiameter(spec);
  const double freeWidth = 2 * minRadius - d;  // room for the rigid tip's axis across the lumen
  if (freeWidth <= 0) {
    r.reason = StopReason::Narrow;
  } else if (turn > 1e-3 && rigidTip(spec) > 2 * freeWidth / std::sin(turn / 2)) {
    r.reason = StopReason::RigidTip;  // longest rod through the corner: 2 w / sin(turn / 2)
  } else {
    r.reason = StopReason::SharpTurn;
  }
}

struct Task {
  int index;             // into ReachMap::branches
  double fromMm;         // start of the insertion
  double fallbackArcMm;  // where the parent's tip got, if this insertion has no shape at all
};

}  // namespace

const char* reachName(Reach r) {
  switch (r) {
    case Reach::Reached:
      return "reached";
    case Reach::Partial:
      return "partial";
    case Reach::Never:
      return "never";
  }
  return "never";
}

const char* stopReasonName(StopReason r) {
  switch (r) {
    case StopReason::None:
      return "none";
    case StopReason::Narrow:
      return "too narrow";
    case StopReason::SharpTurn:
      return "too sharp a turn";
    case StopReason::RigidTip:
      return "rigid tip too long";
    case StopReason::Ancestor:
      return "stopped above";
    case StopReason::Budget:
      return "recursion budget";
  }
  return "none";
}

ReachMap reachability(const Airway& airway, const EndoscopeSpec& spec, const ModelParams& params,
                      const StartPose& start, const ReachOptions& options,
                      const ReachProgress& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  const CenterlineGraph& graph = airway.centerline;
  ReachMap map;
  map.tipDiameterMm = tipDiameter(spec);
  map.rigidTipMm = rigidTip(spec);
  std::map<int, int> slot;  // branch index -> index into map.branches
  std::vector<int> level;   // tree depth of each map entry
  for (int b = 0; b < int(graph.branches.size()); ++b) {
    if (graph.branches[b].generation > options.generations) continue;
    const int parent = graph.branches[b].parent;
    if (parent >= 0 && !slot.count(parent)) continue;  // below a cut-off ancestor
    slot[b] = int(map.branches.size());
    map.branches.push_back({});
    map.branches.back().branch = b;
    level.push_back(parent < 0 ? 0 : level[slot[parent]] + 1);
  }
  const double minDepth = std::max(options.fromMm, spec.minimumDepth() + 1e-3);
  ModelParams single = params;
  single.threads = 1;  // parallel over branches instead; results do not depend on it
  const int levels = level.empty() ? 0 : *std::max_element(level.begin(), level.end()) + 1;
  int done = 0;
  for (int depth = 0; depth < levels; ++depth) {
    std::vector<Task> tasks;
    for (int i = 0; i < int(map.branches.size()); ++i) {
      if (level[i] != depth) continue;
      BranchReach& r = map.branches[i];
      const Branch& branch = graph.branches[r.branch];
      const Route route = routeToBranch(graph, r.branch);
      r.routeEndMm = route.length();
      r.routeStartMm = r.routeEndMm - branch.length();
      if (branch.parent < 0) {
        tasks.push_back({i, minDepth, 0});
        continue;
      }
      const BranchReach& up = map.branches[slot[branch.parent]];
      if (up.reach != Reach::Reached) {  // the tip never left the parent: inherit its stop
        r.reach = Reach::Never;
        r.reason = StopReason::Ancestor;
        r.deepestArcMm = up.deepestArcMm;
        r.deepestDepthMm = up.deepestDepthMm;
        r.deepestTip = up.deepestTip;
        r.stopBranch = up.stopBranch;
        r.lumenRadiusAheadMm = up.lumenRadiusAheadMm;
        r.turnAheadDeg = up.turnAheadDeg;
        continue;
      }
      // The shapes up to the parent's end lie in the shared route prefix: start there.
      // On the same depth grid as a full insertion, one shaft link back.
      const double back = up.endDepthMm - spec.shaftLinkLength - minDepth;
      const double from = options.reusePrefix && back > 0
                              ? minDepth + std::floor(back / options.stepMm + 1e-9) * options.stepMm
                              : minDepth;
      tasks.push_back({i, from, options.reusePrefix ? up.deepestArcMm : 0.0});
    }
    parallelTasks(int(tasks.size()), options.threads, [&](int t, int) {
      BranchReach& r = map.branches[tasks[t].index];
      const Route route = routeToBranch(graph, r.branch);
      const Points3 points(route.points.begin(), route.points.end());
      const std::vector<double> arc = arcLengths(points);
      const BoundingTube tube(graph, route, options.tubeMarginMm);
      const double entryOffset = (start.worldFromStart.translation() - points.front()).norm();
      const double to =
          std::min(spec.shaftLength, r.routeEndMm + entryOffset + 2 * spec.bendingSectionLength() +
                                         2 * spec.shaftLinkLength + options.stepMm);
      r.simulated = true;
      r.fromMm = std::min(tasks[t].fromMm, to);
      r.deepestArcMm = tasks[t].fallbackArcMm;
      const auto ts = std::chrono::steady_clock::now();
      std::optional<InsertionResult> ins;
      try {
        ins = simulateInsertion(airway, spec, single, r.fromMm, to, options.stepMm, start, &tube);
      } catch (const InfeasibleError&) {
        r.reason = StopReason::Budget;
      }
      r.elapsedMs =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - ts).count();
      const double endArc =
          r.routeEndMm - std::min(options.endToleranceMm, 0.5 * (r.routeEndMm - r.routeStartMm));
      if (ins) {
        r.recursiveCalls = ins->recursiveCalls;
        for (const InsertionStep& s : ins->steps) {
          if (s.result.stuck) continue;
          const Eigen::Vector3d tip = s.result.shapes[0].worldFromTip().translation();
          const double a = closestPointOnPolyline(points, tip).arcLengthMm;
          if (a > r.deepestArcMm || r.deepestDepthMm < 0) {
            r.deepestArcMm = std::max(r.deepestArcMm, a);
            r.deepestDepthMm = s.depthMm;
            r.deepestTip = tip;
          }
          if (a >= endArc && r.endDepthMm < 0) r.endDepthMm = s.depthMm;
        }
      }
      const double own = std::max(1e-9, r.routeEndMm - r.routeStartMm);
      r.reachedFraction = std::clamp((r.deepestArcMm - r.routeStartMm) / own, 0.0, 1.0);
      if (r.endDepthMm >= 0) {
        r.reach = Reach::Reached;
        r.reason = StopReason::None;
        r.reachedFraction = 1;
        return;
      }
      r.reach = r.deepestArcMm > r.routeStartMm + 0.5 ? Reach::Partial : Reach::Never;
      // The branch of the route the tip stopped in.
      for (int b : route.branches) {
        const Route to = routeToBranch(graph, b);
        r.stopBranch = b;
        if (to.length() >= r.deepestArcMm) break;
      }
      if (r.reason != StopReason::Budget) explainStop(route, points, arc, r.deepestArcMm, spec, r);
    });
    done += int(tasks.size());
    if (progress) progress(done, int(map.branches.size()));
  }
  for (const BranchReach& r : map.branches) {
    map.reached += r.reach == Reach::Reached;
    map.partial += r.reach == Reach::Partial;
    map.never += r.reach == Reach::Never;
    map.simulatedBranches += r.simulated;
    map.recursiveCalls += r.recursiveCalls;
  }
  map.totalMs =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return map;
}

}  // namespace endoguide
