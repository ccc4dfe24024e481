// The scenario's instrument keys: "endoscope", "start", "route", "model", "insertion".
#include "model/scenario/instrument_scenario.h"

#include <cmath>

#include "model/base/error.h"
#include "model/base/resource_limits.h"

namespace endoguide {

namespace {

long readLong(const JsonFields& f, const char* key, long fallback) {
  if (!f.has(key)) return fallback;
  const auto& v = f.raw(key);
  if (!v.is_number_integer() || v.get<long>() < 1) f.fail(key, "expected an integer >= 1");
  return v.get<long>();
}

StartPose readStart(const JsonFields& f, const Airway& airway) {
  f.allowOnly({"position_mm", "direction", "x_axis"});
  StartPose s = defaultStartPose(airway);
  Eigen::Matrix3d R = s.worldFromStart.linear();
  if (f.has("position_mm")) s.worldFromStart.translation() = f.vector3("position_mm");
  if (!(airway.sdf.value(s.worldFromStart.translation()) < 0))
    f.fail("position_mm", "the start lies outside the lumen");
  Eigen::Vector3d z = R.col(2), x = R.col(0);
  if (f.has("direction")) {
    z = f.vector3("direction");
    if (!(z.norm() > 1e-9)) f.fail("direction", "must not be zero");
    z.normalize();
  }
  if (f.has("x_axis")) x = f.vector3("x_axis");
  x -= z * z.dot(x);
  if (!(x.norm() > 1e-6)) {
    if (f.has("x_axis")) f.fail("x_axis", "must not be parallel to the direction");
    Eigen::Index axis;
    z.cwiseAbs().minCoeff(&axis);
    x = Eigen::Vector3d::Unit(axis) - z * z[axis];
  }
  x.normalize();
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  s.worldFromStart.linear() = R;
  return s;
}

BoundingTube readRoute(const JsonFields& root, const Airway& airway) {
  const CenterlineGraph& g = airway.centerline;
  const auto& v = root.raw("route");
  auto byId = [&](long id, const JsonFields& f, const char* key) {
    const int index = g.indexOfId(int(id));
    if (index < 0) f.fail(key, "no branch with id " + std::to_string(id));
    return routeToBranch(g, index);
  };
  if (v.is_number_integer()) return BoundingTube(g, byId(v.get<long>(), root, "route"), 3.0);
  const JsonFields f = root.object("route");
  f.allowOnly({"branch", "point_mm", "margin_mm"});
  const double margin = f.number("margin_mm", 3.0);
  if (!(margin >= 0)) f.fail("margin_mm", "must be >= 0");
  if (f.has("branch") == f.has("point_mm")) f.fail("branch", "exactly one of 'branch', 'point_mm'");
  if (f.has("branch")) {
    if (!f.raw("branch").is_number_integer()) f.fail("branch", "expected a branch id (integer)");
    return BoundingTube(g, byId(f.raw("branch").get<long>(), f, "branch"), margin);
  }
  return BoundingTube(g, routeToPoint(g, f.vector3("point_mm")), margin);
}

}  // namespace

ModelParams readModelParams(const JsonFields& f, const EndoscopeSpec& spec) {
  f.allowOnly({"method", "u", "v", "theta_deg", "n_prime", "k", "p", "p_last_segment", "workspace",
               "closure_links", "bending_joints", "max_recursive_calls", "uv_approx",
               "active_bending", "sample_spacing_mm", "threads"});
  ModelParams p;
  const std::string method = f.string("method", "approx");
  if (method == "exact")
    p.method = ModelMethod::Exact;
  else if (method != "approx")
    f.fail("method", "expected \"approx\" or \"exact\"");
  // Types here; ranges in the one check of the model layer (model_params.h).
  p.u = f.integer("u", 0);
  if (f.has("u") && p.u == 0) f.fail("u", "must be an integer in [1, 64]");
  p.v = f.integer("v", 0);
  if (f.has("v") && p.v == 0) f.fail("v", "must be an integer in [1, 64]");
  if (f.has("theta_deg")) p.thetaDeg = f.positive("theta_deg", 0);
  p.nPrime = f.integer("n_prime", p.nPrime);
  p.k = f.integer("k", std::min(p.k, std::max(1, p.nPrime)));
  p.p = f.integer("p", p.p);
  checkLimit(f.file(), "field '" + f.pathOf("p") + "'", p.p, kMaxSelectivity);
  p.pLastSegment = f.integer("p_last_segment", 0);
  if (f.has("p_last_segment") && p.pLastSegment == 0)
    f.fail("p_last_segment", "must be an integer in [1, 100000]");
  const std::string workspace = f.string("workspace", "last_segment");
  if (workspace == "beam")
    p.workspace = Workspace::Beam;
  else if (workspace != "last_segment")
    f.fail("workspace", "expected \"last_segment\" or \"beam\"");
  p.closureLinks = f.integer("closure_links", 0);
  if (f.has("closure_links") && p.closureLinks == 0)
    f.fail("closure_links", "must be an integer in [1, n_prime]");
  const std::string joints = f.string("bending_joints", "same");
  if (joints == "flexibility")
    p.bendingJoints = BendingJoints::Flexibility;
  else if (joints != "same")
    f.fail("bending_joints", "expected \"same\" or \"flexibility\"");
  p.maxRecursiveCalls = readLong(f, "max_recursive_calls", p.maxRecursiveCalls);
  p.uvApprox = f.boolean("uv_approx", p.uvApprox);
  p.activeBending = f.boolean("active_bending", p.activeBending);
  if (f.has("sample_spacing_mm")) p.sampleSpacingMm = f.positive("sample_spacing_mm", 1);
  p.threads = f.integer("threads", 0);
  checkModelParams(p, spec, f.file());
  return p;
}

InstrumentScenario readInstrumentScenario(const Scenario& scenario, const Airway& airway) {
  const JsonFields root = scenario.fields();
  InstrumentScenario s;
  if (!root.has("endoscope")) root.fail("endoscope", "missing (a spec path or an inline object)");
  const auto& e = root.raw("endoscope");
  if (e.is_string()) {
    s.spec = readEndoscopeSpec(scenario.resolve(e.get<std::string>()));
  } else if (e.is_object()) {
    s.spec = endoscopeSpecFromJson(e, scenario.path, "endoscope");
  } else {
    root.fail("endoscope", "expected a spec path or an object");
  }
  s.start = root.has("start") ? readStart(root.object("start"), airway) : defaultStartPose(airway);
  if (root.has("route")) s.tube.emplace(readRoute(root, airway));
  s.params =
      root.has("model")
          ? readModelParams(root.object("model"), s.spec)
          : readModelParams(JsonFields(nlohmann::json::object(), scenario.path, "model"), s.spec);
  if (root.has("insertion")) {
    const JsonFields f = root.object("insertion");
    f.allowOnly({"depth_mm", "from_mm", "to_mm", "step_mm"});
    if (f.has("depth_mm")) s.depthMm = f.positive("depth_mm", 1);
    if (f.has("from_mm")) s.fromMm = f.positive("from_mm", 1);
    if (f.has("to_mm")) s.toMm = f.positive("to_mm", 1);
    if (f.has("step_mm")) s.stepMm = f.positive("step_mm", 1);
    for (const char* key : {"depth_mm", "from_mm", "to_mm"})
      if (f.has(key) && f.number(key) > s.spec.shaftLength)
        f.fail(key, "beyond the instrument's working length of " +
                        std::to_string(s.spec.shaftLength) + " mm");
  }
  return s;
}

}  // namespace endoguide
