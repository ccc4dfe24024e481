#pragma once
// The TBNA protocol sheet (Figure 3.7) as an A4 PDF for the bedside:
// numbered instructions with their values, the needle table, the carina
// registration view with its vertical line, one tip view per needle with
// the needle's aim point, an external overview, the cumulative probability
// chart, the inputs and the software version in the footer, and the
// research-use notice; the target's station and size, each needle's puncture
// in clinical words (airway, wall, clock hour, carina distance) and boxes
// for the passes and ROSE. cairo + pango: vector text, embedded images, no
// timestamp (the same bytes for the same inputs).
#include <Eigen/Core>
#include <filesystem>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace endoguide {

struct SheetNeedle {
  int index = 0;                    // 1-based, in the order to execute
  double alphaDeg = 0;              // shaft rotation from rotation zero, deg
  double betaDeg = 0;               // tip angle from a straight tip, deg
  double wheelDeg = 0;              // bending-wheel angle, deg
  double dMm = 0;                   // needle beyond the outlet, mm
  double probability = 0;           // in [0, 1]
  double cumulative = 0;            // in [0, 1]
  double probabilityWithError = 0;  // in [0, 1], under the execution error (Monte Carlo)
  double cumulativeWithError = 0;   // in [0, 1]
  std::string site;                 // where it goes, clinical words (pango markup; "" = no line)
};

struct SheetImage {
  cv::Mat image;                       // CV_8UC3 BGR (empty: a framed placeholder)
  std::string caption;                 // under the image
  std::optional<Eigen::Vector2d> aim;  // pixel (column, row) of the needle's aim point
  bool verticalLine = false;           // draw the vertical reference line through the centre
};

struct ProtocolSheet {
  std::string title = "TBNA protocol";
  std::string subtitle;                   // case / scenario name
  std::string records;                    // patient, author, CT (markup; "" = none)
  std::string order;                      // several targets: their order and why (markup; "")
  std::string target;                     // the target in clinical words (markup)
  std::vector<std::string> instructions;  // numbered lines, values filled in (pango markup allowed)
  std::string conventions;                // sign conventions for the operator
  std::vector<SheetNeedle> needles;
  std::string summary;        // one line under the table (coverage, greedy vs exact)
  std::string wheelNote;      // "" if the wheel table is measured; else why not (marked *)
  std::string errorNote;      // the execution error assumed, in words (markup; "" = none)
  std::string vesselNote;     // the vessel check or why there was none (markup; "" = none)
  std::string breathingNote;  // the CT's breathing phase and the ensemble (markup; "" = none)
  SheetImage carinaView;      // registration view, carina vertical
  SheetImage overview;        // external view of workspace and target
  std::vector<SheetImage> tipViews;  // (needles) tip view per needle
  // Turn by turn: one row of cells per bifurcation (markup), with its
  // thumbnails arriving and after the roll; the assumption under the table.
  std::vector<std::string> routeHeads;
  std::vector<std::vector<std::string>> routeRows;
  std::vector<std::pair<SheetImage, SheetImage>> routeImages;  // (routeRows or empty)
  std::string routeNote;
  std::vector<std::pair<std::string, std::string>> inputs;  // footer: what went in
  std::string version;                                      // endoguide version
  std::string notice =
      "For research use only. Not for clinical use: not a medical device, not validated on "
      "patients.";
};

// Writes the sheet atomically (one A4 page, more if the content needs it);
// several blocks (one per target) each start on a new page, numbered on.
void writeProtocolPdf(const std::vector<ProtocolSheet>& blocks, const std::filesystem::path& path);
void writeProtocolPdf(const ProtocolSheet& sheet, const std::filesystem::path& path);

// Escapes &, <, > for pango markup.
std::string escapeMarkup(const std::string& text);

}  // namespace endoguide
