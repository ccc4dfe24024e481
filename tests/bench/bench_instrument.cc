// Instrument model speed (issue 3): ~FST for the GIF-100 in the lung phantom
// (<= 2 ms at 380 mm), the continuous insertion 140 -> 380 mm in 1 mm steps
// (<= 0.5 s), the exact FST at n = 17 in the bent tube (<= 1 s), and
// Experiments 1.1/1.2: recursive calls against n = 1..31 for FST and ~FST
// with the fitted growth (polynomial, linear) printed. Issue 11: the
// GIF-100's reach with the round and the junction bounding tube, and the
// directions its rigid tip fits in at the left main bronchus's end.
#include <benchmark/benchmark.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <map>
#include <mutex>

#include "model/anatomy/branch_table.h"
#include "model/anatomy/phantoms.h"
#include "model/base/error.h"
#include "model/base/parallel_tasks.h"
#include "model/geometry/rotation_between.h"
#include "model/instrument/bounding_tube.h"
#include "model/instrument/geometry_filter.h"
#include "model/instrument/instrument_model.h"

namespace endoguide {
namespace {

std::string asset(const std::string& rel) {
  return std::string(ENDOGUIDE_SOURCE_DIR) + "/assets/" + rel;
}

struct LungCase {
  Airway airway;
  EndoscopeSpec spec;
  StartPose start;
  std::optional<BoundingTube> tube;
  ModelParams params;
  LungCase() {
    AirwayOptions o;
    o.sdfSpacing = 1.5;  // as the scenario gif100-lung-phantom.json
    o.buildSurface = false;
    airway = lungPhantom(o);
    spec = readEndoscopeSpec(asset("endoscopes/olympus-gif-100.json"));
    start = defaultStartPose(airway);
    tube.emplace(routeToBranch(airway.centerline, airway.centerline.indexOfId(736)), 3.0);
    params.nPrime = 6;
    params.k = 2;
  }
};
const LungCase& lung() {
  static const LungCase c;
  return c;
}

void BM_ApproxFst_Gif100_LungPhantom(benchmark::State& state) {
  const LungCase& c = lung();
  ModelParams p = c.params;
  p.threads = int(state.range(1));
  SimulationResult r;
  for (auto _ : state) {
    r = simulate(c.airway, c.spec, p, double(state.range(0)), c.start, &*c.tube);
    benchmark::DoNotOptimize(r.shapes.data());
  }
  state.counters["links"] = r.links;
  state.counters["calls"] = double(r.recursiveCalls);
  state.counters["stuck"] = r.stuck;
}
BENCHMARK(BM_ApproxFst_Gif100_LungPhantom)
    ->ArgsProduct({{300, 360, 380}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);

// FNV-1a (32 bits: exact as a counter) over the bits of every step's depth,
// calls and shapes (energies, min clearance, link frames): equal hashes,
// bit for bit the same insertion (before and after a change).
std::uint32_t resultHash(const InsertionResult& r) {
  std::uint32_t h = 2166136261u;
  auto add = [&](const void* p, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i)
      h = (h ^ static_cast<const unsigned char*>(p)[i]) * 16777619u;
  };
  for (const InsertionStep& s : r.steps) {
    add(&s.depthMm, sizeof s.depthMm);
    add(&s.result.recursiveCalls, sizeof s.result.recursiveCalls);
    for (const InstrumentShape& shape : s.result.shapes) {
      add(&shape.energy, sizeof shape.energy);
      add(&shape.minClearance, sizeof shape.minClearance);
      for (const Eigen::Isometry3d& f : shape.worldFromLink) add(f.data(), sizeof(double) * 16);
    }
  }
  return h;
}

void BM_ContinuousInsertion_Gif100_140_380(benchmark::State& state) {
  const LungCase& c = lung();
  ModelParams p = c.params;
  p.threads = int(state.range(0));
  InsertionResult r;
  for (auto _ : state) {
    r = simulateInsertion(c.airway, c.spec, p, 140, 380, 1, c.start, &*c.tube);
    benchmark::DoNotOptimize(r.steps.data());
  }
  state.counters["shapes"] = double(r.steps.size() - (r.stuck ? 1 : 0));
  state.counters["last_reachable_mm"] = r.lastReachableMm;
  state.counters["calls"] = double(r.recursiveCalls);
  state.counters["result_hash"] = double(resultHash(r));
}
BENCHMARK(BM_ContinuousInsertion_Gif100_140_380)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

// GIF-100 reach (issue 11): the last reachable depth of a 1 mm insertion
// with p = 1, n' = 6, k = 2 along a route (margin 3 mm), with the round
// bounding tube (Arg 0 = 0) or the junction tube (1). Arg 1: 0 = lung
// phantom, route 736 (gif100-lung-phantom.json: Table 1.3 reached 380 mm,
// Experiment 3.6 420 mm), passive bending; 1 = the same with active
// bending; 2 = the real tree scaled 1.5x (default SDF spacing), route 736;
// 3 = the same, route to the left main bronchus (branch 1). Arg 2: uv_approx.
// Arg 3: p (1: the scenario's; > 1: a beam of p in every segment).
// Counters: the depth, the branch the tip is in and how far along it.
struct ReachCase {
  Airway airway;
  StartPose start;
  double fromMm, toMm;
  int route;
};
const ReachCase& reachCase(int which) {
  static std::map<int, ReachCase> cases;
  static std::mutex mutex;
  std::lock_guard<std::mutex> lock(mutex);
  auto it = cases.find(which);
  if (it != cases.end()) return it->second;
  AirwayOptions o;
  o.buildSurface = false;
  ReachCase c;
  if (which <= 1) {
    o.sdfSpacing = 1.5;
    c.airway = lungPhantom(o);
    c.fromMm = 330, c.toMm = 460, c.route = 736;
  } else {
    c.airway = airwayFromCenterline(readBranchTable(builtinTreePath(), 1.5), "tree x 1.5", o);
    c.fromMm = 150, c.toMm = 420, c.route = which == 2 ? 736 : 1;
  }
  c.start = defaultStartPose(c.airway);
  return cases.emplace(which, std::move(c)).first->second;
}

void BM_Gif100Reach(benchmark::State& state) {
  const int which = int(state.range(1));
  const ReachCase& c = reachCase(which);
  const EndoscopeSpec spec = readEndoscopeSpec(asset("endoscopes/olympus-gif-100.json"));
  const CenterlineGraph& g = c.airway.centerline;
  const Route route = routeToBranch(g, g.indexOfId(c.route));
  const BoundingTube tube = state.range(0) ? BoundingTube(g, route, 3.0) : BoundingTube(route, 3.0);
  ModelParams p;
  p.nPrime = 6;
  p.k = 2;
  p.p = int(state.range(3));
  if (p.p > 1) p.workspace = Workspace::Beam;
  p.activeBending = which == 1;
  p.uvApprox = state.range(2) != 0;
  InsertionResult r;
  for (auto _ : state)
    r = simulateInsertion(c.airway, spec, p, c.fromMm, c.toMm, 1, c.start, &tube);
  state.counters["last_reachable_mm"] = r.lastReachableMm;
  state.counters["stuck"] = r.stuck;
  state.counters["calls"] = double(r.recursiveCalls);
  for (auto s = r.steps.rbegin(); s != r.steps.rend(); ++s) {
    if (s->result.shapes.empty()) continue;
    const Eigen::Vector3d tip = s->result.shapes[0].worldFromTip().translation();
    double off = 0;
    std::size_t segment = 0;
    const int b = g.nearestBranch(tip, &off, &segment);
    double along = 0;
    const auto& pts = g.branches[b].points;
    for (std::size_t i = 0; i < segment; ++i) along += (pts[i + 1] - pts[i]).norm();
    along +=
        std::max(0.0, (tip - pts[segment]).dot((pts[segment + 1] - pts[segment]).normalized()));
    state.counters["tip_branch_id"] = g.branches[b].id;
    state.counters["tip_along_branch_mm"] = along;
    state.counters["tip_off_axis_mm"] = off;
    break;
  }
}
BENCHMARK(BM_Gif100Reach)
    ->ArgsProduct({{0, 1}, {0, 1, 2, 3}, {1, 0}, {1, 20}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

// Why the GIF-100 does not take branch 735 in the lung phantom (issue 11):
// the directions in which its rigid distal link (35 mm, 11 mm, flat face:
// GeometryFilter::insideFlatEnd, the model's own test) fits anywhere within
// 50 mm of the left main bronchus's end (bases every 0.75 mm, 20 000
// directions, ~1.4 deg apart). A continuous turn of the tip from the LMB's
// axis into 735's needs both in one connected set of such directions.
// Counters: connected (0/1), the smallest angle to 735's axis reached from
// the LMB's axis, the largest angle from the LMB's axis reached, the turn
// 735 needs, and 735's own directions feasible (0/1).
void BM_Gif100TipTurnInto735(benchmark::State& state) {
  const LungCase& c = lung();
  const CenterlineGraph& g = c.airway.centerline;
  const Branch& lmb = g.branches[g.indexOfId(1)];
  const Branch& b735 = g.branches[g.indexOfId(735)];
  const Eigen::Vector3d j = lmb.points.back();
  const Eigen::Vector3d a = (j - lmb.points[lmb.points.size() - 2]).normalized();
  const Eigen::Vector3d d735 = (b735.points[1] - b735.points[0]).normalized();
  const double length = c.spec.sleeve2Length, radius = c.spec.bendingDiameter / 2;
  GeometryFilter filter;
  filter.sdf = &c.airway.sdf;
  filter.spacing = defaultSampleSpacing(c.spec.shaftDiameter / 2, c.airway.sdf.spacing);
  const int n = 20000;
  std::vector<Eigen::Vector3d> dirs(n);
  for (int i = 0; i < n; ++i) {  // Fibonacci sphere
    const double z = 1 - 2 * (i + 0.5) / n, phi = M_PI * (3 - std::sqrt(5.0)) * i;
    dirs[i] = Eigen::Vector3d(std::sqrt(1 - z * z) * std::cos(phi),
                              std::sqrt(1 - z * z) * std::sin(phi), z);
  }
  std::vector<Eigen::Vector3d> bases;
  const double h = 0.75, reach = 50;
  for (double x = -reach; x <= reach; x += h)
    for (double y = -reach; y <= reach; y += h)
      for (double z = -reach; z <= reach; z += h) {
        const Eigen::Vector3d b = j + Eigen::Vector3d(x, y, z);
        if ((b - j).norm() > reach) continue;
        if (-double(c.airway.sdf.value(b)) >= radius) bases.push_back(b);
      }
  std::vector<char> feasible(n, 0);
  for (auto _ : state) {
    parallelTasks(n, 0, [&](int i, int) {
      const Eigen::Matrix3d R =
          rotationBetween(Eigen::Vector3d::UnitZ(), dirs[i]).toRotationMatrix();
      for (const Eigen::Vector3d& b : bases)
        if (filter.insideFlatEnd(b, R, length, radius)) {
          feasible[i] = 1;
          return;
        }
    });
  }
  auto angle = [](const Eigen::Vector3d& u, const Eigen::Vector3d& v) {
    return std::acos(std::clamp(u.dot(v), -1.0, 1.0)) * 180 / M_PI;
  };
  int from = 0, to = 0;
  for (int i = 0; i < n; ++i) {
    if (feasible[i] && (!feasible[from] || dirs[i].dot(a) > dirs[from].dot(a))) from = i;
    if (dirs[i].dot(d735) > dirs[to].dot(d735)) to = i;
  }
  // Connected component of the direction nearest the LMB's axis (neighbours
  // within 2.5 direction spacings).
  const double neighbour = std::cos(2.5 * std::sqrt(4 * M_PI / n));
  std::vector<char> seen(n, 0);
  std::vector<int> stack{from};
  seen[from] = 1;
  double closest735 = 180, widest = 0;
  while (!stack.empty()) {
    const int i = stack.back();
    stack.pop_back();
    closest735 = std::min(closest735, angle(dirs[i], d735));
    widest = std::max(widest, angle(dirs[i], a));
    for (int k = 0; k < n; ++k)
      if (feasible[k] && !seen[k] && dirs[k].dot(dirs[i]) >= neighbour) {
        seen[k] = 1;
        stack.push_back(k);
      }
  }
  state.counters["bases"] = double(bases.size());
  state.counters["feasible_dirs"] = double(std::count(feasible.begin(), feasible.end(), 1));
  state.counters["lmb_axis_feasible_deg"] = angle(dirs[from], a);
  state.counters["connected_to_735"] = seen[to];
  state.counters["b735_dir_feasible"] = feasible[to];
  state.counters["closest_to_735_deg"] = closest735;
  state.counters["widest_from_lmb_deg"] = widest;
  state.counters["turn_735_deg"] = angle(a, d735);
}
BENCHMARK(BM_Gif100TipTurnInto735)->Unit(benchmark::kMillisecond)->Iterations(1);

StartPose downZ(double z) {
  StartPose s;
  s.worldFromStart.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
  s.worldFromStart.translation() = Eigen::Vector3d(0, 0, z);
  return s;
}

void BM_ExactFst_BentTube_n17(benchmark::State& state) {
  AirwayOptions o;
  o.sdfSpacing = 1.0;
  o.buildSurface = false;
  static const Airway bent = bentTube({100, 10, 60, 90}, o);
  const EndoscopeSpec spec = uniformShaftSpec("bench", 15, 6, 40, 8, int(state.range(0)));
  ModelParams p;
  p.method = ModelMethod::Exact;
  SimulationResult r;
  for (auto _ : state) {
    r = simulate(bent, spec, p, 17 * 15.0, downZ(-1), nullptr);
    benchmark::DoNotOptimize(r.shapes.data());
  }
  state.counters["calls"] = double(r.recursiveCalls);
  state.counters["stuck"] = r.stuck;
}
BENCHMARK(BM_ExactFst_BentTube_n17)->Arg(1)->Arg(3)->Unit(benchmark::kMillisecond)->Iterations(3);

// Least squares polynomial of `degree` through (x, y); coefficients highest first.
Eigen::VectorXd polyfit(const std::vector<double>& x, const std::vector<double>& y, int degree) {
  Eigen::MatrixXd A(x.size(), degree + 1);
  for (std::size_t i = 0; i < x.size(); ++i)
    for (int d = 0; d <= degree; ++d) A(i, d) = std::pow(x[i], degree - d);
  return A.colPivHouseholderQr().solve(Eigen::Map<const Eigen::VectorXd>(y.data(), y.size()));
}

// Experiments 1.1 and 1.2: a catheter (1.5 mm, 2.4 mm links) in a bent 4 mm
// vessel, n = 1..31 links; FST with u = 8, v = 1 and ~FST with n' = 10,
// k = 5, u = 8, v = 20, theta = 2 deg.
void BM_Experiment_1_1_1_2_RecursiveCalls(benchmark::State& state) {
  AirwayOptions o;
  o.sdfSpacing = 0.3;
  o.buildSurface = false;
  static const Airway vessel = bentTube({30, 2, 15, 90}, o);
  const EndoscopeSpec fstSpec = uniformShaftSpec("bench", 2.4, 1.5, 5, 8, 1, 10);
  const EndoscopeSpec approxSpec = uniformShaftSpec("bench", 2.4, 1.5, 5, 8, 20, 2);
  ModelParams exact, approx;
  exact.method = ModelMethod::Exact;
  exact.bendBound = approx.bendBound = false;  // the text's createFST: its call counts
  approx.nPrime = 10;
  approx.k = 5;
  std::vector<double> n, fst, tilde;
  for (auto _ : state) {
    n.clear();
    fst.clear();
    tilde.clear();
    for (int links = 1; links <= 31; ++links) {
      const double depth = links * 2.4;
      n.push_back(links);
      fst.push_back(double(simulate(vessel, fstSpec, exact, depth, downZ(-0.5)).recursiveCalls));
      tilde.push_back(
          double(simulate(vessel, approxSpec, approx, depth, downZ(-0.5)).recursiveCalls));
    }
  }
  const Eigen::VectorXd p4 = polyfit(n, fst, 4), p1 = polyfit(n, tilde, 1);
  std::printf("Experiments 1.1/1.2 (recursive calls, n = 1..31):\n  n    FST   ~FST\n");
  for (std::size_t i = 0; i < n.size(); ++i)
    std::printf("  %2.0f %8.0f %8.0f\n", n[i], fst[i], tilde[i]);
  std::printf("  FST fit:  y = %.3g x^4 + %.3g x^3 + %.3g x^2 + %.3g x + %.3g\n", p4[0], p4[1],
              p4[2], p4[3], p4[4]);
  std::printf("  ~FST fit: y = %.4g x + %.4g\n", p1[0], p1[1]);
  state.counters["fst_calls_n31"] = fst.back();
  state.counters["approx_calls_n31"] = tilde.back();
  state.counters["approx_slope"] = p1[0];
}
BENCHMARK(BM_Experiment_1_1_1_2_RecursiveCalls)->Unit(benchmark::kMillisecond)->Iterations(1);

// Experiment 1.4 as the text ran it (n = 44, n' = 20, k = 4, p = 1, p = 7 on
// the last segment, closure 12 links: 9 segments) in the M-path, with the
// 8-axis joint of Experiments 1.1/1.2: u = 8, v = 1 (Arg 1) and v = 3
// (Arg 3). Target (issue 11): <= 2 s each. Arg 2 of the name: 1 = with the
// bend bound (FstProblem::bendBound, exact), 0 = without.
void BM_MPath_Experiment_1_4(benchmark::State& state) {
  AirwayOptions o;
  o.sdfSpacing = 2.0;
  o.buildSurface = false;
  static const Airway airway = mPath(o);
  const EndoscopeSpec spec = uniformShaftSpec("GIF-100, 20.45 mm links", 20.45, 9.5, 50, 8, 3);
  StartPose start;
  start.worldFromStart.linear() << 0, 1, 0, 0, 0, 1, 1, 0, 0;
  start.worldFromStart.translation() = Eigen::Vector3d(0, 1, 0);
  ModelParams mp;
  mp.u = 8;
  mp.v = int(state.range(0));
  mp.nPrime = 20;
  mp.k = 4;
  mp.p = 1;
  mp.pLastSegment = 7;
  mp.closureLinks = 12;
  mp.bendBound = state.range(1) != 0;
  // v = 3 is not tractable yet (session 4: segment 1's finest tree found no
  // leaf in > 4 min; session 7, with the cross-tree ceiling: still over 20 M
  // calls, while u = 4, v = 3 now ends at 48.7 M calls, was > 200 M):
  // capped at 20 M calls, reported as over the budget.
  mp.maxRecursiveCalls = mp.v == 1 ? 2'000'000'000 : 20'000'000;
  SimulationResult r;
  for (auto _ : state) {
    try {
      r = simulate(airway, spec, mp, 900, start);
    } catch (const InfeasibleError& e) {
      state.SkipWithError(e.what());
      return;
    }
  }
  state.counters["segments"] = r.segments;
  state.counters["calls"] = double(r.recursiveCalls);
  state.counters["stuck"] = r.stuck;
}
BENCHMARK(BM_MPath_Experiment_1_4)
    ->ArgsProduct({{1, 3}, {1, 0}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

}  // namespace
}  // namespace endoguide

BENCHMARK_MAIN();
