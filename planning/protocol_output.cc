#include "planning/protocol_output.h"

#include <chrono>
#include <cstdio>
#include <future>
#include <sstream>

#include "endoguide/version.h"
#include "model/base/atomic_file.h"
#include "model/base/json_fields.h"
#include "model/base/parallel_tasks.h"
#include "planning/protocol_views.h"
#include "render/video.h"

namespace endoguide {

namespace {

std::string fmtMm(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g mm", v);
  return b;
}

nlohmann::json orNull(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

std::string pct(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f %%", 100 * v);
  return b;
}

nlohmann::json stationJson(const LymphStation& st) {
  return {{"iaslc", st.station},
          {"name", st.name},
          {"rule", st.rule},
          {"nearest_airway", st.airway},
          {"height_above_carina_mm", st.heightMm},
          {"wall_distance_mm", st.wallDistanceMm}};
}

nlohmann::json metricsJson(const TargetMetrics& m) {
  return {{"centre_mm", toJson(m.centre)},
          {"diameters_mm", toJson(m.diametersMm)},
          {"short_axis_mm", m.shortAxisMm},
          {"volume_ml", m.volumeMl},
          {"method", "ellipsoid of the target points' second moments"}};
}

nlohmann::json orNull(const std::optional<int>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

nlohmann::json siteJson(const NeedleSite& s) {
  if (!s.reachesWall) return {{"reaches_wall", false}};
  return {{"reaches_wall", true},
          {"puncture_mm", toJson(s.puncture)},
          {"airway", s.airway},
          {"branch_id", s.branchId},
          {"wall", s.wall},
          {"carina", s.carina},
          {"from_carina_mm", s.fromCarinaMm},
          {"relation", s.distalOfCarina ? "distal" : "proximal"},
          {"cartilage_interspaces", orNull(s.interspaces)},
          {"clock_hour", orNull(s.clockHour)},
          {"clock", clockText(s.clockHour)},
          {"wall_angle_deg", s.wallAngleDeg},
          {"outlet_to_wall_mm", s.outletToWallMm},
          {"needle_beyond_wall_mm", s.needleBeyondWallMm},
          {"max_beyond_wall_mm", s.maxBeyondWallMm},
          {"target_near_mm", orNull(s.nearMm)},
          {"target_centre_mm", s.centreMm},
          {"target_far_mm", orNull(s.farMm)},
          {"line_to_target_mm", s.lineToTargetMm},
          {"wang", s.wang}};
}

std::string fmt0(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

// The vessel check in words for the sheet (markup).
std::string vesselLine(const Protocol& p) {
  if (!p.vesselsChecked)
    return "<b>Vessels not checked</b>: " + escapeMarkup(p.vesselNote) +
           ". Check the vessels near the target on a contrast CT before the puncture.";
  char b[300];
  std::snprintf(
      b, sizeof b,
      "<b>Vessels</b> (contrast CT): %s; needle tracks passing within %.1f mm of a vessel "
      "left out before choosing the needles (%d of %d scans). ",
      escapeMarkup(p.vesselNote).c_str(), p.settings.vesselMarginMm, p.vesselScansRejected,
      p.vesselScansBefore);
  return b + (p.vesselNoGo.empty() ? std::string("No clock sector at the site is no-go.")
                                   : "<b>No-go at the site: " + escapeMarkup(p.vesselNoGo) +
                                         "</b> (most tracks to the target there pass a vessel).");
}

// The breathing ensemble in words for the sheet (markup; "" without one).
std::string breathingLine(const Protocol& p) {
  if (!p.breathing) return "";
  std::vector<BreathingPhase> phases;
  std::vector<double> shifts;
  for (const ProtocolPhase& ph : p.phases)
    phases.push_back(ph.phase), shifts.push_back(ph.targetShiftMm);
  std::string line =
      "<b>Breathing</b>: " + escapeMarkup(describeBreathing(*p.breathing, phases, shifts));
  if (p.phases.size() > 1 && !p.needles.empty()) {
    line += " <b>Coverage by state</b>:";
    char b[160];
    for (std::size_t j = 0; j < p.phases.size(); ++j) {
      std::snprintf(b, sizeof b, "%s %s %.0f %%", j ? "," : "",
                    escapeMarkup(p.phases[j].phase.name).c_str(),
                    100 * p.needles.back().phaseCumulative[j]);
      line += b;
    }
    line +=
        " (each needle's p by state under its row); the needles planned on the CT's state "
        "alone would cover";
    for (std::size_t j = 0; j < p.phases.size(); ++j) {
      std::snprintf(b, sizeof b, "%s %.0f %%", j ? "," : "", 100 * p.phases[j].ctOnlyCoverage);
      line += b;
    }
    line += ".";
  }
  return line;
}

// Each needle's p per breathing phase, one phrase ("" without breathing).
std::string phaseLine(const Protocol& p, const ProtocolNeedle& n) {
  if (n.phaseProbability.size() < 2) return "";
  std::string line = "p by state: ";
  char b[96];
  for (std::size_t j = 0; j < n.phaseProbability.size(); ++j) {
    std::snprintf(b, sizeof b, "%s%s %.0f %%", j ? " · " : "",
                  escapeMarkup(p.phases[j].phase.name).c_str(), 100 * n.phaseProbability[j]);
    line += b;
  }
  return line;
}

// One line under the needle's row on the sheet.
std::string siteLine(const NeedleSite& s) {
  if (!s.reachesWall)
    return "<span foreground='#b81414'>the needle does not reach the wall within its "
           "length</span>";
  std::string line = "<b>" + escapeMarkup(s.airway.empty() ? "unnamed bronchus" : s.airway) +
                     "</b>, " + s.wall + " wall, <b>" + clockText(s.clockHour) +
                     "</b> at rotation zero · " + fmt0("%.0f mm ", s.fromCarinaMm) +
                     (s.distalOfCarina ? "distal" : "proximal") + " of the " +
                     escapeMarkup(s.carina);
  if (s.interspaces) line += " (≈ " + std::to_string(*s.interspaces) + " cartilage interspaces)";
  line += " · " + fmt0("%.0f° to the wall", s.wallAngleDeg) + " · target ";
  if (s.nearMm && s.farMm)
    line += fmt0("%.0f", std::max(0.0, *s.nearMm)) + "–" + fmt0("%.0f mm", *s.farMm) +
            fmt0(" (centre %.0f mm) beyond the wall, ", s.centreMm);
  else
    line += fmt0("centre %.0f mm beyond the wall, ", s.centreMm) +
            fmt0("the needle's line %.1f mm beside it, ", s.lineToTargetMm);
  line += fmt0("needle tip at %.0f mm", s.needleBeyondWallMm);
  if (s.maxBeyondWallMm > 0) line += fmt0(" (reach %.0f mm)", s.maxBeyondWallMm);
  if (!s.wang.empty()) line += " · Wang " + s.wang;
  return line;
}

std::string targetLine(const Protocol& p) {
  const TargetMetrics& m = p.targetMetrics;
  std::string line = "<b>Target</b>: ";
  if (!p.station.station.empty())
    line +=
        "IASLC station <b>" + p.station.station + "</b> (" + escapeMarkup(p.station.name) + ") · ";
  line += fmt0("%.0f", m.diametersMm.x()) + " × " + fmt0("%.0f", m.diametersMm.y()) + " × " +
          fmt0("%.0f mm", m.diametersMm.z()) + fmt0(", short axis %.0f mm", m.shortAxisMm) +
          fmt0(", %.1f mL", m.volumeMl) + " · biopsy site " + escapeMarkup(p.site.description);
  if (!p.station.rule.empty())
    line +=
        "<span foreground='#737379' size='smaller'> · station by: " + escapeMarkup(p.station.rule) +
        "</span>";
  return line;
}

const char* const kRouteAssumption =
    "image orientation carried from rotation zero along the route's centerline by parallel "
    "transport, each roll kept: the shaft transmits torque without twisting (model "
    "assumption); roll + = clockwise as the operator sees it; flexion = the branching angle "
    "(tip up after the roll), clipped by the scope's bending range in practice";

void fillRoute(const Protocol& p, ProtocolSheet& s) {
  if (p.route.empty()) return;
  s.routeHeads = {"#", "take", "opening at", "roll", "tip up", "at"};
  for (std::size_t i = 0; i < p.route.size(); ++i) {
    const RouteStep& r = p.route[i];
    s.routeRows.push_back(
        {std::to_string(i + 1) + fmt0(" (gen. %.0f)", r.generation),
         "<b>" + escapeMarkup(r.take) + "</b>" +
             (r.other.empty() ? ""
                              : "<span size='smaller'> (not " + escapeMarkup(r.other) + ")</span>"),
         clockText(r.clockBefore), "<b>" + fmt0("%+.0f°", r.rollDeg) + "</b>",
         fmt0("%.0f°", r.flexDeg), fmt0("%.0f mm past the main carina", r.pastCarinaMm)});
  }
  if (p.routeViews.size() == 2 * p.route.size())
    for (std::size_t i = 0; i < p.route.size(); ++i)
      s.routeImages.push_back({SheetImage{p.routeViews[2 * i].image, "", std::nullopt, true},
                               SheetImage{p.routeViews[2 * i + 1].image, "", std::nullopt, true}});
  s.routeNote = escapeMarkup(std::string("Route: ") + kRouteAssumption + ".");
}

const char* const kNotInHeader = "not in the header";

// A CT record as the sheet prints it: the value, else "not in the header".
std::string orNotInHeader(const std::string& v) {
  return v.empty() ? std::string("<i>") + kNotInHeader + "</i>" : escapeMarkup(v);
}

std::string ctRecords(const CtMetadata& m) {
  std::string line = " · <b>Study</b> " + orNotInHeader(m.studyId) + " · <b>CT</b> " +
                     orNotInHeader(m.studyDate) + ", slice thickness " +
                     (m.sliceThicknessMm ? fmt0("%g mm", *m.sliceThicknessMm) : orNotInHeader("")) +
                     ", contrast " + orNotInHeader(m.contrast);
  if (!m.description.empty()) line += " (" + m.format + ": " + escapeMarkup(m.description) + ")";
  return line;
}

// The patient as printed: --patient, else the CT's PatientID.
std::string patientOf(const Protocol& p, std::string* from = nullptr) {
  std::string by, who;
  if (!p.patient.empty())
    by = "--patient", who = p.patient;
  else if (p.ct && !p.ct->patientId.empty())
    by = "CT header", who = p.ct->patientId;
  if (from) *from = by;
  return who;
}

std::string recordsLine(const Protocol& p) {
  const std::string blank = "________________";
  const std::string patient = patientOf(p);
  return "<b>Patient</b> " +
         (!patient.empty() ? escapeMarkup(patient)
          : p.ct           ? orNotInHeader("") + " " + blank
                           : blank) +
         (p.ct ? ctRecords(*p.ct) : "") + " · <b>Plan by</b> " +
         (p.author.empty() ? blank : escapeMarkup(p.author)) +
         " · <b>Date</b> __________ · passes per needle: 3 boxes (three passes per station "
         "without rapid on-site evaluation), ROSE: one box";
}

nlohmann::json recordsJson(const Protocol& p) {
  std::string from;
  const std::string patient = patientOf(p, &from);
  nlohmann::json j = {
      {"patient", patient},
      {"patient_from", from.empty() ? nlohmann::json(nullptr) : nlohmann::json(from)},
      {"author", p.author},
      {"software", std::string("endoguide ") + kVersion},
      {"anatomy", p.anatomySource},
      {"passes_per_needle", 3},
      {"rose", "a box per needle, filled in by hand"}};
  if (!p.ct) {
    j["ct"] = nullptr;
    return j;
  }
  const CtMetadata& m = *p.ct;
  auto text = [](const std::string& v) {
    return v.empty() ? nlohmann::json(nullptr) : nlohmann::json(v);
  };
  j["ct"] = {{"format", m.format},
             {"patient_id", text(m.patientId)},
             {"study_id", text(m.studyId)},
             {"study_date", text(m.studyDate)},
             {"slice_thickness_mm",
              m.sliceThicknessMm ? nlohmann::json(*m.sliceThicknessMm) : nlohmann::json(nullptr)},
             {"contrast", text(m.contrast)},
             {"description", text(m.description)},
             {"null_means", kNotInHeader}};
  return j;
}

}  // namespace

std::vector<std::string> protocolAssumptions(const Protocol& p) {
  std::vector<std::string> a = {
      std::string("start pose: the scope's x axis (image up for positive wheel angles) is ") +
          kStartXAxis + ", the natural hold (DESIGN.md; not in the text)",
      "carina touch: the tip's flat face within " + fmtMm(kCarinaTouchToleranceMm) +
          " of the wall near the ridge, depths searched every " + fmtMm(kCarinaTouchStepMm),
  };
  if (!p.spec.wheelCalibrationMeasured)
    a.push_back("bending wheel: not calibrated, wheel angle = tip angle");
  for (const std::string& s : p.spec.assumptions) a.push_back("endoscope: " + s);
  return a;
}

namespace {

// What every target's block shares: the scenario, the scope, the registration, the records.
nlohmann::json sharedJson(const Protocol& p) {
  nlohmann::json j;
  j["scenario"] = p.scenarioPath;
  j["name"] = p.name;
  j["version"] = kVersion;
  j["anatomy"] = p.anatomySource;
  j["proximal_extension_mm"] = p.proximalExtensionMm;
  j["proximal_extension_note"] = p.proximalNote;
  j["endoscope"] = p.spec.name;
  j["carina_touch_depth_mm"] = p.carinaTouchDepthMm;
  j["rotation_site_depth_mm"] = p.rotationSiteDepthMm;
  j["roll_zero_deg"] = p.rollZeroDeg;
  j["roll_geometric_deg"] = orNull(p.rollGeometricDeg);
  j["roll_image_deg"] = orNull(p.rollImageDeg);
  const std::string other = p.rightBronchusImageSide == "left" ? "right" : "left";
  j["main_bronchi"] = {
      {{"bronchus", "right"},
       {"branch_id", p.mainBronchusIds[0]},
       {"image_side", p.rightBronchusImageSide}},
      {{"bronchus", "left"}, {"branch_id", p.mainBronchusIds[1]}, {"image_side", other}}};
  j["main_bronchi_named_by"] = p.mainBronchiNamedBy;
  j["carina_touch"] = {
      {"by", p.carinaTouchBy},
      {"tolerance_mm", kCarinaTouchToleranceMm},
      {"step_mm", kCarinaTouchStepMm},
      {"face_to_wall_mm", p.carinaFaceToWallMm},
      {"contact_mm", {p.carinaContact.x(), p.carinaContact.y(), p.carinaContact.z()}}};
  j["model"] = modelParamsToJson(p.params, p.spec);
  j["start_x_axis"] = kStartXAxis;
  j["wheel_calibrated"] = p.spec.wheelCalibrationMeasured;
  j["wheel_calibration_source"] = p.spec.wheelCalibrationSource;
  j["assumptions"] = protocolAssumptions(p);
  j["records"] = recordsJson(p);
  j["primary_side"] =
      p.primarySide.empty() ? nlohmann::json(nullptr) : nlohmann::json(p.primarySide);
  j["staging_order"] = stagingOrderBasis(p.primarySide);
  j["sign_conventions"] = p.conventions;
  return j;
}

// One target's block: its target, site, route, needles and instructions.
nlohmann::json targetJson(const Protocol& p) {
  const double P = double(p.workspace.size());
  nlohmann::json j;
  j["insertion_depth_mm"] = p.insertionDepthMm;
  j["biopsy_depth_mm"] = p.biopsyDepthMm;
  j["biopsy_site"] = {{"point_mm", toJson(p.site.point)},
                      {"description", p.site.description},
                      {"variant", p.distal ? "distal" : "proximal"},
                      {"tip_to_site_mm", p.tipToSiteMm}};
  j["candidates"] = int(p.workspace.size());
  j["coverable"] = P > 0 ? p.coverable / P : 0.0;
  j["cell"] = {p.settings.cell.alphaDeg, p.settings.cell.betaDeg, p.settings.cell.dMm};
  j["cells"] = p.cells;
  j["tip_model"] = p.settings.tipModel == TipModel::Free ? "free" : "collision";
  j["wall_margin_mm"] = p.settings.wallMarginMm;
  j["target"] = {{"description", p.target.description},
                 {"points", int(p.targetPoints.size())},
                 {"station", stationJson(p.station)},
                 {"metrics", metricsJson(p.targetMetrics)}};
  j["scan_rows"] = p.scans.rows();
  nlohmann::json route = nlohmann::json::array();
  for (std::size_t i = 0; i < p.route.size(); ++i) {
    const RouteStep& r = p.route[i];
    route.push_back({{"step", int(i) + 1},
                     {"generation", r.generation},
                     {"take", r.take},
                     {"branch_id", r.branchId},
                     {"other", r.other},
                     {"past_main_carina_mm", r.pastCarinaMm},
                     {"opening_clock_hour", r.clockBefore},
                     {"roll_deg", r.rollDeg},
                     {"flex_deg", r.flexDeg}});
  }
  j["route"] = {{"steps", route}, {"assumption", kRouteAssumption}};
  nlohmann::json needles = nlohmann::json::array();
  for (std::size_t i = 0; i < p.needles.size(); ++i) {
    const ProtocolNeedle& n = p.needles[i];
    needles.push_back({{"index", n.index},
                       {"alpha_deg", n.alphaDeg},
                       {"beta_deg", n.betaDeg},
                       {"wheel_deg", n.wheelDeg},
                       {"needle_mm", n.dMm},
                       {"probability", n.probability},
                       {"cumulative", n.cumulative},
                       {"viewpoints", n.viewpoints},
                       {"probability_with_error", n.probabilityWithError},
                       {"cumulative_with_error", n.cumulativeWithError},
                       {"alone_with_error", n.aloneWithError},
                       {"vessel_clearance_mm", orNull(n.vesselClearanceMm)},
                       {"site", i < p.needleSites.size() ? siteJson(p.needleSites[i])
                                                         : nlohmann::json(nullptr)}});
    if (p.breathing) {
      needles.back()["phase_probability"] = n.phaseProbability;
      needles.back()["phase_cumulative"] = n.phaseCumulative;
    }
  }
  j["needles"] = needles;
  const ExecutionError& e = p.settings.executionError;
  j["execution_error"] = {{"rotation_zero_deg", e.rotationZeroDeg},
                          {"alpha_deg", e.alphaDeg},
                          {"wheel_deg", e.wheelDeg},
                          {"needle_mm", e.needleMm},
                          {"depth_mm", e.depthMm},
                          {"samples", p.errorSamples},
                          {"seed", e.seed},
                          {"source", e.source},
                          {"in_words", describeExecutionError(e)}};
  j["objective"] = p.settings.expectedObjective ? "expected" : "greedy";
  if (p.breathing) {
    nlohmann::json phases = nlohmann::json::array();
    std::vector<BreathingPhase> list;
    std::vector<double> shifts;
    for (std::size_t i = 0; i < p.phases.size(); ++i) {
      const ProtocolPhase& ph = p.phases[i];
      list.push_back(ph.phase), shifts.push_back(ph.targetShiftMm);
      phases.push_back(
          {{"name", ph.phase.name},
           {"state", ph.phase.state},
           {"length_scale", ph.phase.scale},
           {"weight", ph.phase.weight},
           {"candidates_fitted", ph.fitted},
           {"candidates", ph.candidates},
           {"first_candidate", ph.offset},
           {"target_shift_mm", ph.targetShiftMm},
           {"site_shift_mm", ph.siteShiftMm},
           {"tip_to_site_mm", ph.tipToSiteMm},
           {"coverage", p.needles.empty() ? 0.0 : p.needles.back().phaseCumulative.at(i)},
           {"coverage_by_ct_only_needles", ph.ctOnlyCoverage}});
    }
    j["breathing"] = {{"phases_requested", p.breathing->phases},
                      {"amplitude", p.breathing->amplitude},
                      {"ct_phase", p.breathing->ctInspiration ? "inspiration" : "expiration"},
                      {"phases", phases},
                      {"in_words", describeBreathing(*p.breathing, list, shifts)}};
    nlohmann::json alone = nlohmann::json::array();
    for (const Eigen::Vector3d& c : p.ctOnlyNeedles) alone.push_back(toJson(c));
    j["breathing"]["ct_only_needles_alpha_beta_d"] = alone;
  }
  j["vessels"] = {{"checked", p.vesselsChecked},
                  {"note", p.vesselNote},
                  {"margin_mm", p.settings.vesselMarginMm},
                  {"scans_before", p.vesselScansBefore},
                  {"scans_excluded", p.vesselScansRejected},
                  {"no_go_clock_hours", p.vesselNoGo}};
  if (p.settings.expectedObjective) {
    nlohmann::json g = nlohmann::json::array();
    for (const Eigen::Vector3d& c : p.greedyNeedles) g.push_back(toJson(c));
    j["greedy_for_comparison"] = {{"needles_alpha_beta_d", g},
                                  {"coverage", p.greedyNominal},
                                  {"coverage_with_error", p.greedyWithError},
                                  {"fresh_seed",
                                   {{"seed", p.settings.executionError.seed + 1},
                                    {"greedy_with_error", p.greedyWithErrorFresh},
                                    {"expected_with_error", p.expectedWithErrorFresh}}}};
  }
  j["k"] = p.settings.k;
  j["coverage_requested"] = p.settings.coverage;
  j["greedy_vs_exact"] = {{"k", p.exactK},
                          {"greedy", P > 0 ? p.greedyCovered / P : 0.0},
                          {"exact", P > 0 ? p.exactCovered / P : 0.0},
                          {"exact_proven_optimal", p.exactOptimal}};
  nlohmann::json cover = {{"coverage", p.settings.coverage}};
  if (p.setCoverNeedles) {
    cover["needles"] = *p.setCoverNeedles;
    cover["reached"] = p.setCoverCovered / P;
    cover["proven_minimal"] = p.setCoverOptimal;
  } else {
    cover["needles"] = nullptr;
    cover["reached"] = nullptr;
    cover["note"] = "no set of needles reaches this coverage: only " + pct(p.coverable / P) +
                    " of the candidate positions can reach the target at all";
  }
  j["set_cover"] = cover;
  j["instructions"] = p.instructions;
  nlohmann::json t = nlohmann::json::object();
  for (const auto& [k, v] : p.timingsMs) t[k] = v;
  j["timings_ms"] = t;
  return j;
}

// File names of a target's outputs: unchanged for one target, "target-<i>-" before them for
// several.
std::string outputName(const Protocol& p, const std::string& name) {
  return p.targetCount > 1 ? "target-" + std::to_string(p.targetIndex) + "-" + name : name;
}

}  // namespace

nlohmann::json protocolJson(const std::vector<Protocol>& plans) {
  nlohmann::json j = sharedJson(plans.front());
  j.update(targetJson(plans.front()));  // the single-target fields: the first target's
  nlohmann::json targets = nlohmann::json::array();
  for (const Protocol& p : plans) {
    nlohmann::json t = targetJson(p);
    t["index"] = p.targetIndex;
    t["name"] = p.targetName;
    t["scenario_field"] = p.target.field;
    t["order"] = {{"rank", p.order.rank},
                  {"n_level",
                   p.order.level.empty() ? nlohmann::json(nullptr) : nlohmann::json(p.order.level)},
                  {"reason", p.order.reason},
                  {"carina_distance_mm", p.carinaDistanceMm}};
    nlohmann::json views = nlohmann::json::array();
    for (const ProtocolView& v : p.views) views.push_back("views/" + outputName(p, v.name));
    for (const ProtocolView& v : p.routeViews) views.push_back("views/" + outputName(p, v.name));
    t["files"] = {{"scans", outputName(p, "scans.csv")}, {"views", views}};
    targets.push_back(t);
  }
  j["targets"] = targets;
  return j;
}

ProtocolSheet protocolSheet(const Protocol& p) {
  ProtocolSheet s;
  s.subtitle = p.name + " · " + p.spec.name;
  s.records = recordsLine(p);
  s.target = targetLine(p);
  if (p.targetCount > 1) {
    s.title = "TBNA protocol · target " + std::to_string(p.targetIndex) + " of " +
              std::to_string(p.targetCount);
    s.target = "<b>Target " + std::to_string(p.targetIndex) + " of " +
               std::to_string(p.targetCount) + "</b> · " + escapeMarkup(p.targetName) + " · " +
               escapeMarkup(p.order.reason) +
               fmt0(", %.0f mm from the main carina", p.carinaDistanceMm) + "\n" + s.target;
  }
  fillRoute(p, s);
  s.instructions = p.instructionMarkup;
  s.conventions = escapeMarkup(p.conventions);
  for (std::size_t i = 0; i < p.needles.size(); ++i) {
    const ProtocolNeedle& n = p.needles[i];
    std::string site = i < p.needleSites.size() ? siteLine(p.needleSites[i]) : "";
    if (n.vesselClearanceMm)
      site += (site.empty() ? "" : " · ") + fmt0("nearest vessel ≥ %.1f mm", *n.vesselClearanceMm);
    if (const std::string ph = phaseLine(p, n); !ph.empty())
      site += (site.empty() ? "" : " · ") + ph;
    s.needles.push_back({n.index, n.alphaDeg, n.betaDeg, n.wheelDeg, n.dMm, n.probability,
                         n.cumulative, n.probabilityWithError, n.cumulativeWithError, site});
  }
  const double P = double(p.workspace.size());
  const double planned = p.needles.empty() ? 0 : p.needles.back().cumulative;
  const double withError = p.needles.empty() ? 0 : p.needles.back().cumulativeWithError;
  char b[600];
  std::snprintf(b, sizeof b,
                "%d needle(s) cover %s of %d candidate positions (%s can reach the target at all), "
                "%s with the execution error. Greedy k = %d: %s, exact: %s%s.",
                int(p.needles.size()), pct(planned).c_str(), int(P), pct(p.coverable / P).c_str(),
                pct(withError).c_str(), p.exactK, pct(p.greedyCovered / P).c_str(),
                pct(p.exactCovered / P).c_str(), p.exactOptimal ? "" : " (search budget reached)");
  s.summary = b;
  if (p.settings.expectedObjective) {
    std::snprintf(b, sizeof b,
                  " Needles chosen for the most expected hits under the execution error; the plain "
                  "greedy's %d needle(s) would cover %s, %s with the error.",
                  int(p.greedyNeedles.size()), pct(p.greedyNominal).c_str(),
                  pct(p.greedyWithError).c_str());
    s.summary += b;
  }
  std::snprintf(b, sizeof b,
                " With-error probabilities: Monte Carlo over the candidate positions, %d samples "
                "(±0.5 %% at 95 %%), seed %llu.",
                p.errorSamples, (unsigned long long)p.settings.executionError.seed);
  s.errorNote = escapeMarkup(describeExecutionError(p.settings.executionError) + b);
  s.vesselNote = vesselLine(p);
  s.breathingNote = breathingLine(p);
  if (!p.spec.wheelCalibrationMeasured)
    s.wheelNote = escapeMarkup(
        "Bending wheel not calibrated for the " + p.spec.name +
        ": the wheel angle is the tip angle (a placeholder table" +
        (p.spec.wheelCalibrationSource.empty() ? "" : ": " + p.spec.wheelCalibrationSource) +
        "). Section 1.4.2 asks for a measured table.");
  if (p.setCoverNeedles)
    s.summary += " " + pct(p.settings.coverage) + " need " + std::to_string(*p.setCoverNeedles) +
                 " needle(s)" + (p.setCoverOptimal ? "." : " (greedy bound).");
  for (const ProtocolView& v : p.views) {
    const SheetImage im{v.image, escapeMarkup(v.caption), v.aim, false};
    if (v.name == "carina.png")
      s.carinaView = im;
    else if (v.name == "overview.png")
      s.overview = im;
    else
      s.tipViews.push_back(im);
  }
  char cell[96];
  std::snprintf(cell, sizeof cell, "%g° × %g° × %g mm", p.settings.cell.alphaDeg,
                p.settings.cell.betaDeg, p.settings.cell.dMm);
  char depth[128];
  std::snprintf(depth, sizeof depth,
                "touch %.0f mm, site %.0f mm, l = %.0f mm, rotation zero %+.1f°",
                p.carinaTouchDepthMm, p.biopsyDepthMm, p.insertionDepthMm, p.rollZeroDeg);
  s.inputs = {
      {"scenario", p.scenarioPath},
      {"anatomy", p.anatomySource + (p.proximalNote.empty() ? "" : "; " + p.proximalNote)},
      {"endoscope",
       p.spec.name + (p.spec.file.empty()
                          ? ""
                          : " (" + std::filesystem::path(p.spec.file).filename().string() + ")")},
      {"target", p.target.description},
      {"biopsy site", p.site.description},
      {"model", depth},
      {"candidates",
       std::to_string(p.workspace.size()) +
           (p.phases.size() > 1 ? " over " + std::to_string(p.phases.size()) + " breathing states"
                                : "")},
      {"cells", cell},
      {"tip model", p.settings.tipModel == TipModel::Free ? "f_free" : "f_coll"},
      {"k", std::to_string(p.settings.k)}};
  s.version = kVersion;
  return s;
}

std::vector<ProtocolSheet> protocolSheets(const std::vector<Protocol>& plans) {
  std::vector<ProtocolSheet> sheets;
  for (const Protocol& p : plans) sheets.push_back(protocolSheet(p));
  if (plans.size() > 1) {  // the order, once, on the first block
    std::string order =
        "<b>Order</b> (" + escapeMarkup(stagingOrderBasis(plans[0].primarySide)) + "):";
    for (const Protocol& p : plans)
      order += std::string(p.targetIndex > 1 ? ";" : "") + " " + std::to_string(p.targetIndex) +
               ". " + escapeMarkup(p.targetName) +
               (p.station.station.empty()
                    ? ""
                    : " (" + p.station.station +
                          (p.order.level.empty() ? "" : ", " + p.order.level) + ")");
    order += " · registration (steps 1-5) once, on the first block";
    sheets.front().order = order;
  }
  return sheets;
}

std::vector<std::filesystem::path> writeProtocolOutputs(const std::vector<Protocol>& plans,
                                                        const std::filesystem::path& dir) {
  const auto t0 = std::chrono::steady_clock::now();
  makeOutputDirectories(dir / "views");  // taken back if the run fails
  // The sheet (cairo's deflate of every picture: the longest file) on a second thread while
  // this one writes the PNGs, scans.csv and protocol.json; inline with one thread. Each file
  // is its own, so the bytes do not depend on it.
  const std::filesystem::path pdf = dir / "protocol.pdf";
  const bool beside = workerCount(0) > 1;
  std::future<void> sheet =
      std::async(beside ? std::launch::async : std::launch::deferred,
                 [&plans, &pdf] { writeProtocolPdf(protocolSheets(plans), pdf); });
  std::vector<std::filesystem::path> written;
  try {
    for (const Protocol& p : plans) {
      for (const ProtocolView& v : p.views) {
        written.push_back(dir / "views" / outputName(p, v.name));
        writePng(written.back(), withAimMark(v));
      }
      for (const ProtocolView& v : p.routeViews) {
        written.push_back(dir / "views" / outputName(p, v.name));
        writePng(written.back(), v.image);
      }
      written.push_back(dir / outputName(p, "scans.csv"));
      if (p.scansCsvText.empty())
        writeScansCsv(p.scans, written.back());
      else
        writeTextAtomically(written.back(), p.scansCsvText);
    }
  } catch (...) {
    if (beside) sheet.wait();  // its own error, if any, is dropped: this one is reported
    throw;
  }
  sheet.get();
  written.push_back(pdf);
  // The time to write everything before protocol.json goes into it, beside the stages.
  nlohmann::json json = protocolJson(plans);
  const double writeMs =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  json["timings_ms"]["write_outputs"] = writeMs;
  json["targets"][0]["timings_ms"]["write_outputs"] = writeMs;
  writeTextAtomically(dir / "protocol.json", json.dump(1) + "\n");
  written.push_back(dir / "protocol.json");
  return written;
}

std::string protocolSummaryText(const std::vector<Protocol>& plans) {
  std::string out;
  for (const Protocol& p : plans) {
    if (plans.size() > 1)
      out += "target " + std::to_string(p.targetIndex) + " of " + std::to_string(p.targetCount) +
             ": " + p.targetName + ", station " +
             (p.station.station.empty() ? "-" : p.station.station) + " (" + p.order.reason + ")\n";
    out += protocolSummaryText(p);
  }
  return out;
}

std::string protocolSummaryText(const Protocol& p) {
  std::ostringstream o;
  char b[256];
  std::snprintf(
      b, sizeof b,
      "%s: carina touch %.0f mm, rotation zero %+.1f deg, biopsy site %.0f mm (l = %.0f mm, %s)\n",
      p.spec.name.c_str(), p.carinaTouchDepthMm, p.rollZeroDeg, p.biopsyDepthMm, p.insertionDepthMm,
      p.distal ? "distal" : "proximal");
  o << b;
  std::snprintf(b, sizeof b, "%zu candidate positions, %zu scan rows, %d cells\n",
                p.workspace.size(), p.scans.rows(), p.cells);
  o << b;
  o << "needle  alpha  wheel  (beta)   d mm   prob    cum  prob+err cum+err\n";
  for (const ProtocolNeedle& n : p.needles) {
    std::snprintf(b, sizeof b,
                  "%6d %+6.0f %+6.0f  (%4.0f) %6.0f %6.1f%% %6.1f%%  %6.1f%% %6.1f%%\n", n.index,
                  n.alphaDeg, n.wheelDeg, n.betaDeg, n.dMm, 100 * n.probability, 100 * n.cumulative,
                  100 * n.probabilityWithError, 100 * n.cumulativeWithError);
    o << b;
  }
  const double P = double(p.workspace.size());
  std::snprintf(b, sizeof b, "greedy vs exact (k = %d): %.1f%% vs %.1f%%%s\n", p.exactK,
                100 * p.greedyCovered / P, 100 * p.exactCovered / P,
                p.exactOptimal ? "" : " (budget)");
  o << b;
  if (!p.phases.empty() && !p.needles.empty()) {
    o << "breathing: coverage by phase";
    for (std::size_t j = 0; j < p.phases.size(); ++j) {
      std::snprintf(b, sizeof b, "%s %s %.1f%% (%d candidates)", j ? "," : "",
                    p.phases[j].phase.name.c_str(), 100 * p.needles.back().phaseCumulative[j],
                    p.phases[j].candidates);
      o << b;
    }
    o << "\n";
  }
  return o.str();
}

}  // namespace endoguide
