// ~FST's tentacles as experiment tentacles draws them (Figures 1.24/1.27):
// keeping them changes no shape, there is one per segment, each starts k
// links after the last and its first k links are the shape's (p = 1), the
// closure's is the rest of the shape, and they do not depend on the thread count.
#include <gtest/gtest.h>

#include "model/anatomy/phantoms.h"
#include "model/instrument/instrument_model.h"

namespace endoguide {
namespace {

struct Case {
  Airway vessel;
  EndoscopeSpec spec = uniformShaftSpec("catheter 1.5 mm, 2.4 mm links", 2.4, 1.5, 5, 8, 4, 5);
  StartPose start;
  Case() {
    AirwayOptions ao;
    ao.sdfSpacing = 0.3;
    ao.buildSurface = false;
    vessel = bentTube({30, 2, 15, 90}, ao);
    start.worldFromStart.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
    start.worldFromStart.translation() = Eigen::Vector3d(0, 0, -0.5);
  }
  SimulationResult run(int links, int threads, bool keep, int nPrime = 8, int k = 3) const {
    ModelParams p;
    p.nPrime = nPrime, p.k = k, p.threads = threads, p.keepTentacles = keep;
    return simulate(vessel, spec, p, links * 2.4, start);
  }
};

double gap(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.translation() - b.translation()).norm() + (a.linear() - b.linear()).norm();
}

TEST(Tentacles, OnePerSegmentPiecingTheShapeAndNoEffectOnIt) {
  const Case c;
  for (int links : {5, 9, 14, 20}) {
    const SimulationResult off = c.run(links, 1, false), on = c.run(links, 1, true);
    ASSERT_FALSE(on.stuck) << links;
    EXPECT_TRUE(off.tentacles.empty());
    ASSERT_EQ(on.shapes.size(), off.shapes.size());
    for (std::size_t s = 0; s < on.shapes.size(); ++s)
      for (int i = 0; i < on.shapes[s].links(); ++i)
        EXPECT_EQ(gap(on.shapes[s].worldFromLink[i], off.shapes[s].worldFromLink[i]), 0);
    ASSERT_EQ(int(on.tentacles.size()), on.segments) << links;
    const InstrumentShape& shape = on.shapes.front();
    int pieced = 0;
    for (int h = 0; h < on.segments; ++h) {
      const InstrumentShape& t = on.tentacles[h];
      const bool closure = h + 1 == on.segments;
      ASSERT_LE(t.links(), std::max(8, links - 3 * h));
      const int keep = closure ? t.links() : 3;
      for (int j = 0; j < keep; ++j)
        EXPECT_LT(gap(t.worldFromLink[j], shape.worldFromLink[3 * h + j]), 1e-9);
      pieced += keep;
    }
    EXPECT_EQ(pieced, shape.links());
  }
}

TEST(Tentacles, SameForAnyThreadCount) {
  const Case c;
  const SimulationResult a = c.run(16, 1, true), b = c.run(16, 2, true);
  ASSERT_EQ(a.tentacles.size(), b.tentacles.size());
  for (std::size_t h = 0; h < a.tentacles.size(); ++h) {
    ASSERT_EQ(a.tentacles[h].links(), b.tentacles[h].links());
    for (int i = 0; i < a.tentacles[h].links(); ++i)
      EXPECT_EQ(gap(a.tentacles[h].worldFromLink[i], b.tentacles[h].worldFromLink[i]), 0);
  }
}

}  // namespace
}  // namespace endoguide
