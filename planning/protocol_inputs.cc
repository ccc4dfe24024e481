#include "planning/protocol_inputs.h"

#include <cstdio>

#include "model/anatomy/mesh_airway.h"
#include "model/base/error.h"
#include "model/base/json_fields.h"
#include "model/base/text_format.h"

namespace endoguide {

namespace {

// "axes": three rows, each a principal axis (the direction of semi_axes_mm[i]).
Eigen::Matrix3d readAxes(const JsonFields& f) {
  const auto& v = f.raw("axes");
  Eigen::Matrix3d m;
  if (!v.is_array() || v.size() != 3)
    f.fail("axes", "expected three axes [[x, y, z], [x, y, z], [x, y, z]]");
  for (int r = 0; r < 3; ++r) {
    if (!v[r].is_array() || v[r].size() != 3)
      f.fail("axes", "expected three axes [[x, y, z], ...]");
    for (int c = 0; c < 3; ++c) {
      if (!v[r][c].is_number()) f.fail("axes", "expected numbers");
      m(c, r) = v[r][c].get<double>();  // column r = axis r
    }
  }
  for (int a = 0; a < 3; ++a) {
    if (!(m.col(a).norm() > 1e-9)) f.fail("axes", "an axis is zero");
    m.col(a).normalize();
  }
  if ((m.transpose() * m - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-3)
    f.fail("axes", "the axes must be orthogonal");
  if (m.determinant() < 0)
    m.col(2) = -m.col(2);  // a right-handed frame; the ellipsoid is symmetric
  return m;
}

int readPositiveInt(const JsonFields& f, const char* key, int fallback, int most) {
  const int v = f.integer(key, fallback);
  if (v <= 0 || v > most) f.fail(key, "must be an integer in [1, " + std::to_string(most) + "]");
  return v;
}

// "ct_seed_mm" (+ "window_hu"): the lesion segmented from the anatomy's own CT.
TargetInput readCtLesionTarget(const Scenario& s, const JsonFields& f, TargetInput t) {
  for (const char* k : {"center_mm", "semi_axes_mm", "radius_mm", "axes", "mesh"})
    if (f.has(k)) f.fail(k, "not allowed with 'ct_seed_mm'");
  const JsonFields anatomy = s.fields().object("anatomy");
  if (!anatomy.has("ct")) f.fail("ct_seed_mm", "needs a CT anatomy ('anatomy.ct')");
  t.ct = s.resolve(anatomy.string("ct"));
  t.ctSeed = f.vector3("ct_seed_mm");
  if (f.has("window_hu")) {
    const nlohmann::json& w = f.raw("window_hu");
    if (!w.is_array() || w.size() != 2 || !w[0].is_number() || !w[1].is_number() ||
        !(w[0].get<double>() < w[1].get<double>()))
      f.fail("window_hu", "must be [lo, hi] with lo < hi (HU)");
    t.windowLoHu = w[0].get<double>(), t.windowHiHu = w[1].get<double>();
  }
  t.description = "lesion grown in the CT from " + formatPoint(*t.ctSeed) + ", " +
                  std::to_string(t.points) + " points";
  return t;
}

}  // namespace

TargetInput readTargetInput(const Scenario& s, const JsonFields& root) {
  if (!root.has("target"))
    root.fail("target", "missing (an ellipsoid {center_mm, semi_axes_mm} or {mesh})");
  const JsonFields f = root.object("target");
  f.allowOnly({"center_mm", "semi_axes_mm", "radius_mm", "axes", "points", "seed", "mesh",
               "ct_seed_mm", "window_hu"});
  TargetInput t;
  t.field = root.pathOf("target");
  t.points = readPositiveInt(f, "points", 5000, 1'000'000);
  const int seed = f.integer("seed", 1);
  if (seed < 0) f.fail("seed", "must be >= 0");
  t.seed = std::uint64_t(seed);
  if (f.has("ct_seed_mm")) return readCtLesionTarget(s, f, t);
  if (f.has("mesh")) {
    for (const char* k : {"center_mm", "semi_axes_mm", "radius_mm", "axes"})
      if (f.has(k)) f.fail(k, "not allowed with 'mesh'");
    t.mesh = s.resolve(f.string("mesh"));
    t.description = "mesh " + f.string("mesh") + ", " + std::to_string(t.points) + " points";
    return t;
  }
  TargetEllipsoid e;
  e.center = f.vector3("center_mm");
  if (f.has("semi_axes_mm") == f.has("radius_mm"))
    f.fail("semi_axes_mm", "exactly one of 'semi_axes_mm', 'radius_mm' (or 'mesh')");
  if (f.has("radius_mm")) {
    e.semiAxes = Eigen::Vector3d::Constant(f.positive("radius_mm", 1));
  } else {
    e.semiAxes = f.vector3("semi_axes_mm");
    if (!(e.semiAxes.minCoeff() > 0)) f.fail("semi_axes_mm", "must be > 0");
  }
  if (f.has("axes")) e.axes = readAxes(f);
  e.points = t.points;
  e.seed = t.seed;
  t.ellipsoid = e;
  char b[160];
  std::snprintf(b, sizeof b, "ellipsoid %.1f x %.1f x %.1f mm at %s, %d points", 2 * e.semiAxes.x(),
                2 * e.semiAxes.y(), 2 * e.semiAxes.z(), formatPoint(e.center).c_str(), t.points);
  t.description = b;
  return t;
}

std::vector<Eigen::Vector3d> targetPoints(const TargetInput& t, const Scenario& s,
                                          const Airway& airway) {
  std::vector<Eigen::Vector3d> points;
  if (t.ellipsoid) {
    points = sampleEllipsoid(*t.ellipsoid);
  } else if (t.ctSeed) {
    points = lesionTargetPoints(t.ct, *t.ctSeed, t.windowLoHu, t.windowHiHu, t.points, t.seed);
  } else {
    try {
      points = sampleInsideMesh(readSurfaceMesh(t.mesh), t.points, t.seed);
    } catch (const std::invalid_argument& e) {
      throw inputError(s.path, 0, "field '" + t.field + ".mesh': " + e.what());
    }
  }
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  for (const auto& p : points) center += p / double(points.size());
  for (const auto& p : points)
    if (!airway.sdf.contains(p))
      throw inputError(s.path, 0,
                       "field '" + t.field + "': a target point " + formatPoint(p) +
                           " lies outside the anatomy");
  if (airway.sdf.value(center) < 0)
    throw inputError(s.path, 0,
                     "field '" + t.field + "': the target's centre " + formatPoint(center) +
                         " lies inside the airway lumen (TBNA targets lie behind the wall)");
  return points;
}

BiopsySiteInput readBiopsySite(const JsonFields& root, const Airway& airway,
                               const Eigen::Vector3d& targetCenter) {
  BiopsySiteInput b;
  const CenterlineGraph& g = airway.centerline;
  if (!root.has("biopsy_site")) {
    double dist = 0;
    std::size_t seg = 0;
    b.branch = g.nearestBranch(targetCenter, &dist, &seg);
    const Route r = routeToPoint(g, targetCenter);
    b.point = r.points.back();
    b.description = "nearest centerline point to the target " + formatPoint(b.point);
  } else {
    const JsonFields f = root.object("biopsy_site");
    f.allowOnly({"point_mm", "branch", "offset_mm"});
    if (f.has("point_mm") == f.has("branch"))
      f.fail("point_mm", "exactly one of 'point_mm', 'branch'");
    if (f.has("point_mm")) {
      if (f.has("offset_mm")) f.fail("offset_mm", "only with 'branch'");
      b.point = f.vector3("point_mm");
      b.branch = g.nearestBranch(b.point);
      b.description = "point " + formatPoint(b.point);
      if (!(airway.sdf.value(b.point) < 0)) f.fail("point_mm", "lies outside the airway lumen");
    } else {
      if (!f.raw("branch").is_number_integer()) f.fail("branch", "expected a branch id (integer)");
      const int id = f.raw("branch").get<int>();
      b.branch = g.indexOfId(id);
      if (b.branch < 0) f.fail("branch", "no branch with id " + std::to_string(id));
      const Branch& br = g.branches[b.branch];
      const double offset = f.number("offset_mm", br.length() / 2);
      if (offset < 0 || offset > br.length())
        f.fail("offset_mm",
               "must be within the branch's length, [0, " + std::to_string(br.length()) + "] mm");
      double left = offset;
      b.point = br.points.back();
      for (std::size_t i = 0; i + 1 < br.points.size(); ++i) {
        const double len = (br.points[i + 1] - br.points[i]).norm();
        if (left <= len) {
          b.point = br.points[i] + (br.points[i + 1] - br.points[i]) * (len > 0 ? left / len : 0);
          break;
        }
        left -= len;
      }
      char d[96];
      std::snprintf(d, sizeof d, "branch %d, %.0f mm from its start", id, offset);
      b.description = d;
    }
  }
  return b;
}

namespace {

// "execution_error": {"preset", "rotation_zero_deg", "alpha_deg", "wheel_deg", "needle_mm",
// "depth_mm", "scale", "samples", "seed"}: a preset (Experiment 3.6's "average" or "worst",
// or "none"), then each standard deviation given replaces the preset's, then all times "scale".
ExecutionError readExecutionError(const JsonFields& needles, const ExecutionError& fallback) {
  const JsonFields f = needles.object("execution_error");
  f.allowOnly({"preset", "rotation_zero_deg", "alpha_deg", "wheel_deg", "needle_mm", "depth_mm",
               "scale", "samples", "seed"});
  ExecutionError e = fallback;
  if (f.has("preset")) {
    const std::string preset = f.string("preset");
    if (preset == "average")
      e = experiment36Average();
    else if (preset == "worst")
      e = experiment36Worst();
    else if (preset == "none")
      e = ExecutionError{}, e.source = "";
    else
      f.fail("preset", "expected \"average\", \"worst\" or \"none\" (Experiment 3.6)");
    e.samples = fallback.samples, e.seed = fallback.seed;
  }
  std::string given;
  const std::pair<const char*, double*> sds[] = {{"rotation_zero_deg", &e.rotationZeroDeg},
                                                 {"alpha_deg", &e.alphaDeg},
                                                 {"wheel_deg", &e.wheelDeg},
                                                 {"needle_mm", &e.needleMm},
                                                 {"depth_mm", &e.depthMm}};
  for (const auto& [key, value] : sds) {
    if (!f.has(key)) continue;
    *value = f.number(key);
    if (!(*value >= 0 && *value <= 45)) f.fail(key, "a standard deviation in [0, 45]");
    given += std::string(given.empty() ? "" : ", ") + key;
  }
  if (f.has("scale")) {
    const double s = f.number("scale");
    if (!(s >= 0 && s <= 10)) f.fail("scale", "must be in [0, 10]");
    const std::string source = e.source;
    e = e.scaled(s);
    char b[64];
    std::snprintf(b, sizeof b, "all times %g", s);
    e.source = source + (source.empty() ? "" : "; ") + b;
  }
  if (!given.empty()) e.source += (e.source.empty() ? "" : "; ") + given + " set by the scenario";
  if (f.has("samples")) {
    e.samples = f.integer("samples", 0);
    if (e.samples < 100 || e.samples > 10'000'000) f.fail("samples", "must be in [100, 1e7]");
  }
  if (f.has("seed")) {
    const int seed = f.integer("seed", 1);
    if (seed < 0) f.fail("seed", "must be >= 0");
    e.seed = std::uint64_t(seed);
  }
  return e;
}

}  // namespace

NeedleSettings readNeedleSettings(const JsonFields& root, const NeedleSettings& fallback) {
  NeedleSettings n = fallback;  // a target's "needles" overrides the scenario's key by key
  if (!root.has("needles")) return n;
  const JsonFields f = root.object("needles");
  f.allowOnly({"k", "cell", "coverage", "tip_model", "wall_margin_mm", "execution_error",
               "objective", "vessel_margin_mm"});
  if (f.has("k")) {
    n.k = f.integer("k", n.k);
    if (n.k <= 0 || n.k > 100) f.fail("k", "must be an integer in [1, 100]");
  }
  if (f.has("cell")) {
    const auto& v = f.raw("cell");
    if (!v.is_array() || v.size() != 3) f.fail("cell", "expected [alpha_deg, beta_deg, d_mm]");
    double c[3];
    for (int i = 0; i < 3; ++i) {
      if (!v[i].is_number()) f.fail("cell", "expected [alpha_deg, beta_deg, d_mm] numbers");
      c[i] = v[i].get<double>();
      if (!(c[i] > 0) || c[i] > 360) f.fail("cell", "cell sizes must be > 0 (and at most 360)");
    }
    n.cell = {c[0], c[1], c[2]};
  }
  if (f.has("coverage")) {
    n.coverage = f.number("coverage");
    if (!(n.coverage > 0 && n.coverage <= 1)) f.fail("coverage", "must be in (0, 1]");
  }
  const std::string model =
      f.string("tip_model", n.tipModel == TipModel::Free ? "free" : "collision");
  if (model == "free")
    n.tipModel = TipModel::Free;
  else if (model == "collision")
    n.tipModel = TipModel::Collision;
  else
    f.fail("tip_model", "expected \"collision\" or \"free\"");
  n.wallMarginMm = f.number("wall_margin_mm", n.wallMarginMm);
  if (n.wallMarginMm < 0) f.fail("wall_margin_mm", "must be >= 0");
  n.vesselMarginMm = f.number("vessel_margin_mm", n.vesselMarginMm);
  if (!(n.vesselMarginMm >= 0 && n.vesselMarginMm <= 20))
    f.fail("vessel_margin_mm", "must be in [0, 20] mm");
  if (f.has("execution_error")) n.executionError = readExecutionError(f, n.executionError);
  const std::string objective = f.string("objective", n.expectedObjective ? "expected" : "greedy");
  if (objective == "greedy")
    n.expectedObjective = false;
  else if (objective == "expected")
    n.expectedObjective = true;
  else
    f.fail("objective",
           "expected \"greedy\" (Algorithm 2.1) or \"expected\" (under the "
           "execution error)");
  return n;
}

std::vector<TargetEntry> targetEntries(const Scenario& s) {
  const JsonFields root = s.fields();
  if (root.has("target") == root.has("targets"))
    root.fail("targets", "exactly one of 'target', 'targets' is needed");
  if (root.has("target")) return {TargetEntry{root, -1, ""}};
  for (const char* k : {"biopsy_site"})
    if (root.has(k)) root.fail(k, "not allowed with 'targets' (each target has its own)");
  const nlohmann::json& list = root.raw("targets");
  constexpr int kMostTargets = 12;  // a staging bronchoscopy samples a handful of stations
  if (!list.is_array() || list.empty() || list.size() > kMostTargets)
    root.fail("targets", "expected a list of 1 to " + std::to_string(kMostTargets) +
                             " objects {name, target, biopsy_site, needles}");
  std::vector<TargetEntry> entries;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string at = "targets[" + std::to_string(i) + "]";
    if (!list[i].is_object()) root.fail(at.c_str(), "expected an object");
    const JsonFields f(list[i], s.path, at);
    f.allowOnly({"name", "target", "biopsy_site", "needles"});
    entries.push_back({f, int(i), f.string("name", "target " + std::to_string(i + 1))});
  }
  return entries;
}

std::string readPrimarySide(const Scenario& s) {
  const JsonFields root = s.fields();
  const std::string side = root.string("primary_side", "");
  if (!side.empty() && side != "right" && side != "left")
    root.fail("primary_side", "expected \"right\" or \"left\" (the primary tumour's side)");
  return side;
}

void overrideNeedles(NeedleSettings& n, std::optional<int> k, std::optional<double> coverage) {
  if (k) {
    if (*k <= 0 || *k > 100) throw inputError("--k", 0, "must be an integer in [1, 100]");
    n.k = *k;
  }
  if (coverage) {
    if (!(*coverage > 0 && *coverage <= 1)) throw inputError("--coverage", 0, "must be in (0, 1]");
    n.coverage = *coverage;
  }
}

}  // namespace endoguide
