#pragma once
// The scenario keys the protocol reads (assets/scenarios/README.md,
// "TBNA protocol"): "target", "biopsy_site", "needles", or "targets" (a list
// of such objects, each with an optional "name") and "primary_side".
// Validated with the field's path in every message. `holder` is the object
// that holds the keys: the scenario's root, or one element of "targets".
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "model/anatomy/airway.h"
#include "model/scenario/scenario.h"
#include "planning/execution_error.h"
#include "planning/needle_grid.h"
#include "planning/needle_scans.h"
#include "planning/target.h"

namespace endoguide {

struct TargetInput {
  std::optional<TargetEllipsoid>
      ellipsoid;     // "center_mm", "semi_axes_mm" | "radius_mm", "axes", "points", "seed"
  std::string mesh;  // "mesh": lesion surface file (resolved), else ""
  std::optional<Eigen::Vector3d> ctSeed;  // "ct_seed_mm": a lesion seed in the anatomy's CT, mm
  std::string ct;                         // that CT (resolved), with "ct_seed_mm"
  double windowLoHu = -400, windowHiHu = 400;  // "window_hu": the lesion's HU window
  int points = 5000;                           // |T^Delta|
  std::uint64_t seed = 1;                      // sampling seed
  std::string description;                     // for the sheet's footer
  std::string field = "target";                // its path in the scenario, for messages
};

struct BiopsySiteInput {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // where the tip goes, world mm
  int branch = -1;                                  // branch index (not id) containing it
  std::string description;                          // "branch 12, 20 mm" or "point (x, y, z)"
};

struct NeedleSettings {
  int k = 5;            // most needles on the protocol (up to five aspirations are safe, Section 3)
  NeedleCellSize cell;  // [deg, deg, mm]
  double coverage = 0.99;  // stop once the cumulative probability reaches this; set-cover goal
  TipModel tipModel = TipModel::Collision;  // "tip_model": "collision" (f_coll) | "free" (f_free)
  double wallMarginMm = 0;                  // f_coll: clearance of the tip's axis from the wall, mm
  // "execution_error": the operator's error the needles are assessed (and, with objective
  // "expected", chosen) under; default Experiment 3.6's average ranges.
  ExecutionError executionError = experiment36Average();
  bool expectedObjective = false;  // "objective": "greedy" (Algorithm 2.1) | "expected"
  double vesselMarginMm = 2;       // "vessel_margin_mm": scans whose track comes closer to a vessel
                                   // of the contrast CT are left out, mm
};

// "target" (required). InputError for a missing or malformed field.
TargetInput readTargetInput(const Scenario& scenario, const JsonFields& holder);
// The target's points T^Delta, checked against the anatomy: InputError if
// the target's centre is inside the lumen or any point lies outside the anatomy's grid.
std::vector<Eigen::Vector3d> targetPoints(const TargetInput& target, const Scenario& scenario,
                                          const Airway& airway);

// "biopsy_site": {"point_mm"} or {"branch" (id), "offset_mm" (along it from its start)}.
// Absent: the centerline point nearest to the target. InputError if outside the lumen.
BiopsySiteInput readBiopsySite(const JsonFields& holder, const Airway& airway,
                               const Eigen::Vector3d& targetCenter);

// "needles": {"k", "cell", "coverage", "tip_model", "wall_margin_mm", "execution_error",
// "objective", "vessel_margin_mm"}; each key absent:
// `fallback`'s (a target's "needles" over the scenario's, over the defaults).
NeedleSettings readNeedleSettings(const JsonFields& holder, const NeedleSettings& fallback = {});

// One target of a scenario: where its keys are and what it is called.
struct TargetEntry {
  JsonFields holder;   // the object with "target", "biopsy_site", "needles"
  int fileIndex = -1;  // position in "targets" (0-based); -1 for a lone "target"
  std::string name;    // "name", else "target <fileIndex + 1>" (or "" for a lone target)
};

// "target" (one) or "targets" (a non-empty list, at most 12): exactly one of the two.
// The elements allow "name", "target", "biopsy_site", "needles".
std::vector<TargetEntry> targetEntries(const Scenario& scenario);

// "primary_side": "right" | "left" | absent ("").
std::string readPrimarySide(const Scenario& scenario);

// Command-line overrides (--k, --coverage), checked like the scenario's fields.
void overrideNeedles(NeedleSettings& settings, std::optional<int> k,
                     std::optional<double> coverage);

}  // namespace endoguide
