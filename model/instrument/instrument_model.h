#pragma once
// The flexible instrument model of dissertation Chapter 1, public API: the
// shapes an endoscope (or catheter) takes at an insertion depth, with the
// exact FST (Alg. 1.3) or the approximated ~FST (Alg. 1.2 / 1.9).
//
// Conventions. The start pose is the frame of a virtual start link whose
// top is the entry point: z along the insertion direction. The instrument's
// first link is attached to it through a joint like every other link, so
// the joint at the entry counts in the energy. Insertion depth = the sum of
// the instrument's link lengths (mm from the entry to the tip). Links
// proximal to distal: shaft, sleeve 1, bending links, sleeve 2; every shaft
// link has the spec's link length except the most distal one, which takes
// the remainder (so a deeper insertion keeps every proximal link and the
// trees of successive depths share their prefix, Section 1.6).
#include <Eigen/Geometry>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "model/anatomy/airway.h"
#include "model/base/json_fields.h"
#include "model/instrument/bounding_tube.h"
#include "model/instrument/endoscope_spec.h"
#include "model/instrument/instrument_shape.h"
#include "model/instrument/model_params.h"

namespace endoguide {

// Frame of the virtual start link's top (Alg. 1.3 input L): origin at the
// entry, z along the insertion direction, x the first rotation axis.
struct StartPose {
  Eigen::Isometry3d worldFromStart = Eigen::Isometry3d::Identity();
};

// At the Airway's entry point along the trachea axis, x fixed in the world
// as the operator holds the scope (DESIGN.md): the patient's anterior (LPS
// -y) projected perpendicular to the trachea axis (if the axis runs
// antero-posteriorly: LPS +z, the head). The default of the scenario's
// "start" key. Rotation zero is then the turn the operator really makes.
constexpr const char* kStartXAxis = "anterior (LPS -y) projected perpendicular to the trachea axis";
StartPose defaultStartPose(const Airway& airway);

struct SimulationResult {
  std::vector<InstrumentShape> shapes;  // lowest energy first, distinct; empty if stuck
  long recursiveCalls = 0;              // createFST calls (the basic operation, Exp. 1.1-1.2)
  bool stuck = false;                   // no shape of this length fits
  double elapsedMs = 0;                 // wall time, ms
  double depthMm = 0;                   // the insertion depth simulated, mm
  int links = 0;                        // links of each shape
  int segments = 0;                     // ~FST sub-instruments m (Eq. 1.9); 1 for exact
  // With ModelParams::keepTentacles, ~FST only: per segment the best
  // tentacle in full (Figure 1.24 top, 1.27 left), its links only (from the
  // segment's first link), lowest-energy partial instrument of that segment.
  std::vector<InstrumentShape> tentacles;
};

// The shapes at `depthMm`. Throws InputError for a depth beyond the
// instrument (or shorter than its bending section) or a start outside the
// lumen, InfeasibleError when the enumeration passes maxRecursiveCalls.
SimulationResult simulate(const Airway& airway, const EndoscopeSpec& spec,
                          const ModelParams& params, double depthMm, const StartPose& start,
                          const BoundingTube* tube = nullptr);

struct InsertionStep {
  double depthMm = 0;       // mm
  SimulationResult result;  // shapes at this depth (lowest energy first)
};

struct InsertionResult {
  std::vector<InsertionStep> steps;  // one per depth step, up to and including the first stuck one
  double lastReachableMm = -1;       // deepest depth with a shape, mm; -1 if none
  bool stuck = false;                // the insertion stopped before `to`
  double stuckAtMm = -1;             // first depth without a shape, mm; -1 if never stuck
  long recursiveCalls = 0;           // over all steps
  double totalMs = 0;                // wall time, ms
};

// Progress callback: (step index, step count).
using InsertionProgress = std::function<void(int, int)>;

// Insertion from `fromMm` to `toMm` in `stepMm` steps (Table 1.3). A
// continuous insertion: the ~FST segments whose tentacles lie in the
// proximal, fixed part of the shaft are reused from the previous depth
// (Section 1.6), so a step costs about one closure. Stops at the first
// depth where the scope is stuck.
InsertionResult simulateInsertion(const Airway& airway, const EndoscopeSpec& spec,
                                  const ModelParams& params, double fromMm, double toMm,
                                  double stepMm, const StartPose& start,
                                  const BoundingTube* tube = nullptr,
                                  const InsertionProgress& progress = {});

// The insertion depth at which the tip touches the main carina (DESIGN.md,
// Equation 3.1): the first depth on a `stepMm` grid (from the shortest
// instrument on) at which the best shape's distal face (the disc of the tip
// diameter, Def. 1.4.7) comes within `toleranceMm` of the lumen wall at a
// wall point within one tip diameter (+ tolerance) of the carina ridge. If
// the scope gets stuck first with its tip near the ridge: the last reachable
// depth (stuck). If its tip passes the ridge's level without meeting it:
// that depth (passed). No bounding tube. InfeasibleError if the tip never
// comes near the carina before the trachea is passed.
constexpr double kCarinaTouchToleranceMm = 1.0;  // face -> wall at the touch, mm
constexpr double kCarinaTouchStepMm = 0.5;       // depth grid of the search, mm
struct CarinaTouch {
  double depthMm = 0;       // rl, mm
  bool stuck = false;       // found as the stuck depth rather than by contact
  bool passed = false;      // the tip passed the ridge's level without meeting the wall
  double tipToRidgeMm = 0;  // tip centre -> carina ridge, mm
  double faceToWallMm = 0;  // distal face -> nearest wall point at rl, mm
  Eigen::Vector3d contact = Eigen::Vector3d::Zero();  // that wall point, mm
  InstrumentShape shape;                              // the best shape at that depth
};
CarinaTouch carinaTouchDepth(const Airway& airway, const EndoscopeSpec& spec,
                             const ModelParams& params, const StartPose& start,
                             double toleranceMm = kCarinaTouchToleranceMm,
                             double stepMm = kCarinaTouchStepMm);

// The distal face's clearance to the wall (min -sdf over the face disc,
// mm) and the nearest wall point (`contact`).
double faceToWall(const SdfGrid& sdf, const InstrumentShape& shape, Eigen::Vector3d* contact);

// One instrument run as a scenario describes it (read by
// model/scenario/instrument_scenario.h): the scope, its parameters, its
// start, the optional route tube and the insertion depths.
struct InstrumentScenario {
  EndoscopeSpec spec;
  ModelParams params;
  StartPose start;
  std::optional<BoundingTube> tube;            // from "route"
  std::optional<double> depthMm;               // insertion.depth_mm
  std::optional<double> fromMm, toMm, stepMm;  // insertion.from_mm / to_mm / step_mm
};

// The shapes at `depthMm` of `instrument`; InfeasibleError saying where the
// scope got stuck (the last reachable depth and its tip) if no shape fits.
SimulationResult shapesAtDepth(const Airway& airway, const InstrumentScenario& instrument,
                               double depthMm);

}  // namespace endoguide
