#include "planning/protocol.h"

#include <chrono>
#include <cmath>
#include <sstream>

#include "model/base/error.h"
#include "model/instrument/tip_alignment.h"
#include "model/scenario/instrument_scenario.h"
#include "planning/needle_grid.h"
#include "planning/needle_scans.h"
#include "planning/protocol_views.h"
#include "planning/registration.h"
#include "render/instrument_view.h"
#include "render/renderer.h"

namespace endoguide {

namespace {

using Clock = std::chrono::steady_clock;

class Stopwatch {
 public:
  explicit Stopwatch(Protocol& p) : p_(p), t_(Clock::now()) {}
  void lap(const std::string& name) {
    const auto now = Clock::now();
    p_.timingsMs.emplace_back(name, std::chrono::duration<double, std::milli>(now - t_).count());
    t_ = now;
  }

 private:
  Protocol& p_;
  Clock::time_point t_;
};

std::string mm(double v) {
  std::ostringstream s;
  s.precision(1);
  s << std::fixed << v << " mm";
  return s.str();
}

int partIndex(const InstrumentShape& s, LinkPart part) {
  for (int i = 0; i < s.links(); ++i)
    if (s.part[i] == part) return i;
  throw std::logic_error("shape without a first or second sleeve");
}

// rb (Eq. 3.1): the depth at which the tip comes nearest to b, inserting
// along the route in 1 mm steps. InfeasibleError if the scope gets stuck
// first or never comes within reach of b.
void findBiopsyDepth(const Airway& airway, const InstrumentScenario& instrument,
                     const BoundingTube& tube, Protocol& p) {
  ModelParams best = instrument.params;
  best.p = 1;
  best.pLastSegment = 0;
  const double routeLen = tube.route().length();
  const double from = std::ceil(std::max(instrument.spec.minimumDepth(), routeLen - 60));
  const double to = std::min(instrument.spec.shaftLength, std::max(from + 1, routeLen + 40));
  InsertionResult ins =
      simulateInsertion(airway, instrument.spec, best, from, to, 1.0, instrument.start, &tube);
  if (ins.lastReachableMm < 0 &&
      from > instrument.spec.minimumDepth() + 1)  // stuck before `from`: where?
    ins =
        simulateInsertion(airway, instrument.spec, best, std::ceil(instrument.spec.minimumDepth()),
                          from, 1.0, instrument.start, &tube);
  double bestDist = 1e300, bestDepth = -1;
  for (const InsertionStep& s : ins.steps) {
    if (s.result.shapes.empty()) continue;
    const double d = (s.result.shapes.front().worldFromTip().translation() - p.site.point).norm();
    if (d < bestDist) bestDist = d, bestDepth = s.depthMm;
  }
  // Within reach: the tip within the lumen's radius there (at least 5 mm) of b.
  const Route& r = tube.route();
  const double reach = std::max(5.0, r.radii.empty() ? 5.0 : r.radii.back());
  if (bestDepth < 0 || bestDist > reach || ins.steps.back().depthMm < from) {
    std::ostringstream why;
    why << "the " << instrument.spec.name << " cannot reach the biopsy site " << p.site.description
        << " (" << mm(routeLen) << " along the route): ";
    if (ins.stuck) {
      why << "it gets stuck at " << mm(ins.stuckAtMm);
      if (ins.lastReachableMm >= 0)
        why << " (last reachable depth " << mm(ins.lastReachableMm) << ")";
      if (bestDepth >= 0) why << ", the tip no closer than " << mm(bestDist) << " to the site";
    } else if (bestDepth < 0) {
      why << "no shape fits between " << mm(from) << " and " << mm(to);
    } else {
      why << "its tip comes no closer than " << mm(bestDist) << " (at " << mm(bestDepth) << ")";
    }
    throw InfeasibleError(why.str());
  }
  p.biopsyDepthMm = bestDepth;
  p.tipToSiteMm = bestDist;
}

// Lines 10-25 of Algorithm 2.1 and the comparisons.
void chooseNeedles(const CoverageProblem& pr, Protocol& p, Stopwatch& watch) {
  const int P = pr.viewpoints;
  const int goal = int(std::ceil(p.settings.coverage * P - 1e-9));
  const CoverageSolution greedy = greedyUntil(pr, p.settings.k, goal);
  watch.lap("kcp_greedy");
  p.coverable = coverableViewpoints(pr);
  std::vector<char> taken(P, 0);
  double cumulative = 0;
  for (std::size_t i = 0; i < greedy.cells.size(); ++i) {
    ProtocolNeedle n;
    n.index = int(i) + 1;
    const Eigen::Vector3d c = pr.center(greedy.cells[i]);
    n.alphaDeg = c.x(), n.betaDeg = c.y(), n.dMm = c.z();
    n.wheelDeg = wheelAngleForTip(p.spec, n.betaDeg);
    n.viewpoints = greedy.gained[i];
    n.probability = double(greedy.gained[i]) / P;
    cumulative += n.probability;
    n.cumulative = cumulative;
    n.representative = -1;
    const std::uint64_t* set = pr.set(greedy.cells[i]);
    for (int v = 0; v < P; ++v)  // the covered viewpoint of lowest energy (shapes are sorted)
      if (!taken[v] && (set[v / 64] >> (v % 64) & 1)) {
        if (n.representative < 0) n.representative = v;
        taken[v] = 1;
      }
    p.needles.push_back(n);
  }
  p.exactK = std::max(1, int(greedy.cells.size()));
  p.greedyCovered = greedy.covered;
  const CoverageSolution exact = exactKCoverage(pr, p.exactK);
  p.exactCovered = exact.covered;
  p.exactOptimal = exact.optimal;
  watch.lap("kcp_exact");
  if (goal <= p.coverable) {
    const CoverageSolution cover = minimumSetCover(pr, goal);
    p.setCoverNeedles = int(cover.cells.size());
    p.setCoverCovered = cover.covered;
    p.setCoverOptimal = cover.optimal;
  }
  watch.lap("set_cover");
}

}  // namespace

Protocol planProtocol(const std::string& path, const PlanOptions& options,
                      const ProtocolProgress& progress) {
  constexpr int kStages = 7;
  auto stage = [&](int i, const std::string& what) {
    if (progress) progress(i, kStages, what);
  };
  Protocol p;
  Stopwatch watch(p);
  const auto start = Clock::now();
  stage(0, "anatomy");
  const Scenario scenario = readScenario(path);
  p.scenarioPath = path;
  p.name = scenario.fields().string("name", std::filesystem::path(path).stem().string());
  p.target = readTargetInput(scenario);
  p.settings = readNeedleSettings(scenario);
  overrideNeedles(p.settings, options.k, options.coverage);
  const RenderSettings render = readRenderSettings(scenario);
  const Airway airway = loadScenarioAnatomy(scenario);
  p.anatomySource = airway.source;
  if (!airway.landmarks.hasCarina)
    throw inputError(
        path, 0,
        "field 'anatomy': has no main carina to register the bronchoscope to (Section 3.2.3)");
  InstrumentScenario instrument = readInstrumentScenario(scenario, airway);
  p.spec = instrument.spec;
  const TipGeometry tip = tipGeometry(instrument.spec);
  p.targetPoints = targetPoints(p.target, scenario, airway);
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  for (const auto& t : p.targetPoints) center += t / double(p.targetPoints.size());
  p.site = readBiopsySite(scenario, airway, center);
  const bool hasP = scenario.json.contains("model") && scenario.json["model"].contains("p");
  if (!hasP) instrument.params.p = options.defaultWorkspace;
  watch.lap("anatomy");

  stage(1, "carina registration");
  std::optional<Renderer> renderer;
  renderer.emplace(render.width, render.height);
  const RenderAirway renderAirway(airway);
  const CarinaRegistration reg =
      registerCarina(airway, renderAirway, instrument, render, *renderer);
  p.carinaTouchDepthMm = reg.touch.depthMm;
  p.rotationSiteDepthMm = reg.rotationSiteDepthMm;
  p.rollZeroDeg = reg.rollZeroDeg;
  p.rollGeometricDeg = reg.rollGeometricDeg;
  p.rollImageDeg = reg.rollImageDeg;
  watch.lap("registration");

  stage(2, "insertion to the biopsy site");
  const BoundingTube tube = instrument.tube
                                ? *instrument.tube
                                : BoundingTube(routeToPoint(airway.centerline, p.site.point), 3.0);
  findBiopsyDepth(airway, instrument, tube, p);
  p.insertionDepthMm = std::abs(p.biopsyDepthMm - p.carinaTouchDepthMm);
  p.distal = p.biopsyDepthMm >= p.rotationSiteDepthMm;
  watch.lap("biopsy_depth");

  stage(3, "workspace");
  InstrumentScenario along = instrument;
  along.tube = tube;
  p.workspace = shapesAtDepth(airway, along, p.biopsyDepthMm).shapes;
  watch.lap("workspace");

  stage(4, "scans");
  std::vector<Eigen::Isometry3d> frames;
  std::vector<Eigen::Vector3d>
      passive;  // sleeve 2's axis in sleeve 1's frame: where f_coll's swing starts
  for (const InstrumentShape& s : p.workspace) {
    frames.push_back(s.worldFromLink[partIndex(s, LinkPart::Sleeve1)]);
    passive.push_back(frames.back().linear().transpose() *
                      s.worldFromLink[partIndex(s, LinkPart::Sleeve2)].linear().col(2));
  }
  ScanOptions so;
  so.model = p.settings.tipModel;
  so.wallMarginMm = p.settings.wallMarginMm;
  so.alphaZeroDeg = p.rollZeroDeg;
  p.scans = scanTargets(tip, frames, p.targetPoints, &airway.sdf, so, passive);
  if (p.scans.rows() == 0)
    throw InfeasibleError("no needle reaches the target from any of the " +
                          std::to_string(frames.size()) + " candidate positions at " +
                          mm(p.biopsyDepthMm) + " (tip model " +
                          (so.model == TipModel::Free ? "free" : "collision") +
                          "): the target is out of the needle's reach from this biopsy site");
  watch.lap("scans");

  stage(5, "needles");
  const CoverageProblem problem = buildCoverage(p.scans, p.settings.cell);
  p.cells = problem.cells();
  watch.lap("binning");
  chooseNeedles(problem, p, watch);
  writeInstructions(p);

  stage(6, "views");
  if (options.render) renderProtocolViews(airway, renderAirway, tip, render, *renderer, reg, p);
  watch.lap("render");
  p.timingsMs.emplace_back("total",
                           std::chrono::duration<double, std::milli>(Clock::now() - start).count());
  return p;
}

}  // namespace endoguide
