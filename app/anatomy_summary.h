#pragma once
// The summary `inspect` and `demo` print and write.
#include <nlohmann/json.hpp>
#include <string>

#include "model/anatomy/airway.h"

namespace endoguide::app {

nlohmann::json anatomySummary(const Airway& airway);
std::string anatomySummaryText(const Airway& airway);

}  // namespace endoguide::app
