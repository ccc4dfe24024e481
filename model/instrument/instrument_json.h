#pragma once
// Instrument shapes and simulation results as JSON (the fields of
// `endoguide simulate` / `insert`, assets/scenarios/README.md), mm and unit vectors.
#include <nlohmann/json.hpp>

#include "model/instrument/instrument_model.h"

namespace endoguide {

const char* linkPartName(LinkPart part);  // "shaft", "sleeve1", "bending", "sleeve2"

// {energy, bending_energy, torsion_energy, min_clearance_mm, links: [...], tip: {...}}
nlohmann::json shapeToJson(const InstrumentShape& shape);
// {position_mm, direction}
nlohmann::json tipToJson(const InstrumentShape& shape);
// {depth_mm, method, params, recursive_calls, elapsed_ms, stuck, links, segments, shapes}
nlohmann::json simulationToJson(const SimulationResult& result, const ModelParams& params,
                                const EndoscopeSpec& spec);
// {steps: [{depth_mm, energy, recursive_calls, elapsed_ms, stuck, tip}], last_reachable_mm, ...}
nlohmann::json insertionToJson(const InsertionResult& result, const ModelParams& params,
                               const EndoscopeSpec& spec);

}  // namespace endoguide
