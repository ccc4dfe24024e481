// The geometry filter's per-thread memo (FstProblem::memo, fst.cc): a search
// under a memo id finds what it finds without one, bit for bit (the same
// leaves, energies, paths and recursive calls), with the memo empty, warm
// from the same windows, holding another id's answers, or those of thicker
// or longer links from the same frames.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <string>
#include <vector>

#include "model/anatomy/phantoms.h"
#include "model/instrument/bounding_tube.h"
#include "model/instrument/fst.h"
#include "model/instrument/instrument_model.h"
#include "model/instrument/model_params.h"

namespace endoguide {
namespace {

struct Found {
  long calls = 0;
  bool exceeded = false;
  std::vector<double> energy;
  std::vector<JointChoice> paths;
};

Found search(const FstProblem& pr, const ChainFrame& start) {
  FstSearch s;
  s.run(pr, start);
  Found f;
  f.calls = s.calls();
  f.exceeded = s.exceeded();
  for (int i = 0; i < s.found(); ++i) {
    f.energy.push_back(s.energy(i));
    f.paths.insert(f.paths.end(), s.path(i), s.path(i) + pr.count);
  }
  return f;
}

void expectSame(const Found& a, const Found& b, const std::string& what) {
  EXPECT_EQ(a.calls, b.calls) << what;
  EXPECT_EQ(a.exceeded, b.exceeded) << what;
  ASSERT_EQ(a.energy.size(), b.energy.size()) << what;
  EXPECT_EQ(std::memcmp(a.energy.data(), b.energy.data(), sizeof(double) * a.energy.size()), 0)
      << what;
  EXPECT_EQ(a.paths, b.paths) << what;
}

// Windows of 6 links (and of 1) along the GIF-100's best shape at 300 mm in the lung
// phantom (near the walls: many filter calls fail), the last ones with the
// flat-ended distal link; two rings of the joint, p = 3, with and without
// the tube.
TEST(FilterMemo, SameSearchWithAndWithoutTheMemo) {
  AirwayOptions o;
  o.sdfSpacing = 1.5;
  o.buildSurface = false;
  const Airway lung = lungPhantom(o);
  const EndoscopeSpec spec = readEndoscopeSpec(std::string(ENDOGUIDE_SOURCE_DIR) +
                                               "/assets/endoscopes/olympus-gif-100.json");
  const BoundingTube tube(routeToBranch(lung.centerline, lung.centerline.indexOfId(736)), 3.0);
  const StartPose start = defaultStartPose(lung);
  ModelParams mp;
  mp.nPrime = 6;
  mp.k = 2;
  const double depth = 300;
  const SimulationResult r = simulate(lung, spec, mp, depth, start, &tube);
  ASSERT_FALSE(r.stuck);
  const InstrumentShape& shape = r.shapes.front();
  const LinkLayout L = layoutForDepth(spec, depth);
  ASSERT_EQ(shape.links(), L.links());
  const EffectiveJoint joint = effectiveJoint(spec, mp);
  const JointTable shaft = makeJointTable(joint.u, joint.v, joint.thetaDeg * M_PI / 180);
  FstJoints joints;
  joints.table[0] = joints.table[1] = &shaft;
  joints.choices[0] = shaft.ringChoices(1);  // trees of the (u, v)-approximation
  joints.choices[1] = shaft.ringChoices(std::min(2, joint.v));
  LinkLayout thin = L, shorter = L;
  for (double& radius : thin.radius) radius *= 0.8;
  for (double& length : shorter.length) length *= 0.6;
  FstProblem pr;
  pr.layout = &L;
  pr.joints = &joints;
  pr.geometry.sdf = &lung.sdf;
  pr.geometry.spacing = defaultSampleSpacing(L.radius.back(), lung.sdf.spacing);
  pr.selectivity = 3;
  pr.budget = 2'000'000;
  const std::uint64_t id = newFilterMemoId(), other = newFilterMemoId();
  EXPECT_NE(id, 0u);
  EXPECT_NE(id, other);
  int windows = 0, leaves = 0;
  for (const int count : {6, 1})  // one link alone: its key from the same frame each time
    for (const BoundingTube* t : {static_cast<const BoundingTube*>(nullptr), &tube}) {
      pr.count = count;
      pr.tube = t;
      for (int first = 0; first + pr.count <= L.links(); ++first) {
        for (int window : {first, L.links() - pr.count}) {  // and the distal window again
          pr.first = window;
          pr.tubeAtLastTop = t && window + pr.count == L.links();
          ChainFrame f;  // the shape's frame before link `window`
          if (window == 0) {
            f.rotation = start.worldFromStart.linear();
            f.top = start.worldFromStart.translation();
          } else {
            f.rotation = shape.worldFromLink[window - 1].linear();
            f.top = shape.worldFromLink[window].translation();
          }
          const std::string what = std::string(t ? "tube" : "no tube") + ", " +
                                   std::to_string(count) + " links from " + std::to_string(window);
          pr.layout = &L;
          pr.memo = 0;
          const Found without = search(pr, f);
          pr.memo = id;
          expectSame(without, search(pr, f), what + ", memo");
          expectSame(without, search(pr, f), what + ", memo warm");
          pr.memo = other;
          expectSame(without, search(pr, f), what + ", another id");
          // Thinner or shorter links from the same frames under the same id: the
          // same bases and axes, another radius or length (both in the key).
          for (const LinkLayout* variant : {&thin, &shorter}) {
            pr.layout = variant;
            pr.memo = 0;
            const Found alone = search(pr, f);
            pr.memo = id;
            expectSame(alone, search(pr, f), what + (variant == &thin ? ", thinner" : ", shorter"));
          }
          ++windows;
          leaves += int(without.energy.size());
        }
      }
    }
  EXPECT_GT(windows, 20) << L.links();
  EXPECT_GT(leaves, 20);
}

}  // namespace
}  // namespace endoguide
