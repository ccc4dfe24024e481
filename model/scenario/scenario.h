#pragma once
// Scenario files (assets/scenarios/README.md): JSON, paths relative to the
// file. Each layer reads its own section; this file knows the top-level
// keys and the anatomy section.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "model/anatomy/airway.h"
#include "model/base/json_fields.h"
#include "model/ct/ct_volume.h"

namespace endoguide {

struct Scenario {
  std::string path;               // the scenario file, as given
  std::filesystem::path baseDir;  // relative paths in the file resolve against this
  nlohmann::json json;            // the whole document

  JsonFields fields() const { return JsonFields(json, path, ""); }
  std::string resolve(const std::string& relative) const;
};

// Reads and checks the top-level keys of a scenario.
Scenario readScenario(const std::string& path);

// The Airway the scenario's "anatomy" names. `scale` > 0 overrides its scale.
Airway loadScenarioAnatomy(const Scenario& scenario, AirwayOptions options = {}, double scale = 0);

// The header records (patient, study, date, slice thickness, contrast) of
// the scenario's CT anatomy ("anatomy.ct"), read from the header only;
// nullopt if the anatomy is not a CT.
std::optional<CtMetadata> scenarioCtMetadata(const Scenario& scenario);

// The scenario's CT file ("anatomy.ct", resolved), or "" if the anatomy is not a CT.
std::string scenarioCtPath(const Scenario& scenario);

// An Airway straight from an anatomy file: branch table (.csv), mesh, or a
// scenario (.json). `scale` > 0 scales it.
Airway loadAnatomyFile(const std::string& path, AirwayOptions options = {}, double scale = 0);

}  // namespace endoguide
