#pragma once
// Breathing (Section 3.4, issue 15): plan on an ensemble of anatomies
// instead of one. From the scenario's anatomy (the CT's breathing state, an
// assumption the scenario states) K deformed copies at states spread over
// the breathing cycle (model/anatomy/breathing.h); the candidate shapes of
// every copy at the protocol's insertion depth, with the target moved with
// the tissue, make one position domain P (each phase weighted by its share
// of the cycle); k-coverage runs on that union, and each needle's
// probability is reported per phase.
//
// Scenario: "anatomy": {..., "breathing": {"phases": K, "amplitude": A,
// "ct_phase": "expiration" | "inspiration"}} (assets/scenarios/README.md).
#include <Eigen/Core>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "model/anatomy/airway.h"
#include "model/anatomy/breathing.h"
#include "model/instrument/instrument_model.h"
#include "model/scenario/scenario.h"
#include "planning/needle_grid.h"
#include "planning/scans.h"

namespace endoguide {

struct BreathingSettings {
  int phases = 1;              // K, 1..kMaxBreathingPhases (1: the CT's anatomy only)
  double amplitude = 0.05;     // branch lengths at full inspiration / full expiration - 1
  bool ctInspiration = false;  // the CT's state: false full expiration (b = 0), true inspiration
  // The anatomy is a capsule union ("tree", "phantom"): a state is rebuilt from its deformed
  // centerline exactly. Else (a mesh's or CT's lumen) its SDF is warped (deformSdf).
  bool capsules = true;
};
constexpr int kMaxBreathingPhases = 9;

// "anatomy.breathing" (nullopt when absent). InputError naming the file and the key.
std::optional<BreathingSettings> readBreathing(const Scenario& scenario);

struct BreathingPhase {
  std::string name;   // "expiration", "inspiration", "mid-breath", "b = 0.25"; the CT's + " (CT)"
  double state = 0;   // b in [0, 1]: 0 full expiration, 1 full inspiration
  double scale = 1;   // branch lengths (and radii) relative to the CT's
  double weight = 1;  // its share of the breathing cycle (the weights add up to 1)
};

// K states b_j evenly spaced over [0, 1], the CT's first (j = 0: b = 0 for an expiration CT,
// then upward; 1 for an inspiration CT, then downward). Weights: the time a sinusoidal
// breathing cycle, volume (1 - cos wt) / 2, spends nearest to each state (the arcsine law:
// 1/2 each for K = 2, 1/3 each for K = 3). K = 1 or amplitude 0: the CT's state, weight 1.
std::vector<BreathingPhase> breathingPhases(const BreathingSettings& settings);

// The phases' anatomies. Phase 0 is the CT's own Airway (referenced, not copied); the others
// are rebuilt from its deformed centerline (airwayFromCenterline, the CT's SDF spacing) or, for
// a mesh or CT lumen, its SDF warped (deformSdf) with the deformed centerline; no surface (they
// are not rendered). Through the anatomy cache when it is on. `threads` as parallelTasks; the
// result does not depend on it.
class BreathingAnatomies {
 public:
  BreathingAnatomies(const Airway& ct, const BreathingSettings& settings, int threads = 0);
  int size() const { return int(phases_.size()); }
  const std::vector<BreathingPhase>& phases() const { return phases_; }
  const Airway& airway(int phase) const { return phase == 0 ? ct_ : rebuilt_[phase - 1]; }
  const CenterlineDeformation& deformation(int phase) const { return deformations_[phase]; }
  // Where a point of the CT's anatomy is in `phase` (breathingDisplacement on the CT's graph).
  Eigen::Vector3d move(int phase, const Eigen::Vector3d& p) const;

 private:
  const Airway& ct_;
  std::vector<BreathingPhase> phases_;
  std::vector<CenterlineDeformation> deformations_;
  std::deque<Airway> rebuilt_;
};

// One phase's position domain.
struct PhaseWorkspace {
  std::vector<InstrumentShape> shapes;        // its candidates at the depth, lowest energy first
  std::vector<Eigen::Vector3d> targetPoints;  // T^Delta moved with the tissue (one rigid shift)
  Eigen::Vector3d targetShift = Eigen::Vector3d::Zero();  // the target's move, mm
  Eigen::Vector3d site = Eigen::Vector3d::Zero();         // the biopsy site moved with its branch
  double targetShiftMm = 0, siteShiftMm = 0;              // how far they moved from the CT's, mm
};

// Each phase's candidates at `depthMm` (the same depth along the scope: the carina is held).
// Phase 0 is `instrument` (the CT's run, its tube set) on the CT's anatomy; phase j runs on
// its own anatomy with the tube moved along (deformRoute). A phase in which no shape fits
// throws InfeasibleError naming the phase.
std::vector<PhaseWorkspace> phaseWorkspaces(const BreathingAnatomies& anatomies,
                                            const InstrumentScenario& instrument,
                                            const Eigen::Vector3d& site,
                                            const std::vector<Eigen::Vector3d>& targetPoints,
                                            double depthMm, int threads = 0);

// How many of each phase's candidates (its lowest-energy ones) go into P so that phase j's
// share of P is its weight to within 1 / |P|: round(min size * w_j / max w), at least 1.
std::vector<int> phaseShares(const std::vector<int>& sizes, const std::vector<double>& weights);

// The union of the phases' scans: of phase j (viewpoints 0..) the rows of its first shares[j]
// viewpoints, renumbered after the earlier phases' shares.
Scans unionScans(const std::vector<Scans>& phases, const std::vector<int>& shares);

// Per needle (cells, in the order executed) and phase: the share of the phase's candidates
// the needle newly covers (as Algorithm 2.1's p, within the phase) and that all needles so
// far cover. Phase j's viewpoints are [offsets[j], offsets[j] + counts[j]).
struct PhaseProbabilities {
  std::vector<std::vector<double>> probability;  // (needles)(phases)
  std::vector<std::vector<double>> cumulative;   // (needles)(phases)
};
PhaseProbabilities phaseProbabilities(const CoverageProblem& problem, const std::vector<int>& cells,
                                      const std::vector<int>& offsets,
                                      const std::vector<int>& counts);

// What breathing costs a plan made on the CT's state alone: Algorithm 2.1's needles (greedy, at
// most k, stopping at `coverage`) on phase 0's rows of `scans` only (the plain plan's needles),
// and the share of each phase's candidates they cover: a candidate is covered when one of its
// rows falls into a chosen cell of phase 0's own grid.
struct CtOnlyNeedles {
  std::vector<Eigen::Vector3d> needles;  // cell centres (alpha, beta, d) as chosen, deg, deg, mm
  std::vector<double> coverage;          // (phases)
};
CtOnlyNeedles ctOnlyNeedles(const Scans& scans, const std::vector<int>& offsets,
                            const std::vector<int>& counts, const NeedleCellSize& cell, int k,
                            double coverage);

// The sheet's sentence: the CT's phase, what the ensemble assumed, the CT-to-body divergence.
// With targetShiftMm (per phase), how far the target moved in each.
std::string describeBreathing(const BreathingSettings& settings,
                              const std::vector<BreathingPhase>& phases,
                              const std::vector<double>& targetShiftMm = {});

}  // namespace endoguide
