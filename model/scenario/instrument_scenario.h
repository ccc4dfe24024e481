#pragma once
// The scenario's instrument section (assets/scenarios/README.md):
// "endoscope" (spec path relative to the scenario, or an inline object),
// "start" {"position_mm", "direction", "x_axis"}, "route" (branch id,
// {"branch": id, "margin_mm"} or {"point_mm": [x,y,z], "margin_mm"}),
// "model" {...ModelParams keys}, "insertion" {"depth_mm", "from_mm", "to_mm", "step_mm"}.
#include "model/base/json_fields.h"
#include "model/instrument/instrument_model.h"
#include "model/scenario/scenario.h"

namespace endoguide {

// Selectivity p ("model.p", simulate --p): shapes kept per segment. The
// dissertation works with tens to hundreds; beyond this a search takes hours.
constexpr int kMaxSelectivity = 10000;

InstrumentScenario readInstrumentScenario(const Scenario& scenario, const Airway& airway);

// ModelParams from a JSON object ("model" key); InputError naming the field.
ModelParams readModelParams(const JsonFields& fields, const EndoscopeSpec& spec);

}  // namespace endoguide
