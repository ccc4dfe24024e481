#include "model/instrument/instrument_json.h"

#include "model/base/json_fields.h"

namespace endoguide {

const char* linkPartName(LinkPart part) {
  switch (part) {
    case LinkPart::Shaft:
      return "shaft";
    case LinkPart::Sleeve1:
      return "sleeve1";
    case LinkPart::Bending:
      return "bending";
    case LinkPart::Sleeve2:
      return "sleeve2";
  }
  return "shaft";
}

nlohmann::json tipToJson(const InstrumentShape& s) {
  const Eigen::Isometry3d tip = s.worldFromTip();
  return {{"position_mm", toJson(tip.translation())}, {"direction", toJson(tip.linear().col(2))}};
}

nlohmann::json shapeToJson(const InstrumentShape& s) {
  nlohmann::json links = nlohmann::json::array();
  for (int i = 0; i < s.links(); ++i)
    links.push_back({{"part", linkPartName(s.part[i])},
                     {"origin_mm", toJson(s.worldFromLink[i].translation())},
                     {"z_axis", toJson(s.worldFromLink[i].linear().col(2))},
                     {"x_axis", toJson(s.worldFromLink[i].linear().col(0))},
                     {"length_mm", s.length[i]},
                     {"diameter_mm", s.diameter[i]}});
  return {{"energy", s.energy},
          {"bending_energy", s.bendingEnergy},
          {"torsion_energy", s.torsionEnergy},
          {"min_clearance_mm", s.minClearance},
          {"links", links},
          {"tip", tipToJson(s)}};
}

nlohmann::json simulationToJson(const SimulationResult& r, const ModelParams& p,
                                const EndoscopeSpec& spec) {
  nlohmann::json shapes = nlohmann::json::array();
  for (const InstrumentShape& s : r.shapes) shapes.push_back(shapeToJson(s));
  return {{"depth_mm", r.depthMm},
          {"method", p.method == ModelMethod::Exact ? "exact" : "approx"},
          {"endoscope", spec.name},
          {"params", modelParamsToJson(p, spec)},
          {"recursive_calls", r.recursiveCalls},
          {"elapsed_ms", r.elapsedMs},
          {"stuck", r.stuck},
          {"links", r.links},
          {"segments", r.segments},
          {"shapes", shapes}};
}

nlohmann::json insertionToJson(const InsertionResult& r, const ModelParams& p,
                               const EndoscopeSpec& spec) {
  nlohmann::json steps = nlohmann::json::array();
  for (const InsertionStep& s : r.steps) {
    nlohmann::json step = {
        {"depth_mm", s.depthMm},
        {"energy", s.result.stuck ? nlohmann::json() : nlohmann::json(s.result.shapes[0].energy)},
        {"recursive_calls", s.result.recursiveCalls},
        {"elapsed_ms", s.result.elapsedMs},
        {"stuck", s.result.stuck},
        {"links", s.result.links},
        {"tip", s.result.stuck ? nlohmann::json() : tipToJson(s.result.shapes[0])}};
    steps.push_back(step);
  }
  return {{"endoscope", spec.name},
          {"method", p.method == ModelMethod::Exact ? "exact" : "approx"},
          {"params", modelParamsToJson(p, spec)},
          {"steps", steps},
          {"last_reachable_mm",
           r.lastReachableMm >= 0 ? nlohmann::json(r.lastReachableMm) : nlohmann::json()},
          {"stuck", r.stuck},
          {"stuck_at_mm", r.stuck ? nlohmann::json(r.stuckAtMm) : nlohmann::json()},
          {"recursive_calls", r.recursiveCalls},
          {"total_ms", r.totalMs}};
}

}  // namespace endoguide
