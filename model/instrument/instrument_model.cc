#include "model/instrument/instrument_model.h"

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <memory>
#include <mutex>
#include <sstream>

#include "model/base/error.h"
#include "model/base/parallel_tasks.h"
#include "model/instrument/fst_approx.h"

namespace endoguide {

namespace {

constexpr double kDeg = M_PI / 180;
using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Everything one simulation needs, built once per depth (tables per run).
struct Prepared {
  LinkLayout layout;
  JointTable shaft, bending;
  FstSetup setup;
  ChainFrame start;
};

// Joint tables (Def. 1.4.4-1.4.6): shaft joints v increments of theta with
// v theta = f~(l, r) unless given; bending-section joints the same theta,
// as many increments as f~(l_b, r) (passive) or activeJointRangeDeg allow.
void makeTables(const EndoscopeSpec& spec, const ModelParams& p, Prepared& out) {
  const EffectiveJoint joint = effectiveJoint(spec, p);
  const int u = joint.u, v = joint.v;
  const double thetaDeg = joint.thetaDeg;
  out.shaft = makeJointTable(u, v, thetaDeg * kDeg);
  int vb = v;  // passive, Section 1.4.2: the same maneuverability as the shaft
  if (spec.hasBendingSection &&
      (p.activeBending || p.bendingJoints == BendingJoints::Flexibility)) {
    const double rangeDeg =
        p.activeBending ? spec.activeJointRangeDeg
                        : 2 * std::asin(spec.bendingLinkLength() / (2 * spec.minLoopRadius)) / kDeg;
    vb = std::clamp(int(std::lround(rangeDeg / thetaDeg)), 1, 64);
    if (p.activeBending) vb = std::max(vb, v);
  }
  out.bending = makeJointTable(u, vb, thetaDeg * kDeg);
}

void makeJoints(const Prepared& in, const ModelParams& p, FstSetup& s) {
  s.full.table[0] = &in.shaft;
  s.full.table[1] = &in.bending;
  s.full.choices[0] = in.shaft.allChoices();
  s.full.choices[1] = in.bending.allChoices();
  s.trees.clear();
  if (p.method == ModelMethod::Exact || !p.uvApprox) {
    s.trees.push_back(s.full);
    return;
  }
  // Alg. 1.1: tree j bends shaft joints by 0 or j theta; bending-section
  // joints by 0 or min(j, v_b) theta passively, by any of theirs when active.
  for (int j = 1; j <= in.shaft.v; ++j) {
    FstJoints t;
    t.table[0] = &in.shaft;
    t.table[1] = &in.bending;
    t.choices[0] = in.shaft.ringChoices(j);
    t.choices[1] = p.activeBending ? in.bending.allChoices()
                                   : in.bending.ringChoices(std::min(j, in.bending.v));
    s.trees.push_back(std::move(t));
  }
}

void checkStart(const Airway& airway, const StartPose& start) {
  const Eigen::Matrix3d R = start.worldFromStart.linear();
  if (!((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-6 && R.determinant() > 0))
    throw InputError("field 'start': the start frame is not a rotation");
  if (!(airway.sdf.value(start.worldFromStart.translation()) < 0))
    throw InputError("field 'start.position_mm': the start lies outside the lumen");
}

// `layout` (if given): layoutForDepth(spec, depth), moved from.
void prepare(const Airway& airway, const EndoscopeSpec& spec, const ModelParams& p, double depth,
             const StartPose& start, const BoundingTube* tube, Prepared& out, bool tablesReady,
             LinkLayout* layout = nullptr) {
  checkModelParams(p, spec);
  checkStart(airway, start);
  out.layout = layout ? std::move(*layout) : layoutForDepth(spec, depth, "depth_mm");
  if (!tablesReady) {
    makeTables(spec, p, out);
    makeJoints(out, p, out.setup);
  }
  double minRadius = INFINITY;
  for (double r : out.layout.radius) minRadius = std::min(minRadius, r);
  const double spacing = p.sampleSpacingMm > 0
                             ? p.sampleSpacingMm
                             : defaultSampleSpacing(minRadius, airway.sdf.spacing);
  // The geometry filter's memo keys hold each link's own inputs (base, axes,
  // length, radius): one id serves every depth with the same SDF and spacing.
  if (!tablesReady || out.setup.geometry.sdf != &airway.sdf ||
      !(out.setup.geometry.spacing == spacing))
    out.setup.memo = newFilterMemoId();
  out.setup.layout = &out.layout;
  out.setup.geometry.sdf = &airway.sdf;
  out.setup.geometry.spacing = spacing;
  out.setup.tube = tube;
  out.setup.alpha = spec.alpha;
  out.setup.beta = spec.beta;
  out.setup.threads = p.threads;
  out.setup.bendBound = p.bendBound;
  out.start.rotation = start.worldFromStart.linear();
  out.start.top = start.worldFromStart.translation();
}

// The chain of `path` (every link from the start); only links from `first`
// on go into the shape (a tentacle), the energies over all of them.
InstrumentShape shapeOf(const Prepared& pr, const std::vector<JointChoice>& path, int first = 0) {
  InstrumentShape shape;
  const LinkLayout& L = pr.layout;
  ChainFrame f = pr.start;
  TorsionState torsion;
  FstProblem replay;
  replay.layout = &L;
  replay.joints = &pr.setup.full;
  replay.alpha = pr.setup.alpha;
  replay.beta = pr.setup.beta;
  shape.minClearance = INFINITY;
  for (int i = 0; i < int(path.size()) && i < L.links(); ++i) {
    const JointChoice c = path[i];
    const JointTable& t = *pr.setup.full.table[L.table[i]];
    const Eigen::Vector3d z0 = f.rotation.col(2);
    const ChainFrame g = attachLink(f, replay, i, c);
    if (i >= first) {
      Eigen::Isometry3d worldFromLink = Eigen::Isometry3d::Identity();
      worldFromLink.linear() = g.rotation;
      worldFromLink.translation() = f.top;
      shape.worldFromLink.push_back(worldFromLink);
      shape.length.push_back(L.length[i]);
      shape.diameter.push_back(2 * L.radius[i]);
      shape.part.push_back(L.part[i]);
    }
    shape.bendingEnergy += pr.setup.alpha * t.kappa2[c];
    shape.torsionEnergy += pr.setup.beta * torsionSquared(z0, g.rotation.col(2), c != 0, torsion);
    const GeometryFilter& geo = pr.setup.geometry;
    const bool tip = i + 1 == L.links();
    const double body = tip ? std::max(0.0, L.length[i] - L.radius[i]) : L.length[i];
    double clearance =
        body > 0 ? geo.clearance(f.top, g.rotation.col(2), body, L.radius[i]) : INFINITY;
    // The end zone's clearance matters only below the rest of the shape's.
    if (tip)
      clearance = geo.endZoneClearance(f.top, g.rotation, body, L.length[i], L.radius[i], nullptr,
                                       false, false, std::min(shape.minClearance, clearance));
    shape.minClearance = std::min(shape.minClearance, clearance);
    f = g;
  }
  shape.energy = shape.bendingEnergy + shape.torsionEnergy;
  return shape;
}

SimulationResult simulatePrepared(const Prepared& pr, const ModelParams& p, ApproxCache* cache) {
  const auto t0 = Clock::now();
  SimulationResult r;
  r.depthMm = pr.layout.depth;
  r.links = pr.layout.links();
  const int pLast = closureSelectivity(p);
  const FstOutcome o = p.method == ModelMethod::Exact
                           ? runExactFst(pr.setup, pr.start, pLast, p.maxRecursiveCalls)
                           : runApproxFst(pr.setup, pr.start, p.nPrime, p.k, segmentSelectivity(p),
                                          pLast, p.maxRecursiveCalls, cache, p.closureLinks);
  r.recursiveCalls = o.calls;
  r.segments = o.segments;
  for (const BeamState& s : o.shapes) r.shapes.push_back(shapeOf(pr, s.path));
  if (p.keepTentacles)
    for (std::size_t h = 0; h < o.tentaclePaths.size(); ++h)
      r.tentacles.push_back(shapeOf(pr, o.tentaclePaths[h], o.tentacleFirst[h]));
  r.stuck = r.shapes.empty();
  r.elapsedMs = msSince(t0);
  return r;
}

}  // namespace

StartPose defaultStartPose(const Airway& airway) {
  const Landmarks& lm = airway.landmarks;
  const Eigen::Vector3d z = lm.tracheaAxis.normalized();
  Eigen::Vector3d x = -Eigen::Vector3d::UnitY();  // anterior in LPS
  x -= z * z.dot(x);
  if (x.norm() < 0.1) {  // the trachea runs antero-posteriorly: toward the head instead
    x = Eigen::Vector3d::UnitZ() - z * z.z();
  }
  x.normalize();
  StartPose s;
  s.worldFromStart.linear().col(0) = x;
  s.worldFromStart.linear().col(1) = z.cross(x);
  s.worldFromStart.linear().col(2) = z;
  s.worldFromStart.translation() = lm.entry;
  return s;
}

SimulationResult simulate(const Airway& airway, const EndoscopeSpec& spec,
                          const ModelParams& params, double depthMm, const StartPose& start,
                          const BoundingTube* tube) {
  const auto t0 = Clock::now();
  Prepared pr;
  prepare(airway, spec, params, depthMm, start, tube, pr, false);
  SimulationResult r = simulatePrepared(pr, params, nullptr);
  r.elapsedMs = msSince(t0);
  return r;
}

InsertionResult simulateInsertion(const Airway& airway, const EndoscopeSpec& spec,
                                  const ModelParams& params, double fromMm, double toMm,
                                  double stepMm, const StartPose& start, const BoundingTube* tube,
                                  const InsertionProgress& progress) {
  const auto t0 = Clock::now();
  if (!(stepMm > 0 && std::isfinite(stepMm))) throw InputError("field 'step_mm': must be > 0");
  if (!(toMm >= fromMm)) throw InputError("field 'to_mm': must be >= from_mm");
  const int steps = int(std::floor((toMm - fromMm) / stepMm + 1e-9)) + 1;
  // Check both ends before any work.
  layoutForDepth(spec, fromMm, "from_mm");
  layoutForDepth(spec, fromMm + (steps - 1) * stepMm, "to_mm");
  auto depthOf = [&](int i) { return fromMm + i * stepMm; };
  // A depth's result depends only on the cache it starts from, and runApproxFst
  // changes the cache only at a depth whose cacheable segment count differs
  // from the cached one (cacheableSegments): such a depth `extends` it. Depth i
  // starts from the cache after the last extending depth before it (needs[i],
  // -1: the empty cache), as in a loop over the depths in order; depths
  // between two extending ones are independent, so up to `threads` workers take
  // depths in order, each waiting only for the extending depth it needs (taken
  // before it, so running). The steps are kept in order up to the first stuck
  // or failed depth: the same results, calls and errors on any thread count.
  std::vector<LinkLayout> layouts(steps);  // each moved into its depth's Prepared
  std::vector<int> needs(steps, -1);
  std::vector<char> extends(steps, 0);
  int cached = 0, lastExtending = -1;
  for (int i = 0; i < steps; ++i) {
    layouts[i] = layoutForDepth(spec, depthOf(i), "depth_mm");
    if (params.method == ModelMethod::Exact) continue;
    needs[i] = lastExtending;
    const int count = cacheableSegments(layouts[i], params.nPrime, params.k, params.closureLinks);
    if (count != cached) extends[i] = 1, lastExtending = i, cached = count;
  }
  std::vector<InsertionStep> done(steps);
  std::vector<std::exception_ptr> failed(steps);
  std::vector<char> finished(steps, 0);
  std::vector<std::shared_ptr<const ApproxCache>> caches(steps);  // after extending depth i
  std::exception_ptr progressError;  // what a progress call threw: the loop's error
  std::mutex mutex;
  std::condition_variable changed;
  int next = 0, stop = steps, reported = 0;  // no depth >= stop is taken
  const int workers = std::max(1, std::min(workerCount(params.threads), steps));
  auto worker = [&](int, int) {
    Prepared pr;
    bool tablesReady = false;
    // This worker's cache: the one after extending depth `mine` (-1: empty,
    // -2: unknown), used in place while the next depth needs that one.
    ApproxCache cache;
    int mine = -1;
    for (;;) {
      int i;
      std::shared_ptr<const ApproxCache> from;
      {
        std::unique_lock<std::mutex> lock(mutex);
        if (next >= stop) return;
        i = next++;
        const int need = needs[i];
        if (need != mine) {
          changed.wait(lock, [&] { return i >= stop || need < 0 || caches[need]; });
          if (i >= stop) return;
          from = need >= 0 ? caches[need] : std::make_shared<const ApproxCache>();
          mine = need;
        }
      }
      InsertionStep step;
      std::exception_ptr error;
      std::shared_ptr<const ApproxCache> after;  // for other workers' depths (one worker: none)
      try {
        const auto s0 = Clock::now();
        if (from) cache = *from;
        prepare(airway, spec, params, depthOf(i), start, tube, pr, tablesReady, &layouts[i]);
        tablesReady = true;
        step.depthMm = depthOf(i);
        step.result = simulatePrepared(pr, params, &cache);
        step.result.elapsedMs = msSince(s0);
        if (extends[i] && !step.result.stuck && workers > 1)
          after = std::make_shared<const ApproxCache>(cache);
      } catch (...) {
        error = std::current_exception();
      }
      {
        std::lock_guard<std::mutex> lock(mutex);
        const bool last = error || step.result.stuck;
        done[i] = std::move(step);
        failed[i] = error;
        finished[i] = 1;
        if (last) {
          stop = std::min(stop, i + 1);
          mine = -2;  // perhaps changed part way
        } else if (extends[i]) {
          mine = i;
          caches[i] = std::move(after);
        }
        // Progress in step order, for the steps kept. A progress call that
        // throws ends the insertion there, as in the loop: no later depth is
        // taken, and it is what simulateInsertion throws.
        while (progress && !progressError && reported < stop && finished[reported] &&
               !failed[reported]) {
          try {
            progress(reported++, steps);
          } catch (...) {
            progressError = std::current_exception();
            stop = reported;
          }
        }
      }
      changed.notify_all();
    }
  };
  parallelTasks(workers, params.threads, worker);
  if (progressError) std::rethrow_exception(progressError);
  InsertionResult out;
  for (int i = 0; i < stop; ++i) {
    if (failed[i]) std::rethrow_exception(failed[i]);
    out.recursiveCalls += done[i].result.recursiveCalls;
    const bool stuck = done[i].result.stuck;
    out.steps.push_back(std::move(done[i]));
    if (stuck) {
      out.stuck = true;
      out.stuckAtMm = depthOf(i);
      break;
    }
    out.lastReachableMm = depthOf(i);
  }
  out.totalMs = msSince(t0);
  return out;
}

double faceToWall(const SdfGrid& sdf, const InstrumentShape& shape, Eigen::Vector3d* contact) {
  GeometryFilter g;
  g.sdf = &sdf;
  const int last = shape.links() - 1;
  const double length = shape.length[last], radius = shape.diameter[last] / 2;
  Eigen::Vector3d at = shape.worldFromTip().translation();
  const double clearance = g.endZoneClearance(shape.worldFromLink[last].translation(),
                                              shape.worldFromLink[last].linear(), length, length,
                                              radius, &at, false, true);
  if (contact) {
    const Eigen::Vector3d n = sdf.gradient(at);
    *contact = n.norm() > 1e-9 ? Eigen::Vector3d(at + clearance * n.normalized()) : at;
  }
  return clearance;
}

CarinaTouch carinaTouchDepth(const Airway& airway, const EndoscopeSpec& spec,
                             const ModelParams& params, const StartPose& start, double toleranceMm,
                             double stepMm) {
  const Landmarks& lm = airway.landmarks;
  const Eigen::Vector3d ridge = lm.carinaRidge, axis = lm.tracheaAxis.normalized();
  const double from = std::ceil(spec.minimumDepth() / stepMm) * stepMm;
  const double reach = (ridge - start.worldFromStart.translation()).norm();
  const double to = std::min(spec.shaftLength, std::max(from, 1.5 * reach + 50));
  Prepared pr;
  ApproxCache cache;
  CarinaTouch last;
  bool any = false;
  for (int i = 0;; ++i) {
    const double depth = from + i * stepMm;
    if (depth > to + 1e-9) break;
    prepare(airway, spec, params, depth, start, nullptr, pr, i > 0);
    SimulationResult r = simulatePrepared(pr, params, &cache);
    if (r.stuck) {
      const double r0 = last.shape.diameter.empty() ? 0 : last.shape.diameter.back() / 2;
      if (any && last.tipToRidgeMm <= r0 + 2 * toleranceMm + 2) {
        last.stuck = true;
        return last;
      }
      break;
    }
    const InstrumentShape& best = r.shapes.front();
    const Eigen::Vector3d tip = best.worldFromTip().translation();
    const double diameter = best.diameter.back();
    last = CarinaTouch{depth, false, false, (tip - ridge).norm(), 0, tip, best};
    last.faceToWallMm = faceToWall(airway.sdf, best, &last.contact);
    any = true;
    if (last.faceToWallMm <= toleranceMm && (last.contact - ridge).norm() <= diameter + toleranceMm)
      return last;
    if ((tip - ridge).dot(axis) >= 0) {
      last.passed = true;
      return last;
    }
  }
  std::ostringstream s;
  s << "the tip never reaches the main carina (ridge at " << ridge.transpose() << " mm)";
  if (any)
    s << "; deepest shape at " << last.depthMm << " mm ends " << last.tipToRidgeMm << " mm from it";
  throw InfeasibleError(s.str());
}

SimulationResult shapesAtDepth(const Airway& airway, const InstrumentScenario& instrument,
                               double depthMm) {
  const BoundingTube* tube = instrument.tube ? &*instrument.tube : nullptr;
  SimulationResult r =
      simulate(airway, instrument.spec, instrument.params, depthMm, instrument.start, tube);
  if (!r.shapes.empty()) return r;
  // Where did it get stuck? Insert up to the depth in 1 mm steps.
  const double from = std::min(depthMm, std::ceil(instrument.spec.minimumDepth()));
  const InsertionResult ins = simulateInsertion(airway, instrument.spec, instrument.params, from,
                                                depthMm, 1.0, instrument.start, tube);
  std::ostringstream why;
  why << "the " << instrument.spec.name << " cannot reach " << depthMm << " mm: ";
  const InstrumentShape* last = nullptr;
  for (const InsertionStep& s : ins.steps)
    if (!s.result.shapes.empty()) last = &s.result.shapes.front();
  if (last) {
    const Eigen::Vector3d tip = last->worldFromTip().translation();
    why << "stuck at " << ins.stuckAtMm << " mm; last reachable depth " << ins.lastReachableMm
        << " mm with the tip at (" << tip.x() << ", " << tip.y() << ", " << tip.z() << ") mm";
  } else {
    why << "no shape fits at any depth from " << from << " mm";
  }
  throw InfeasibleError(why.str());
}

}  // namespace endoguide
