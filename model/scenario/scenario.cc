#include "model/scenario/scenario.h"

#include <algorithm>

#include "model/anatomy/branch_table.h"
#include "model/anatomy/mesh_airway.h"
#include "model/anatomy/phantoms.h"
#include "model/base/error.h"
#include "model/base/resource_limits.h"
#include "model/base/text_format.h"
#include "model/ct/ct_airway.h"
#include "model/ct/ct_io.h"

namespace endoguide {

namespace fs = std::filesystem;

namespace {

Airway loadTree(const std::string& path, double scale, AirwayOptions options) {
  if (!fs::exists(path)) throw inputError(path, 0, "file not found");
  options.sourceKind = "branch table";
  return airwayFromCenterline(readBranchTable(path, scale), path, options);
}

Airway loadMesh(const std::string& path, double scale, AirwayOptions options) {
  if (!fs::exists(path)) throw inputError(path, 0, "file not found");
  options.sourceKind = "mesh";
  return airwayFromMesh(readSurfaceMesh(path, scale), path, options);
}

Airway loadPhantom(const JsonFields& a, const AirwayOptions& options) {
  const std::string name = a.string("phantom");
  a.allowOnly({"phantom", "length_mm", "radius_mm", "bend_radius_mm", "angle_deg", "entry_mm",
               "sdf_spacing_mm", "reference_above_carina_mm", "breathing"});
  TubeParameters p;
  p.length = a.positive("length_mm", name == "bent" ? 100 : p.length);
  p.radius = a.positive("radius_mm", p.radius);
  p.bendRadius = a.positive("bend_radius_mm", p.bendRadius);
  p.angleDeg = a.positive("angle_deg", p.angleDeg);
  // Phantom sizes (mm, deg), generous for a body: the M-path is 1050 mm long.
  const auto bound = [&](const char* key, double value, double limit) {
    checkLimit(a.file(), "field '" + a.pathOf(key) + "'", value, limit);
  };
  bound("length_mm", p.length, 5000);
  bound("radius_mm", p.radius, 500);
  bound("bend_radius_mm", p.bendRadius, 5000);
  bound("angle_deg", p.angleDeg, 360);
  if (name == "straight") return straightTube(p, options);
  if (name == "bent") return bentTube(p, options);
  if (name == "m-path") return mPath(options);
  if (name == "lung") return lungPhantom(options);
  a.fail("phantom", "unknown phantom '" + name + "' (m-path, straight, bent, lung)");
}

}  // namespace

std::string Scenario::resolve(const std::string& relative) const {
  const fs::path p(relative);
  return p.is_absolute() ? relative : (baseDir / p).lexically_normal().string();
}

Scenario readScenario(const std::string& path) {
  Scenario s;
  s.path = path;
  s.baseDir = fs::absolute(path).parent_path();
  s.json = readJsonFile(path);
  s.fields().allowOnly({"name", "description", "anatomy", "endoscope", "start", "route", "model",
                        "insertion", "target", "targets", "primary_side", "biopsy_site", "needles",
                        "planning", "render"});
  if (!s.json.contains("anatomy")) s.fields().fail("anatomy", "missing");
  return s;
}

Airway loadScenarioAnatomy(const Scenario& scenario, AirwayOptions options, double scale) {
  const JsonFields a = scenario.fields().object("anatomy");
  if (a.has("entry_mm")) options.entry = a.vector3("entry_mm");
  if (a.has("sdf_spacing_mm")) options.sdfSpacing = a.positive("sdf_spacing_mm", 0.5);
  if (a.has("reference_above_carina_mm")) {
    options.referenceAboveCarinaMm = a.number("reference_above_carina_mm", kReferenceAboveCarinaMm);
    if (!(options.referenceAboveCarinaMm >= 0 && options.referenceAboveCarinaMm <= 300))
      a.fail("reference_above_carina_mm", "must be in [0, 300] mm (0: no proximal extension)");
  }
  const int sources =
      int(a.has("tree")) + int(a.has("mesh")) + int(a.has("phantom")) + int(a.has("ct"));
  if (sources != 1) a.fail("tree", "exactly one of 'tree', 'mesh', 'phantom', 'ct' is needed");
  if (a.has("phantom")) return loadPhantom(a, options);
  if (a.has("ct")) {
    a.allowOnly(
        {"ct", "seed_mm", "entry_mm", "sdf_spacing_mm", "reference_above_carina_mm", "breathing"});
    const auto seed = a.has("seed_mm") ? std::optional(a.vector3("seed_mm")) : std::nullopt;
    return loadCtAnatomy(scenario.resolve(a.string("ct")), seed, options);
  }
  // "breathing" is the planner's (planning/breathing.h): the Airway is the CT's phase.
  a.allowOnly({"tree", "mesh", "scale", "entry_mm", "sdf_spacing_mm", "reference_above_carina_mm",
               "breathing"});
  const double s = scale > 0 ? scale : a.positive("scale", 1.0);
  if (a.has("tree")) return loadTree(scenario.resolve(a.string("tree")), s, options);
  return loadMesh(scenario.resolve(a.string("mesh")), s, options);
}

std::optional<CtMetadata> scenarioCtMetadata(const Scenario& scenario) {
  const JsonFields a = scenario.fields().object("anatomy");
  if (!a.has("ct")) return std::nullopt;
  return readCtMetadata(scenario.resolve(a.string("ct")));
}

std::string scenarioCtPath(const Scenario& scenario) {
  const JsonFields a = scenario.fields().object("anatomy");
  return a.has("ct") ? scenario.resolve(a.string("ct")) : "";
}

Airway loadAnatomyFile(const std::string& path, AirwayOptions options, double scale) {
  if (!fs::exists(path)) throw inputError(path, 0, "file not found");
  if (!(scale >= 0)) throw inputError(path, 0, "field 'scale': must be > 0");
  const std::string ext = lowerExtension(path);
  if (ext == ".json") return loadScenarioAnatomy(readScenario(path), options, scale);
  if (isCtPath(path)) return loadCtAnatomy(path, std::nullopt, options);
  if (ext == ".csv") return loadTree(path, scale > 0 ? scale : 1.0, options);
  return loadMesh(path, scale > 0 ? scale : 1.0, options);
}

}  // namespace endoguide
