#include "planning/breathing.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>

#include "model/base/error.h"
#include "model/base/parallel_tasks.h"
#include "model/scenario/anatomy_cache.h"
#include "planning/k_coverage.h"

namespace endoguide {

namespace {

// The arcsine law: the share of a cycle (1 - cos wt) / 2 spends at or below b.
double timeBelow(double b) {
  return 2 / M_PI * std::asin(std::sqrt(std::clamp(b, 0.0, 1.0)));
}

std::string phaseName(double b, bool ct) {
  char s[48];
  if (b == 0)
    std::snprintf(s, sizeof s, "expiration");
  else if (b == 1)
    std::snprintf(s, sizeof s, "inspiration");
  else if (b == 0.5)
    std::snprintf(s, sizeof s, "mid-breath");
  else
    std::snprintf(s, sizeof s, "b = %.2f", b);
  return std::string(s) + (ct ? " (CT)" : "");
}

constexpr double kWarpNodeMm = 2.0;  // deformSdf's displacement lattice, mm

// The anatomy cache's key (model/scenario/anatomy_cache.h) of a state's Airway: everything
// airwayFromCenterline reads, the graph as the XXH64 of its fields' bytes.
std::string phaseKey(const CenterlineGraph& g, const std::string& source, const AirwayOptions& o,
                     const SdfGrid* warped) {
  std::string bytes;
  auto put = [&](const auto& v) { bytes.append(reinterpret_cast<const char*>(&v), sizeof v); };
  for (const Branch& b : g.branches) {
    put(b.id), put(b.parent), put(b.generation), put(b.lobe), put(b.segment);
    put(b.points.size());
    for (const Eigen::Vector3d& x : b.points) put(x.x()), put(x.y()), put(x.z());
    for (double r : b.radii) put(r);
  }
  char hash[40];
  std::snprintf(hash, sizeof hash, "%016llx:%zu", (unsigned long long)xxh64(bytes), bytes.size());
  char from[120] = "";
  if (warped) {  // the source SDF (the graph is the deformed one: the scale is in its hash)
    std::string grid;
    const auto add = [&](const auto& v) {
      grid.append(reinterpret_cast<const char*>(&v), sizeof v);
    };
    add(warped->origin.x()), add(warped->origin.y()), add(warped->origin.z());
    add(warped->spacing), add(warped->dims.x()), add(warped->dims.y()), add(warped->dims.z());
    add(warped->band);
    for (std::size_t b = 0; b < warped->bricks(); ++b) {  // a kind byte, a brick's values
      const SdfGrid::Brick kind = warped->brickKind(b);
      grid.push_back(char(kind));
      if (kind == SdfGrid::Brick::kValues)
        grid.append(reinterpret_cast<const char*>(warped->brickValues(b)),
                    SdfGrid::kBrickVoxels * sizeof(float));
    }
    std::snprintf(from, sizeof from, "%016llx:%zu node %g", (unsigned long long)xxh64(grid),
                  grid.size(), kWarpNodeMm);
  }
  const nlohmann::json key = {
      {"call", "breathing state"},
      {"graph", hash},
      {"branches", g.branches.size()},
      {"source", source},
      {"sdf_spacing", o.sdfSpacing},
      {"band", o.band},
      {"surface", o.buildSurface},
      {"max_voxels", o.maxVoxels},
      {"reference_above_carina", o.referenceAboveCarinaMm},
      {"kind", o.sourceKind},
      {"entry", o.entry ? nlohmann::json({o.entry->x(), o.entry->y(), o.entry->z()})
                        : nlohmann::json(nullptr)},
      {"warped_sdf", from}};
  return key.dump();
}

}  // namespace

std::optional<BreathingSettings> readBreathing(const Scenario& scenario) {
  const JsonFields a = scenario.fields().object("anatomy");
  if (!a.has("breathing")) return std::nullopt;
  if (!a.raw("breathing").is_object())
    a.fail("breathing", "must be an object {\"phases\", \"amplitude\", \"ct_phase\"}");
  const JsonFields f = a.object("breathing");
  f.allowOnly({"phases", "amplitude", "ct_phase"});
  BreathingSettings s;
  if (!f.has("phases")) f.fail("phases", "missing (the number of breathing states, 1..9)");
  if (!f.raw("phases").is_number_integer()) f.fail("phases", "must be an integer in [1, 9]");
  s.phases = f.integer("phases", 1);
  if (s.phases < 1 || s.phases > kMaxBreathingPhases)
    f.fail("phases", "must be an integer in [1, 9]");
  s.amplitude = f.number("amplitude", s.amplitude);
  if (!(s.amplitude >= 0 && s.amplitude <= 0.5))
    f.fail("amplitude", "must be in [0, 0.5] (branch length change, inspiration / expiration - 1)");
  const std::string ct = f.string("ct_phase", "expiration");
  if (ct != "expiration" && ct != "inspiration")
    f.fail("ct_phase", "expected \"expiration\" or \"inspiration\"");
  s.ctInspiration = ct == "inspiration";
  s.capsules = a.has("tree") || a.has("phantom");
  return s;
}

std::vector<BreathingPhase> breathingPhases(const BreathingSettings& s) {
  const double ct = s.ctInspiration ? 1 : 0;
  std::vector<BreathingPhase> out;
  const int K = s.amplitude == 0 ? 1 : s.phases;  // amplitude 0: every state is the CT's
  for (int j = 0; j < K; ++j) {
    BreathingPhase p;
    const double u = K == 1 ? 0 : double(j) / (K - 1);
    p.state = s.ctInspiration ? 1 - u : u;
    p.scale = j == 0 ? 1.0 : breathingScale(s.amplitude, ct, p.state);
    if (K == 1) {
      p.weight = 1;
    } else {
      const double h = 0.5 / (K - 1);
      p.weight = timeBelow(p.state + h) - timeBelow(p.state - h);
    }
    p.name = phaseName(p.state, j == 0);
    out.push_back(p);
  }
  return out;
}

BreathingAnatomies::BreathingAnatomies(const Airway& ct, const BreathingSettings& settings,
                                       int threads)
    : ct_(ct), phases_(breathingPhases(settings)) {
  for (const BreathingPhase& p : phases_)
    deformations_.push_back(breathingDeformation(ct.centerline, p.scale));
  rebuilt_.resize(phases_.size() - 1);
  AirwayOptions options;
  options.sdfSpacing = ct.sdf.spacing;
  options.buildSurface = false;
  options.sourceKind = settings.capsules ? "tree" : "warped lumen";
  // The CT's graph already starts at r (its proximal extension): nothing is added again; a
  // warped lumen keeps the CT's r.
  if (!settings.capsules) options.entry = ct.landmarks.entry;
  // Through the anatomy cache when it is on (the app turns it on): a state is built once.
  parallelTasks(int(rebuilt_.size()), threads, [&](int i, int) {
    const CenterlineGraph graph = deformCenterline(ct.centerline, deformations_[i + 1]);
    const std::string source = ct.source + " (" + phases_[i + 1].name + ")";
    const double scale = phases_[i + 1].scale;
    const auto build = [&] {
      if (settings.capsules) return airwayFromCenterline(graph, source, options);
      return finishAirway(deformSdf(ct.sdf, ct.centerline, scale, kWarpNodeMm), graph, {}, source,
                          options);
    };
    rebuilt_[i] =
        anatomyCache().enabled
            ? cachedAirway(phaseKey(graph, source, options, settings.capsules ? nullptr : &ct.sdf),
                           build)
            : build();
  });
}

Eigen::Vector3d BreathingAnatomies::move(int phase, const Eigen::Vector3d& p) const {
  if (phase == 0) return p;
  return p + breathingDisplacement(ct_.centerline, deformations_[phase], p);
}

std::vector<PhaseWorkspace> phaseWorkspaces(const BreathingAnatomies& anatomies,
                                            const InstrumentScenario& instrument,
                                            const Eigen::Vector3d& site,
                                            const std::vector<Eigen::Vector3d>& targetPoints,
                                            double depthMm, int threads) {
  const int K = anatomies.size();
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& t : targetPoints) center += t / double(targetPoints.size());
  std::vector<PhaseWorkspace> out(K);
  std::vector<std::string> failed(K);
  parallelTasks(K, threads, [&](int j, int) {
    PhaseWorkspace& w = out[j];
    InstrumentScenario run = instrument;
    if (j > 0 && instrument.tube) {
      const BoundingTube& t = *instrument.tube;
      const Route moved =
          deformRoute(anatomies.airway(0).centerline, t.route(), anatomies.deformation(j));
      run.tube = t.junctions() ? BoundingTube(anatomies.airway(j).centerline, moved, t.margin())
                               : BoundingTube(moved, t.margin());
    }
    const Eigen::Vector3d shift = anatomies.move(j, center) - center;
    w.targetShift = shift;
    w.targetShiftMm = shift.norm();
    for (const Eigen::Vector3d& t : targetPoints) w.targetPoints.push_back(t + shift);
    w.site = anatomies.move(j, site);
    w.siteShiftMm = (w.site - site).norm();
    try {
      w.shapes = shapesAtDepth(anatomies.airway(j), run, depthMm).shapes;
    } catch (const InfeasibleError& e) {
      failed[j] = e.what();
    }
  });
  for (int j = 0; j < K; ++j)
    if (!failed[j].empty())
      throw InfeasibleError("breathing phase " + anatomies.phases()[j].name + ": " + failed[j]);
  return out;
}

std::vector<int> phaseShares(const std::vector<int>& sizes, const std::vector<double>& weights) {
  if (sizes.empty()) return {};
  const int least = *std::min_element(sizes.begin(), sizes.end());
  const double most = *std::max_element(weights.begin(), weights.end());
  std::vector<int> out;
  for (std::size_t j = 0; j < sizes.size(); ++j)
    out.push_back(
        std::clamp(int(std::lround(least * weights[j] / most)), std::min(1, least), sizes[j]));
  return out;
}

Scans unionScans(const std::vector<Scans>& phases, const std::vector<int>& shares) {
  Scans u;
  int offset = 0;
  std::size_t rows = 0;
  for (const Scans& s : phases) rows += s.rows();
  u.reserve(rows);
  for (std::size_t j = 0; j < phases.size(); ++j) {
    const Scans& s = phases[j];
    for (std::size_t r = 0; r < s.rows(); ++r)
      if (s.viewpoint[r] < shares[j])
        u.add(s.alphaDeg[r], s.betaDeg[r], s.dMm[r], s.viewpoint[r] + offset);
    offset += shares[j];
  }
  u.viewpoints = offset;
  return u;
}

PhaseProbabilities phaseProbabilities(const CoverageProblem& pr, const std::vector<int>& cells,
                                      const std::vector<int>& offsets,
                                      const std::vector<int>& counts) {
  PhaseProbabilities out;
  const std::size_t K = counts.size();
  std::vector<char> taken(std::size_t(pr.viewpoints), 0);
  std::vector<int> total(K, 0);
  for (int c : cells) {
    const std::uint64_t* set = pr.set(c);
    std::vector<double> p(K, 0), cum(K, 0);
    for (std::size_t j = 0; j < K; ++j) {
      int gained = 0;
      for (int v = offsets[j]; v < offsets[j] + counts[j]; ++v)
        if ((set[v / 64] >> (v % 64) & 1) && !taken[std::size_t(v)])
          taken[std::size_t(v)] = 1, ++gained;
      total[j] += gained;
      p[j] = counts[j] > 0 ? double(gained) / counts[j] : 0.0;
      cum[j] = counts[j] > 0 ? double(total[j]) / counts[j] : 0.0;
    }
    out.probability.push_back(p);
    out.cumulative.push_back(cum);
  }
  return out;
}

CtOnlyNeedles ctOnlyNeedles(const Scans& scans, const std::vector<int>& offsets,
                            const std::vector<int>& counts, const NeedleCellSize& cell, int k,
                            double coverage) {
  CtOnlyNeedles out;
  Scans first;
  first.viewpoints = counts.at(0);
  for (std::size_t r = 0; r < scans.rows(); ++r)
    if (scans.viewpoint[r] < counts[0])
      first.add(scans.alphaDeg[r], scans.betaDeg[r], scans.dMm[r], scans.viewpoint[r]);
  out.coverage.assign(counts.size(), 0.0);
  if (first.rows() == 0) return out;
  const CoverageProblem pr = buildCoverage(first, cell);
  const int goal = int(std::ceil(coverage * pr.viewpoints - 1e-9));
  const CoverageSolution g = greedyUntil(pr, k, goal);
  std::vector<char> chosen(std::size_t(pr.grid.dims.prod()), 0);
  for (int c : g.cells) {
    out.needles.push_back(pr.center(c));
    chosen[std::size_t(pr.grid.linear(pr.index[c]))] = 1;
  }
  std::vector<char> hit(std::size_t(scans.viewpoints), 0);
  for (std::size_t r = 0; r < scans.rows(); ++r) {
    const Eigen::Vector3i i = pr.grid.nearest({scans.alphaDeg[r], scans.betaDeg[r], scans.dMm[r]});
    if ((i.array() < 0).any() || (i.array() >= pr.grid.dims.array()).any()) continue;
    if (chosen[std::size_t(pr.grid.linear(i))]) hit[std::size_t(scans.viewpoint[r])] = 1;
  }
  for (std::size_t j = 0; j < counts.size(); ++j) {
    int n = 0;
    for (int v = offsets[j]; v < offsets[j] + counts[j]; ++v) n += hit[std::size_t(v)];
    out.coverage[j] = counts[j] > 0 ? double(n) / counts[j] : 0.0;
  }
  return out;
}

std::string describeBreathing(const BreathingSettings& s, const std::vector<BreathingPhase>& phases,
                              const std::vector<double>& targetShiftMm) {
  std::string list;
  for (std::size_t j = 0; j < phases.size(); ++j) {
    char one[128];
    std::snprintf(one, sizeof one, "%s%s (lengths %+.1f %%, weight %.0f %%", j ? "; " : "",
                  phases[j].name.c_str(), 100 * (phases[j].scale - 1), 100 * phases[j].weight);
    list += one;
    if (j < targetShiftMm.size()) {
      std::snprintf(one, sizeof one, ", target moved %.1f mm", targetShiftMm[j]);
      list += one;
    }
    list += ")";
  }
  char b[4096];  // nine states fit with room to spare
  std::snprintf(
      b, sizeof b,
      "The CT is assumed taken in full %s (scenario: ct_phase). Planned on %d breathing "
      "state(s), P their union: %s. Model: branches below the trachea %.1f %% longer and wider "
      "at full inspiration than at full expiration, branching angles kept, trachea and main "
      "carina held (isotropic inflation, Section 3.4); the target moves with its nearest "
      "branch. CT-to-body divergence is the largest error of navigation bronchoscopy: an "
      "expiration CT places a nodule within about 4.5 mm of its true position, an inspiration "
      "CT about 15 mm.",
      s.ctInspiration ? "inspiration" : "expiration", int(phases.size()), list.c_str(),
      100 * s.amplitude);
  return b;
}

}  // namespace endoguide
