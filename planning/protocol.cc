#include "planning/protocol.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>

#include "model/base/error.h"
#include "model/base/parallel_tasks.h"
#include "model/ct/ct_io.h"
#include "model/instrument/tip_alignment.h"
#include "model/scenario/instrument_scenario.h"
#include "planning/execution_error.h"
#include "planning/needle_grid.h"
#include "planning/needle_scans.h"
#include "planning/protocol_views.h"
#include "planning/registration.h"
#include "planning/render_worker.h"
#include "planning/scans.h"
#include "planning/vessel_clearance.h"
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

// The first sleeves' frames of the candidate shapes (the needle's start, Eq. 1.24).
std::vector<Eigen::Isometry3d> sleeve1Frames(const std::vector<InstrumentShape>& workspace) {
  std::vector<Eigen::Isometry3d> frames;
  for (const InstrumentShape& s : workspace)
    frames.push_back(s.worldFromLink[s.firstLink(LinkPart::Sleeve1)]);
  return frames;
}

// The protocol's needles for the chosen cells, in that order: Algorithm 2.1's
// probabilities (viewpoints newly covered) and those under the execution error.
void fillNeedles(const CoverageProblem& pr, const std::vector<int>& cells,
                 const NeedlesUnderError& err, Protocol& p) {
  const int P = pr.viewpoints;
  std::vector<char> taken(P, 0);
  double cumulative = 0;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    ProtocolNeedle n;
    n.index = int(i) + 1;
    const Eigen::Vector3d c = pr.center(cells[i]);
    // The cell's centre, alpha wrapped into (-180, 180] (cells near the
    // seam can be centred beyond it).
    n.alphaDeg = std::remainder(c.x(), 360.0), n.betaDeg = c.y(), n.dMm = c.z();
    if (n.alphaDeg <= -180) n.alphaDeg += 360;
    n.wheelDeg = wheelAngleForTip(p.spec, n.betaDeg);
    // The newly covered viewpoint of lowest energy (shapes are sorted) for its tip view;
    // any covered one if none is new (objective "expected" can pick such a cell).
    n.representative = -1;
    int anyCovered = -1;
    const std::uint64_t* set = pr.set(cells[i]);
    for (int v = 0; v < P; ++v)
      if (set[v / 64] >> (v % 64) & 1) {
        if (anyCovered < 0) anyCovered = v;
        if (taken[v]) continue;
        if (n.representative < 0) n.representative = v;
        ++n.viewpoints, taken[v] = 1;
      }
    if (n.representative < 0) n.representative = anyCovered;
    n.probability = double(n.viewpoints) / P;
    cumulative += n.probability;
    n.cumulative = cumulative;
    n.probabilityWithError = err.probability[i];
    n.cumulativeWithError = err.cumulative[i];
    n.aloneWithError = err.alone[i];
    p.needles.push_back(n);
  }
}

// Each needle's least vessel clearance over the scans in its cell (its planned tracks).
void vesselClearances(const CoverageProblem& pr, const std::vector<int>& cells, Protocol& p) {
  std::vector<double> least(cells.size(), std::numeric_limits<double>::infinity());
  for (std::size_t r = 0; r < p.scans.rows(); ++r) {
    const Eigen::Vector3i i =
        pr.grid.nearest({p.scans.alphaDeg[r], p.scans.betaDeg[r], p.scans.dMm[r]});
    for (std::size_t n = 0; n < cells.size(); ++n)
      if (i == pr.index[cells[n]]) least[n] = std::min(least[n], double(p.scanClearanceMm[r]));
  }
  for (std::size_t n = 0; n < cells.size(); ++n)
    if (std::isfinite(least[n])) p.needles[n].vesselClearanceMm = least[n];
}

// Lines 10-25 of Algorithm 2.1 (or the expected coverage under the execution error) and the
// comparisons.
void chooseNeedles(const CoverageProblem& pr, const TipGeometry& tip, Protocol& p,
                   Stopwatch& watch) {
  const int P = pr.viewpoints;
  const int goal = int(std::ceil(p.settings.coverage * P - 1e-9));
  const CoverageSolution greedy = greedyUntil(pr, p.settings.k, goal);
  watch.lap("kcp_greedy");
  p.coverable = coverableViewpoints(pr);
  const std::vector<Eigen::Isometry3d> frames = sleeve1Frames(p.workspace);
  ExecutionGeometry geometry;
  geometry.tip = &tip;
  geometry.worldFromSleeve1 = &frames;
  geometry.spec = &p.spec;
  geometry.alphaZeroDeg = p.rollZeroDeg;
  geometry.alphaWindowCenterDeg = p.alphaWindowDeg;
  const ExecutionError& error = p.settings.executionError;
  std::vector<int> cells = greedy.cells;
  if (p.settings.expectedObjective) {
    const NeedlesUnderError g = needlesUnderError(pr, greedy.cells, error, geometry);
    for (int c : greedy.cells) p.greedyNeedles.push_back(pr.center(c));
    p.greedyNominal = double(greedy.covered) / P;
    p.greedyWithError = g.cumulative.empty() ? 0 : g.cumulative.back();
    cells = expectedKCoverage(pr, p.settings.k, p.settings.coverage, error, geometry);
    watch.lap("expected_coverage");
    // Both judged again on draws neither was chosen on (the next seed): the expected
    // objective's own samples flatter it.
    ExecutionError fresh = error;
    fresh.seed = error.seed + 1;
    const NeedlesUnderError gf = needlesUnderError(pr, greedy.cells, fresh, geometry);
    const NeedlesUnderError ef = needlesUnderError(pr, cells, fresh, geometry);
    p.greedyWithErrorFresh = gf.cumulative.empty() ? 0 : gf.cumulative.back();
    p.expectedWithErrorFresh = ef.cumulative.empty() ? 0 : ef.cumulative.back();
  }
  const NeedlesUnderError err = needlesUnderError(pr, cells, error, geometry);
  p.errorSamples = err.samples;
  fillNeedles(pr, cells, err, p);
  if (!p.phases.empty()) {
    std::vector<int> offsets, counts;
    for (const ProtocolPhase& ph : p.phases)
      offsets.push_back(ph.offset), counts.push_back(ph.candidates);
    const PhaseProbabilities pp = phaseProbabilities(pr, cells, offsets, counts);
    for (std::size_t i = 0; i < p.needles.size(); ++i)
      p.needles[i].phaseProbability = pp.probability[i],
      p.needles[i].phaseCumulative = pp.cumulative[i];
    // The tip view and site are drawn in the CT's anatomy: a candidate of the CT's state the
    // needle covers, if any (else its own state's, seen in the CT's airway).
    for (std::size_t i = 0; i < p.needles.size(); ++i)
      if (p.needles[i].representative >= p.phases[0].candidates) {
        const std::uint64_t* set = pr.set(cells[i]);
        for (int v = 0; v < p.phases[0].candidates; ++v)
          if (set[v / 64] >> (v % 64) & 1) {
            p.needles[i].representative = v;
            break;
          }
      }
    // What planning on the CT's state alone would have given in each state.
    const CtOnlyNeedles alone =
        ctOnlyNeedles(p.scans, offsets, counts, p.settings.cell, p.settings.k, p.settings.coverage);
    p.ctOnlyNeedles = alone.needles;
    for (std::size_t j = 0; j < p.phases.size(); ++j)
      p.phases[j].ctOnlyCoverage = alone.coverage[j];
  }
  if (p.vesselsChecked) vesselClearances(pr, cells, p);
  watch.lap("execution_error");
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

// What the stages share: the scenario and what it names.
struct Inputs {
  Scenario scenario;
  RenderSettings render;
  Airway airway;
  InstrumentScenario instrument;
  std::optional<CtVolume> ct;  // the CT anatomy's volume, for its vessels (nullopt: not a CT)
  std::optional<BreathingSettings> breathing;  // "anatomy.breathing" (nullopt: none)
};

// Stage 0: the scenario, the anatomy, the scope; what every target's block shares.
// The model's threads as the scenario gives them (checked with the rest of "model" later; 0 if
// absent or not an integer), known before the anatomy is loaded.
int scenarioThreads(const Scenario& scenario) {
  const nlohmann::json& j = scenario.json;
  if (j.is_object() && j.contains("model") && j["model"].is_object() &&
      j["model"].contains("threads") && j["model"]["threads"].is_number_integer())
    return j["model"]["threads"].get<int>();
  return 0;
}

// `beforeAnatomy` is called once the scenario and its render settings are read.
template <class Hook>
Inputs readInputs(const std::string& path, const PlanOptions& options, Protocol& p,
                  const Hook& beforeAnatomy) {
  Inputs in{readScenario(path), {}, {}, {}, std::nullopt, std::nullopt};
  p.scenarioPath = path;
  p.name = in.scenario.fields().string("name", std::filesystem::path(path).stem().string());
  p.primarySide = readPrimarySide(in.scenario);
  p.settings = readNeedleSettings(in.scenario.fields());  // the targets' default
  in.render = readRenderSettings(in.scenario);
  in.breathing = readBreathing(in.scenario);  // before the anatomy: its errors are quick
  beforeAnatomy(in.scenario, in.render);
  in.airway = loadScenarioAnatomy(in.scenario);
  p.anatomySource = in.airway.source;
  p.proximalExtensionMm = in.airway.proximal.lengthMm;
  p.proximalNote = in.airway.proximalNote;
  in.instrument = readInstrumentScenario(in.scenario, in.airway);
  p.spec = in.instrument.spec;
  tipGeometry(in.instrument.spec);  // InputError now for a scope without a bendable tip
  p.patient = options.patient, p.author = options.author;
  p.ct = scenarioCtMetadata(in.scenario);
  if (const std::string ct = scenarioCtPath(in.scenario); !ct.empty()) in.ct = readCtVolume(ct);
  p.labels = labelAirway(in.airway.centerline);
  const nlohmann::json& j = in.scenario.json;
  if (!(j.contains("model") && j["model"].contains("p")))
    in.instrument.params.p = options.defaultWorkspace;
  p.params = in.instrument.params;
  return in;
}

// One target: its points, biopsy site, needle settings, station and metrics.
void readTarget(const Inputs& in, const TargetEntry& e, const PlanOptions& options, Protocol& p) {
  p.fileIndex = e.fileIndex;
  p.targetName = e.name;
  p.target = readTargetInput(in.scenario, e.holder);
  p.settings = readNeedleSettings(e.holder, p.settings);
  overrideNeedles(p.settings, options.k, options.coverage);
  p.targetPoints = targetPoints(p.target, in.scenario, in.airway);
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  for (const auto& t : p.targetPoints) center += t / double(p.targetPoints.size());
  p.site = readBiopsySite(e.holder, in.airway, center);
  if (p.site.branch >= 0 && !p.labels.branches[p.site.branch].within.empty())
    p.site.description =
        "in the " + p.labels.branches[p.site.branch].within + ": " + p.site.description;
  p.station = lymphStation(in.airway.centerline, in.airway.landmarks, p.labels, center);
  p.targetMetrics = targetMetrics(p.targetPoints);
  p.carinaDistanceMm = (center - in.airway.landmarks.carina).norm();
}

void takeRegistration(const CarinaRegistration& reg, Protocol& p) {
  p.carinaTouchDepthMm = reg.touch.depthMm;
  p.rotationSiteDepthMm = reg.rotationSiteDepthMm;
  p.rollZeroDeg = reg.rollZeroDeg;
  if (reg.geometric) p.rollGeometricDeg = reg.geometric->rollDeg;
  if (reg.image) p.rollImageDeg = reg.image->rollDeg;
  p.rightBronchusImageSide = reg.rightBronchusImageSide;
  p.mainBronchiNamedBy = reg.mainBronchiNamedBy;
  p.mainBronchusIds = reg.mainBronchusIds;
  p.carinaContact = reg.touch.contact;
  p.carinaFaceToWallMm = reg.touch.faceToWallMm;
  p.carinaTouchBy = reg.touch.stuck ? "stuck" : reg.touch.passed ? "passed" : "contact";
}

// Stage 2: rb and l = |rb - rl| (Eq. 3.1) along the route to the site.
BoundingTube insertToSite(const Inputs& in, Protocol& p) {
  const BoundingTube tube =
      in.instrument.tube ? *in.instrument.tube
                         : BoundingTube(in.airway.centerline,
                                        routeToPoint(in.airway.centerline, p.site.point), 3.0);
  findBiopsyDepth(in.airway, in.instrument, tube, p);
  p.insertionDepthMm = std::abs(p.biopsyDepthMm - p.carinaTouchDepthMm);
  p.distal = p.biopsyDepthMm >= p.rotationSiteDepthMm;
  return tube;
}

// The scans S^T(p) from every candidate's first sleeve (Eq. 2.12).
Scans scanShapes(const Airway& airway, const TipGeometry& tip,
                 const std::vector<InstrumentShape>& shapes,
                 const std::vector<Eigen::Vector3d>& targetPoints, const Protocol& p) {
  std::vector<Eigen::Isometry3d> frames;
  std::vector<Eigen::Vector3d>
      passive;  // sleeve 2's axis in sleeve 1's frame: f_coll's swing start
  for (const InstrumentShape& s : shapes) {
    frames.push_back(s.worldFromLink[s.firstLink(LinkPart::Sleeve1)]);
    passive.push_back(frames.back().linear().transpose() *
                      s.worldFromLink[s.firstLink(LinkPart::Sleeve2)].linear().col(2));
  }
  ScanOptions so;
  so.model = p.settings.tipModel;
  so.wallMarginMm = p.settings.wallMarginMm;
  so.alphaZeroDeg = p.rollZeroDeg;
  return scanTargets(tip, frames, targetPoints, &airway.sdf, so, passive);
}

// Stage 4: the scans of P (InfeasibleError if there are none).
void scanWorkspace(const Inputs& in, const TipGeometry& tip, Protocol& p) {
  if (p.phases.empty()) p.scans = scanShapes(in.airway, tip, p.workspace, p.targetPoints, p);
  if (p.scans.rows() == 0)
    throw InfeasibleError("no needle reaches the target from any of the " +
                          std::to_string(p.workspace.size()) + " candidate positions at " +
                          mm(p.biopsyDepthMm) + " (tip model " +
                          (p.settings.tipModel == TipModel::Free ? "free" : "collision") +
                          "): the target is out of the needle's reach from this biopsy site");
}

// Stages 3-4 with breathing: each phase's candidates at rb and their scans of the target
// moved with the tissue; P is their union, each phase's share its weight.
void breathingWorkspace(const BreathingAnatomies& anatomies, const InstrumentScenario& along,
                        const TipGeometry& tip, Protocol& p, Stopwatch& watch) {
  std::vector<PhaseWorkspace> ws =
      phaseWorkspaces(anatomies, along, p.site.point, p.targetPoints, p.biopsyDepthMm);
  watch.lap("workspace");
  std::vector<int> sizes;
  std::vector<double> weights;
  for (int j = 0; j < anatomies.size(); ++j)
    sizes.push_back(int(ws[j].shapes.size())), weights.push_back(anatomies.phases()[j].weight);
  const std::vector<int> shares = phaseShares(sizes, weights);
  std::vector<Scans> scans(ws.size());
  int offset = 0;
  for (int j = 0; j < anatomies.size(); ++j) {
    ProtocolPhase ph;
    ph.phase = anatomies.phases()[j];
    ph.fitted = sizes[j];
    ph.candidates = shares[j];
    ph.offset = offset;
    ph.targetShift = ws[j].targetShift;
    ph.targetShiftMm = ws[j].targetShiftMm;
    ph.siteShiftMm = ws[j].siteShiftMm;
    ph.tipToSiteMm = (ws[j].shapes.front().worldFromTip().translation() - ws[j].site).norm();
    ws[j].shapes.resize(std::size_t(shares[j]));
    scans[j] = scanShapes(anatomies.airway(j), tip, ws[j].shapes, ws[j].targetPoints, p);
    p.workspace.insert(p.workspace.end(), ws[j].shapes.begin(), ws[j].shapes.end());
    offset += shares[j];
    p.phases.push_back(ph);
  }
  p.scans = unionScans(scans, shares);
}

// Scans whose needle track passes within the margin of a vessel of the contrast CT are
// left out before k-coverage (a non-contrast CT, or no CT: nothing checked, said so).
void excludeVesselScans(const Inputs& in, const TipGeometry& tip, Protocol& p) {
  p.alphaWindowDeg = alphaWindowCenter(p.scans);
  if (!in.ct) {
    p.vesselNote = "the anatomy is not a CT: vessels not checked";
    return;
  }
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& t : p.targetPoints) center += t / double(p.targetPoints.size());
  const VesselMap map = mapVessels(*in.ct, center);
  p.vesselNote = map.note;
  if (!map.contrast) return;
  // With breathing, the vessels near the target move with it (as one body, like the target):
  // each state's tracks are taken back by its target's move onto the CT's vessels.
  std::vector<Eigen::Isometry3d> frames = sleeve1Frames(p.workspace);
  for (const ProtocolPhase& ph : p.phases)
    for (int v = ph.offset; v < ph.offset + ph.candidates; ++v)
      frames[std::size_t(v)].pretranslate(-ph.targetShift);
  const VesselCheck check =
      checkVessels(map, *in.ct, tip, frames, p.scans, p.rollZeroDeg, p.settings.vesselMarginMm);
  p.vesselsChecked = true;
  p.vesselScansBefore = int(p.scans.rows());
  p.vesselScansRejected = check.rejected;
  p.vesselNoGo = noGoSectors(check);
  for (std::size_t r = 0; r < p.scans.rows(); ++r)
    if (check.clearanceMm[r] >= check.marginMm) p.scanClearanceMm.push_back(check.clearanceMm[r]);
  p.scans = scansClearOfVessels(p.scans, check);
  if (p.scans.rows() == 0)
    throw InfeasibleError("every needle track to the target from the biopsy site passes within " +
                          mm(p.settings.vesselMarginMm) + " of a vessel (" + map.note + ")");
}

// Each needle's puncture, in clinical words, from its representative shape.
void describeNeedleSites(const Inputs& in, const TipGeometry& tip, Protocol& p) {
  for (const ProtocolNeedle& n : p.needles) {
    const InstrumentShape& shape = p.workspace[n.representative];
    const Eigen::Isometry3d f = shape.worldFromLink[shape.firstLink(LinkPart::Sleeve1)];
    p.needleSites.push_back(needleSite(in.airway, p.labels, tip, f,
                                       {n.alphaDeg + p.rollZeroDeg, n.betaDeg, n.dMm},
                                       p.rollZeroDeg, p.targetPoints, p.station, p.site.branch));
  }
}

// The renderer and the airway as drawn: made, used and destroyed on the render worker.
struct Drawing {
  std::optional<Renderer> renderer;
  std::optional<RenderAirway> airway;
  CarinaRegistration registration;                        // as drawn: the view, the image roll
  std::vector<std::pair<std::string, double>> timingsMs;  // the worker's stages
};

// The protocol's pictures, drawn on the render worker as soon as the planner knows what they
// show (the route's after the biopsy depth, the overview after the workspace, the needles' after
// the needles), beside the planner's next stages. A job reads only the copies held here, the
// inputs and the drawing (both outlive every job), so it may still run after planTarget threw.
struct PendingViews {
  std::optional<Lesion> lesion;
  AirwayLabels labels;
  std::vector<ProtocolView> route, needles;
  std::optional<ProtocolView> overview;
};

// Posts `draw(views)` on the worker, timed as `name` among the worker's stages; skipped if the
// renderer or the airway's drawing copy could not be made (worker.wait() reports why).
template <class Draw>
void postViews(RenderWorker& worker, Drawing& drawing, const std::shared_ptr<PendingViews>& views,
               const char* name, Draw draw) {
  worker.post([&drawing, views, name, draw] {
    if (!drawing.renderer || !drawing.airway) return;
    const auto t0 = Clock::now();
    draw(*views);
    drawing.timingsMs.emplace_back(
        name, std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  });
}

// Stages 2-6 for one target, after the registration: `reg` as far as the planner needs it (the
// registration's pictures are drawn on `worker` into `drawing`, and so are this target's).
template <class Stage>
void planTarget(const Inputs& in, const BreathingAnatomies* anatomies,
                const CarinaRegistration& reg, const TipGeometry& tip, Drawing& drawing,
                RenderWorker& worker, const PlanOptions& options, const Stage& stage, Protocol& p) {
  Stopwatch watch(p);
  const auto views = std::make_shared<PendingViews>();
  views->lesion = targetLesion(p.targetPoints);
  views->labels = p.labels;
  stage(2, "insertion to the biopsy site");
  InstrumentScenario along = in.instrument;
  along.tube = insertToSite(in, p);
  p.route = routeSteps(
      in.airway.centerline, p.labels, along.tube->route(),
      tipCamera(reg.rotationSiteShape, tipFovDeg(in.render, p.spec), 0).rolled(p.rollZeroDeg));
  watch.lap("biopsy_depth");
  if (options.render)
    postViews(worker, drawing, views, "render_route",
              [&in, &drawing, route = p.route](PendingViews& v) {
                v.route = routeViews(in.airway, *drawing.airway, in.render, *drawing.renderer,
                                     v.labels, route, v.lesion);
              });
  watch.lap("route_views_post");  // inline: drawing them

  stage(3, "workspace");
  p.breathing = in.breathing;
  if (anatomies) {
    breathingWorkspace(*anatomies, along, tip, p, watch);
  } else {
    p.workspace = shapesAtDepth(in.airway, along, p.biopsyDepthMm).shapes;
    watch.lap("workspace");
  }
  if (options.render && !p.workspace.empty())  // none: the scans' InfeasibleError follows
    postViews(worker, drawing, views, "render_overview",
              [&in, &drawing, workspace = p.workspace, depth = p.biopsyDepthMm](PendingViews& v) {
                v.overview = overviewView(in.airway, *drawing.airway, in.render, *drawing.renderer,
                                          v.labels, workspace, v.lesion, depth);
              });
  watch.lap("overview_post");  // inline: drawing it

  stage(4, "scans");
  scanWorkspace(in, tip, p);
  watch.lap("scans");
  excludeVesselScans(in, tip, p);
  watch.lap("vessels");

  stage(5, "needles");
  const CoverageProblem problem = buildCoverage(p.scans, p.settings.cell);
  p.cells = problem.cells();
  watch.lap("binning");
  chooseNeedles(problem, tip, p, watch);
  describeNeedleSites(in, tip, p);
  writeInstructions(p);
  watch.lap("needle_sites");

  stage(6, "views");
  if (options.render) {
    std::vector<InstrumentShape> shapes;
    for (const ProtocolNeedle& n : p.needles) shapes.push_back(p.workspace[n.representative]);
    postViews(worker, drawing, views, "render_needles",
              [&in, &drawing, tip, needles = p.needles, shapes = std::move(shapes),
               roll = p.rollZeroDeg, fov = tipFovDeg(in.render, p.spec)](PendingViews& v) {
                v.needles =
                    needleViews(in.airway, *drawing.airway, tip, in.render, *drawing.renderer,
                                v.labels, needles, shapes, roll, fov, v.lesion);
              });
    watch.lap("needle_views_post");  // inline: drawing them
    // Meanwhile scans.csv's text.
    p.scansCsvText = scansCsv(p.scans);
    watch.lap("scans_csv");
  }
  worker.wait();  // the renderer, the registration's pictures and this target's (or their errors)
  if (options.render) {
    p.views.push_back(carinaView(drawing.registration, p));
    p.views.push_back(std::move(*views->overview));
    for (ProtocolView& v : views->needles) p.views.push_back(std::move(v));
    p.routeViews = std::move(views->route);
  }
  if (drawing.registration.image) p.rollImageDeg = drawing.registration.image->rollDeg;
  watch.lap("views_wait");
}

}  // namespace

std::vector<Protocol> planProtocols(const std::string& path, const PlanOptions& options,
                                    const ProtocolProgress& progress) {
  constexpr int kStages = 7;
  auto stage = [&](int i, const std::string& what) {
    if (progress) progress(i, kStages, what);
  };
  Protocol shared;
  Stopwatch watch(shared);
  const auto start = Clock::now();
  stage(0, "anatomy");
  // Every picture is drawn on the render worker, beside the planner (with one thread, inline in
  // the same order): the renderer while the anatomy loads, the airway's drawing copy while the
  // touch is searched, the registration's views while the planner inserts to the site, then the
  // protocol's views. Declared in this order so that the inputs outlive every job.
  std::optional<Inputs> inputs;
  Drawing drawing;
  const auto lapOnWorker = [&drawing](const char* name, Clock::time_point t0) {
    drawing.timingsMs.emplace_back(
        name, std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  };
  std::optional<RenderWorker> worker;
  struct Release {  // GL objects go on the thread they were made on, before `drawing` goes
    Drawing& d;
    std::optional<RenderWorker>& w;
    ~Release() {
      if (!w) return;
      try {
        w->post([this] {
           d.renderer.reset();
           d.airway.reset();
         }).wait();
      } catch (...) {
      }
    }
  } release{drawing, worker};
  std::shared_future<void> renderer;  // jobs take the futures they wait for by value
  inputs.emplace(readInputs(
      path, options, shared, [&](const Scenario& scenario, const RenderSettings& render) {
        worker.emplace(options.renderWorker && workerCount(scenarioThreads(scenario)) > 1);
        renderer = worker->post([&drawing, &lapOnWorker, render] {
          const auto t0 = Clock::now();
          drawing.renderer.emplace(render.width, render.height);
          lapOnWorker("renderer", t0);
        });
      }));
  const Inputs& in = *inputs;
  const std::vector<TargetEntry> entries = targetEntries(in.scenario);
  if (entries.size() > 1 && in.instrument.tube)
    in.scenario.fields().fail("route",
                              "not allowed with 'targets' (each target's route runs to "
                              "its biopsy site)");
  std::vector<Protocol> targets(entries.size(), shared);
  std::vector<TargetOrderKey> keys;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    readTarget(in, entries[i], options, targets[i]);
    keys.push_back({targets[i].station.station, targets[i].carinaDistanceMm});
  }
  const std::vector<TargetOrder> orders = targetOrders(keys, shared.primarySide);
  const std::vector<int> order = stagingOrder(keys, shared.primarySide);
  const TipGeometry tip = tipGeometry(in.instrument.spec);
  watch.lap("anatomy");
  std::optional<BreathingAnatomies> anatomies;  // the phases' anatomies, shared by the targets
  if (in.breathing) {
    anatomies.emplace(in.airway, *in.breathing);
    watch.lap("breathing_anatomies");
  }

  stage(1, "carina registration");  // once for all targets
  const std::shared_future<void> setup = worker->post([&, renderer] {
    renderer.get();  // its error, if the renderer could not be made
    const auto t0 = Clock::now();
    drawing.airway.emplace(in.airway);
    drawing.airway->gpu();
    lapOnWorker("render_setup", t0);
  });
  CarinaRegistration reg = registerCarinaGeometry(in.airway, in.instrument, in.render,
                                                  in.render.width, in.render.height, path);
  watch.lap("registration");
  drawing.registration = reg;
  const std::shared_future<void> carina = worker->post([&, setup] {
    setup.get();  // its error, if the renderer could not be made
    const auto t0 = Clock::now();
    drawCarinaRegistration(in.airway, *drawing.airway, in.render, *drawing.renderer,
                           drawing.registration);
    lapOnWorker("carina_view", t0);
  });
  if (!reg.geometric) {  // rotation zero from the picture
    carina.get();
    reg = drawing.registration;
  }
  watch.lap("carina_view_wait");  // inline: drawing them

  std::vector<Protocol> plans;
  for (std::size_t i = 0; i < order.size(); ++i) {
    Protocol p = std::move(targets[order[i]]);
    p.order = orders[order[i]];
    p.targetIndex = int(i) + 1, p.targetCount = int(order.size());
    if (i > 0) p.previousMoveMm = plans.back().biopsyDepthMm - plans.back().rotationSiteDepthMm;
    takeRegistration(reg, p);
    try {
      planTarget(in, anatomies ? &*anatomies : nullptr, reg, tip, drawing, *worker, options, stage,
                 p);
    } catch (const InfeasibleError& e) {
      if (order.size() == 1) throw;
      throw InfeasibleError(p.targetName + " (" + p.target.field + "): " + e.what());
    }
    plans.push_back(std::move(p));
  }
  // The shared stages' times go with the first block, then the worker's (beside the others:
  // the planner's stages and its waits add up to "total", which covers all).
  plans.front().timingsMs.insert(plans.front().timingsMs.begin(), shared.timingsMs.begin(),
                                 shared.timingsMs.end());
  worker->wait();
  plans.front().timingsMs.insert(plans.front().timingsMs.end(), drawing.timingsMs.begin(),
                                 drawing.timingsMs.end());
  plans.front().timingsMs.emplace_back(
      "total", std::chrono::duration<double, std::milli>(Clock::now() - start).count());
  return plans;
}

}  // namespace endoguide
