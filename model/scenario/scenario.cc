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
#include "model/scenario/anatomy_cache.h"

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
  // A phantom has no file of its own: its errors (sdf_spacing_mm too fine for
  // the voxel limit or the memory budget) name the scenario and the field.
  try {
    if (name == "straight") return straightTube(p, options);
    if (name == "bent") return bentTube(p, options);
    if (name == "m-path") return mPath(options);
    if (name == "lung") return lungPhantom(options);
  } catch (const InputError& e) {
    throw inputError(a.file(), 0, "field '" + a.pathOf("phantom") + "': " + e.what());
  }
  a.fail("phantom", "unknown phantom '" + name + "' (m-path, straight, bent, lung)");
}

// The cache key's part for the options: every field of AirwayOptions.
nlohmann::json optionsKey(const AirwayOptions& o) {
  nlohmann::json j = {{"sdf_spacing", o.sdfSpacing},
                      {"band", o.band},
                      {"entry", nullptr},
                      {"surface", o.buildSurface},
                      {"max_voxels", o.maxVoxels},
                      {"reference_above_carina", o.referenceAboveCarinaMm},
                      {"kind", o.sourceKind}};
  if (o.entry) j["entry"] = {o.entry->x(), o.entry->y(), o.entry->z()};
  return j;
}

// The files a source reads, by path, with their content hashes: the file
// (a DICOM folder: every file in it); a MetaImage or detached NRRD header
// also reads its data file, which sits beside it under the header's stem
// (x.mhd + x.raw, x.nhdr + x.raw.gz): every such file is hashed.
nlohmann::json filesKey(const std::string& path) {
  nlohmann::json files = nlohmann::json::object();
  files[path] = contentHash(path);
  const std::string ext = lowerExtension(path);
  if ((ext == ".mhd" || ext == ".nhdr") && !fs::is_directory(path)) {
    const fs::path p(path);
    const std::string prefix = p.stem().string() + ".";
    const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string name = e.path().filename().string();
      if (e.is_regular_file() && e.path().filename() != p.filename() &&
          name.compare(0, prefix.size(), prefix) == 0)
        files[e.path().string()] = contentHash(e.path());
    }
  }
  return files;
}

// Everything that changes a scenario's Airway (anatomy_cache.h adds the
// program's part): the anatomy section (but "breathing", which is the
// planner's), the folder its paths resolve against, the files it reads,
// the scale override and the options. Throws for an anatomy it cannot
// read; the caller then builds, which names the error.
std::string scenarioAnatomyKey(const Scenario& scenario, const AirwayOptions& options,
                               double scale) {
  nlohmann::json anatomy = scenario.json.at("anatomy");
  if (!anatomy.is_object()) throw std::runtime_error("anatomy: not an object");
  anatomy.erase("breathing");
  nlohmann::json files = nlohmann::json::object();
  for (const char* source : {"tree", "mesh", "ct"})
    if (anatomy.contains(source))
      files = filesKey(scenario.resolve(anatomy[source].get<std::string>()));
  const nlohmann::json key = {{"call", "scenario"},
                              {"anatomy", anatomy},
                              {"base", scenario.baseDir.string()},
                              {"scale", scale},
                              {"options", optionsKey(options)},
                              {"files", files}};
  return key.dump();
}

Airway buildScenarioAnatomy(const Scenario& scenario, AirwayOptions options, double scale) {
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

Airway buildAnatomyFile(const std::string& path, const AirwayOptions& options, double scale) {
  if (isCtPath(path)) return loadCtAnatomy(path, std::nullopt, options);
  if (lowerExtension(path) == ".csv") return loadTree(path, scale > 0 ? scale : 1.0, options);
  return loadMesh(path, scale > 0 ? scale : 1.0, options);
}

// cachedAirway(key(), build) when the cache is on and the key can be made.
template <class Key, class Build>
Airway maybeCached(Key&& key, Build&& build) {
  if (!anatomyCache().enabled) return build();
  std::string k;
  try {
    k = key();
  } catch (const std::exception&) {
    return build();  // an unreadable source: the build names what is wrong
  }
  return cachedAirway(k, build);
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
  return maybeCached([&] { return scenarioAnatomyKey(scenario, options, scale); },
                     [&] { return buildScenarioAnatomy(scenario, options, scale); });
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
  if (lowerExtension(path) == ".json")
    return loadScenarioAnatomy(readScenario(path), options, scale);
  return maybeCached(
      [&] {
        const nlohmann::json key = {{"call", "file"},
                                    {"path", path},
                                    {"scale", scale},
                                    {"options", optionsKey(options)},
                                    {"files", filesKey(path)}};
        return key.dump();
      },
      [&] { return buildAnatomyFile(path, options, scale); });
}

}  // namespace endoguide
