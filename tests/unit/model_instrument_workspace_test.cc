// The candidate set P (Section 1.5.2, Experiment 2.5): "last_segment" keeps
// p = 1 through the segments and the p best closures, so every candidate
// shares the segments before the closure; "beam" keeps p partial
// instruments per segment. Both return p distinct shapes, lowest energy
// first, and the best shape of last_segment is the p = 1 shape.
#include <gtest/gtest.h>

#include "model/anatomy/phantoms.h"
#include "model/instrument/instrument_model.h"

namespace endoguide {
namespace {

TEST(Workspace, LastSegmentSharesThePrefixBeamDoesNot) {
  AirwayOptions o;
  o.sdfSpacing = 1.0;
  o.buildSurface = false;
  const Airway a = bentTube({}, o);
  const EndoscopeSpec spec = readEndoscopeSpec(std::string(ENDOGUIDE_SOURCE_DIR) +
                                               "/assets/endoscopes/thin-bronchoscope-5mm.json");
  const StartPose start = defaultStartPose(a);
  ModelParams mp;
  mp.nPrime = 5;
  mp.k = 2;
  mp.p = 20;
  const double depth = 200;
  const SimulationResult last = simulate(a, spec, mp, depth, start);
  mp.workspace = Workspace::Beam;
  const SimulationResult beam = simulate(a, spec, mp, depth, start);
  mp.p = 1;
  const SimulationResult one = simulate(a, spec, mp, depth, start);
  ASSERT_EQ(last.shapes.size(), 20u);
  ASSERT_EQ(beam.shapes.size(), 20u);
  ASSERT_EQ(last.segments, beam.segments);
  const int prefix = mp.k * (last.segments - 1);
  auto samePrefix = [&](const InstrumentShape& x, const InstrumentShape& y) {
    for (int i = 0; i < prefix; ++i)
      if (!x.worldFromLink[i].isApprox(y.worldFromLink[i], 1e-12)) return false;
    return true;
  };
  bool beamDiffers = false;
  for (const InstrumentShape& s : last.shapes) EXPECT_TRUE(samePrefix(s, last.shapes.front()));
  for (const InstrumentShape& s : beam.shapes)
    beamDiffers = beamDiffers || !samePrefix(s, beam.shapes.front());
  EXPECT_TRUE(beamDiffers);
  for (const SimulationResult* r : {&last, &beam})
    for (std::size_t i = 1; i < r->shapes.size(); ++i)
      EXPECT_LE(r->shapes[i - 1].energy, r->shapes[i].energy);
  // p = 1 is the same chain either way: last_segment's best shape.
  EXPECT_NEAR(last.shapes.front().energy, one.shapes.front().energy, 1e-12);
}

}  // namespace
}  // namespace endoguide
