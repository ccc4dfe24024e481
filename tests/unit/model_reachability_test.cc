// Reachability map: the prefix reuse gives what full insertions give, the map does not
// depend on the thread count, and a child is never reached without its parent.
#include <gtest/gtest.h>

#include <map>

#include "model/anatomy/phantoms.h"
#include "model/instrument/reachability.h"

namespace endoguide {
namespace {

std::string asset(const std::string& rel) {
  return std::string(ENDOGUIDE_SOURCE_DIR) + "/assets/" + rel;
}

const Airway& lung() {
  static const Airway a = [] {
    AirwayOptions o;
    o.sdfSpacing = 1.5;
    o.buildSurface = false;
    return lungPhantom(o);
  }();
  return a;
}

ReachMap run(const EndoscopeSpec& spec, ReachOptions o) {
  ModelParams p;
  p.nPrime = 6;
  p.k = 2;
  return reachability(lung(), spec, p, defaultStartPose(lung()), o);
}

ReachOptions options(int threads, bool reuse) {
  ReachOptions o;
  o.generations = 3;
  o.stepMm = 4;
  o.tubeMarginMm = 3;
  o.threads = threads;
  o.reusePrefix = reuse;
  return o;
}

TEST(Reachability, PrefixReuseAgreesWithFullInsertionsAndThreads) {
  const EndoscopeSpec gif = readEndoscopeSpec(asset("endoscopes/olympus-gif-100.json"));
  const ReachMap reuse = run(gif, options(2, true));
  const ReachMap full = run(gif, options(1, false));
  const ReachMap reuse1 = run(gif, options(1, true));
  ASSERT_EQ(reuse.branches.size(), full.branches.size());
  ASSERT_GT(reuse.branches.size(), 7u);
  EXPECT_GT(reuse.reached, 2);  // trachea and both main bronchi at least
  EXPECT_GT(reuse.never + reuse.partial, 0);
  for (size_t i = 0; i < reuse.branches.size(); ++i) {
    const BranchReach &a = reuse.branches[i], &b = full.branches[i], &c = reuse1.branches[i];
    EXPECT_EQ(a.reach, b.reach) << "branch " << a.branch;
    EXPECT_NEAR(a.deepestArcMm, b.deepestArcMm, 1.0) << "branch " << a.branch;
    // Thread-count independence: the same numbers, not just the same classes.
    EXPECT_EQ(a.reach, c.reach);
    EXPECT_EQ(a.deepestArcMm, c.deepestArcMm);
    EXPECT_EQ(a.deepestDepthMm, c.deepestDepthMm);
    EXPECT_EQ(a.recursiveCalls, c.recursiveCalls);
  }
  EXPECT_LT(reuse.recursiveCalls, full.recursiveCalls);  // the reuse saves work
}

TEST(Reachability, ChildrenNeedTheirParentAndReasonsAreGiven) {
  const EndoscopeSpec gif = readEndoscopeSpec(asset("endoscopes/olympus-gif-100.json"));
  const ReachMap m = run(gif, options(0, true));
  std::map<int, const BranchReach*> byBranch;
  for (const BranchReach& r : m.branches) byBranch[r.branch] = &r;
  for (const BranchReach& r : m.branches) {
    const int parent = lung().centerline.branches[r.branch].parent;
    if (parent >= 0 && byBranch[parent]->reach != Reach::Reached) {
      EXPECT_EQ(r.reach, Reach::Never);
      EXPECT_EQ(r.reason, StopReason::Ancestor);
      EXPECT_FALSE(r.simulated);
    }
    EXPECT_EQ(r.reach == Reach::Reached, r.reason == StopReason::None);
    if (r.reach == Reach::Reached) EXPECT_GE(r.endDepthMm, 0);
  }
}

}  // namespace
}  // namespace endoguide
