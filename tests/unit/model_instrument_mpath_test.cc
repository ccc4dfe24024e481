// Experiment 1.4: the GIF-100 model inserted 900 mm into the M-shaped
// calibration path stays inside, gets there and stays planar (torsion term).
#include <gtest/gtest.h>

#include "model/anatomy/phantoms.h"
#include "model/instrument/fst_approx.h"
#include "model/instrument/geometry_filter.h"
#include "model/instrument/instrument_model.h"

namespace endoguide {
namespace {

TEST(MPath, InsideNineHundredMillimetresAndPlanar) {
  AirwayOptions o;
  o.sdfSpacing = 2.0;
  o.buildSurface = false;
  const Airway airway = mPath(o);
  const EndoscopeSpec spec = uniformShaftSpec("GIF-100, 20.45 mm links", 20.45, 9.5, 50, 8, 3);
  StartPose start;
  start.worldFromStart.linear() << 0, 1, 0,  // x = world z (bends in the plane), z = world y
      0, 0, 1,                               //
      1, 0, 0;
  start.worldFromStart.translation() = Eigen::Vector3d(0, 1, 0);
  ModelParams mp;
  mp.u = 4;  // as assets/scenarios/m-path.json
  mp.v = 1;
  mp.nPrime = 20;
  mp.k = 4;
  mp.p = 1;
  mp.pLastSegment = 7;
  mp.closureLinks = 12;  // the text's segmentation
  const SimulationResult r = simulate(airway, spec, mp, 900, start);
  ASSERT_FALSE(r.stuck);
  EXPECT_EQ(r.links, 44);
  EXPECT_EQ(r.segments, 9);  // "the first 8 of 4 links, the last of 12 links"
  ASSERT_EQ(r.shapes.size(), 7u);
  GeometryFilter g{&airway.sdf, 2.0};
  for (const InstrumentShape& s : r.shapes) {
    double length = 0;
    for (int i = 0; i < s.links(); ++i) {
      const Eigen::Isometry3d& f = s.worldFromLink[i];
      length += s.length[i];
      const double r = s.diameter[i] / 2;
      EXPECT_TRUE(i + 1 == s.links()
                      ? g.insideFlatEnd(f.translation(), f.linear(), s.length[i], r)
                      : g.insideAllSamples(f.translation(), f.linear().col(2), s.length[i], r));
      EXPECT_NEAR(f.translation().z(), 0, 1e-6);  // planar: no out-of-plane bend
      EXPECT_NEAR(f.linear().col(2).z(), 0, 1e-9);
    }
    EXPECT_NEAR(length, 900, 1e-9);
    EXPECT_NEAR(s.torsionEnergy, 0, 1e-12);
    // 900 of the path's 1050 mm: the tip is in the last leg (x = 300), heading down.
    const Eigen::Isometry3d tip = s.worldFromTip();
    EXPECT_GT(tip.translation().x(), 250);
    EXPECT_LT(tip.linear().col(2).y(), -0.5);
  }
}

// Eq. 1.9 with the closure's length: n' (7 segments for n = 44, n' = 20,
// k = 4) or Experiment 1.4's 12 (9 segments: 8 x 4 + 12).
TEST(MPath, SegmentCount) {
  EXPECT_EQ(subInstrumentCount(44, 20, 4), 7);
  EXPECT_EQ(subInstrumentCount(44, 20, 4, 20), 7);
  EXPECT_EQ(subInstrumentCount(44, 20, 4, 12), 9);
  EXPECT_EQ(subInstrumentCount(13, 6, 1), 8);  // Figure 1.8: sub-instruments (a)-(h)
}

}  // namespace
}  // namespace endoguide
