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

// protocol.json (documented in assets/scenarios/README.md, "TBNA protocol"):
// the shared fields (scenario, scope, registration, records), the first
// target's fields at the top level as for a single target, and "targets":
// every target's block in the staging order.
nlohmann::json protocolJson(const std::vector<Protocol>& plans);

// The values the protocol rests on that are neither in the text nor from a
// datasheet: the model's and the endoscope spec's (protocol.json "assumptions").
std::vector<std::string> protocolAssumptions(const Protocol& p);

// The A4 sheet's content for one target's block; for several, one block each
// (the order said on the first).
ProtocolSheet protocolSheet(const Protocol& p);
std::vector<ProtocolSheet> protocolSheets(const std::vector<Protocol>& plans);

// Writes everything into `dir` (created); returns the paths written. Several
// targets: views/target-<i>-*.png and target-<i>-scans.csv, one PDF and one JSON.
std::vector<std::filesystem::path> writeProtocolOutputs(const std::vector<Protocol>& plans,
                                                        const std::filesystem::path& dir);

// The short table printed at the end of `plan` / `demo` (per target).
std::string protocolSummaryText(const Protocol& p);
std::string protocolSummaryText(const std::vector<Protocol>& plans);

}  // namespace endoguide
