#pragma once
// What `endoguide reach` writes: reach.json, branches.csv (one row per
// branch), summary.csv (per lobe and segment) and the external views of the
// tree coloured by reachability (reached green, partial amber, never red)
// from the front and from the side, PNG and SVG. Fields: planning/README.md.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "model/anatomy/airway.h"
#include "model/instrument/reachability.h"

namespace endoguide {

// "RUL", "RML", "RLL", "LUL", "LLL" for the Schmidt tree's lobe codes 1-5; "" otherwise.
std::string lobeName(int lobe);

nlohmann::json reachJson(const ReachMap& map, const Airway& airway, const std::string& endoscope,
                         const ReachOptions& options);

// Writes everything into `dir` (created), each file atomically; returns the paths.
std::vector<std::filesystem::path> writeReachOutputs(const ReachMap& map, const Airway& airway,
                                                     const nlohmann::json& json,
                                                     const std::string& title,
                                                     const std::filesystem::path& dir);

}  // namespace endoguide
