#pragma once
// Model validation (dissertation Section 1.5.2, Experiment 1.4, Appendix
// A.2): the shapes of a simulation (`endoguide simulate` JSON) against the
// measured marker positions of a real instrument (CSV x,y,z in mm, any
// frame). Each shape's joint chain is registered rigidly to the markers
// (model/geometry/rigid_registration.h) and scored by the modified
// Hausdorff distance; the best shape is the one of the smallest MHD.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "model/geometry/rigid_registration.h"

namespace endoguide {

// Markers, one "x,y,z" (mm) per line; '#' comments, blank lines and one
// header line are skipped. InputError "file:line: ..." on anything else,
// fewer than 3 markers, or markers on one line (no rotation follows from them).
Points3 readMarkersCsv(const std::string& path);

struct SimulatedShapes {
  std::vector<Points3> curves;   // (shapes) joint chains: link origins and the tip, mm
  std::vector<double> energies;  // (shapes) deformation energy
  double depthMm = 0;            // insertion depth of the simulation, mm
  std::string endoscope;         // its name
};
// The shapes of a `simulate` result; InputError naming the field
// ("shapes[2].links[0].origin_mm"); InfeasibleError for a stuck run (no shape).
SimulatedShapes readSimulatedShapes(const std::string& path);

struct ShapeValidation {
  int shape = 0;                              // index into SimulatedShapes
  CurveRegistration registration;             // markers -> the shape's (world) frame
  Points3 registered;                         // (markers) markers in the shape's frame, mm
  std::vector<PolylinePoint> closest;         // (markers) their closest points on the shape
  double coveredFromMm = 0, coveredToMm = 0;  // arc length of the shape the markers cover, mm
  HausdorffDistances mhd;  // a = registered markers, b = the covered part of the shape
};

struct ValidationResult {
  std::vector<ShapeValidation> shapes;  // one per validated shape
  int best = 0;                         // index into `shapes`: smallest MHD
  PlaneFit markerPlane;                 // the markers' plane (Appendix A.1), mm
};

// Validates shape `only` (>= 0) or every shape (-1).
ValidationResult validateShapes(const SimulatedShapes& shapes, const Points3& markers,
                                int only = -1);

// validation.json's content (documented in planning/README.md).
nlohmann::json validationJson(const ValidationResult& r, const SimulatedShapes& shapes,
                              const Points3& markers, const std::string& shapesFile,
                              const std::string& markersFile);

// validation.json, markers.csv, validation.png, validation.svg into `dir`
// (created), each atomically; returns the paths.
std::vector<std::filesystem::path> writeValidationOutputs(const ValidationResult& r,
                                                          const SimulatedShapes& shapes,
                                                          const Points3& markers,
                                                          const nlohmann::json& json,
                                                          const std::filesystem::path& dir);

}  // namespace endoguide
