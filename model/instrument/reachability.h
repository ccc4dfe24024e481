#pragma once
// Reachability map (dissertation Figure 1.30, issue 16): for every branch of
// the airway tree down to a generation, an insertion of the scope along the
// route to the branch's end (bounding tube of Alg. 1.7 around that route),
// how deep the tip gets, whether it reaches the branch, and - if not - where
// and why it stops.
//
// Work is shared along the tree: a branch's insertion starts where its
// parent's insertion reached the parent's end (the shapes up to there lie in
// the common route prefix), and the subtree below a branch the tip never
// leaves is not simulated (it inherits the stop). Branches of one generation
// run in parallel; each runs the instrument model single-threaded, so the
// map does not depend on the thread count.
#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "model/anatomy/airway.h"
#include "model/instrument/endoscope_spec.h"
#include "model/instrument/instrument_model.h"

namespace endoguide {

enum class Reach { Reached, Partial, Never };
// Why the tip stopped short of a branch's end (a reading of the geometry
// ahead of the stop: lumen radius, turn angle and the rigid tip's length).
enum class StopReason {
  None,       // reached
  Narrow,     // the lumen ahead is narrower than the scope
  SharpTurn,  // the route turns more than the scope's joints bend there
  RigidTip,   // the rigid distal part is too long for the corner in that lumen
  Ancestor,   // the tip stopped in a branch above (not simulated)
  Budget,     // the model's recursion budget ran out (max_recursive_calls)
};
const char* reachName(Reach r);            // "reached", "partial", "never"
const char* stopReasonName(StopReason r);  // "none", "too narrow", ...

struct ReachOptions {
  int generations = 8;        // branches of generation <= this
  double stepMm = 2;          // insertion step, mm
  double fromMm = 0;          // first insertion depth; 0 = the spec's minimum depth
  double tubeMarginMm = 2;    // bounding tube margin around the route, mm (Alg. 1.7)
  double endToleranceMm = 3;  // the tip within this of a branch's end counts as reached, mm
  int threads = 0;            // branches in parallel; 0 = hardware
  bool reusePrefix = true;    // false: every insertion from fromMm (to check the reuse)
};

struct BranchReach {
  int branch = 0;  // index into the centerline graph
  Reach reach = Reach::Never;
  StopReason reason = StopReason::None;
  bool simulated = false;      // false: inherited from an ancestor's stop
  double routeStartMm = 0;     // arc length of the branch's start along its route, mm
  double routeEndMm = 0;       // arc length of its end (= route length), mm
  double deepestArcMm = 0;     // deepest tip position along the route, mm
  double deepestDepthMm = -1;  // insertion depth that got there, mm (-1: none)
  double reachedFraction = 0;  // of the branch's own length, [0, 1]
  double endDepthMm = -1;      // first insertion depth with the tip at the end, mm (-1: never)
  Eigen::Vector3d deepestTip = Eigen::Vector3d::Zero();  // tip position there, mm
  int stopBranch = -1;                                   // branch the tip stopped in (-1: reached)
  double lumenRadiusAheadMm = 0;  // smallest lumen radius just beyond the stop, mm
  double turnAheadDeg = 0;        // route turn just beyond the stop, deg
  double fromMm = 0;              // insertion simulated from this depth (prefix reuse), mm
  long recursiveCalls = 0;        // of this branch's insertion
  double elapsedMs = 0;           // wall time of this branch's insertion, ms
};

struct ReachMap {
  std::vector<BranchReach> branches;  // generation <= G, in graph order (parents first)
  int reached = 0, partial = 0, never = 0;
  int simulatedBranches = 0;  // insertions run (the others inherited)
  long recursiveCalls = 0;
  double totalMs = 0;        // wall time, ms
  double tipDiameterMm = 0;  // the distal diameter the narrowness test uses, mm
  double rigidTipMm = 0;     // the rigid distal length the corner test uses, mm
};

using ReachProgress = std::function<void(int done, int total)>;

ReachMap reachability(const Airway& airway, const EndoscopeSpec& spec, const ModelParams& params,
                      const StartPose& start, const ReachOptions& options,
                      const ReachProgress& progress = {});

}  // namespace endoguide
