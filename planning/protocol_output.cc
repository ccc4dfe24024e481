#include "planning/protocol_output.h"

#include <chrono>
#include <cstdio>
#include <sstream>

#include "endoguide/version.h"
#include "model/base/atomic_file.h"
#include "model/base/json_fields.h"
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

std::string recordsLine(const Protocol& p) {
  const std::string blank = "________________";
  return "<b>Patient</b> " + (p.patient.empty() ? blank : escapeMarkup(p.patient)) +
         " · <b>Plan by</b> " + (p.author.empty() ? blank : escapeMarkup(p.author)) +
         " · <b>Date</b> __________ · passes per needle: 3 boxes (three passes per station "
         "without rapid on-site evaluation), ROSE: one box";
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

nlohmann::json protocolJson(const Protocol& p) {
  const double P = double(p.workspace.size());
  nlohmann::json j;
  j["scenario"] = p.scenarioPath;
  j["name"] = p.name;
  j["version"] = kVersion;
  j["anatomy"] = p.anatomySource;
  j["proximal_extension_mm"] = p.proximalExtensionMm;
  j["proximal_extension_note"] = p.proximalNote;
  j["endoscope"] = p.spec.name;
  j["insertion_depth_mm"] = p.insertionDepthMm;
  j["carina_touch_depth_mm"] = p.carinaTouchDepthMm;
  j["rotation_site_depth_mm"] = p.rotationSiteDepthMm;
  j["biopsy_depth_mm"] = p.biopsyDepthMm;
  j["biopsy_site"] = {{"point_mm", toJson(p.site.point)},
                      {"description", p.site.description},
                      {"variant", p.distal ? "distal" : "proximal"},
                      {"tip_to_site_mm", p.tipToSiteMm}};
  j["roll_zero_deg"] = p.rollZeroDeg;
  j["roll_geometric_deg"] = orNull(p.rollGeometricDeg);
  j["roll_image_deg"] = orNull(p.rollImageDeg);
  const std::string other = p.rightBronchusImageSide == "left" ? "right" : "left";
  j["main_bronchi"] = {
      {{"bronchus", "right"},
       {"branch_id", p.mainBronchusIds[0]},
       {"image_side", p.rightBronchusImageSide}},
      {{"bronchus", "left"}, {"branch_id", p.mainBronchusIds[1]}, {"image_side", other}}};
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
  j["records"] = {{"patient", p.patient},
                  {"author", p.author},
                  {"software", std::string("endoguide ") + kVersion},
                  {"anatomy", p.anatomySource},
                  {"passes_per_needle", 3},
                  {"rose", "a box per needle, filled in by hand"}};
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
                       {"site", i < p.needleSites.size() ? siteJson(p.needleSites[i])
                                                         : nlohmann::json(nullptr)}});
  }
  j["needles"] = needles;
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
  j["sign_conventions"] = p.conventions;
  nlohmann::json t = nlohmann::json::object();
  for (const auto& [k, v] : p.timingsMs) t[k] = v;
  j["timings_ms"] = t;
  return j;
}

ProtocolSheet protocolSheet(const Protocol& p) {
  ProtocolSheet s;
  s.subtitle = p.name + " · " + p.spec.name;
  s.records = recordsLine(p);
  s.target = targetLine(p);
  fillRoute(p, s);
  s.instructions = p.instructionMarkup;
  s.conventions = escapeMarkup(p.conventions);
  for (std::size_t i = 0; i < p.needles.size(); ++i) {
    const ProtocolNeedle& n = p.needles[i];
    s.needles.push_back({n.index, n.alphaDeg, n.betaDeg, n.wheelDeg, n.dMm, n.probability,
                         n.cumulative, i < p.needleSites.size() ? siteLine(p.needleSites[i]) : ""});
  }
  const double P = double(p.workspace.size());
  char b[400];
  std::snprintf(b, sizeof b,
                "%d needle(s) cover %s of %d candidate positions (%s can reach the target at all). "
                "Greedy k = %d: %s, exact: %s%s.",
                int(p.needles.size()), pct(p.greedyCovered / P).c_str(), int(P),
                pct(p.coverable / P).c_str(), p.exactK, pct(p.greedyCovered / P).c_str(),
                pct(p.exactCovered / P).c_str(), p.exactOptimal ? "" : " (search budget reached)");
  s.summary = b;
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
      {"candidates", std::to_string(p.workspace.size())},
      {"cells", cell},
      {"tip model", p.settings.tipModel == TipModel::Free ? "f_free" : "f_coll"},
      {"k", std::to_string(p.settings.k)}};
  s.version = kVersion;
  return s;
}

std::vector<std::filesystem::path> writeProtocolOutputs(const Protocol& p,
                                                        const std::filesystem::path& dir) {
  makeOutputDirectories(dir / "views");  // taken back if the run fails
  std::vector<std::filesystem::path> written;
  for (const ProtocolView& v : p.views) {
    writePng(dir / "views" / v.name, withAimMark(v));
    written.push_back(dir / "views" / v.name);
  }
  for (const ProtocolView& v : p.routeViews) {
    writePng(dir / "views" / v.name, v.image);
    written.push_back(dir / "views" / v.name);
  }
  writeScansCsv(p.scans, dir / "scans.csv");
  written.push_back(dir / "scans.csv");
  writeProtocolPdf(protocolSheet(p), dir / "protocol.pdf");
  written.push_back(dir / "protocol.pdf");
  writeTextAtomically(dir / "protocol.json", protocolJson(p).dump(1) + "\n");
  written.push_back(dir / "protocol.json");
  return written;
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
  o << "needle  alpha  wheel  (beta)   d mm   prob    cum\n";
  for (const ProtocolNeedle& n : p.needles) {
    std::snprintf(b, sizeof b, "%6d %+6.0f %+6.0f  (%4.0f) %6.0f %6.1f%% %6.1f%%\n", n.index,
                  n.alphaDeg, n.wheelDeg, n.betaDeg, n.dMm, 100 * n.probability,
                  100 * n.cumulative);
    o << b;
  }
  const double P = double(p.workspace.size());
  std::snprintf(b, sizeof b, "greedy vs exact (k = %d): %.1f%% vs %.1f%%%s\n", p.exactK,
                100 * p.greedyCovered / P, 100 * p.exactCovered / P,
                p.exactOptimal ? "" : " (budget)");
  o << b;
  return o.str();
}

}  // namespace endoguide
