#pragma once
// What a protocol run writes: protocol.json, scans.csv, protocol.pdf and
// views/*.png, each atomically, after all planning is done (a failed run
// writes nothing).
#include <filesystem>
#include <nlohmann/json.hpp>
#include <vector>

#include "planning/protocol.h"
#include "planning/protocol_sheet.h"

namespace endoguide {

// protocol.json (documented in assets/scenarios/README.md, "TBNA protocol").
nlohmann::json protocolJson(const Protocol& p);

// The values the protocol rests on that are neither in the text nor from a
// datasheet: the model's and the endoscope spec's (protocol.json "assumptions").
std::vector<std::string> protocolAssumptions(const Protocol& p);

// The A4 sheet's content.
ProtocolSheet protocolSheet(const Protocol& p);

// Writes everything into `dir` (created); returns the paths written.
std::vector<std::filesystem::path> writeProtocolOutputs(const Protocol& p,
                                                        const std::filesystem::path& dir);

// The short table printed at the end of `plan` / `demo`.
std::string protocolSummaryText(const Protocol& p);

}  // namespace endoguide
