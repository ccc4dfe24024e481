// The instrument model: joint table, energies, exact FST against brute force,
// ~FST against FST, filters, selectivity, threads, budget.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <functional>
#include <random>

#include "model/anatomy/phantoms.h"
#include "model/base/error.h"
#include "model/instrument/energy.h"
#include "model/instrument/geometry_filter.h"
#include "model/instrument/instrument_model.h"
#include "model/instrument/joint_table.h"
#include "model/instrument/link_layout.h"

namespace endoguide {
namespace {

constexpr double kDeg = M_PI / 180;

AirwayOptions coarse(double spacing = 1.0) {
  AirwayOptions o;
  o.sdfSpacing = spacing;
  o.buildSurface = false;
  return o;
}

const Airway& bent() {
  static const Airway a = bentTube({100, 10, 60, 90}, coarse());
  return a;
}
const Airway& straight() {
  static const Airway a = straightTube({250, 10, 60, 90}, coarse());
  return a;
}

// A catheter-like instrument: links of `link` mm, no bending section.
EndoscopeSpec tinySpec(double link, double diameter, double loop, int u, int v, double beta = 0.5) {
  nlohmann::json j = {{"name", "test catheter"},
                      {"shaft",
                       {{"length_mm", 1000},
                        {"diameter_mm", diameter},
                        {"link_length_mm", link},
                        {"min_loop_radius_mm", loop}}},
                      {"material", {{"alpha", 1.0}, {"beta", beta}}},
                      {"joint", {{"u", u}, {"v", v}}}};
  return endoscopeSpecFromJson(j, "test.json");
}

StartPose startAt(const Eigen::Vector3d& p, const Eigen::Vector3d& z, const Eigen::Vector3d& x) {
  StartPose s;
  s.worldFromStart.linear().col(0) = x.normalized();
  s.worldFromStart.linear().col(2) = z.normalized();
  s.worldFromStart.linear().col(1) = z.normalized().cross(x.normalized());
  s.worldFromStart.translation() = p;
  return s;
}
StartPose tubeStart() {
  return startAt({0, 0, -1}, {0, 0, -1}, {1, 0, 0});
}

std::vector<Eigen::Vector3d> directions(const InstrumentShape& s) {
  std::vector<Eigen::Vector3d> d;
  for (const auto& f : s.worldFromLink) d.push_back(f.linear().col(2));
  return d;
}

TEST(JointTable, RotationsAndCurvature) {
  const JointTable t = makeJointTable(8, 3, 5 * kDeg);
  ASSERT_EQ(t.size(), 25);
  for (int c = 0; c < t.size(); ++c) {
    const Eigen::Matrix3d& R = t.rotation[c];
    EXPECT_NEAR((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 0, 1e-12);
    // The link's z turns by j theta, about an axis in the xy-plane.
    const double angle = std::acos(std::clamp(R(2, 2), -1.0, 1.0));
    EXPECT_NEAR(angle, t.increment[c] * 5 * kDeg, 1e-9);
    EXPECT_NEAR(t.kappa2[c], std::pow(2 * std::tan(angle / 2), 2), 1e-12);
    if (c > 0) EXPECT_GE(t.kappa2[c], t.kappa2[c - 1]);
  }
  EXPECT_EQ(t.ringChoices(2).size(), 9u);
}

TEST(Energy, PlanarArcByHand) {
  // A planar arc: every joint bends by 10 degrees in the same plane.
  std::vector<Eigen::Vector3d> d;
  for (int i = 1; i <= 6; ++i) d.emplace_back(std::sin(i * 10 * kDeg), 0, std::cos(i * 10 * kDeg));
  const ShapeEnergy e = shapeEnergy({0, 0, 1}, d, 2.0, 3.0);
  EXPECT_NEAR(e.bending, 2.0 * 6 * std::pow(2 * std::tan(5 * kDeg), 2), 1e-12);
  EXPECT_NEAR(e.torsion, 0, 1e-12);  // planar: no torsion
  // An S-curve in one plane: still no torsion.
  std::vector<Eigen::Vector3d> s{{std::sin(10 * kDeg), 0, std::cos(10 * kDeg)}, {0, 0, 1}};
  EXPECT_NEAR(shapeEnergy({0, 0, 1}, s, 1, 1).torsion, 0, 1e-12);
}

TEST(Energy, OutOfPlaneBendCostsTorsion) {
  // Bend in the xz-plane, then in the yz-plane: tau = |b0 . n1|.
  const Eigen::Vector3d z0(0, 0, 1);
  const Eigen::Vector3d z1 = Eigen::AngleAxisd(10 * kDeg, Eigen::Vector3d::UnitY()) * z0;
  const Eigen::Vector3d z2 = Eigen::AngleAxisd(-10 * kDeg, Eigen::Vector3d::UnitX()) * z1;
  const Eigen::Vector3d b0 = z0.cross(z1).normalized(), n1 = (z2 - z1).normalized();
  const ShapeEnergy e = shapeEnergy(z0, {z1, z2}, 1.0, 0.5);
  EXPECT_NEAR(e.torsion, 0.5 * std::pow(b0.dot(n1), 2), 1e-12);
  EXPECT_GT(e.torsion, 0.1);
  // Across a straight link the binormal carries over.
  EXPECT_NEAR(
      shapeEnergy(z0, {z1, z1, Eigen::AngleAxisd(-10 * kDeg, Eigen::Vector3d::UnitX()) * z1}, 1,
                  0.5)
          .torsion,
      e.torsion, 1e-12);
}

TEST(GeometryFilter, SkippingEqualsAllSamples) {
  const Airway& a = bent();
  GeometryFilter g{&a.sdf, 0.5};
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1, 1);
  int inside = 0;
  for (int i = 0; i < 3000; ++i) {
    const Eigen::Vector3d base(6 * U(rng), 6 * U(rng), -100 + 100 * U(rng));
    Eigen::Vector3d z(0.4 * U(rng), 0.4 * U(rng), -1);
    z.normalize();
    const double len = 5 + 20 * (U(rng) + 1), r = 1 + 3 * (U(rng) + 1);
    const bool in = g.inside(base, z, len, r);
    EXPECT_EQ(in, g.insideAllSamples(base, z, len, r)) << base.transpose() << " " << len;
    inside += in;
  }
  EXPECT_GT(inside, 100);
  EXPECT_LT(inside, 2900);
}

TEST(LinkLayout, DepthToLinks) {
  const EndoscopeSpec gif = readEndoscopeSpec(std::string(ENDOGUIDE_SOURCE_DIR) +
                                              "/assets/endoscopes/olympus-gif-100.json");
  const LinkLayout a = layoutForDepth(gif, 380);
  EXPECT_EQ(a.links(), 14);  // Table 1.3: 10 shaft + 4 bending-section links
  double sum = 0;
  for (double l : a.length) sum += l;
  EXPECT_NEAR(sum, 380, 1e-9);
  EXPECT_EQ(a.part.back(), LinkPart::Sleeve2);
  EXPECT_DOUBLE_EQ(a.radius.back(), 5.5);
  EXPECT_DOUBLE_EQ(a.radius.front(), 4.75);
  // A deeper insertion keeps the fixed shaft links.
  const LinkLayout b = layoutForDepth(gif, 381);
  for (int i = 0; i < a.fixedLinks; ++i) EXPECT_EQ(a.length[i], b.length[i]);
  EXPECT_THROW(layoutForDepth(gif, 1001), InputError);
  EXPECT_THROW(layoutForDepth(gif, 95), InputError);
}

// Brute force: every joint sequence, the geometry filter, energies from
// the shape, the p lowest.
std::vector<double> bruteForce(const Airway& a, const EndoscopeSpec& spec, int n, int p,
                               const StartPose& start, double spacing) {
  const JointTable t = makeJointTable(spec.jointU, spec.jointV, spec.jointThetaDeg() * kDeg);
  GeometryFilter g{&a.sdf, spacing};
  const double l = spec.shaftLinkLength, r = spec.shaftDiameter / 2;
  std::vector<double> energies;
  std::vector<Eigen::Vector3d> dirs(n);
  std::function<void(int, const Eigen::Matrix3d&, const Eigen::Vector3d&)> rec =
      [&](int i, const Eigen::Matrix3d& R, const Eigen::Vector3d& base) {
        if (i == n) {
          energies.push_back(
              shapeEnergy(start.worldFromStart.linear().col(2), dirs, spec.alpha, spec.beta)
                  .total());
          return;
        }
        for (int c = 0; c < t.size(); ++c) {
          const Eigen::Matrix3d R2 = R * t.rotation[c];
          if (!g.insideAllSamples(base, R2.col(2), l, r)) continue;
          dirs[i] = R2.col(2);
          rec(i + 1, R2, base + l * R2.col(2));
        }
      };
  rec(0, start.worldFromStart.linear(), start.worldFromStart.translation());
  std::sort(energies.begin(), energies.end());
  if (int(energies.size()) > p) energies.resize(p);
  return energies;
}

TEST(Fst, ExactEqualsBruteForce) {
  for (int u : {4, 6}) {
    const EndoscopeSpec spec = tinySpec(12, 6, 30, u, 2);
    for (int n : {3, 4}) {
      ModelParams mp;
      mp.method = ModelMethod::Exact;
      mp.p = 5;
      mp.sampleSpacingMm = 1.0;
      const StartPose s = startAt({0, 0, -70}, {0, 0, -1}, {1, 0, 0});
      const SimulationResult r = simulate(bent(), spec, mp, n * 12.0, s);
      const std::vector<double> brute = bruteForce(bent(), spec, n, 5, s, 1.0);
      ASSERT_EQ(r.shapes.size(), brute.size()) << "u " << u << " n " << n;
      for (std::size_t i = 0; i < brute.size(); ++i)
        EXPECT_NEAR(r.shapes[i].energy, brute[i], 1e-9) << "u " << u << " n " << n << " i " << i;
    }
  }
}

TEST(Fst, ApproxWithFullLengthTentacleEqualsExact) {
  const EndoscopeSpec spec = tinySpec(12, 6, 30, 8, 3);
  const StartPose s = startAt({0, 0, -95}, {0, 0, -1}, {1, 0, 0});  // into the bend
  ModelParams exact;
  exact.method = ModelMethod::Exact;
  exact.p = 3;
  for (bool uv : {false, true}) {
    ModelParams approx = exact;
    approx.method = ModelMethod::Approx;
    approx.nPrime = 5;
    approx.k = 2;
    approx.uvApprox = uv;
    if (uv) approx.v = exact.v = 1;  // with v = 1 the (u, v)-approximation is exact
    const SimulationResult a = simulate(bent(), spec, approx, 60, s);
    const SimulationResult e = simulate(bent(), spec, exact, 60, s);
    ASSERT_EQ(e.shapes.size(), 3u);
    EXPECT_GT(e.recursiveCalls, 20);
    EXPECT_GT(e.shapes[0].energy, 0);
    ASSERT_EQ(a.shapes.size(), e.shapes.size());
    for (std::size_t i = 0; i < a.shapes.size(); ++i) {
      EXPECT_NEAR(a.shapes[i].energy, e.shapes[i].energy, 1e-12);
      for (int j = 0; j < a.shapes[i].links(); ++j)
        EXPECT_TRUE(a.shapes[i].worldFromLink[j].isApprox(e.shapes[i].worldFromLink[j], 1e-12));
    }
  }
}

void expectInside(const Airway& a, const SimulationResult& r, double spacing) {
  GeometryFilter g{&a.sdf, spacing};
  for (const InstrumentShape& s : r.shapes)
    for (int i = 0; i < s.links(); ++i)
      EXPECT_TRUE(g.insideAllSamples(s.worldFromLink[i].translation(),
                                     s.worldFromLink[i].linear().col(2), s.length[i],
                                     s.diameter[i] / 2))
          << "link " << i;
}

TEST(Fst, ShapesSortedDistinctInsideAndConnected) {
  const EndoscopeSpec spec = tinySpec(15, 6, 40, 8, 3);
  ModelParams mp;
  mp.p = 20;
  mp.nPrime = 5;
  mp.k = 2;
  mp.sampleSpacingMm = 1.0;
  const SimulationResult r = simulate(bent(), spec, mp, 240, tubeStart());
  ASSERT_EQ(r.shapes.size(), 20u);
  expectInside(bent(), r, 1.0);
  for (std::size_t i = 0; i < r.shapes.size(); ++i) {
    const InstrumentShape& s = r.shapes[i];
    if (i > 0) EXPECT_LE(r.shapes[i - 1].energy, s.energy);
    EXPECT_NEAR(s.energy, s.bendingEnergy + s.torsionEnergy, 1e-12);
    const ShapeEnergy e = shapeEnergy({0, 0, -1}, directions(s), spec.alpha, spec.beta, 1e-6);
    EXPECT_NEAR(e.total(), s.energy, 1e-6);
    EXPECT_GE(s.minClearance, 0);
    for (int j = 0; j + 1 < s.links(); ++j)  // each link starts at its predecessor's top
      EXPECT_NEAR((s.worldFromLink[j] * Eigen::Vector3d(0, 0, s.length[j]) -
                   s.worldFromLink[j + 1].translation())
                      .norm(),
                  0, 1e-9);
    for (std::size_t k = 0; k < i; ++k) {
      double d = 0;
      for (int j = 0; j < s.links(); ++j)
        d = std::max(
            d,
            (s.worldFromLink[j].translation() - r.shapes[k].worldFromLink[j].translation()).norm());
      d = std::max(
          d, (s.worldFromTip().translation() - r.shapes[k].worldFromTip().translation()).norm());
      EXPECT_GT(d, 1e-6) << "shapes " << i << " and " << k << " coincide";
    }
  }
}

TEST(Fst, ThreadCountDoesNotChangeTheResult) {
  const EndoscopeSpec spec = tinySpec(15, 6, 40, 8, 4);
  ModelParams mp;
  mp.p = 4;
  mp.pLastSegment = 9;
  SimulationResult ref;
  for (int threads : {1, 2, 3, 7}) {
    mp.threads = threads;
    const SimulationResult r = simulate(bent(), spec, mp, 230, tubeStart());
    if (threads == 1) {
      ref = r;
      ASSERT_EQ(r.shapes.size(), 9u);
      continue;
    }
    EXPECT_EQ(r.recursiveCalls, ref.recursiveCalls);
    ASSERT_EQ(r.shapes.size(), ref.shapes.size());
    for (std::size_t i = 0; i < r.shapes.size(); ++i) {
      EXPECT_EQ(r.shapes[i].energy, ref.shapes[i].energy);
      for (int j = 0; j < r.shapes[i].links(); ++j)
        EXPECT_TRUE(r.shapes[i].worldFromLink[j].matrix() ==
                    ref.shapes[i].worldFromLink[j].matrix());
    }
  }
}

TEST(Fst, BudgetThrowsInfeasible) {
  const EndoscopeSpec spec = tinySpec(15, 6, 40, 8, 3);
  ModelParams mp;
  mp.method = ModelMethod::Exact;
  mp.maxRecursiveCalls = 1000;
  try {
    simulate(bent(), spec, mp, 200, tubeStart());
    FAIL() << "no throw";
  } catch (const InfeasibleError& e) {
    EXPECT_NE(std::string(e.what()).find("max_recursive_calls"), std::string::npos);
  }
  mp.method = ModelMethod::Approx;
  mp.maxRecursiveCalls = 50;
  EXPECT_THROW(simulate(straight(), spec, mp, 240, tubeStart()), InfeasibleError);
}

TEST(Fst, BadInputIsInputError) {
  const EndoscopeSpec spec = tinySpec(15, 6, 40, 8, 3);
  ModelParams mp;
  EXPECT_THROW(simulate(straight(), spec, mp, 1200, tubeStart()), InputError);
  mp.p = 0;
  EXPECT_THROW(simulate(straight(), spec, mp, 100, tubeStart()), InputError);
  mp.p = 1;
  EXPECT_THROW(simulate(straight(), spec, mp, 100, startAt({50, 0, -50}, {0, 0, -1}, {1, 0, 0})),
               InputError);
}

TEST(Fst, TooThickIsStuck) {
  const EndoscopeSpec spec = tinySpec(15, 21, 40, 8, 3);  // wider than the 20 mm tube
  const SimulationResult r = simulate(straight(), spec, ModelParams{}, 100, tubeStart());
  EXPECT_TRUE(r.stuck);
  EXPECT_TRUE(r.shapes.empty());
}

TEST(Insertion, ContinuousEqualsFreshAndStopsWhenStuck) {
  const EndoscopeSpec spec = tinySpec(15, 6, 40, 8, 3);
  ModelParams mp;
  const InsertionResult ins = simulateInsertion(bent(), spec, mp, 100, 160, 5, tubeStart());
  ASSERT_EQ(ins.steps.size(), 13u);
  EXPECT_FALSE(ins.stuck);
  EXPECT_DOUBLE_EQ(ins.lastReachableMm, 160);
  long fresh = 0;
  for (const InsertionStep& s : ins.steps) {
    const SimulationResult r = simulate(bent(), spec, mp, s.depthMm, tubeStart());
    fresh += r.recursiveCalls;
    ASSERT_EQ(r.shapes.size(), s.result.shapes.size());
    EXPECT_NEAR(r.shapes[0].energy, s.result.shapes[0].energy, 1e-12) << s.depthMm;
    EXPECT_TRUE(r.shapes[0].worldFromTip().isApprox(s.result.shapes[0].worldFromTip(), 1e-12));
  }
  EXPECT_LT(ins.recursiveCalls, fresh);  // reuse saved work
  // The bent tube is 100 + 94 + 100 mm long (+ its 10 mm round cap): the insertion gets stuck.
  const InsertionResult deep = simulateInsertion(bent(), spec, mp, 200, 400, 10, tubeStart());
  EXPECT_TRUE(deep.stuck);
  EXPECT_GT(deep.lastReachableMm, 250);
  EXPECT_LT(deep.lastReachableMm, 310);
  EXPECT_DOUBLE_EQ(deep.stuckAtMm, deep.steps.back().depthMm);
}

}  // namespace
}  // namespace endoguide
