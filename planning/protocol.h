#pragma once
// The TBNA protocol (Section 3.2, Algorithm 3.1 createTBNAprotocol): the
// carina registration, the insertion depth l to the biopsy site b (Eq.
// 3.1), the workspace at that depth as the initial position domain P, and
// the k-needle strategy (Chapter 2) with the instructions of Figure 3.7.
#include <Eigen/Core>
#include <array>
#include <functional>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "model/anatomy/airway_labels.h"
#include "model/anatomy/lymph_stations.h"
#include "model/ct/ct_volume.h"
#include "model/instrument/instrument_model.h"
#include "planning/breathing.h"
#include "planning/k_coverage.h"
#include "planning/needle_site.h"
#include "planning/protocol_inputs.h"
#include "planning/protocol_order.h"
#include "planning/route_steps.h"
#include "planning/scans.h"
#include "planning/target.h"
#include "render/render_settings.h"

namespace endoguide {

struct ProtocolNeedle {
  int index = 0;           // 1-based, the order to execute (decreasing probability)
  double alphaDeg = 0;     // shaft rotation from rotation zero (cell centre), deg
  double betaDeg = 0;      // tip angle from a straight tip (cell centre), deg
  double wheelDeg = 0;     // bending-wheel angle for beta (calibration table), deg
  double dMm = 0;          // needle length beyond the outlet (cell centre), mm
  double probability = 0;  // |V_i| / |P| after removing earlier needles' viewpoints
  double cumulative = 0;   // sum of the probabilities so far
  int viewpoints = 0;      // |V_i|, viewpoints newly covered
  int representative = 0;  // covered viewpoint of lowest energy (0-based), for its tip view
  // Under the execution error (planning/execution_error.h), Monte Carlo:
  double probabilityWithError = 0;  // hits, and no earlier needle did
  double cumulativeWithError = 0;   // any needle so far hits
  double aloneWithError = 0;        // this needle's own hit probability
  // The least clearance of its planned tracks (the scans in its cell) from a vessel of the
  // contrast CT, mm (capped at the map's 40 mm); none without a vessel check.
  std::optional<double> vesselClearanceMm = std::nullopt;
  // Breathing (planning/breathing.h), per phase (empty without "anatomy.breathing"): the share
  // of the phase's candidates this needle newly covers, and all needles so far.
  std::vector<double> phaseProbability = {}, phaseCumulative = {};
};

// One breathing phase of the ensemble P was drawn from.
struct ProtocolPhase {
  BreathingPhase phase;
  int fitted = 0;      // its candidates at the biopsy depth
  int candidates = 0;  // of those in P (its lowest-energy ones: its weight's share)
  int offset = 0;      // its first viewpoint in P (0-based)
  Eigen::Vector3d targetShift = Eigen::Vector3d::Zero();  // the target's move (with the tissue)
  double targetShiftMm = 0, siteShiftMm = 0;              // the target and biopsy site moved, mm
  double tipToSiteMm = 0;     // its best shape's tip -> its biopsy site, mm
  double ctOnlyCoverage = 0;  // of its candidates, by the needles planned on the CT's state alone
};

struct ProtocolView {
  std::string name;  // file name under views/, e.g. "needle-1.png"
  cv::Mat image;     // BGR
  std::string caption;
  std::optional<Eigen::Vector2d> aim;  // pixel of the needle's aim point
};

struct Protocol {
  // Inputs.
  std::string scenarioPath, name, anatomySource;
  double proximalExtensionMm = 0;  // airway added above the anatomy's top cut up to r, mm
  std::string proximalNote;        // that, in words ("" when nothing was added)
  EndoscopeSpec spec;
  ModelParams params;  // the instrument model's parameters (workspace mode, p, ...)
  TargetInput target;
  BiopsySiteInput site;
  NeedleSettings settings;
  std::vector<Eigen::Vector3d> targetPoints;  // T^Delta, world mm
  std::string patient, author;   // the sheet's records (--patient, --author; "" = not given)
  std::optional<CtMetadata> ct;  // the CT anatomy's header records (nullopt: not a CT)

  // Several targets (planning/protocol_order.h): this one's block on the sheet.
  int targetIndex = 1, targetCount = 1;  // 1-based place in the staging order, of how many
  int fileIndex = -1;                    // its place in the scenario's "targets" (-1: "target")
  std::string targetName;                // the entry's "name" ("" for a lone "target")
  std::string primarySide;               // scenario "primary_side" ("" = not given)
  TargetOrder order;                     // N level (or station tier) and why
  double carinaDistanceMm = 0;           // target centre -> main carina, mm
  double previousMoveMm = 0;  // the previous target's stopper move (its step 6), mm; 0 if first

  // The target in clinical terms (model/anatomy/lymph_stations.h).
  AirwayLabels labels;          // bronchial names of the anatomy's branches
  LymphStation station;         // IASLC station of the target's centre
  TargetMetrics targetMetrics;  // diameters, short axis, volume

  // Registration (Section 3.2.3).
  double carinaTouchDepthMm = 0;   // rl: reference point r -> carina touch, mm
  double rotationSiteDepthMm = 0;  // rl - 30 mm
  double rollZeroDeg = 0;          // rotation zero, deg
  std::optional<double> rollGeometricDeg, rollImageDeg;
  std::string rightBronchusImageSide;  // "left" / "right": where the right main bronchus opens
  std::array<int, 2> mainBronchusIds{-1, -1};  // branch ids of the right and left main bronchi
  std::string mainBronchiNamedBy;  // how right was told from left (anatomy or world direction)
  Eigen::Vector3d carinaContact = Eigen::Vector3d::Zero();  // wall point the tip face meets, mm
  double carinaFaceToWallMm = 0;  // the face's clearance there (<= the touch tolerance), mm
  std::string carinaTouchBy;      // "contact", "stuck" or "passed" (instrument_model.h)

  // Insertion (Eq. 3.1).
  double biopsyDepthMm = 0;      // rb: r -> biopsy site, mm
  double insertionDepthMm = 0;   // l = |rb - rl|, mm
  bool distal = true;            // b distal of the rotation site (Figure 3.7, left column)
  double tipToSiteMm = 0;        // best shape's tip -> b at rb, mm
  std::vector<RouteStep> route;  // turn by turn from the rotation site to b

  // The needle strategy (Chapter 2).
  std::vector<InstrumentShape> workspace;  // P: candidate shapes at rb, lowest energy first
  // Breathing: the settings ("anatomy.breathing"; nullopt: the CT's anatomy only) and the
  // phases whose candidates P unites, in order (P is phase 0's, then phase 1's, ...).
  std::optional<BreathingSettings> breathing;
  std::vector<ProtocolPhase> phases;
  std::vector<Eigen::Vector3d> ctOnlyNeedles;  // those needles (alpha, beta, d), for comparison
  Scans scans;
  std::string scansCsvText;  // scansCsv(scans), made while the views are drawn ("": not yet)
  int cells = 0;             // non-empty cells of N^Delta
  int coverable = 0;         // viewpoints any cell covers
  std::vector<ProtocolNeedle> needles;
  int errorSamples = 0;  // Monte Carlo samples behind the *WithError figures
  // needles.objective "expected": the plain greedy's needles for comparison (cells' centres
  // alpha, beta, d; nominal and under-error coverage of P).
  std::vector<Eigen::Vector3d> greedyNeedles;
  double greedyNominal = 0, greedyWithError = 0;
  // Both needle sets under the error on fresh draws (seed + 1), for an unbiased comparison.
  double greedyWithErrorFresh = 0, expectedWithErrorFresh = 0;
  // Vessels (contrast CT, model/ct/ct_vessels.h, planning/vessel_clearance.h).
  bool vesselsChecked = false;  // false: not a CT, or no contrast (vesselNote says which)
  std::string vesselNote;       // what the vessel map found, or why there was none
  int vesselScansRejected = 0, vesselScansBefore = 0;  // scans within the margin, of all
  std::string vesselNoGo;              // clock hours where most tracks pass a vessel ("" if none)
  std::vector<float> scanClearanceMm;  // (scans rows, after exclusion) each track's, mm
  double alphaWindowDeg = 0;  // the scans' alpha window centre (needle_scans.h), before exclusion
  std::vector<NeedleSite> needleSites;  // (needles) where each goes, in clinical words
  int exactK = 0;                       // the greedy-vs-exact comparison at this k
  int greedyCovered = 0, exactCovered = 0;
  bool exactOptimal = true;
  std::optional<int>
      setCoverNeedles;  // fewest needles reaching settings.coverage; none if unreachable
  int setCoverCovered = 0;
  bool setCoverOptimal = true;

  // Presentation.
  std::vector<std::string> instructions;       // plain text, values filled in
  std::vector<std::string> instructionMarkup;  // the same for the sheet (pango markup)
  std::string conventions;                     // sign conventions in words
  std::vector<ProtocolView> views;             // carina, overview, needle-1 ...
  std::vector<ProtocolView> routeViews;        // (2 x route) arriving / after the roll, per step
  std::vector<std::pair<std::string, double>> timingsMs;  // in the order run
};

// Stage callback: (stage index, stage count, what).
using ProtocolProgress = std::function<void(int, int, const std::string&)>;

struct PlanOptions {
  std::optional<int> k;            // --k overrides needles.k
  std::optional<double> coverage;  // --coverage overrides needles.coverage
  bool render = true;              // false: no views (and no PDF pictures)
  int defaultWorkspace = 150;      // p when the scenario's "model" has none (Figure 1.28)
  std::string patient, author;     // --patient, --author: printed on the sheet as given
  // Draw the pictures on the process's render thread beside the planner (planning/render_worker.h;
  // inline when the model has one thread). Only for a process that draws nothing on any other
  // thread (`plan`, `demo`): the shared GL context is current on one thread.
  bool renderWorker = false;
};

// Algorithm 3.1 on a scenario file, for each of its targets in the staging
// order (planning/protocol_order.h), the carina registration done once.
// InputError for bad input (file and field named), InfeasibleError when no
// plan exists for a target (say which and where the scope got stuck).
std::vector<Protocol> planProtocols(const std::string& scenarioPath, const PlanOptions& options,
                                    const ProtocolProgress& progress = {});

// The instructions of Figure 3.7 for both variants, values filled in.
void writeInstructions(Protocol& p);

}  // namespace endoguide
