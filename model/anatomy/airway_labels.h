#pragma once
// Bronchial names for a centerline graph (trachea, RMB, LMB, RUL, BI, RML,
// RLL, LUL, lingula, LLL, segmental RB1-RB10 / LB1-LB10), either from the
// source's own lobe and segment columns (the Schmidt tree) or by matching
// the graph to an atlas (the Schmidt tree) bifurcation by bifurcation.
//
// Matching works in a frame each tree defines for itself, so a tree turned
// about its trachea, scaled or with coordinates in another convention is
// labelled the same: z = up the trachea, x = from the right to the left main
// bronchus (perpendicular to the trachea), y = z x x (posterior). Which main
// bronchus is the right one is decided by anatomy (the right is shorter and
// steeper), with the LPS x axis (patient left) as a tie-breaker.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "model/anatomy/centerline.h"

namespace endoguide {

struct BranchLabel {
  std::string name;       // "trachea", "RMB", "RB1", ...; "" where unnamed or unsure
  std::string within;     // the nearest named branch at or above this one ("" if none)
  std::string side;       // "right", "left", "" (trachea)
  double confidence = 0;  // [0, 1]; 1 for labels read from the source
  int atlasBranch = -1;   // index of the matched atlas branch, -1 if unmatched
};

struct AirwayLabels {
  std::vector<BranchLabel> branches;  // (graph.branches.size()) one per branch index
  std::string method;                 // "source" (lobe/segment columns) or "atlas"
  int rightMainBronchus = -1;         // branch index, -1 if the tree has no main carina
  int leftMainBronchus = -1;          // branch index, -1 if the tree has no main carina
  std::string sideCue;                // what decided right from left, in words

  // The branch index carrying `name`, -1 if none does.
  int find(const std::string& name) const;
};

// True if the graph carries lobe/segment labels below its main bronchi.
bool hasSourceLabels(const CenterlineGraph& graph);

// Names from the source's lobe (1 RUL, 2 RML, 3 RLL, 4 LUL, 5 LLL) and
// segment columns, as the Schmidt tree codes them.
AirwayLabels labelsFromSource(const CenterlineGraph& graph);

// Names by matching `graph` to a labelled `atlas`. Labels below
// `minConfidence` are cleared (the confidence stays in the result).
AirwayLabels labelsByAtlas(const CenterlineGraph& graph, const CenterlineGraph& atlas,
                           const AirwayLabels& atlasLabels, double minConfidence = 0.5);

// The source's labels where it has them, else the built-in Schmidt tree as
// the atlas (read once per process).
AirwayLabels labelAirway(const CenterlineGraph& graph);

// {"method", "side_cue", "branches": [{"branch" (the source's id), "name",
// "within", "side", "confidence"}]} for every named branch and every branch
// of generations 1-3 (named or not: its confidence says how sure).
nlohmann::json labelsToJson(const CenterlineGraph& graph, const AirwayLabels& labels);

}  // namespace endoguide
